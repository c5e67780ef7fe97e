// Stippling quality measures: tone (blurred PSNR / SSIM / MAE), edge fidelity (Canny edges and
// distance transforms) and dot overlap. The only file of bbn that includes OpenCV.
#include <fmt/format.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "bbn/apps/stipple.hpp"
#include "bbn/core/error.hpp"

namespace bbn {

namespace {

cv::Mat as_mat(const Raster& r) {  // a 1-channel float view (no copy)
  return cv::Mat(r.height, r.width, CV_32F, const_cast<float*>(r.data.data()));
}

cv::Mat blur(const cv::Mat& m, double sigma) {
  cv::Mat out;
  if (sigma <= 0) return m.clone();
  cv::GaussianBlur(m, out, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
  return out;
}

cv::Mat to_8u(const Raster& grey) {
  cv::Mat m8;
  as_mat(grey).convertTo(m8, CV_8U, 255.0);
  return m8;
}

}  // namespace

ToneComparison compare_tone(const Raster& a, const Raster& b, double sigma_px) {
  if (a.channels != 1 || b.channels != 1 || a.width != b.width || a.height != b.height)
    throw InputError("compare_tone: two grey rasters of the same size are expected");
  const cv::Mat A = blur(as_mat(a), sigma_px), B = blur(as_mat(b), sigma_px);
  ToneComparison t;
  cv::Mat diff;
  cv::absdiff(A, B, diff);
  t.mae = cv::mean(diff)[0];
  const double mse = cv::mean(diff.mul(diff))[0];
  t.psnr = mse > 0 ? 10.0 * std::log10(1.0 / mse) : 99.0;
  // SSIM (Wang, Bovik, Sheikh and Simoncelli 2004), data range 1, 11×11 Gaussian window σ = 1.5.
  const double C1 = 0.01 * 0.01, C2 = 0.03 * 0.03;
  auto window = [](const cv::Mat& m) {
    cv::Mat o;
    cv::GaussianBlur(m, o, cv::Size(11, 11), 1.5, 1.5, cv::BORDER_REFLECT);
    return o;
  };
  const cv::Mat mu_a = window(A), mu_b = window(B);
  const cv::Mat mu_aa = mu_a.mul(mu_a), mu_bb = mu_b.mul(mu_b), mu_ab = mu_a.mul(mu_b);
  const cv::Mat s_aa = window(A.mul(A)) - mu_aa, s_bb = window(B.mul(B)) - mu_bb,
                s_ab = window(A.mul(B)) - mu_ab;
  cv::Mat num = (2 * mu_ab + C1).mul(2 * s_ab + C2);
  cv::Mat den = (mu_aa + mu_bb + C1).mul(s_aa + s_bb + C2);
  cv::Mat ssim;
  cv::divide(num, den, ssim);
  t.ssim = cv::mean(ssim)[0];
  return t;
}

Raster canny_edges(const Raster& grey, const StippleMeasureOptions& o) {
  if (grey.channels != 1) throw InputError("canny_edges: a grey raster is expected");
  cv::Mat g8 = to_8u(grey), edges;
  if (o.canny_blur_px > 0) cv::GaussianBlur(g8, g8, cv::Size(0, 0), o.canny_blur_px);
  cv::Canny(g8, edges, o.canny_low, o.canny_high, 3, true);
  Raster out(grey.width, grey.height, 1);
  for (int y = 0; y < grey.height; ++y) {
    const unsigned char* row = edges.ptr<unsigned char>(y);
    for (int x = 0; x < grey.width; ++x) out.at(x, y) = row[x] ? 1.f : 0.f;
  }
  return out;
}

LineFidelity line_fidelity(const StippleResult& r, const Raster& lines, double distance_px) {
  if (lines.channels != 1 || lines.width != r.width_px || lines.height != r.height_px)
    throw InputError("line_fidelity: the line map must have the stippled image's size");
  LineFidelity f;
  const int w = lines.width, h = lines.height;
  const std::size_t n = r.size();
  // Distance of every pixel to the nearest line pixel, and to the nearest dot.
  cv::Mat not_line(h, w, CV_8U, cv::Scalar(255));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (lines.at(x, y) > 0) not_line.at<unsigned char>(y, x) = 0, ++f.line_pixels;
  if (f.line_pixels == 0 || n == 0) return f;
  cv::Mat to_line;
  cv::distanceTransform(not_line, to_line, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  const float lim = float(distance_px);
  std::size_t near = 0, area = 0;
  for (int y = 0; y < h; ++y) {
    const float* row = to_line.ptr<float>(y);
    for (int x = 0; x < w; ++x) area += row[x] <= lim;
  }
  cv::Mat not_dot(h, w, CV_8U, cv::Scalar(255));
  for (std::size_t i = 0; i < n; ++i) {
    const int px = std::clamp(int(r.x_px(i)), 0, w - 1);
    const int py = std::clamp(int(r.y_px(i)), 0, h - 1);
    near += to_line.at<float>(py, px) <= lim;
    not_dot.at<unsigned char>(py, px) = 0;
  }
  cv::Mat to_dot;
  cv::distanceTransform(not_dot, to_dot, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  std::size_t covered = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (lines.at(x, y) > 0) covered += to_dot.at<float>(y, x) <= lim;
  f.fraction = double(near) / double(n);
  f.area_fraction = double(area) / double(lines.pixels());
  f.coverage = double(covered) / double(f.line_pixels);
  return f;
}

StippleMeasures measure_stipple(const StippleResult& r, const Raster& grey,
                                const StippleMeasureOptions& o) {
  if (grey.channels != 1 || grey.width != r.width_px || grey.height != r.height_px)
    throw InputError("measure_stipple: the grey input must have the stippled image's size");
  StippleMeasures m;
  const std::size_t n = r.size();
  const double spacing =
      std::sqrt(double(r.width_px) * r.height_px / double(std::max<std::size_t>(n, 1)));
  m.tone_sigma_px = o.tone_sigma_px > 0 ? o.tone_sigma_px : std::max(1.0, spacing);
  m.edge_distance_px = o.edge_distance_px > 0 ? o.edge_distance_px : spacing;

  // Tone: the render's luma against the input, both blurred by the same Gaussian.
  // Inverted: compared as stippled, black on white, with the tone-adjusted (inverted) input.
  Raster render = luma(render_stipple(r, 1.0));
  if (r.inverted)
    for (float& v : render.data) v = 1.f - v;
  const ToneComparison t = compare_tone(render, grey, m.tone_sigma_px);
  m.tone_psnr = t.psnr, m.tone_ssim = t.ssim, m.tone_mae = t.mae;
  double ink = 0;
  for (float v : render.data) ink += 1.0 - v;
  m.mean_ink = ink / double(render.pixels());

  // Edges: the dots against the Canny edge pixels.
  const LineFidelity e = line_fidelity(r, canny_edges(grey, o), m.edge_distance_px);
  m.edge_pixels = e.line_pixels;
  m.edge_fraction = e.fraction;
  m.edge_area_fraction = e.area_fraction;
  m.edge_coverage = e.coverage;

  // Overlap: dots whose disk meets another's (centre distance < r_i + r_j), by a uniform grid.
  if (n > 1) {
    float rmax = 0;
    for (float q : r.dot_radii) rmax = std::max(rmax, q);
    const double cell = std::max(1e-6, 2.0 * rmax);
    const int gw = std::max(1, int(std::ceil(r.width_px / cell))),
              gh = std::max(1, int(std::ceil(r.height_px / cell)));
    std::vector<std::uint32_t> start(std::size_t(gw) * gh + 1, 0), items(n);
    auto cell_of = [&](std::size_t i) {
      const int cx = std::clamp(int(r.x_px(i) / cell), 0, gw - 1),
                cy = std::clamp(int(r.y_px(i) / cell), 0, gh - 1);
      return std::size_t(cy) * gw + cx;
    };
    for (std::size_t i = 0; i < n; ++i) ++start[cell_of(i) + 1];
    for (std::size_t c = 0; c < std::size_t(gw) * gh; ++c) start[c + 1] += start[c];
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) items[fill[cell_of(i)]++] = std::uint32_t(i);
    std::size_t overlapping = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double xi = r.x_px(i), yi = r.y_px(i);
      const int cx = std::clamp(int(xi / cell), 0, gw - 1),
                cy = std::clamp(int(yi / cell), 0, gh - 1);
      bool hit = false;
      for (int y = std::max(0, cy - 1); y <= std::min(gh - 1, cy + 1) && !hit; ++y)
        for (int x = std::max(0, cx - 1); x <= std::min(gw - 1, cx + 1) && !hit; ++x) {
          const std::size_t c = std::size_t(y) * gw + x;
          for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
            const std::uint32_t j = items[k];
            if (j == i) continue;
            const double dx = r.x_px(j) - xi, dy = r.y_px(j) - yi,
                         s = double(r.dot_radii[i]) + r.dot_radii[j];
            if (dx * dx + dy * dy < s * s) {
              hit = true;
              break;
            }
          }
        }
      overlapping += hit;
    }
    m.overlap_fraction = double(overlapping) / double(n);
  }
  return m;
}

}  // namespace bbn
