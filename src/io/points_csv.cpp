#include "bbn/io/points_csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "bbn/core/error.hpp"
#include "bbn/io/file.hpp"
#include "bbn/io/output.hpp"

namespace bbn::io {

std::string format_points(const SampleSet& s, const std::vector<ExtraColumn>& extra,
                          const std::vector<ExtraColumn>& leading) {
  fmt::memory_buffer b;
  static const char* axes[] = {"x", "y", "z"};
  for (const auto& e : leading) fmt::format_to(std::back_inserter(b), "{},", e.name);
  for (int d = 0; d < s.position_dim; ++d)
    fmt::format_to(std::back_inserter(b), "{}{}", d ? "," : "", axes[d]);
  for (int k = 0; k < s.feature_dim; ++k) fmt::format_to(std::back_inserter(b), ",v{}", k);
  if (s.adaptive()) fmt::format_to(std::back_inserter(b), ",radius");
  for (const auto& e : extra) fmt::format_to(std::back_inserter(b), ",{}", e.name);
  b.push_back('\n');
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto p = s.position(i), v = s.feature(i);
    for (const auto& e : leading) fmt::format_to(std::back_inserter(b), "{},", e.values[i]);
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
  write_output(path, Format::Csv, format_points(s, extra));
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

namespace {
// A header as the user would want to see it in a message: unprintable bytes escaped.
std::string printable(std::string_view line) {
  std::string out;
  for (unsigned char c : line.substr(0, 120)) {
    if (c >= 0x20 && c < 0x7f)
      out.push_back(char(c));
    else
      out += fmt::format("\\x{:02x}", c);
  }
  if (line.size() > 120) out += "...";
  return out;
}

// The next line of `text` from `pos` (without its '\n'); false at the end.
bool next_line(std::string_view text, std::size_t& pos, std::string_view& line) {
  if (pos >= text.size()) return false;
  const std::size_t e = std::min(text.find('\n', pos), text.size());
  line = text.substr(pos, e - pos);
  pos = e + 1;
  return true;
}
}  // namespace

SampleSet read_points(const std::string& path, std::vector<ExtraColumn>* others) {
  return parse_points(read_input(path, "points file"), input_name(path), others);
}

SampleSet parse_points(std::string_view text, const std::string& name,
                       std::vector<ExtraColumn>* others) {
  if (text.substr(0, 3) == "\xef\xbb\xbf") text.remove_prefix(3);  // UTF-8 byte-order mark
  std::size_t pos = 0;
  std::string_view first;
  if (!next_line(text, pos, first) || first.find_first_not_of(" \t\r") == std::string_view::npos)
    throw InputError(fmt::format("'{}' is empty: expected a header line such as x,y,v0", name));
  const std::string line0(first);
  const auto header = split(line0);
  int np = 0, nv = 0, radius_col = -1;
  std::vector<int> pos_col(3, -1), feat_col, other_col;
  for (int c = 0; c < int(header.size()); ++c) {
    const std::string& h = header[c];
    int* slot = nullptr;
    if (h == "x")
      slot = &pos_col[0];
    else if (h == "y")
      slot = &pos_col[1];
    else if (h == "z")
      slot = &pos_col[2];
    else if (h == "radius")
      slot = &radius_col;
    else if (h.size() >= 2 && h.size() <= 4 && h[0] == 'v' &&
             std::all_of(h.begin() + 1, h.end(),
                         [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; })) {
      const int k = std::stoi(h.substr(1));
      if (k >= kMaxFeatureColumns)
        throw InputError(fmt::format("'{}': feature column {}: at most {} feature columns", name, h,
                                     kMaxFeatureColumns));
      if (k >= int(feat_col.size())) feat_col.resize(k + 1, -1);
      slot = &feat_col[k];
    }
    if (slot) {
      if (*slot >= 0)
        throw InputError(fmt::format("'{}': the header names column {} twice", name, h));
      *slot = c;
    } else {
      other_col.push_back(c);
    }
  }
  if (pos_col[0] < 0 || pos_col[1] < 0)
    throw InputError(fmt::format("'{}': the header must name columns x and y (got '{}')", name,
                                 printable(first)));
  np = pos_col[2] >= 0 ? 3 : 2;
  nv = int(feat_col.size());
  for (int k = 0; k < nv; ++k)
    if (feat_col[k] < 0)
      throw InputError(fmt::format("'{}': feature column v{} is missing", name, k));
  SampleSet s(np, nv);
  if (others) {
    others->clear();
    for (int c : other_col) others->push_back({header[std::size_t(c)], {}});
  }
  std::vector<double> row(header.size());
  std::string_view view;
  for (std::size_t lineno = 2; next_line(text, pos, view); ++lineno) {
    if (view.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    const auto cells = split(std::string(view));
    if (cells.size() != header.size())
      throw InputError(fmt::format("'{}' line {}: {} values, the header has {}", name, lineno,
                                   cells.size(), header.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string& t = cells[c];
      double v = 0;
      const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
      if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(v))
        throw InputError(
            fmt::format("'{}' line {}: '{}' is not a finite number", name, lineno, printable(t)));
      row[c] = v;
    }
    for (int d = 0; d < np; ++d) s.positions.push_back(row[pos_col[d]]);
    for (int k = 0; k < nv; ++k) s.features.push_back(row[feat_col[k]]);
    if (radius_col >= 0) {
      if (!(row[radius_col] > 0))
        throw InputError(
            fmt::format("'{}' line {}: radius {} is not positive", name, lineno, row[radius_col]));
      s.radius.push_back(row[radius_col]);
    }
    if (others)
      for (std::size_t k = 0; k < other_col.size(); ++k)
        (*others)[k].values.push_back(row[std::size_t(other_col[k])]);
  }
  if (s.empty()) throw InputError(fmt::format("'{}' has a header but no samples", name));
  return s;
}

}  // namespace bbn::io
