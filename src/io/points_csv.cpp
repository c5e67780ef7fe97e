#include "bbn/io/points_csv.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"

namespace bbn::io {

std::string format_points(const SampleSet& s, const std::vector<ExtraColumn>& extra) {
  fmt::memory_buffer b;
  static const char* axes[] = {"x", "y", "z"};
  for (int d = 0; d < s.position_dim; ++d)
    fmt::format_to(std::back_inserter(b), "{}{}", d ? "," : "", axes[d]);
  for (int k = 0; k < s.feature_dim; ++k) fmt::format_to(std::back_inserter(b), ",v{}", k);
  if (s.adaptive()) fmt::format_to(std::back_inserter(b), ",radius");
  for (const auto& e : extra) fmt::format_to(std::back_inserter(b), ",{}", e.name);
  b.push_back('\n');
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto p = s.position(i), v = s.feature(i);
    for (int d = 0; d < s.position_dim; ++d)
      fmt::format_to(std::back_inserter(b), "{}{}", d ? "," : "", p[d]);
    for (double x : v) fmt::format_to(std::back_inserter(b), ",{}", x);
    if (s.adaptive()) fmt::format_to(std::back_inserter(b), ",{}", s.radius[i]);
    for (const auto& e : extra) fmt::format_to(std::back_inserter(b), ",{}", e.values[i]);
    b.push_back('\n');
  }
  return fmt::to_string(b);
}

void write_points(const std::string& path, const SampleSet& s,
                  const std::vector<ExtraColumn>& extra) {
  write_atomically(path, format_points(s, extra));
}

namespace {
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur), cur.clear();
    } else if (c != '\r' && c != ' ' && c != '\t') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}
}  // namespace

SampleSet read_points(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot open points file '{}'", path));
  std::string line;
  if (!std::getline(in, line))
    throw InputError(fmt::format("'{}' is empty: expected a header line such as x,y,v0", path));
  const auto header = split(line);
  int np = 0, nv = 0, radius_col = -1;
  std::vector<int> pos_col(3, -1), feat_col;
  for (int c = 0; c < int(header.size()); ++c) {
    const std::string& h = header[c];
    if (h == "x")
      pos_col[0] = c;
    else if (h == "y")
      pos_col[1] = c;
    else if (h == "z")
      pos_col[2] = c;
    else if (h == "radius")
      radius_col = c;
    else if (h.size() >= 2 && h[0] == 'v' && std::all_of(h.begin() + 1, h.end(), ::isdigit)) {
      const int k = std::stoi(h.substr(1));
      if (k >= int(feat_col.size())) feat_col.resize(k + 1, -1);
      feat_col[k] = c;
    }
  }
  if (pos_col[0] < 0 || pos_col[1] < 0)
    throw InputError(
        fmt::format("'{}': the header must name columns x and y (got '{}')", path, line));
  np = pos_col[2] >= 0 ? 3 : 2;
  nv = int(feat_col.size());
  for (int k = 0; k < nv; ++k)
    if (feat_col[k] < 0)
      throw InputError(fmt::format("'{}': feature column v{} is missing", path, k));
  SampleSet s(np, nv);
  std::vector<double> row(header.size());
  for (std::size_t lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty() || line == "\r") continue;
    const auto cells = split(line);
    if (cells.size() != header.size())
      throw InputError(fmt::format("'{}' line {}: {} values, the header has {}", path, lineno,
                                   cells.size(), header.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string& t = cells[c];
      double v = 0;
      const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
      if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(v))
        throw InputError(fmt::format("'{}' line {}: '{}' is not a finite number", path, lineno, t));
      row[c] = v;
    }
    for (int d = 0; d < np; ++d) s.positions.push_back(row[pos_col[d]]);
    for (int k = 0; k < nv; ++k) s.features.push_back(row[feat_col[k]]);
    if (radius_col >= 0) s.radius.push_back(row[radius_col]);
  }
  if (s.empty()) throw InputError(fmt::format("'{}' has a header but no samples", path));
  return s;
}

}  // namespace bbn::io
