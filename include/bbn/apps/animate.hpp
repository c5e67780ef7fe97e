#pragma once
// Cross-dimensional stylization of a moving 3-D object (paper, Section 6.4, Eq. 15, Figure 10):
// stipples placed in screen space that draw a turning mesh.
//
// Each frame the mesh is ray cast (mesh_view.hpp): per pixel its shading c and eye-space normal
// n (0 where the ray misses). The methods (the four columns of Figure 10):
//   cross   Eq. 15: screen-space bilateral sampling with the feature v(s) = (α·c(s), n(s′)),
//           s′ = raycast(s), the radius r(s) from the shading (the tone curve, as bbn stipple);
//           samples tied to their surface point s′ follow the object's motion projected to the
//           screen (projection tracking) and are dropped when s′ is hidden or leaves the image;
//           samples on the background (rays that miss) stay where they are on the screen and
//           are dropped when the object covers them; then the remove/add step of the video
//           pipeline (temporal_stipple.hpp) under the frame's bilateral distance.
//   plain   the same with σv = ∞: non-bilateral cross-dimensional sampling (Vanderhaeghe et al.
//           2007).
//   screen  the image stippling of each rendered frame on its own, v = c (bbn stipple on the
//           shading): no temporal coherence (every frame's samples are new).
//   object  bilateral dart throwing on the surface (normals as features, bbn mesh) once, the
//           samples fixed to the object; each frame shows the visible ones, projected, with dot
//           sizes from the shading (the tone match).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bbn/apps/mesh_view.hpp"
#include "bbn/apps/stipple.hpp"
#include "bbn/apps/temporal_stipple.hpp"

namespace bbn {

enum class AnimateMethod { Cross, Screen, Object, Plain };
/// "cross" | "screen" | "object" | "plain" (InputError otherwise).
AnimateMethod parse_animate_method(const std::string& s);
const char* to_string(AnimateMethod m);
/// All four, in the order above.
std::vector<AnimateMethod> all_animate_methods();

struct AnimateOptions {
  /// N (dots in the first frame), σv, tone curve, dot sizes, seed. The metric and feature fields
  /// are set by the method (cross, object: bilateral; plain: σv = ∞; screen: bilateral on c).
  StippleOptions stipple;
  AnimateMethod method = AnimateMethod::Cross;
  double alpha = 1;  ///< Eq. 15's weight of the shading c against the normal n, ≥ 0
  CameraSpec camera;
  Spin spin;
  ShadingModel shading;
  double crease_angle = 40;  ///< degrees: normals smoothed within it; crease lines beyond it
  /// Rays a pixel along each axis (MeshScene::render): 2 anti-aliases the outlines, which steadies
  /// the features of the samples along them (docs/EXPERIMENTS.md, "Cross-dimensional").
  int supersample = 2;
  int fill_failures = 1;  ///< as VideoStippleOptions::fill_failures
  bool measure = true;    ///< per-frame measures (ρ, tone, flicker, line fidelity)
  StippleMeasureOptions measure_options{};
};

/// One frame's statistics: the video's, plus what the camera saw and the line fidelity.
struct AnimateFrameStats : FrameStats {
  double angle = 0;  ///< the object's rotation, degrees
  /// Samples dropped by the motion: their surface point became hidden, the object covered a
  /// background sample, or the sample came to lie on white (where nothing is stippled).
  std::size_t hidden = 0;
  std::size_t object_count = 0;  ///< samples on the object (the rest are on the background)
  /// Samples within one mean spacing √(W·H/N) of a silhouette (crease) pixel, and the image
  /// area within that distance (what random samples would get).
  double silhouette_fraction = 0, silhouette_area_fraction = 0;
  double crease_fraction = 0, crease_area_fraction = 0;
  double render_seconds = 0;  ///< ray casting (in flow_seconds too: the motion's cost)
};

/// The stylizer: each step() renders and stipples the next frame.
class MeshAnimator {
 public:
  /// InputError: an empty or broken mesh (MeshScene), bad options (N = 0, α < 0, negative σv),
  /// or a first frame in which the camera sees nothing to stipple.
  MeshAnimator(const TriangleMesh& mesh, const AnimateOptions& options);
  ~MeshAnimator();
  MeshAnimator(const MeshAnimator&) = delete;
  MeshAnimator& operator=(const MeshAnimator&) = delete;

  /// Renders frame frames() (the object turned by frames() × the spin) and stipples it.
  void step();

  /// The current frame's stippling (positions in the frame's normalised coordinates, as
  /// bbn stipple's; dot radii and colours in pixels).
  const StippleResult& current() const;
  /// Stable ids of current()'s samples (same order); for `screen`, new every frame.
  const std::vector<std::uint64_t>& ids() const;
  /// The surface point s′ of each current sample (3 per sample, object space; NaN for a
  /// background sample).
  const std::vector<double>& surface_points() const;
  const AnimateFrameStats& stats() const;
  const MeshFrame& frame() const;  ///< the last rendered frame
  const PinholeCamera& camera() const;
  const MeshScene& scene() const;
  double radius() const;  ///< the conflict radius at full importance (lifted units)
  long long frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bbn
