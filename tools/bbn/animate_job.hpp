#pragma once
// bbn animate's run of one method over the frames (shared by the plain run and --compare):
// render, stipple, write the video and the per-frame files, and the summary the report carries.
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "bbn/apps/animate.hpp"
#include "bbn/io/video.hpp"
#include "frame_outputs.hpp"
#include "stipple_args.hpp"
#include "video_job.hpp"

namespace bbn::cli {

struct AnimateArgs {
  std::string input, output, points_dir, svg_dir, png_dir, report, compare, stills,
      method = "cross", methods, rotate, camera = "30,20", size = "640x480", up = "y";
  long long n = 8000, frames = 60;
  double alpha = 1, background = 1, crease_angle = AnimateOptions{}.crease_angle, scale = 1.0,
         fps = 25;
  int threads = 0, panel = 360, fill_failures = AnimateOptions{}.fill_failures,
      supersample = AnimateOptions{}.supersample;
  bool no_measures = false;
  StippleLook look;
};

/// --size WxH: both sides 16..8192 pixels (InputError otherwise).
std::pair<int, int> parse_frame_size(const std::string& s);
/// The camera of the options: --size, --up and --camera (AZIMUTH,ELEVATION[,FOV]).
CameraSpec camera_spec(const AnimateArgs& a);
/// The turn per frame: --rotate, or by default 2° a frame about the --up axis.
Spin spin_of(const AnimateArgs& a);
/// The --rotate text the run used ("y:2" when not given and --up y).
std::string rotate_text(const AnimateArgs& a);
/// --methods m1,m2,… (each once, at least one; empty: all four).
std::vector<AnimateMethod> parse_methods(const std::string& s);

/// The library's options for a run with `method`.
AnimateOptions animate_options(const AnimateArgs& a, AnimateMethod method);

/// The per-frame statistics summed up for the report's keys: bbn video's, and the lines'.
struct AnimateSummary {
  VideoSummary video;
  double silhouette_sum = 0, silhouette_area_sum = 0, crease_sum = 0, crease_area_sum = 0,
         hidden_sum = 0, object_sum = 0;
  void add(const AnimateFrameStats& s);
};

struct Animated {
  AnimateMethod method = AnimateMethod::Cross;
  AnimateSummary sum;
  nlohmann::json per_frame = nlohmann::json::array();
  double seconds = 0;  ///< construction (scene, first frame's setup) to the last encode, wall clock
  double radius = 0;
  BilateralMetric metric{};
  int width = 0, height = 0;
  std::vector<std::pair<long long, Raster>> stills;  ///< renders of the requested frames
  std::vector<AnimateFrameStats> still_stats;
};

/// Stylizes a.frames frames of `mesh` with `method`: every render goes to `writer` (if given)
/// and to the per-frame files of a.points_dir / a.svg_dir / a.png_dir; the renders of the frames
/// listed in `stills` are kept (at `still_scale`). InputError: MeshAnimator's (an empty mesh, a
/// camera that sees nothing, bad options).
Animated animate(const AnimateArgs& a, const TriangleMesh& mesh, AnimateMethod method,
                 io::VideoWriter* writer, const std::vector<long long>& stills = {},
                 double still_scale = 1.0);

/// The report's summary keys of a run (frames, frames_per_second, mean_survival, …,
/// silhouette_fraction_mean, crease_fraction_mean, hidden_mean, per_frame).
void add_animate_summary(nlohmann::json& j, const Animated& s, long long n, bool measured);

/// One sheet row's title and the stills' captions: count, survival, ρ, silhouette and crease
/// fraction.
SheetRow animate_sheet_row(const std::string& name, const Animated& s);

}  // namespace bbn::cli
