#pragma once
// What `bbn sample` and the Python module's bbn.sample share: the arguments, and the run after
// they are checked (options → dart throwing or --init → relaxation → the report's keys), so that
// both give the same samples and the same report for the same options.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "anisotropy_args.hpp"
#include "bbn/core/raster.hpp"
#include "bbn/core/sample_set.hpp"
#include "bbn/synthesis/dart_throwing.hpp"
#include "bbn/synthesis/relaxation.hpp"
#include "common.hpp"
#include "sigma_v_map_args.hpp"

namespace bbn::cli {

struct SampleArgs {
  DomainArgs domain;
  long long n = 0;
  std::string sigma_v = "9";
  std::string seed = "1";
  std::string output, report, conflict = "mean", importance;
  double radius = 0, rho_target = 0.75, max_ratio = 8;
  int threads = 0;
  std::string relax, init;  // --relax lloyd|ccvt, --init points.csv
  double relocate_below = RelaxationOptions{}.relocate_below;  // --relocate-below
  double relocate_first = RelaxationOptions{}.relocate_first;  // --relocate-first
  int iterations = 10;
  SampleLimitArgs limits;
  AnisotropyArgs anisotropy;  // --anisotropy, --anisotropy-ratio
  SigmaVMapArgs sigma_v_map;  // --sigma-v-map
  bool maximal = false;       // --maximal
  long long maximal_target = 0;
  double maximal_resolution = DartThrowingOptions{}.maximal_resolution;
};

/// The images of a run that are not files (the Python module's arrays); nullptr: read the files
/// the arguments name.
struct SampleImages {
  /// The domain's image in grey, for --importance darkness|brightness when the domain was not
  /// read from a file.
  const Raster* grey = nullptr;
  /// The importance map itself (grey, values in [0, 1]) instead of the file --importance names;
  /// `importance_name` names it in messages.
  const Raster* importance = nullptr;
  std::string importance_name;
  bool progress = false;  ///< progress bars on stderr (when it is a terminal)
};

struct SampleOutcome {
  SampleSet samples;
  nlohmann::json report;  ///< the --report keys (built only when asked for)
  /// The warnings and notes the CLI prints after "bbn: " ("warning: the domain saturated ...").
  std::vector<std::string> notes;
};

/// The run of checked arguments on a loaded domain (limit the threads before calling). InputError
/// for what only the files can tell (an importance image of the wrong size, bad --init points).
SampleOutcome run_sample_job(const SampleArgs& a, const LoadedDomain& d, bool want_report,
                             const SampleImages& images = {});

}  // namespace bbn::cli
