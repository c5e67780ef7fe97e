#include "ghosts.hpp"

#include <algorithm>

namespace bbn::detail {

WithGhosts add_ghosts(const std::vector<double>& p, int dim, const Periodicity& per,
                      double margin) {
  WithGhosts g;
  const std::size_t n = p.size() / dim;
  g.pts = p;
  g.origin.resize(n);
  for (std::size_t i = 0; i < n; ++i) g.origin[i] = i;
  if (!per.toroidal) return g;
  margin = std::min(margin, std::max(per.width, per.height));
  for (std::size_t i = 0; i < n; ++i) {
    const double x = p[i * dim], y = p[i * dim + 1];
    for (int sx = -1; sx <= 1; ++sx)
      for (int sy = -1; sy <= 1; ++sy) {
        if (!sx && !sy) continue;
        if (sx == -1 && x < per.width - margin) continue;  // shifted left: must be near the right
        if (sx == 1 && x > margin) continue;
        if (sy == -1 && y < per.height - margin) continue;
        if (sy == 1 && y > margin) continue;
        for (int d = 0; d < dim; ++d) g.pts.push_back(p[i * dim + d]);
        g.pts[g.pts.size() - dim] += sx * per.width;
        g.pts[g.pts.size() - dim + 1] += sy * per.height;
        g.origin.push_back(i);
      }
  }
  return g;
}

}  // namespace bbn::detail
