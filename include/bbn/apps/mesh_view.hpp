#pragma once
// Seeing a mesh from a pinhole camera by ray casting (Embree, inside src/apps/mesh_view.cpp):
// what `bbn animate` knows of a moving object per frame (paper, Section 6.4, Eq. 15) — for each
// pixel the triangle hit, its depth, its eye-space normal and its shading — plus the surface
// point behind any screen point (s′ = raycast(s)), whether a surface point is seen, and the
// silhouette and crease lines the measures compare the samples with.
//
// Conventions. Eye space: x right, y up, z towards the viewer (the camera looks along −z), as in
// OpenGL. Screen: pixels, x right, y down, pixel (i, j) covering [i, i+1) × [j, j+1) with its
// centre at (i + ½, j + ½). The object turns about an axis through its bounding-sphere centre;
// the camera and the light stay put (the scene is built once and the camera is moved by the
// inverse rotation: the same picture).
//
// Normals: each triangle corner gets the area-weighted mean of the face normals around its vertex
// whose angle to the corner's face is within the crease angle (smoothing groups): smooth shading
// on curved parts, sharp creases on a mechanical part. Faces are two-sided: a normal is flipped to
// face the camera (meshes do not all orient their faces consistently).
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bbn/core/raster.hpp"
#include "bbn/core/surface.hpp"

namespace bbn {

using Vec3 = std::array<double, 3>;

/// A pinhole camera: an eye, an orthonormal frame and a focal length in pixels.
struct PinholeCamera {
  Vec3 eye{0, 0, 0};
  Vec3 right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, -1};  ///< forward = −z of eye space
  double focal_px = 1;  ///< pixels per unit of image plane at distance 1
  int width = 0, height = 0;

  /// Screen position (pixels) and depth (distance along `forward`) of a point: {x, y, depth};
  /// depth ≤ 0 for a point at or behind the eye (x, y then meaningless).
  Vec3 project(const Vec3& p) const;
  /// The unit direction of the ray from the eye through the screen point (px, py).
  Vec3 ray(double px, double py) const;
  /// A direction's eye-space coordinates (x right, y up, z towards the viewer).
  Vec3 to_eye(const Vec3& d) const;
};

/// Where the camera stands, relative to the mesh's bounding sphere.
struct CameraSpec {
  /// Degrees, about the up axis / above the horizon. Azimuth 0, elevation 0 looks from +z for
  /// up y (from +x for up z, from +y for up x); the azimuth turns the camera counter-clockwise
  /// seen from above.
  double azimuth = 30, elevation = 20;
  double fov = 30;                ///< vertical field of view, degrees, in (1, 150)
  char up = 'y';                  ///< the mesh's up axis: 'x', 'y' or 'z'
  int width = 640, height = 480;  ///< pixels, 16..8192 a side
  /// The bounding sphere fills the smaller image side but this fraction of it (each side): the
  /// object stays in the frame whatever its rotation.
  double margin = 0.05;
};
/// "AZIMUTH,ELEVATION" or "AZIMUTH,ELEVATION,FOV" (degrees) into `base` (other fields kept).
/// InputError for anything else, elevation outside [−89, 89], FOV outside (1, 150).
CameraSpec parse_camera(const std::string& text, CameraSpec base = {});

/// The object's motion: a turn about an axis through its bounding-sphere centre per frame.
struct Spin {
  Vec3 axis{0, 1, 0};  ///< unit
  double degrees_per_frame = 2;
};
/// "AXIS:DEGREES" with AXIS one of x, y, z or three numbers "a,b,c" (normalised; not zero), e.g.
/// "y:2" or "1,1,0:-3". InputError otherwise (or non-finite degrees, |degrees| > 360).
Spin parse_rotation(const std::string& text);

/// The lighting model (stated in --help and docs/ARCHITECTURE.md): Lambert under one directional
/// light fixed in eye space plus an ambient term,
///     c = ambient + (1 − ambient) · max(0, n · l),
/// n the shading normal (facing the camera), l the unit light direction; c = background where
/// the ray misses.
struct ShadingModel {
  Vec3 light_eye{-0.4, 0.6, 1.0};  ///< towards the light, eye space (normalised on use)
  double ambient = 0.1;            ///< in [0, 1]
  double background = 1;           ///< in [0, 1]; 1 = white, where stippling puts no dots
};

/// One frame as the camera sees it (one ray through each pixel centre). Rows top to bottom.
struct MeshFrame {
  int width = 0, height = 0;
  std::vector<std::int32_t> triangle;  ///< per pixel: the triangle hit, −1 on a miss
  std::vector<float> depth;            ///< per pixel: distance along `forward`, +∞ on a miss
  /// 3 channels: the eye-space unit shading normal, 0 on a miss. Turned with its face towards
  /// the eye, so z ≥ 0 but where perspective or the smoothing tilts it just past a silhouette.
  Raster normal;
  Raster shading;        ///< 1 channel in [0, 1], the lighting model; its background on a miss
  std::size_t hits = 0;  ///< pixels that see the mesh
};

/// The silhouette and crease lines of a frame: 1 on a line pixel, else 0 (1 channel each).
struct FeatureLines {
  Raster silhouette;  ///< outer and inner: hit next to miss, or a depth discontinuity
  Raster crease;      ///< two visible faces meeting at more than the crease angle
};

/// A mesh ready for ray casting (Embree's scene and the corner normals), built once.
class MeshScene {
 public:
  /// InputError: no triangle, a vertex index out of range, a non-finite coordinate, zero total
  /// area, crease angle outside [0, 180]. Degenerate triangles are kept: their face normal is 0
  /// and no ray hits them.
  explicit MeshScene(const TriangleMesh& mesh, double crease_angle_deg = 40);
  ~MeshScene();
  MeshScene(const MeshScene&) = delete;
  MeshScene& operator=(const MeshScene&) = delete;

  const TriangleMesh& mesh() const;
  /// The bounding sphere: the bounding box's centre and the largest vertex distance to it.
  Vec3 centre() const;
  double radius() const;
  double crease_angle() const;  ///< degrees

  /// The camera of `spec` (looking at the centre, framing the bounding sphere) with the object
  /// turned by `angle_deg` about `spin.axis`. InputError for a bad spec.
  PinholeCamera camera(const CameraSpec& spec, const Spin& spin = {}, double angle_deg = 0) const;

  /// Casts one ray through every pixel centre (parallel over rows of 4×4 tiles; the same bytes
  /// for any thread count). InputError for a bad camera or shading model.
  /// `supersample` k (1..8): where a pixel's ray may not stand for the pixel — a neighbour (of 8)
  /// with the other hit status, a normal ~11° apart or a depth 2 % apart: outlines, creases,
  /// occlusions — k×k rays on a regular grid, the normal and the shading their means (a miss
  /// counts as a zero normal and the background: anti-aliased outlines, so that the features of a
  /// sample near an outline change smoothly as the object moves), the triangle and the depth
  /// those of the nearest hit. InputError outside 1..8.
  MeshFrame render(const PinholeCamera& cam, const ShadingModel& shading = {},
                   int supersample = 1) const;

  /// s′ = raycast(s) for n screen points (xy_px: 2 per point, pixels): the first surface point
  /// on each ray (3 per point, object space) and its triangle, or NaN and −1 where the ray
  /// misses (or the screen point is not finite). The points lie on their triangles (barycentric,
  /// in doubles). `triangles` may be null. Parallel.
  void cast(const PinholeCamera& cam, const double* xy_px, std::size_t n, double* points,
            std::int32_t* triangles = nullptr) const;
  /// Whether each of n object-space points (3 per point) is seen: in front of the eye, projected
  /// inside the image, and nothing on its ray nearer than its own distance minus `tolerance`
  /// (0: 1e-4 of the bounding diameter + what float precision needs). A point with a NaN
  /// coordinate is not seen. Parallel.
  void visible(const PinholeCamera& cam, const double* points, std::size_t n, std::uint8_t* seen,
               double tolerance = 0) const;

  /// The unit face normal of triangle t (object space, the mesh's orientation; 0 for a
  /// degenerate triangle). InputError for t ≥ triangle_count().
  Vec3 face_normal(std::size_t t) const;
  /// The lines of a frame rendered with `cam`: silhouette where a hit pixel has a missed
  /// 4-neighbour or its depth is discontinuous with one (a jump the surface's slope there cannot
  /// explain); crease where two 4-neighbours see different faces whose normals differ by more
  /// than the crease angle and the depth is continuous. The line pixel is the nearer of the two.
  /// The discontinuity test: each pixel's face plane predicts the neighbour's depth, with an
  /// error and a step from its own depth; a fold between two planes leaves the smaller error at
  /// most half the steps' difference, so the pair is discontinuous when the smaller error
  /// exceeds the larger step (+ 1e-4 of the depth). Face normals are turned towards the eye
  /// before they are compared. InputError if the frame's size is not the camera's.
  FeatureLines lines(const MeshFrame& frame, const PinholeCamera& cam) const;

 private:
  void supersample_edges(MeshFrame& f, const PinholeCamera& cam, const ShadingModel& shading,
                         int k) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bbn
