// The nearest-point queries the deformation needs, by CGAL: the closest point of a triangle mesh
// (an AABB tree, for the data term's closest points on X_h) and the k nearest of a point set (a
// k-d tree, for X_h's vertices' nearest mesh vertex and a strand point's nearest anchors). CGAL's
// headers stay in one source file. Both are safe to query from several threads once built.
#pragma once

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include "formats/mesh.h"
#include "formats/vec3.h"

namespace hair {

class ClosestSurfacePoint {
 public:
  /// `mesh` must have faces; throws ValueError otherwise.
  explicit ClosestSurfacePoint(const TriangleMesh& mesh);
  ~ClosestSurfacePoint();
  ClosestSurfacePoint(const ClosestSurfacePoint&) = delete;
  ClosestSurfacePoint& operator=(const ClosestSurfacePoint&) = delete;

  struct Hit {
    Vec3 point{};
    Vec3 face_normal{};  // Unit normal of the face the point lies on (counter-clockwise side).
    double distance = 0;  // Metres.
    std::size_t face = 0;  // Its index in the mesh.
  };
  Hit Closest(const Vec3& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class NearestPoints {
 public:
  explicit NearestPoints(const std::vector<Vec3>& points);
  ~NearestPoints();
  NearestPoints(const NearestPoints&) = delete;
  NearestPoints& operator=(const NearestPoints&) = delete;

  /// The (up to) `k` nearest points' indices and squared distances, nearest first, into `out`.
  void Nearest(const Vec3& p, std::size_t k, std::vector<std::pair<std::size_t, double>>& out) const;
  std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hair
