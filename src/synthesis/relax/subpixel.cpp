// The sub-pixel pieces of the dense points that Voronoi bisectors cut (planar Lloyd; see Piece in
// internal.hpp).
#include <tbb/parallel_for.h>

#include <algorithm>

#include "internal.hpp"

namespace bbn::relaxation {

namespace {

// Convex polygon clipped by the half-plane f0 + g·u ≤ 0 (Sutherland–Hodgman).
int clip(const double* px, const double* py, int n, double f0, double gx, double gy, double* qx,
         double* qy) {
  int m = 0;
  for (int a = 0; a < n; ++a) {
    const int b = a + 1 == n ? 0 : a + 1;
    const double fa = f0 + gx * px[a] + gy * py[a], fb = f0 + gx * px[b] + gy * py[b];
    if (fa <= 0) qx[m] = px[a], qy[m] = py[a], ++m;
    if ((fa < 0 && fb > 0) || (fa > 0 && fb < 0)) {
      const double t = fa / (fa - fb);
      qx[m] = px[a] + t * (px[b] - px[a]), qy[m] = py[a] + t * (py[b] - py[a]), ++m;
    }
  }
  return m;
}

}  // namespace

Pieces make_pieces(const DiscreteDomain& d, const SampleSet& sites, std::span<const Index> owner) {
  const std::size_t n = sites.size(), M = d.size();
  const int nv = sites.feature_dim;
  const double ip2 = d.metric().inv_sigma_p() * d.metric().inv_sigma_p();
  const double iv2 =
      d.metric().spatial_only() ? 0.0 : d.metric().inv_sigma_v() * d.metric().inv_sigma_v();
  constexpr int kMaxSites = 8, kMaxVerts = 4 + kMaxSites + 2;
  const std::vector<double> Ms = site_metrics(d, sites);
  Pieces P;
  P.cut.assign(M, 0);
  const std::size_t blocks = (M + kBlock - 1) / kBlock;
  std::vector<std::vector<Piece>> found(blocks);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t blk) {
    Index S[kMaxSites];
    double f0[kMaxSites], gx[kMaxSites], gy[kMaxSites];
    double ax[kMaxVerts], ay[kMaxVerts], bx[kMaxVerts], by[kMaxVerts];
    auto& out = found[blk];
    for (std::size_t k = blk * kBlock; k < std::min(M, (blk + 1) * kBlock); ++k) {
      int m = 0;
      S[m++] = owner[k];
      for (Index q : d.neighbours(k)) {
        const Index j = owner[q];
        if (m < kMaxSites && std::find(S, S + m, j) == S + m) S[m++] = j;
      }
      if (m == 1) continue;
      P.cut[k] = 1;
      // D_s(u) = d²(x_k, s) + g_s·u (+ a part common to all sites), u the offset from x_k.
      const double* x = d.position(k);
      const double* G = d.gradient(k);
      const double* v = d.feature(k);
      for (int t = 0; t < m; ++t) {
        const double* s = &sites.positions[2 * S[t]];
        const double* sv = site_feature(sites, S[t]);
        f0[t] = d.distance2(k, s, sv, site_metric_of(Ms, S[t]));
        const double dx = d.delta_x(x[0], s[0]), dy = d.delta_y(x[1], s[1]);
        if (Ms.empty()) {
          gx[t] = 2 * ip2 * dx, gy[t] = 2 * ip2 * dy;
        } else {
          // ∇ of Δpᵀ M̄ Δp/σp² with M̄ = (M(x) + M(s))/2 held at the point's value (a constant
          // field: exact; the cut lines then stay straight).
          const double* Mx = d.anisotropy_metric(k);
          const double* Mt = &Ms[3 * S[t]];
          const double a = 0.5 * (Mx[0] + Mt[0]), b = 0.5 * (Mx[1] + Mt[1]);
          const double c = 0.5 * (Mx[2] + Mt[2]);
          gx[t] = 2 * ip2 * (a * dx + b * dy), gy[t] = 2 * ip2 * (b * dx + c * dy);
        }
        for (int c = 0; c < nv && iv2 > 0; ++c) {
          const double dv = v[c] - sv[c];
          gx[t] += 2 * iv2 * dv * G[2 * c], gy[t] += 2 * iv2 * dv * G[2 * c + 1];
        }
      }
      const std::size_t pieces_before = out.size();
      const double hx = 0.5 * d.extent(k)[0], hy = 0.5 * d.extent(k)[1];
      const double area = 4 * hx * hy;
      for (int t = 0; t < m; ++t) {
        int nvtx = 4;
        ax[0] = -hx, ay[0] = -hy, ax[1] = hx, ay[1] = -hy;
        ax[2] = hx, ay[2] = hy, ax[3] = -hx, ay[3] = hy;
        double *px = ax, *py = ay, *qx = bx, *qy = by;
        for (int o = 0; o < m && nvtx > 0; ++o) {
          if (o == t) continue;
          nvtx = clip(px, py, nvtx, f0[t] - f0[o], gx[t] - gx[o], gy[t] - gy[o], qx, qy);
          std::swap(px, qx), std::swap(py, qy);
        }
        if (nvtx < 3) continue;
        // Area, first and second moments of the polygon (the shoelace sums, all × 2).
        double A = 0, cx = 0, cy = 0, sxx = 0;
        for (int a = 0; a < nvtx; ++a) {
          const int b = a + 1 == nvtx ? 0 : a + 1;
          const double cr = px[a] * py[b] - px[b] * py[a];
          A += cr, cx += (px[a] + px[b]) * cr, cy += (py[a] + py[b]) * cr;
          sxx += cr * (px[a] * px[a] + px[a] * px[b] + px[b] * px[b] + py[a] * py[a] +
                       py[a] * py[b] + py[b] * py[b]);
        }
        if (!(A > 0)) continue;
        const double mx = cx / (3 * A), my = cy / (3 * A);
        // ∫|u|² dA / area = sxx / (6 A); minus |c|² about the centroid (never below 0 in floats).
        const double m2 = std::max(0.0, sxx / (6 * A) - mx * mx - my * my);
        out.push_back({Index(k), S[t], float(0.5 * A / area), float(mx), float(my), float(m2)});
      }
      if (out.size() == pieces_before) P.cut[k] = 0;  // degenerate cut: the point stays whole
    }
  });
  P.start.assign(n + 1, 0);
  for (const auto& b : found)
    for (const Piece& p : b) ++P.start[p.site + 1];
  for (std::size_t i = 0; i < n; ++i) P.start[i + 1] += P.start[i];
  P.list.resize(P.start[n]);
  std::vector<std::size_t> fill(P.start.begin(), P.start.end() - 1);
  for (const auto& b : found)
    for (const Piece& p : b) P.list[fill[p.site]++] = p;
  return P;
}

}  // namespace bbn::relaxation
