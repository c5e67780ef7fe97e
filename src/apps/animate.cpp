// Cross-dimensional stylization of a turning mesh (see include/bbn/apps/animate.hpp): render,
// track, remove/add, dots, measures.
#include "bbn/apps/animate.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "bbn/analysis/spacing.hpp"
#include "bbn/apps/surface_sampling.hpp"
#include "bbn/core/error.hpp"
#include "bbn/domain/surface_domain.hpp"
#include "bbn/synthesis/dart_throwing.hpp"

namespace bbn {

AnimateMethod parse_animate_method(const std::string& s) {
  if (s == "cross") return AnimateMethod::Cross;
  if (s == "screen") return AnimateMethod::Screen;
  if (s == "object") return AnimateMethod::Object;
  if (s == "plain") return AnimateMethod::Plain;
  throw InputError(
      fmt::format("unknown animation method '{}': use cross, screen, object or plain", s));
}
const char* to_string(AnimateMethod m) {
  switch (m) {
    case AnimateMethod::Screen:
      return "screen";
    case AnimateMethod::Object:
      return "object";
    case AnimateMethod::Plain:
      return "plain";
    case AnimateMethod::Cross:
      break;
  }
  return "cross";
}
std::vector<AnimateMethod> all_animate_methods() {
  return {AnimateMethod::Cross, AnimateMethod::Screen, AnimateMethod::Object, AnimateMethod::Plain};
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The stippling options a method runs with: cross and object bilateral, plain σv = ∞ (the
// adaptive metric), screen bilateral on the shading alone.
StippleOptions method_options(const AnimateOptions& o, AnimateMethod m) {
  StippleOptions s = o.stipple;
  s.color = false;
  s.feature = StippleFeature::Grey;
  s.metric = m == AnimateMethod::Plain ? StippleMetric::Adaptive : StippleMetric::Bilateral;
  return s;
}

// Eq. 15's feature raster: (α·c, n) with n the eye-space normal (0 where the ray misses).
Raster cross_features(const MeshFrame& f, double alpha) {
  Raster v(f.width, f.height, 4);
  const std::size_t n = f.shading.pixels();
  const float a = float(alpha);
  for (std::size_t i = 0; i < n; ++i) v.data[i] = a * f.shading.data[i];
  std::copy(f.normal.data.begin(), f.normal.data.end(), v.data.begin() + std::ptrdiff_t(n));
  return v;
}

}  // namespace

struct MeshAnimator::Impl {
  AnimateOptions o;
  StippleOptions so;  // the method's
  MeshScene scene;
  TemporalStippler ts;
  FrameMeasurer measurer;
  PinholeCamera cam;
  MeshFrame frame;
  AnimateFrameStats stats;
  long long frames = 0;
  // screen and object: their own stippling and ids; cross and plain: ts's.
  StippleResult own;
  std::vector<std::uint64_t> own_ids;
  std::uint64_t next_id = 0;
  std::vector<double> points;  // s′ of each current sample, 3 each (NaN: background)
  // object: the samples on the surface (object space), and which were seen last frame.
  std::vector<double> surface;
  std::vector<std::uint8_t> seen_before;
  double r_measure = 0;  // the radius the measures evaluate the samples with (lifted units)

  Impl(const TriangleMesh& mesh, const AnimateOptions& opt)
      : o(opt),
        so(method_options(opt, opt.method)),
        scene(mesh, opt.crease_angle),
        ts(so, opt.fill_failures),
        measurer(opt.measure_options) {
    if (o.stipple.dots == 0) throw InputError("animate: the number of samples must be positive");
    if (!(o.alpha >= 0) || !std::isfinite(o.alpha))
      throw InputError(fmt::format("animate: --alpha must be 0 or more, got {}", o.alpha));
    if (!(o.stipple.sigma_v > 0))
      throw InputError(fmt::format("animate: σv must be positive, got {}", o.stipple.sigma_v));
    if (o.fill_failures < 1)
      throw InputError(
          fmt::format("animate: fill failures must be at least 1, got {}", o.fill_failures));
    if (!std::isfinite(o.spin.degrees_per_frame))
      throw InputError("animate: the rotation per frame is not finite");
  }

  const StippleResult& current() const {
    return o.method == AnimateMethod::Cross || o.method == AnimateMethod::Plain ? ts.current()
                                                                                : own;
  }
  const std::vector<std::uint64_t>& ids() const {
    return o.method == AnimateMethod::Cross || o.method == AnimateMethod::Plain ? ts.ids()
                                                                                : own_ids;
  }

  // The plan of this frame for a method: the shading as the tone, the method's features.
  StipplePlan plan_for(AnimateMethod m, const StippleOptions& opts) const {
    if (m == AnimateMethod::Cross)
      return plan_stipple(frame.shading, cross_features(frame, o.alpha), opts);
    return plan_stipple(frame.shading, frame.shading, opts);
  }

  void step() {
    const auto t0 = std::chrono::steady_clock::now();
    AnimateFrameStats st;
    st.frame = frames;
    st.angle = double(frames) * o.spin.degrees_per_frame;
    cam = scene.camera(o.camera, o.spin, st.angle);
    frame = scene.render(cam, o.shading, o.supersample);
    st.render_seconds = seconds_since(t0);
    if (frames == 0 && frame.hits == 0)
      throw InputError(
          "animate: the camera sees nothing of the mesh (no ray through a pixel centre hits it)");
    const auto t_plan = std::chrono::steady_clock::now();
    StipplePlan plan;
    try {
      plan = plan_for(
          o.method == AnimateMethod::Cross ? AnimateMethod::Cross : AnimateMethod::Screen, so);
    } catch (const InputError&) {
      if (frames == 0)
        throw InputError(
            "animate: the first frame is white (the lit mesh on a white background leaves "
            "nothing to stipple): lower --background or the light");
      blank(st);
      return;
    }
    st.plan_seconds = seconds_since(t_plan);
    switch (o.method) {
      case AnimateMethod::Cross:
      case AnimateMethod::Plain:
        coherent(plan, st);
        break;
      case AnimateMethod::Screen:
        screen(plan, st);
        break;
      case AnimateMethod::Object:
        object(plan, st);
        break;
    }
    const StippleResult& r = current();
    st.count = r.size();
    st.object_count = 0;
    for (std::size_t i = 0; i < r.size(); ++i) st.object_count += !std::isnan(points[3 * i]);
    st.seconds = seconds_since(t0);
    if (o.measure) {
      const auto t_m = std::chrono::steady_clock::now();
      measure(st, plan);
      st.measure_seconds = seconds_since(t_m);
    }
    stats = st;
    ++frames;
  }

  // cross and plain: projection tracking, then the video's remove/add step.
  void coherent(const StipplePlan& plan, AnimateFrameStats& st) {
    const auto t_track = std::chrono::steady_clock::now();
    st.flow_seconds = st.render_seconds;  // the motion's cost: rendering the turned object
    if (frames == 0) {
      ts.first(plan, frame.shading, st);
      attach_points({}, {});
      return;
    }
    const StippleResult& prev = ts.current();
    const std::vector<std::uint64_t>& prev_ids = ts.ids();
    const std::size_t n = prev.size();
    st.advected = n;
    std::vector<std::uint8_t> seen(n, 0);
    scene.visible(cam, points.data(), n, seen.data());
    const double h = plan.domain.pixel_size();
    std::vector<std::uint8_t> covered(n, 0);
    {
      std::vector<double> xy;
      std::vector<std::size_t> ground;
      for (std::size_t i = 0; i < n; ++i)
        if (std::isnan(points[3 * i]))
          ground.push_back(i), xy.push_back(prev.x_px(i)), xy.push_back(prev.y_px(i));
      std::vector<double> hit(3 * ground.size());
      scene.cast(cam, xy.data(), ground.size(), hit.data());
      for (std::size_t j = 0; j < ground.size(); ++j) covered[ground[j]] = !std::isnan(hit[3 * j]);
    }
    std::vector<double> moved;
    std::vector<std::uint64_t> moved_ids;
    std::vector<double> moved_points;
    moved.reserve(2 * n), moved_ids.reserve(n), moved_points.reserve(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const double* p = &points[3 * i];
      double x, y;
      if (std::isnan(p[0])) {
        // A background sample stays where it is on the screen, unless the object now covers it
        // (its ray hits: asked exactly, not of the pixel, so that the samples on the rim of the
        // outline stay).
        x = prev.sampling.samples.positions[2 * i], y = prev.sampling.samples.positions[2 * i + 1];
        if (covered[i]) {
          ++st.hidden;
          continue;
        }
      } else {
        if (!seen[i]) {
          ++st.hidden;
          continue;
        }
        const Vec3 s = cam.project({p[0], p[1], p[2]});
        x = s[0] * h, y = s[1] * h;
        if (!(x >= 0 && y >= 0 && x < plan.domain.width() && y < plan.domain.height())) continue;
      }
      // Nothing is stippled on white (importance 0): a sample carried there (a background
      // sample the outline left behind on a white ground) goes, as it would never be placed.
      const int px = std::clamp(int(x / h), 0, frame.width - 1),
                py = std::clamp(int(y / h), 0, frame.height - 1);
      if (plan.importance.at(px, py) <= 0) {
        ++st.hidden;
        continue;
      }
      moved.push_back(x), moved.push_back(y);
      moved_ids.push_back(prev_ids[i]);
      moved_points.insert(moved_points.end(), p, p + 3);
    }
    st.remove_seconds = seconds_since(t_track);  // the tracking; next() adds the removal
    const std::vector<std::uint64_t> known = moved_ids;
    ts.next(plan, frame.shading, std::move(moved), std::move(moved_ids), st);
    st.left_frame -= std::min(st.left_frame, st.hidden);  // what left the image, not hidden
    attach_points(known, moved_points);
  }

  // The surface points of ids(): a known sample's from `known_points` (parallel to `known`, whose
  // ids ascend: TemporalStippler hands them out in order and the survivors keep theirs, so the
  // moved samples, a subsequence of the last frame's, ascend too), a new sample's by ray casting
  // through it (NaN on the background).
  void attach_points(const std::vector<std::uint64_t>& known,
                     const std::vector<double>& known_points) {
    const StippleResult& r = current();
    const std::vector<std::uint64_t>& id = ids();
    const std::size_t n = r.size();
    points.assign(3 * n, kNaN);
    std::vector<double> xy;
    std::vector<std::size_t> fresh;
    for (std::size_t i = 0; i < n; ++i) {
      const auto it = std::lower_bound(known.begin(), known.end(), id[i]);
      if (it != known.end() && *it == id[i]) {
        std::copy_n(&known_points[3 * std::size_t(it - known.begin())], 3, &points[3 * i]);
      } else {
        fresh.push_back(i);
        xy.push_back(r.x_px(i)), xy.push_back(r.y_px(i));
      }
    }
    std::vector<double> hit(3 * fresh.size());
    scene.cast(cam, xy.data(), fresh.size(), hit.data());
    for (std::size_t j = 0; j < fresh.size(); ++j)
      std::copy_n(&hit[3 * j], 3, &points[3 * fresh[j]]);
  }

  // screen: every frame stippled on its own (new samples, new ids).
  void screen(const StipplePlan& plan, AnimateFrameStats& st) {
    st.advected = own.size();
    DartThrowingOptions d = stipple_darts(plan, so);
    d.progress = {};
    own = stipple(plan, d, frame.shading, so);
    own_ids.resize(own.size());
    for (auto& i : own_ids) i = next_id++;
    st.removed = st.advected;
    st.survival = frames == 0 ? 1.0 : 0.0;
    st.added = own.size();
    st.target = so.dots;
    st.add_seconds = own.sampling.seconds;
    st.weighted_area = own.sampling.weighted_area;
    st.saturated = own.sampling.saturated;
    st.rounds = own.sampling.rounds;
    attach_points({}, {});
  }

  // object: bilateral dart throwing on the surface once (normals as features, as bbn mesh), about
  // N / (visible fraction of the area) samples so that about N are seen in frame 0.
  void sample_object() {
    const TriangleMesh& mesh = scene.mesh();
    double visible_area = 0;
    for (int y = 0; y < frame.height; ++y)
      for (int x = 0; x < frame.width; ++x) {
        const std::size_t k = std::size_t(y) * frame.width + x;
        if (frame.triangle[k] < 0) continue;
        // A pixel's footprint on the surface: (depth / focal)² over the cosine to the view.
        const double side = double(frame.depth[k]) / cam.focal_px;
        visible_area += side * side / std::max(0.1, double(frame.normal.at(x, y, 2)));
      }
    const double fraction = std::clamp(visible_area / mesh.area(), 0.02, 1.0);
    const auto total = std::size_t(std::llround(double(so.dots) / fraction));
    SurfaceDomainOptions sdo;
    sdo.spacing = hexagonal_spacing(1.0, double(total));
    const SurfaceDomain dom = SurfaceDomain::from_mesh(mesh, sdo, "mesh");
    SurfaceSamplingOptions sso;
    sso.method = SurfaceMethod::Dart;
    sso.count = total;
    sso.metric = BilateralMetric{1.0, so.sigma_v};
    sso.seed = so.seed;
    const SurfaceSamplingResult res = sample_surface(dom, sso);
    surface = res.samples.positions;
    for (std::size_t i = 0; i + 2 < surface.size(); i += 3) dom.frame().from_unit(&surface[i]);
    seen_before.assign(surface.size() / 3, 0);
  }

  void object(const StipplePlan& plan, AnimateFrameStats& st) {
    const auto t_track = std::chrono::steady_clock::now();
    if (surface.empty()) sample_object();
    const std::size_t total = surface.size() / 3;
    std::vector<std::uint8_t> seen(total, 0);
    scene.visible(cam, surface.data(), total, seen.data());
    const double h = plan.domain.pixel_size();
    own = StippleResult{};
    own.width_px = frame.width, own.height_px = frame.height;
    own.domain = plan.domain;
    own.metric = StippleMetric::Bilateral;
    own.bilateral = BilateralMetric{1.0, so.sigma_v};
    own.mean_darkness = plan.mean_darkness;
    own.sampling.samples = SampleSet(2, 0);
    own_ids.clear();
    points.clear();
    std::size_t before = 0, kept = 0;
    for (std::size_t i = 0; i < total; ++i) {
      before += seen_before[i];
      if (seen[i]) {
        const double* p = &surface[3 * i];
        const Vec3 q = cam.project({p[0], p[1], p[2]});
        const double x = q[0] * h, y = q[1] * h;
        if (!(x >= 0 && y >= 0 && x < plan.domain.width() && y < plan.domain.height())) {
          seen[i] = 0;
          continue;
        }
        own.sampling.samples.positions.push_back(x);
        own.sampling.samples.positions.push_back(y);
        own_ids.push_back(i);
        points.insert(points.end(), p, p + 3);
        kept += seen_before[i];
      }
    }
    st.advected = frames == 0 ? 0 : before;
    st.hidden = frames == 0 ? 0 : before - kept;
    st.added = own_ids.size() - (frames == 0 ? 0 : kept);
    st.survival = frames == 0 || before == 0 ? 1.0 : double(kept) / double(before);
    st.target = so.dots;
    seen_before = std::move(seen);
    st.remove_seconds = seconds_since(t_track);
    const auto t_dots = std::chrono::steady_clock::now();
    assign_dots(own, frame.shading, so);
    st.dots_seconds = seconds_since(t_dots);
  }

  // A frame with nothing to stipple (the mesh turned out of view): every sample goes.
  void blank(AnimateFrameStats& st) {
    st.advected = current().size();
    st.removed = st.advected;
    st.survival = st.advected ? 0.0 : 1.0;
    ts.clear();
    own.sampling.samples = SampleSet(2, 0);
    own.dot_radii.clear();
    own_ids.clear();
    points.clear();
    std::fill(seen_before.begin(), seen_before.end(), 0);
    measurer.reset();
    stats = st;
    ++frames;
  }

  // The measures of every method under one yardstick: the samples evaluated on the frame's
  // cross plan (Eq. 15's features, the shading's radii), ρ against its conflict rule; the tone,
  // edges and flicker of the dots; the line fidelity.
  void measure(AnimateFrameStats& st, const StipplePlan& plan) {
    const StippleResult& r = current();
    const StippleOptions cross = method_options(o, AnimateMethod::Cross);
    StipplePlan other;
    const StipplePlan* mp = &plan;
    if (o.method != AnimateMethod::Cross) {
      other = plan_for(AnimateMethod::Cross, cross);
      mp = &other;
    }
    DartThrowingOptions d = stipple_darts(*mp, cross);
    d.importance_max = 1;
    d.progress = {};
    const double w =
        o.method == AnimateMethod::Cross ? st.weighted_area : dart_weighted_area(mp->domain, d);
    if (r_measure == 0)
      r_measure = o.method == AnimateMethod::Cross
                      ? ts.radius()
                      : cross.rho_target * hexagonal_spacing(w, double(cross.dots));
    d.radius = r_measure;
    StippleResult e = r;
    e.sampling.samples = evaluate_samples(mp->domain, d, r.sampling.samples.positions);
    e.bilateral = d.metric;
    FrameStats m = st;
    m.weighted_area = w;
    measurer.measure(m, *mp, e, cross, r_measure, mp->grey);  // the tone-adjusted shading
    st.rho = m.rho, st.rho_spatial = m.rho_spatial, st.rho_bilateral = m.rho_bilateral;
    st.tone_psnr = m.tone_psnr, st.edge_fraction = m.edge_fraction;
    st.edge_area_fraction = m.edge_area_fraction;
    st.flicker = m.flicker, st.flicker_input = m.flicker_input;
    const FeatureLines lines = scene.lines(frame, cam);
    const double spacing =
        std::sqrt(double(frame.width) * frame.height / double(std::max<std::size_t>(1, r.size())));
    const LineFidelity sil = line_fidelity(r, lines.silhouette, spacing);
    const LineFidelity cre = line_fidelity(r, lines.crease, spacing);
    st.silhouette_fraction = sil.fraction, st.silhouette_area_fraction = sil.area_fraction;
    st.crease_fraction = cre.fraction, st.crease_area_fraction = cre.area_fraction;
  }
};

MeshAnimator::MeshAnimator(const TriangleMesh& mesh, const AnimateOptions& options)
    : impl_(std::make_unique<Impl>(mesh, options)) {}
MeshAnimator::~MeshAnimator() = default;
void MeshAnimator::step() {
  impl_->step();
}
const StippleResult& MeshAnimator::current() const {
  return impl_->current();
}
const std::vector<std::uint64_t>& MeshAnimator::ids() const {
  return impl_->ids();
}
const std::vector<double>& MeshAnimator::surface_points() const {
  return impl_->points;
}
const AnimateFrameStats& MeshAnimator::stats() const {
  return impl_->stats;
}
const MeshFrame& MeshAnimator::frame() const {
  return impl_->frame;
}
const PinholeCamera& MeshAnimator::camera() const {
  return impl_->cam;
}
const MeshScene& MeshAnimator::scene() const {
  return impl_->scene;
}
double MeshAnimator::radius() const {
  return impl_->o.method == AnimateMethod::Cross || impl_->o.method == AnimateMethod::Plain
             ? impl_->ts.radius()
             : impl_->r_measure;
}
long long MeshAnimator::frames() const {
  return impl_->frames;
}

}  // namespace bbn
