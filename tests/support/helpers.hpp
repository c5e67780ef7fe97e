#pragma once
// Small helpers shared by the tests: brute-force checks that do not reuse the code under test,
// temporary folders and running the bbn binary.
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "bbn/core/metric.hpp"
#include "bbn/core/sample_set.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace bbn::test {

/// Smallest pairwise bilateral distance / threshold over all pairs, O(N²): 1 or more means no
/// conflict. Toroidal differences when `torus` (unit period).
double min_conflict_ratio(const SampleSet& s, const BilateralMetric& m, double radius,
                          ConflictRule rule, bool torus, double width = 1, double height = 1);

/// A fresh empty directory under the system's temp folder.
std::string temp_dir(const std::string& name);

struct RunResult {
  int exit_code = 0;
  std::string out, err;
};
/// Runs the bbn CLI with the given arguments (shell-quoted by the caller where needed).
RunResult run_cli(const std::string& args);
/// Expects the CLI to refuse `args` as bad input should be: a non-zero exit and exactly one line on
/// stderr, which contains `needle` (GoogleTest expectations).
void expect_refused(const std::string& args, const std::string& needle);

bool file_exists(const std::string& path);
/// Copies data/NAME of the source tree into `dir`; returns the copy's path.
std::string copy_data(const std::string& dir, const std::string& name);
/// How many times `what` occurs in `s` (overlapping occurrences counted).
std::size_t count(const std::string& s, const std::string& what);
/// The points of every `<path d="M… L…">` of an SVG, in order (x0 y0 x1 y1 …).
std::vector<std::vector<double>> svg_paths(const std::string& svg);
/// Whether `program` is an executable name found in one of $PATH's directories.
bool on_path(const std::string& program);
std::string read_file(const std::string& path);
/// Writes `bytes` to `path` as they are (binary), replacing the file.
void write_bytes(const std::string& path, const std::string& bytes);
/// The JSON document in the file at `path` (a --report); throws nlohmann's parse_error if it is
/// not.
nlohmann::json read_json(const std::string& path);
/// The number of '\n' in `s` (lines of a text file whose last line is terminated).
int count_lines(const std::string& s);

/// The message of the InputError `f` throws, or "no error".
std::string error_of(const std::function<void()>& f);
/// Path of a file under the source tree (data/camera.png...).
std::string source_path(const std::string& rel);

}  // namespace bbn::test
