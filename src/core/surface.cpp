#include "bbn/core/surface.hpp"

#include <cmath>

namespace bbn {

double TriangleMesh::area() const {
  double a = 0;
  for (std::size_t t = 0; t < triangle_count(); ++t) {
    const double* p = vertex(triangles[3 * t]);
    const double* q = vertex(triangles[3 * t + 1]);
    const double* r = vertex(triangles[3 * t + 2]);
    const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
    const double v[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    a += 0.5 * std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  }
  return a;
}

}  // namespace bbn
