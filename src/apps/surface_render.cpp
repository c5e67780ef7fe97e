// A picture of where the samples went on a surface (paper, Figure 4): the surface ray cast with
// Embree under an orthographic camera, Lambert-shaded, and the samples as dark dots where the
// camera sees them.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "bbn/apps/surface_eval.hpp"
#include "bbn/core/error.hpp"
#include "bbn/core/raster.hpp"
#include "bbn/io/image.hpp"
#include "embree_scene.hpp"
#include "vec3.hpp"

namespace bbn {
namespace {

using Vec = std::array<double, 3>;
using namespace detail::vec;

/// An orthographic camera looking at the origin (the box centre) along `forward`, framing the
/// mesh's projection with a margin.
struct Camera {
  Vec forward, right, up;
  double cx = 0, cy = 0;  ///< centre of the projected extent, in (right, up) coordinates
  double scale = 1;       ///< pixels per unit length
  double distance = 1;    ///< ray origins lie this far behind the centre
  int width = 0, height = 0;

  Vec origin(double px, double py) const {
    const double x = cx + (px - 0.5 * width) / scale, y = cy - (py - 0.5 * height) / scale;
    Vec o;
    for (int k = 0; k < 3; ++k) o[k] = x * right[k] + y * up[k] - distance * forward[k];
    return o;
  }
};

Camera make_camera(const TriangleMesh& m, const Vec& centre, double diagonal,
                   const RenderView& view) {
  const double az = view.azimuth * std::numbers::pi / 180,
               el = view.elevation * std::numbers::pi / 180;
  Camera cam;
  // z is up (the height fields and the cube of Section 6.2 are built so); the camera sits at
  // (azimuth, elevation) on a sphere around the centre.
  const Vec to_camera{std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
  cam.forward = {-to_camera[0], -to_camera[1], -to_camera[2]};
  Vec right = cross(cam.forward, {0, 0, 1});
  if (dot(right, right) < 1e-12) right = cross(cam.forward, {0, 1, 0});  // looking straight down
  cam.right = normalized(right);
  cam.up = cross(cam.right, cam.forward);
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (std::uint32_t v : m.triangles) {
    const Vec p = sub(at(m.vertex(v)), centre);
    const double x = dot(p, cam.right), y = dot(p, cam.up);
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  const double margin = 0.06;
  const double ex = std::max(x1 - x0, 1e-12 * diagonal), ey = std::max(y1 - y0, 1e-12 * diagonal);
  cam.scale = std::min(view.width * (1 - 2 * margin) / ex, view.height * (1 - 2 * margin) / ey);
  cam.cx = 0.5 * (x0 + x1), cam.cy = 0.5 * (y0 + y1);
  cam.distance = 2 * diagonal;
  cam.width = view.width, cam.height = view.height;
  return cam;
}

void validate(const TriangleMesh& m, const double* samples, std::size_t n, const RenderView& v) {
  if (m.empty()) throw InputError("render: the surface has no triangles");
  if (v.width < 16 || v.height < 16 || v.width > 16384 || v.height > 16384)
    throw InputError(fmt::format("render: image size {}x{} is outside 16..16384 pixels a side",
                                 v.width, v.height));
  if (!std::isfinite(v.azimuth) || !std::isfinite(v.elevation) || std::abs(v.elevation) > 90)
    throw InputError(
        fmt::format("render: view {},{} is not an azimuth and an elevation in "
                    "[-90, 90] degrees",
                    v.azimuth, v.elevation));
  if (!(v.point_radius >= 0) || v.point_radius > 64)
    throw InputError(
        fmt::format("render: point radius {} is outside 0..64 pixels", v.point_radius));
  if (n > 0 && !samples) throw InputError("render: samples are missing");
  for (std::uint32_t i : m.triangles)
    if (i >= m.vertex_count())
      throw InputError(
          fmt::format("render: a triangle refers to vertex {} of {}", i, m.vertex_count()));
  for (double x : m.positions)
    if (!std::isfinite(x)) throw InputError("render: the surface has a non-finite coordinate");
  for (std::size_t i = 0; i < 3 * n; ++i)
    if (!std::isfinite(samples[i]))
      throw InputError(fmt::format("render: sample {} has a non-finite coordinate", i / 3));
}

}  // namespace

RenderView parse_view(const std::string& text) {
  RenderView v;
  const auto bad = [&] {
    return InputError(fmt::format(
        "--view '{}': expected AZIMUTH,ELEVATION in degrees, elevation in [-90, 90], e.g. 35,25",
        text));
  };
  const auto comma = text.find(',');
  if (comma == std::string::npos) throw bad();
  const auto number = [&](std::size_t begin, std::size_t end) {
    while (begin < end && text[begin] == ' ') ++begin;
    while (end > begin && text[end - 1] == ' ') --end;
    double x = 0;
    const auto [ptr, ec] = std::from_chars(text.data() + begin, text.data() + end, x);
    if (begin == end || ec != std::errc() || ptr != text.data() + end || !std::isfinite(x))
      throw bad();
    return x;
  };
  v.azimuth = number(0, comma);
  v.elevation = number(comma + 1, text.size());
  if (std::abs(v.elevation) > 90) throw bad();
  return v;
}

std::string render_surface_png(const TriangleMesh& surface, const double* samples, std::size_t n,
                               const RenderView& view) {
  return io::encode_png(render_surface(surface, samples, n, view));
}

Raster render_surface(const TriangleMesh& surface, const double* samples, std::size_t n,
                      const RenderView& view) {
  validate(surface, samples, n, view);
  Vec lo{std::numeric_limits<double>::infinity(), 0, 0}, hi;
  lo[1] = lo[2] = lo[0], hi = {-lo[0], -lo[0], -lo[0]};
  for (std::uint32_t v : surface.triangles)
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min(lo[k], surface.vertex(v)[k]), hi[k] = std::max(hi[k], surface.vertex(v)[k]);
  const Vec centre{0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  const double diagonal = std::sqrt(dot(sub(hi, lo), sub(hi, lo)));
  if (!(diagonal > 0)) throw InputError("render: the surface's vertices all coincide");
  const detail::EmbreeScene scene(surface, centre, "render");
  const Camera cam = make_camera(surface, centre, diagonal, view);
  const int w = view.width, h = view.height;

  // The surface: 2×2 rays a pixel (a little anti-aliasing), two-sided Lambert under a light
  // above and to the left of the camera, plus ambient. depth: the nearest hit, for the dots.
  const Vec light = normalized({-0.35 * cam.right[0] + 0.5 * cam.up[0] - cam.forward[0],
                                -0.35 * cam.right[1] + 0.5 * cam.up[1] - cam.forward[1],
                                -0.35 * cam.right[2] + 0.5 * cam.up[2] - cam.forward[2]});
  const float base[3] = {0.80f, 0.82f, 0.88f}, background = 1.f;
  Raster image(w, h, 3, background);
  std::vector<double> depth(std::size_t(w) * h, std::numeric_limits<double>::infinity());
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y)
      for (int x = 0; x < w; ++x) {
        double shade = 0, d = std::numeric_limits<double>::infinity();
        int hits = 0;
        for (int s = 0; s < 4; ++s) {
          Vec normal;
          const double t = scene.intersect(
              cam.origin(x + 0.25 + 0.5 * (s & 1), y + 0.25 + 0.5 * (s >> 1)), cam.forward, normal);
          if (!std::isfinite(t)) continue;
          ++hits, d = std::min(d, t);
          shade += 0.35 + 0.65 * std::abs(dot(normal, light));
        }
        depth[std::size_t(y) * w + x] = d;
        for (int c = 0; c < 3; ++c)
          image.at(x, y, c) = float((shade * base[c] + (4 - hits) * background) / 4);
      }
  });

  if (n > 0) {
    // A dot is drawn where its sample is visible (nothing nearer on its ray than a small
    // tolerance: samples lie on the surface, up to float rounding) and, pixel by pixel, where
    // no nearer surface covers it (so a dot beside a silhouette does not spill onto the front).
    const double tol = 2e-3 * diagonal;
    double radius = view.point_radius;
    if (radius == 0) {
      const double spacing = std::sqrt(surface.area() / double(n)) * cam.scale;
      radius = std::clamp(0.2 * spacing, 1.0, 4.0);
    }
    // The surface under a dot is not at the sample's depth away from its centre: allow for
    // slopes up to ~75° over the dot's radius.
    const double pixel_tol = tol + 4 * (radius + 1) / cam.scale;
    std::vector<float> alpha(std::size_t(w) * h, 0.f);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec p = sub(at(samples + 3 * i), centre);
      const double sx = 0.5 * w + (dot(p, cam.right) - cam.cx) * cam.scale,
                   sy = 0.5 * h - (dot(p, cam.up) - cam.cy) * cam.scale;
      const double t = dot(p, cam.forward) + cam.distance;
      if (scene.occluded(cam.origin(sx, sy), cam.forward, t - tol)) continue;
      const int x0 = std::max(0, int(std::floor(sx - radius - 1))),
                x1 = std::min(w - 1, int(std::ceil(sx + radius + 1)));
      const int y0 = std::max(0, int(std::floor(sy - radius - 1))),
                y1 = std::min(h - 1, int(std::ceil(sy + radius + 1)));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const std::size_t k = std::size_t(y) * w + x;
          if (depth[k] < t - pixel_tol) continue;
          const double r = std::hypot(x + 0.5 - sx, y + 0.5 - sy);
          alpha[k] = std::max(alpha[k], float(std::clamp(radius + 0.5 - r, 0.0, 1.0)));
        }
    }
    const float dot_colour[3] = {0.08f, 0.08f, 0.12f};
    for (int c = 0; c < 3; ++c)
      for (std::size_t k = 0; k < alpha.size(); ++k) {
        float& v = image.plane(c)[k];
        v += (dot_colour[c] - v) * alpha[k];
      }
  }
  return image;
}

}  // namespace bbn
