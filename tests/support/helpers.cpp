#include "support/helpers.hpp"

#include "bbn/core/error.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace bbn::test {

double min_conflict_ratio(const SampleSet& s, const BilateralMetric& m, double radius,
                          ConflictRule rule, bool torus, double width, double height) {
  double worst = std::numeric_limits<double>::infinity();
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      double dp[2] = {s.positions[2 * i] - s.positions[2 * j],
                      s.positions[2 * i + 1] - s.positions[2 * j + 1]};
      if (torus) {
        dp[0] -= width * std::round(dp[0] / width);
        dp[1] -= height * std::round(dp[1] / height);
      }
      double dv[4] = {0, 0, 0, 0};
      for (int k = 0; k < s.feature_dim; ++k)
        dv[k] = s.features[i * s.feature_dim + k] - s.features[j * s.feature_dim + k];
      const double d = m.distance({dp, 2}, {dv, std::size_t(s.feature_dim)});
      const double t = s.adaptive() ? conflict_threshold(rule, s.radius[i], s.radius[j]) : radius;
      worst = std::min(worst, d / t);
    }
  return worst;
}

std::string temp_dir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path p =
      fs::temp_directory_path() / ("bbn-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

void expect_refused(const std::string& args, const std::string& needle) {
  const auto r = run_cli(args);
  EXPECT_NE(r.exit_code, 0) << args;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\n" << r.err;
}

RunResult run_cli(const std::string& args) {
  const std::string dir = temp_dir("cli-run");
  const std::string out = dir + "/out", err = dir + "/err";
  const std::string cmd =
      std::string(BBN_CLI) + " " + args + " >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

std::string copy_data(const std::string& dir, const std::string& name) {
  std::ifstream src(source_path("data/" + name), std::ios::binary);
  const std::string dst = dir + "/" + name;
  std::ofstream(dst, std::ios::binary) << src.rdbuf();
  return dst;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

std::vector<std::vector<double>> svg_paths(const std::string& svg) {
  std::vector<std::vector<double>> out;
  const std::string tag = "<path d=\"";
  for (std::size_t p = svg.find(tag); p != std::string::npos; p = svg.find(tag, p + 1)) {
    const std::size_t from = p + tag.size();
    std::string s = svg.substr(from, svg.find('"', from) - from);
    for (char& c : s)
      if (c == 'M' || c == 'L') c = ' ';
    std::istringstream in(s);
    std::vector<double> xy;
    for (double v; in >> v;) xy.push_back(v);
    out.push_back(std::move(xy));
  }
  return out;
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::istringstream dirs(path);
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && std::filesystem::exists(std::filesystem::path(d) / program)) return true;
  return false;
}

bool file_exists(const std::string& path) {
  return std::filesystem::exists(path);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

nlohmann::json read_json(const std::string& path) {
  return nlohmann::json::parse(read_file(path));
}

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

std::string source_path(const std::string& rel) {
  return std::string(BBN_SOURCE_DIR) + "/" + rel;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace bbn::test
