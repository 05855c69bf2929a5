#include "recon/d_hair_strands/surface_queries.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/property_map.h>

#include <boost/iterator/counting_iterator.hpp>

#include "base/errors.h"

namespace hair {

namespace {

// Inexact predicates are enough for distances: no construction decides topology here.
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point ToPoint(const Vec3& p) { return Point(p[0], p[1], p[2]); }

// The k-d tree holds indices into `points`; the property map gives their positions.
using PointMap = CGAL::Pointer_property_map<Point>::const_type;
using KdTraits = CGAL::Search_traits_adapter<std::size_t, PointMap, CGAL::Search_traits_3<Kernel>>;
using KdDistance = CGAL::Distance_adapter<std::size_t, PointMap, CGAL::Euclidean_distance<CGAL::Search_traits_3<Kernel>>>;
using KnnSearch = CGAL::Orthogonal_k_neighbor_search<KdTraits, KdDistance>;

}  // namespace

struct ClosestSurfacePoint::Impl {
  std::vector<Triangle> triangles;
  std::vector<Vec3> normals;
  AabbTree tree;
};

ClosestSurfacePoint::ClosestSurfacePoint(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.num_faces() == 0) throw ValueError("closest surface point: the mesh has no faces");
  auto vertex = [&](std::uint32_t i) { return Vec3{mesh.vertices[3 * i], mesh.vertices[3 * i + 1], mesh.vertices[3 * i + 2]}; };
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = vertex(mesh.faces[3 * f]), b = vertex(mesh.faces[3 * f + 1]), c = vertex(mesh.faces[3 * f + 2]);
    impl_->triangles.emplace_back(ToPoint(a), ToPoint(b), ToPoint(c));
    impl_->normals.push_back(Normalized(Cross(b - a, c - a)));
  }
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  // Builds the search hint now, so that later queries from several threads only read.
  impl_->tree.accelerate_distance_queries();
}

ClosestSurfacePoint::~ClosestSurfacePoint() = default;

ClosestSurfacePoint::Hit ClosestSurfacePoint::Closest(const Vec3& p) const {
  const auto [point, primitive] = impl_->tree.closest_point_and_primitive(ToPoint(p));
  Hit hit;
  hit.point = {point.x(), point.y(), point.z()};
  hit.face = std::size_t(primitive - impl_->triangles.cbegin());
  hit.face_normal = impl_->normals[hit.face];
  hit.distance = Norm(hit.point - p);
  return hit;
}

struct NearestPoints::Impl {
  std::vector<Point> points;
  std::unique_ptr<KnnSearch::Tree> tree;
};

NearestPoints::NearestPoints(const std::vector<Vec3>& points) : impl_(std::make_unique<Impl>()) {
  for (const Vec3& p : points) impl_->points.push_back(ToPoint(p));
  impl_->tree = std::make_unique<KnnSearch::Tree>(boost::counting_iterator<std::size_t>(0), boost::counting_iterator<std::size_t>(points.size()),
                                                  KnnSearch::Tree::Splitter(), KdTraits(PointMap(impl_->points.data())));
  impl_->tree->build();
}

NearestPoints::~NearestPoints() = default;

std::size_t NearestPoints::size() const { return impl_->points.size(); }

void NearestPoints::Nearest(const Vec3& p, std::size_t k, std::vector<std::pair<std::size_t, double>>& out) const {
  out.clear();
  if (impl_->points.empty() || k == 0) return;
  const KnnSearch search(*impl_->tree, ToPoint(p), unsigned(k), 0, true, KdDistance(PointMap(impl_->points.data())));
  for (const auto& [index, squared] : search) out.emplace_back(index, squared);
}

}  // namespace hair
