// Same input, same output whatever --threads (README): every command run at --threads 1, 2 and 2
// again writes byte-identical files, and its JSON report is the same apart from the timing keys
// and `threads`. Floating-point sums combined in an order that depends on the schedule (per-thread
// partial sums, an auto partitioner) break this in the last digits, so the reports are compared
// exactly (every digit the JSON writer prints), not within a tolerance.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "support/helpers.hpp"

namespace bbn {
namespace {

namespace fs = std::filesystem;

const std::set<std::string> kTimingKeys = {"seconds",      "samples_per_second", "relax_seconds",
                                           "path_seconds", "peak_memory_mib",    "threads"};

void drop_timing(nlohmann::json& j) {
  if (j.is_object()) {
    for (const std::string& k : kTimingKeys) j.erase(k);
    for (auto& [k, v] : j.items()) drop_timing(v);
  } else if (j.is_array()) {
    for (auto& v : j) drop_timing(v);
  }
}

// Runs `bbn ARGS --threads T`, ARGS writing its outputs into OUT (every run the same directory, so
// that paths quoted in the reports agree); returns every file written there, by name.
std::map<std::string, std::string> run_outputs(const std::string& out, const std::string& args,
                                               int threads) {
  fs::remove_all(out);
  fs::create_directories(out);
  const auto r = test::run_cli(args + " --threads " + std::to_string(threads));
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(out))
    files[e.path().filename().string()] = test::read_file(e.path().string());
  return files;
}

// ARGS at --threads 1, 2 and 2: the same files (at least `expected`), byte for byte; reports
// (*.json) equal but for the timing keys. "OUT" in ARGS stands for the output directory.
void expect_thread_independent(const std::string& name, std::string args,
                               const std::set<std::string>& expected) {
  const std::string out = test::temp_dir("determinism-" + name) + "/out";
  for (std::size_t p; (p = args.find("OUT")) != std::string::npos;) args.replace(p, 3, out);
  const auto one = run_outputs(out, args, 1);
  for (const std::string& f : expected) EXPECT_TRUE(one.count(f)) << name << ": no " << f;
  int run = 0;
  for (int threads : {2, 2}) {
    ++run;
    const auto other = run_outputs(out, args, threads);
    ASSERT_EQ(other.size(), one.size()) << name << " run " << run;
    for (const auto& [file, bytes] : one) {
      ASSERT_TRUE(other.count(file)) << name << ": " << file << " missing at --threads 2";
      const std::string& b = other.at(file);
      if (file.ends_with(".json")) {
        nlohmann::json ja = nlohmann::json::parse(bytes), jb = nlohmann::json::parse(b);
        drop_timing(ja), drop_timing(jb);
        EXPECT_EQ(ja, jb) << name << ": " << file << " (--threads 1 vs 2, run " << run
                          << ") differs: " << nlohmann::json::diff(ja, jb).dump();
      } else {
        EXPECT_TRUE(bytes == b) << name << ": " << file << " (--threads 1 vs 2, run " << run
                                << ") differs";
      }
    }
  }
}

std::string camera() {
  return test::source_path("data/camera.png");
}

// A points file made once (its own thread independence is checked by the sampling tests).
std::string make_points(const std::string& name, const std::string& args) {
  const std::string path = test::temp_dir("determinism-in-" + name) + "/points.csv";
  const auto r = test::run_cli("sample " + args + " -o " + path);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return path;
}

TEST(Determinism, AnalyzeBilateralCameraSetAnyThreadCount) {
  // 5000 points: the spectrum is gridded (NUFFT), the DDA bilateral.
  const std::string pts =
      make_points("camera", "--domain image:" + camera() + " -n 5000 --seed 3 --sigma-v 9");
  expect_thread_independent(
      "analyze-camera",
      "analyze " + pts + " --domain image:" + camera() +
          " --sigma-v 9 --spectrum OUT/s.png --dda OUT/d.png --radial OUT/r.csv"
          " --overview OUT/o.png --report OUT/r.json",
      {"s.png", "d.png", "r.csv", "r_dda.csv", "r_mean.png", "r_dda_anisotropy.png", "o.png",
       "r.json"});
}

TEST(Determinism, AnalyzeTorusAndAdaptiveSetsAnyThreadCount) {
  // 2000 points on the torus: the exact spectrum and the uniform DDA.
  const std::string torus = make_points("torus", "--domain torus --sigma-v inf -n 2000 --seed 4");
  expect_thread_independent("analyze-torus",
                            "analyze " + torus +
                                " --domain torus --sigma-v inf --spectrum OUT/s.png --dda OUT/d.png"
                                " --radial OUT/r.csv --report OUT/r.json",
                            {"s.png", "d.png", "r.csv", "r_dda.csv", "r.json"});
  // Adaptive radii (a radius column): the adaptive DDA.
  const std::string adaptive = make_points(
      "adaptive", "--domain image:" + camera() + " --importance darkness -n 3000 --sigma-v inf");
  expect_thread_independent("analyze-adaptive",
                            "analyze " + adaptive + " --domain image:" + camera() +
                                " --sigma-v inf --dda OUT/d.png --radial OUT/r.csv"
                                " --report OUT/r.json",
                            {"d.png", "r.csv", "r.json"});
}

TEST(Determinism, SampleDartThrowingAnyThreadCount) {
  expect_thread_independent(
      "sample-camera",
      "sample --domain image:" + camera() + " -n 5000 --seed 3 -o OUT/p.csv --report OUT/r.json",
      {"p.csv", "r.json"});
  expect_thread_independent("sample-torus",
                            "sample --domain torus --sigma-v inf -n 20000 --seed 5 -o OUT/p.csv"
                            " --report OUT/r.json",
                            {"p.csv", "r.json"});
}

TEST(Determinism, SampleRelaxedAnyThreadCount) {
  for (const char* relax : {"ccvt", "lloyd"})
    expect_thread_independent(std::string("sample-") + relax,
                              std::string("sample --domain square --feature step --resolution 128"
                                          " -n 1000 --seed 2 --relax ") +
                                  relax + " --iterations 5 -o OUT/p.csv --report OUT/r.json",
                              {"p.csv", "r.json"});
  // σv = ∞ Lloyd with 50 iterations: L-BFGS and the relocation rounds.
  expect_thread_independent("sample-lloyd-torus",
                            "sample --domain torus --resolution 128 --sigma-v inf -n 300 --seed 2"
                            " --relax lloyd --iterations 50 -o OUT/p.csv --report OUT/r.json",
                            {"p.csv", "r.json"});
}

TEST(Determinism, StippleAnyThreadCount) {
  expect_thread_independent("stipple",
                            "stipple " + camera() +
                                " -n 3000 --seed 2 -o OUT/s.svg --png OUT/s.png --points OUT/p.csv"
                                " --report OUT/r.json",
                            {"s.svg", "s.png", "p.csv", "r.json"});
  expect_thread_independent("stipple-plotter",
                            "stipple " + camera() +
                                " -n 3000 --seed 2 --dots uniform --plotter -o OUT/s.svg"
                                " --png OUT/s.png --report OUT/r.json",
                            {"s.svg", "s.png", "r.json"});
  expect_thread_independent("stipple-plotter-fill",
                            "stipple " + camera() +
                                " -n 2000 --seed 2 --plotter fill=spiral -o OUT/s.svg"
                                " --report OUT/r.json",
                            {"s.svg", "r.json"});
  expect_thread_independent("stipple-plotter-tsp-color",
                            "stipple " + camera() +
                                " -n 2000 --seed 2 --feature rgb --color --plotter tsp,pens=3"
                                " -o OUT/s.svg --report OUT/r.json",
                            {"s.svg", "r.json"});
}

TEST(Determinism, CompareAnyThreadCount) {
  expect_thread_independent(
      "compare", "compare " + camera() + " -n 3000 --seed 2 -o OUT/c.png --report OUT/r.json",
      {"c.png", "r.json"});
}

}  // namespace
}  // namespace bbn
