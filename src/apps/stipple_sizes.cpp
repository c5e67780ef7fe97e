// Tone-preserving dot sizes from the dots' actual packing (SizeRule::Density): pixel Voronoi
// territories of the dots, target ink = darkness summed over each territory, radii fitted on the
// render so that every territory gets its ink, overlaps included.
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"

namespace bbn {

std::vector<std::int32_t> dot_territories(const StippleResult& r, const Raster* darkness) {
  const int w = r.width_px, h = r.height_px;
  const std::size_t n = r.size();
  std::vector<std::int32_t> label(std::size_t(std::max(w, 0)) * std::max(h, 0), -1);
  if (n == 0 || w <= 0 || h <= 0) return label;
  if (n > std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw InputError("dot_territories: too many dots");
  // Uniform grid of the dot centres, cells of one mean dot spacing, the dots stored in cell order
  // (CSR) with their coordinates, so a cell's dots are read contiguously.
  const double cell = std::max(1.0, std::sqrt(double(w) * h / double(n)));
  const int gw = std::max(1, int(std::ceil(w / cell))), gh = std::max(1, int(std::ceil(h / cell)));
  std::vector<std::uint32_t> start(std::size_t(gw) * gh + 1, 0), cell_of(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = std::clamp(int(r.x_px(i) / cell), 0, gw - 1),
              cy = std::clamp(int(r.y_px(i) / cell), 0, gh - 1);
    cell_of[i] = std::uint32_t(std::size_t(cy) * gw + cx);
    ++start[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < std::size_t(gw) * gh; ++c) start[c + 1] += start[c];
  std::vector<float> xs(n), ys(n);
  std::vector<std::int32_t> ids(n);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {  // index order within a cell: ties go to the lower index
      const std::uint32_t k = fill[cell_of[i]]++;
      xs[k] = float(r.x_px(i)), ys[k] = float(r.y_px(i)), ids[k] = std::int32_t(i);
    }
  }
  const int max_ring = std::max(gw, gh);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      const float py = float(y + 0.5);
      const int cy = std::clamp(int(py / cell), 0, gh - 1);
      for (int x = 0; x < w; ++x) {
        const float px = float(x + 0.5);
        const int cx = std::clamp(int(px / cell), 0, gw - 1);
        const bool white = darkness && darkness->data[std::size_t(y) * w + x] <= 0.f;
        const int rings = white ? 2 : max_ring;
        float best = std::numeric_limits<float>::infinity();
        std::int32_t bi = -1;
        auto visit_row = [&](int gy, int gx0, int gx1) {  // cells gx0..gx1 of grid row gy
          const std::size_t row = std::size_t(gy) * gw;
          for (std::uint32_t k = start[row + gx0]; k < start[row + gx1 + 1]; ++k) {
            const float dx = xs[k] - px, dy = ys[k] - py, d2 = dx * dx + dy * dy;
            if (d2 < best || (d2 == best && ids[k] < bi)) best = d2, bi = ids[k];
          }
        };
        for (int k = 0; k <= rings; ++k) {
          // Ring k: the cells at Chebyshev distance k from (cx, cy), clipped to the grid.
          const int gx0 = std::max(0, cx - k), gx1 = std::min(gw - 1, cx + k);
          for (int gy = std::max(0, cy - k); gy <= std::min(gh - 1, cy + k); ++gy) {
            if (gy == cy - k || gy == cy + k) {
              visit_row(gy, gx0, gx1);
            } else {
              if (cx - k >= 0) visit_row(gy, cx - k, cx - k);
              if (cx + k < gw) visit_row(gy, cx + k, cx + k);
            }
          }
          // Every dot outside rings 0..k is farther than k cells from a point of cell (cx, cy).
          const float reach = float(k * cell);
          if (bi >= 0 && best <= reach * reach) break;
          if (cx - k <= 0 && cy - k <= 0 && cx + k >= gw - 1 && cy + k >= gh - 1) break;
        }
        if (white && bi >= 0 && best > float(4 * cell * cell)) bi = -1;
        label[std::size_t(y) * w + x] = bi;
      }
    }
  });
  return label;
}

namespace {

// One box pass of width 2h+1 with replicated borders, by running sums: along rows, or along
// columns (then a row of running sums sweeps down, so memory is read row by row).
void box_pass(const std::vector<float>& in, std::vector<float>& out, int w, int ht, int h,
              bool along_rows) {
  const double inv = 1.0 / (2 * h + 1);
  if (along_rows) {
    tbb::parallel_for(tbb::blocked_range<int>(0, ht, 16), [&](const tbb::blocked_range<int>& b) {
      for (int y = b.begin(); y < b.end(); ++y) {
        const float* row = &in[std::size_t(y) * w];
        float* o = &out[std::size_t(y) * w];
        auto at = [&](int k) { return row[std::clamp(k, 0, w - 1)]; };
        double sum = 0;
        for (int k = -h; k <= h; ++k) sum += at(k);
        for (int x = 0; x < w; ++x) {
          o[x] = float(sum * inv);
          sum += at(x + h + 1) - at(x - h);
        }
      }
    });
    return;
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, w, 256), [&](const tbb::blocked_range<int>& b) {
    const int x0 = b.begin(), nx = b.end() - b.begin();
    std::vector<double> sum(std::size_t(nx), 0.0);
    auto row = [&](int y) { return &in[std::size_t(std::clamp(y, 0, ht - 1)) * w + x0]; };
    for (int k = -h; k <= h; ++k) {
      const float* r = row(k);
      for (int x = 0; x < nx; ++x) sum[x] += r[x];
    }
    for (int y = 0; y < ht; ++y) {
      float* o = &out[std::size_t(y) * w + x0];
      const float *add = row(y + h + 1), *sub = row(y - h);
      for (int x = 0; x < nx; ++x) {
        o[x] = float(sum[x] * inv);
        sum[x] += double(add[x]) - sub[x];
      }
    }
  });
}

}  // namespace

void approx_gaussian_blur(std::vector<float>& img, int w, int h, double sigma,
                          std::vector<float>* scratch) {
  // Three box passes per axis of odd widths wl or wl + 2 (Kovesi's mix): a box of width W has
  // variance (W² − 1) / 12, and m passes of wl with 3 − m of wl + 2 come closest to σ².
  if (!(sigma > 0) || w <= 0 || h <= 0) return;
  const double ideal = std::sqrt(4 * sigma * sigma + 1);
  int wl = int(std::floor(ideal));
  if (wl % 2 == 0) --wl;
  const int m = std::clamp(
      int(std::lround((12 * sigma * sigma - 3.0 * wl * wl - 12.0 * wl - 9) / (-4.0 * wl - 4))), 0,
      3);
  std::vector<float> own;
  std::vector<float>& tmp = scratch ? *scratch : own;
  tmp.resize(img.size());
  for (int axis = 0; axis < 2; ++axis)
    for (int pass = 0; pass < 3; ++pass) {
      const int width = pass < m ? wl : wl + 2;
      if (width <= 1) continue;
      box_pass(img, tmp, w, h, (width - 1) / 2, axis == 0);
      img.swap(tmp);
    }
}

void check_radius_bounds(double lo, double hi, const char* who) {
  if (!(lo >= 0) || !(hi >= 0) || !std::isfinite(lo) || !std::isfinite(hi) || (hi > 0 && lo > hi))
    throw InputError(fmt::format(
        "{}: the dot radius bounds must be 0 (none) or positive with min <= max, got [{}, {}]", who,
        lo, hi));
}

void fit_dot_sizes(StippleResult& r, const Raster& grey, const DotFitOptions& o) {
  if (!(o.max_size_ratio >= 1) || !std::isfinite(o.max_size_ratio))
    throw InputError(fmt::format("--max-size-ratio must be at least 1, got {}", o.max_size_ratio));
  check_radius_bounds(o.min_radius_px, o.max_radius_px, "fit_dot_sizes");
  const std::size_t n = r.size();
  if (grey.channels != 1 || grey.width != r.width_px || grey.height != r.height_px)
    throw InputError("fit_dot_sizes: the grey input must have the stippled image's size");
  r.dot_radii.assign(n, 0.f);
  r.dot_radius_px = 0;
  if (n == 0) return;
  const int w = grey.width, h = grey.height;
  std::vector<float> dark(grey.pixels());
  for (std::size_t p = 0; p < dark.size(); ++p) dark[p] = std::clamp(1.f - grey.data[p], 0.f, 1.f);
  Raster dark_raster(w, h, 1);
  dark_raster.data = dark;
  const std::vector<std::int32_t> label = dot_territories(r, &dark_raster);
  // Target ink and area of every territory.
  std::vector<double> target(n, 0.0), cap(n, 0.0), ink(n);
  for (std::size_t p = 0; p < label.size(); ++p)
    if (label[p] >= 0) target[std::size_t(label[p])] += dark[p], cap[std::size_t(label[p])] += 1;
  // A disk of twice its territory's area is the largest worth drawing: it covers a (irregular)
  // blue-noise Voronoi cell; more would only spill ink into the neighbours. A black territory's
  // ink cannot be reached exactly, and without this bound its dot would grow without limit.
  for (double& c : cap) c *= 2.0;
  // π r² e_i = target: a dot of luma L darkens what it covers by e = 1 − L (black dots: 1).
  std::vector<double> area(n);
  for (std::size_t i = 0; i < n; ++i) {
    double e = 1.0;
    if (!r.dot_colors.empty()) {
      const float* c = &r.dot_colors[3 * i];
      e = 1.0 - (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]);
    }
    area[i] = target[i] / std::max(e, 0.05);
  }
  std::vector<double> sorted(n);
  auto apply = [&] {
    // [r_hi / ratio, r_hi], r_hi the 99.5 % quantile: one outlier must not set the floor.
    for (std::size_t i = 0; i < n; ++i) sorted[i] = std::min(area[i], cap[i]);
    const std::size_t q = std::min(n - 1, std::size_t(0.995 * double(n)));
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(q), sorted.end());
    const double hi = std::sqrt(std::max(sorted[q], 1e-12) / std::numbers::pi);
    const double lo = hi / o.max_size_ratio;
    // The caller's bounds (pixels, 0: none) after the ratio's, so that they always hold.
    auto bound = [&](double rad) { return bound_radius(rad, o.min_radius_px, o.max_radius_px); };
    for (std::size_t i = 0; i < n; ++i) {
      const double rad =
          bound(std::clamp(std::sqrt(std::min(area[i], cap[i]) / std::numbers::pi), lo, hi));
      r.dot_radii[i] = float(rad);
      area[i] = std::numbers::pi * rad * rad;
    }
    r.dot_radius_px = bound(hi);
  };
  apply();
  // Hard territories: the rendered ink inside each territory against its target.
  Raster render;
  for (int it = 0; it < o.territory_iterations; ++it) {
    render_stipple_luma(r, render);
    std::fill(ink.begin(), ink.end(), 0.0);
    for (std::size_t p = 0; p < label.size(); ++p)
      if (label[p] >= 0) ink[std::size_t(label[p])] += 1.0 - double(render.data[p]);
    for (std::size_t i = 0; i < n; ++i)
      area[i] *= ink[i] > 0 ? std::clamp(target[i] / ink[i], 0.25, 4.0) : 4.0;
    apply();
  }
  // Soft territories: the ink and the darkness both blurred over one mean dot spacing, compared at
  // the dot (a territory with Gaussian weights; hard ones misplace the ink of dots that sit off
  // their territory's centre, as on an edge).
  if (o.blur_iterations <= 0) return;
  const double sigma = std::sqrt(double(w) * h / double(n));
  std::vector<float> want = dark, have(dark.size()), scratch;
  approx_gaussian_blur(want, w, h, sigma, &scratch);
  std::vector<std::size_t> at(n);
  for (std::size_t i = 0; i < n; ++i)
    at[i] = std::size_t(std::clamp(int(r.y_px(i)), 0, h - 1)) * w +
            std::size_t(std::clamp(int(r.x_px(i)), 0, w - 1));
  for (int it = 0; it < o.blur_iterations; ++it) {
    render_stipple_luma(r, render);
    for (std::size_t p = 0; p < have.size(); ++p) have[p] = 1.f - render.data[p];
    approx_gaussian_blur(have, w, h, sigma, &scratch);
    for (std::size_t i = 0; i < n; ++i)
      area[i] *= std::clamp((want[at[i]] + 1e-3) / (have[at[i]] + 1e-3), 0.5, 2.0);
    apply();
  }
}

}  // namespace bbn
