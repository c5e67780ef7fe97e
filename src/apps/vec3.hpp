#pragma once
// The few 3-vector operations the ray-casting files (mesh_view.cpp, surface_render.cpp) need, on
// plain std::array<double, 3> (the type of Embree's inputs here): not worth Eigen's headers in
// code that otherwise has none. Internal to src/apps.
#include <array>
#include <cmath>

namespace bbn::detail::vec {

using V = std::array<double, 3>;

inline V sub(const V& a, const V& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline V add(const V& a, const V& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline V scale(const V& a, double s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
inline double dot(const V& a, const V& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline V cross(const V& a, const V& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
/// a / |a|, or 0 for the zero vector.
inline V normalized(const V& a) {
  const double l = std::sqrt(dot(a, a));
  return l > 0 ? scale(a, 1 / l) : V{0, 0, 0};
}
inline V at(const double* p) {
  return {p[0], p[1], p[2]};
}

}  // namespace bbn::detail::vec
