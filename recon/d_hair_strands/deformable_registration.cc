#include "recon/d_hair_strands/deformable_registration.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>

#include "base/errors.h"
#include "recon/d_hair_strands/surface_queries.h"

namespace hair {

Vec3 AffineMap::Apply(const Vec3& x) const {
  return {m[0] * x[0] + m[1] * x[1] + m[2] * x[2] + m[3], m[4] * x[0] + m[5] * x[1] + m[6] * x[2] + m[7],
          m[8] * x[0] + m[9] * x[1] + m[10] * x[2] + m[11]};
}

Vec3 AffineMap::ApplyLinear(const Vec3& v) const {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[4] * v[0] + m[5] * v[1] + m[6] * v[2], m[8] * v[0] + m[9] * v[1] + m[10] * v[2]};
}

void RegistrationOptions::Check() const {
  if (smoothness.empty()) throw ValueError("registration: at least one smoothness level is needed");
  for (double s : smoothness)
    if (!(s > 0 && std::isfinite(s))) throw ValueError("registration: each smoothness weight must be positive");
  if (iterations_per_level < 1 || iterations_per_level > 100) throw ValueError("registration: iterations per level must be in [1, 100]");
  if (!(match_distance > 0 && match_distance < 1)) throw ValueError("registration: the match distance must be in (0, 1) metres");
  if (!(normal_agreement >= -1 && normal_agreement < 1)) throw ValueError("registration: the normal agreement must be a cosine in [-1, 1)");
  if (!(reverse_weight >= 0 && std::isfinite(reverse_weight))) throw ValueError("registration: the reverse weight must be >= 0");
  if (!(stay_weight > 0 && std::isfinite(stay_weight))) throw ValueError("registration: the stay weight must be positive");
  if (!(node_spacing >= 0 && node_spacing < 1)) throw ValueError("registration: the node spacing must be in [0, 1) metres");
}

std::vector<Vec3> MeshVertices(const TriangleMesh& mesh) {
  std::vector<Vec3> v(mesh.num_vertices());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = {mesh.vertices[3 * i], mesh.vertices[3 * i + 1], mesh.vertices[3 * i + 2]};
  return v;
}

TriangleMesh WithVertices(const TriangleMesh& mesh, const std::vector<Vec3>& vertices) {
  if (vertices.size() != mesh.num_vertices()) throw ValueError("mesh: the new vertex count differs from the mesh's");
  TriangleMesh out;
  out.faces = mesh.faces;
  out.texcoords = mesh.texcoords;
  out.vertices.reserve(3 * vertices.size());
  for (const Vec3& v : vertices) out.vertices.insert(out.vertices.end(), {float(v[0]), float(v[1]), float(v[2])});
  return out;
}

std::vector<Vec3> VertexNormals(const std::vector<Vec3>& vertices, const std::vector<std::uint32_t>& faces) {
  std::vector<Vec3> n(vertices.size(), Vec3{0, 0, 0});
  for (std::size_t f = 0; f + 2 < faces.size(); f += 3) {
    const Vec3& a = vertices[faces[f]];
    const Vec3 area_normal = Cross(vertices[faces[f + 1]] - a, vertices[faces[f + 2]] - a);  // Twice the area.
    for (int k = 0; k < 3; ++k) n[faces[f + std::size_t(k)]] += area_normal;
  }
  for (Vec3& v : n) v = Normalized(v);
  return n;
}

std::vector<std::vector<std::uint32_t>> VertexNeighbours(const TriangleMesh& mesh) {
  std::vector<std::vector<std::uint32_t>> neighbours(mesh.num_vertices());
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = mesh.faces[3 * f + std::size_t(k)], b = mesh.faces[3 * f + std::size_t((k + 1) % 3)];
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
    }
  }
  for (auto& list : neighbours) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return neighbours;
}

std::vector<std::uint8_t> BorderFaces(const TriangleMesh& mesh) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = mesh.faces[3 * f + std::size_t(k)], b = mesh.faces[3 * f + std::size_t((k + 1) % 3)];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  std::vector<std::uint8_t> border_vertex(mesh.num_vertices(), 0);
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) border_vertex[edges[i].first] = border_vertex[edges[i].second] = 1;
    i = j;
  }
  std::vector<std::uint8_t> border(mesh.num_faces(), 0);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    border[f] = border_vertex[mesh.faces[3 * f]] | border_vertex[mesh.faces[3 * f + 1]] | border_vertex[mesh.faces[3 * f + 2]];
  return border;
}

namespace {

// A closest point on a border face counts only when the vertex lies nearly straight off the face
// (this cosine), not out beyond the border.
constexpr double kBorderAlongNormal = 0.9;

using Triplet = Eigen::Triplet<double>;
using Homogeneous = Eigen::Vector4d;

// One match: the source vertex `vertex` should land on `target` (normalised units) with `weight`.
struct Match {
  std::size_t vertex;
  Eigen::Vector3d target;
  double weight;
};

}  // namespace

RegistrationResult RegisterMesh(const TriangleMesh& source, const TriangleMesh& target, const RegistrationOptions& options,
                                const std::vector<double>& offsets) {
  options.Check();
  RegistrationResult result;
  const std::size_t n = source.num_vertices();
  if (!offsets.empty() && offsets.size() != n) throw ValueError("registration: one offset per source vertex is needed");
  result.transforms.assign(n, AffineMap{});
  result.deformed = source;
  if (n == 0 || target.num_faces() == 0) return result;

  // Normalised units: centred on the source's centroid, unit RMS radius, so that the translation
  // column and the linear part of each transform are alike in size and one smoothness weight
  // suits meshes of any size.
  const std::vector<Vec3> x = MeshVertices(source);
  Vec3 centre{0, 0, 0};
  for (const Vec3& p : x) centre += p;
  centre = centre * (1.0 / double(n));
  double radius = 0;
  for (const Vec3& p : x) radius += Dot(p - centre, p - centre);
  radius = std::max(std::sqrt(radius / double(n)), 1e-6);
  std::vector<Homogeneous> h(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 u = (x[i] - centre) * (1.0 / radius);
    h[i] = Homogeneous(u[0], u[1], u[2], 1);
  }
  auto to_local = [&](const Vec3& p) { const Vec3 u = (p - centre) * (1.0 / radius); return Eigen::Vector3d(u[0], u[1], u[2]); };

  // The deformation graph: node of each vertex (grid cells numbered in the order their first
  // vertex comes), and node edges where mesh edges cross between nodes.
  std::vector<std::uint32_t> node_of(n);
  std::size_t nodes = 0;
  {
    std::map<std::array<std::int64_t, 3>, std::uint32_t> cell_node;
    for (std::size_t i = 0; i < n; ++i) {
      if (options.node_spacing == 0) {
        node_of[i] = std::uint32_t(i);
        continue;
      }
      std::array<std::int64_t, 3> cell;
      for (std::size_t k = 0; k < 3; ++k) cell[k] = std::int64_t(std::floor(x[i][k] / options.node_spacing));
      const auto [it, inserted] = cell_node.emplace(cell, std::uint32_t(cell_node.size()));
      node_of[i] = it->second;
    }
    nodes = options.node_spacing == 0 ? n : cell_node.size();
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  const auto neighbours = VertexNeighbours(source);
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t j : neighbours[i])
      if (node_of[i] != node_of[j]) edges.emplace_back(std::min(node_of[i], node_of[j]), std::max(node_of[i], node_of[j]));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const double per_node = double(n) / double(nodes);
  result.nodes = nodes;

  const ClosestSurfacePoint surface(target);
  const std::vector<std::uint8_t> border = BorderFaces(target);
  const std::vector<Vec3> target_vertices = MeshVertices(target);
  const std::vector<Vec3> target_normals = VertexNormals(target_vertices, target.faces);
  const double reverse_each = target_vertices.empty() ? 0 : options.reverse_weight * double(n) / double(target_vertices.size());

  // X: 4 nodes x 3, node g's block maps [u; 1] to u' (rows 4g..4g+3); starts at the identity.
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(Eigen::Index(4 * nodes), 3);
  for (std::size_t g = 0; g < nodes; ++g) X.block<3, 3>(Eigen::Index(4 * g), 0).setIdentity();
  Eigen::MatrixXd identity = X;
  std::vector<Vec3> current = x;

  auto find_matches = [&](double* rms, std::size_t* matched) {
    std::vector<Match> matches;
    const std::vector<Vec3> normals = VertexNormals(current, source.faces);
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const ClosestSurfacePoint::Hit hit = surface.Closest(current[i]);
      if (hit.distance > options.match_distance || Dot(normals[i], hit.face_normal) < options.normal_agreement) continue;
      if (border[hit.face] && hit.distance > 1e-9 && std::abs(Dot(current[i] - hit.point, hit.face_normal)) < kBorderAlongNormal * hit.distance) continue;
      const double offset = offsets.empty() ? 0.0 : offsets[i];
      matches.push_back({i, to_local(hit.point + hit.face_normal * offset), 1.0});
      const double residual = Norm(current[i] - (hit.point + hit.face_normal * offset));
      sum += residual * residual;
      ++count;
    }
    if (rms) *rms = count ? std::sqrt(sum / double(count)) : 0;
    if (matched) *matched = count;
    if (reverse_each > 0) {
      const NearestPoints nearest(current);
      std::vector<std::pair<std::size_t, double>> found;
      for (std::size_t j = 0; j < target_vertices.size(); ++j) {
        nearest.Nearest(target_vertices[j], 1, found);
        if (found.empty()) continue;
        const std::size_t i = found[0].first;
        if (std::sqrt(found[0].second) > options.match_distance || Dot(normals[i], target_normals[j]) < options.normal_agreement) continue;
        matches.push_back({i, to_local(target_vertices[j]), reverse_each});
      }
    }
    return matches;
  };

  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  bool analysed = false;
  std::size_t matched = 0;
  find_matches(&result.rms_before, &matched);
  for (double smoothness : options.smoothness) {
    for (int iteration = 0; iteration < options.iterations_per_level; ++iteration) {
      const std::vector<Match> matches = find_matches(nullptr, nullptr);
      // Normal equations; every vertex's dense 4 x 4 block is always present (zeros included) so
      // that the sparsity pattern, analysed once, never changes.
      std::vector<Triplet> triplets;
      triplets.reserve(16 * nodes + 8 * edges.size());
      const double stay = options.stay_weight * per_node, smooth = smoothness * per_node;
      std::vector<Eigen::Matrix4d> blocks(nodes, Eigen::Matrix4d::Identity() * stay);
      Eigen::MatrixXd rhs = identity * stay;
      for (const Match& m : matches) {
        const std::size_t g = node_of[m.vertex];
        blocks[g] += m.weight * h[m.vertex] * h[m.vertex].transpose();
        rhs.block<4, 3>(Eigen::Index(4 * g), 0) += m.weight * h[m.vertex] * m.target.transpose();
      }
      for (const auto& [i, j] : edges) {
        blocks[i].diagonal().array() += smooth;
        blocks[j].diagonal().array() += smooth;
        for (int r = 0; r < 4; ++r) {
          triplets.emplace_back(int(4 * i) + r, int(4 * j) + r, -smooth);
          triplets.emplace_back(int(4 * j) + r, int(4 * i) + r, -smooth);
        }
      }
      for (std::size_t g = 0; g < nodes; ++g)
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c) triplets.emplace_back(int(4 * g) + r, int(4 * g) + c, blocks[g](r, c));
      Eigen::SparseMatrix<double> normal(Eigen::Index(4 * nodes), Eigen::Index(4 * nodes));
      normal.setFromTriplets(triplets.begin(), triplets.end());
      if (!analysed) solver.analyzePattern(normal), analysed = true;
      solver.factorize(normal);
      if (solver.info() != Eigen::Success) throw ValueError("registration: the normal equations are not positive definite");
      X = solver.solve(rhs);
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d u = X.block<4, 3>(Eigen::Index(4 * node_of[i]), 0).transpose() * h[i];
        current[i] = centre + Vec3{u[0], u[1], u[2]} * radius;
      }
    }
  }
  find_matches(&result.rms_after, &matched);
  result.matched_fraction = double(matched) / double(n);

  // Back to metres: u' = B^T [u; 1] with u = (x - c) / r and x' = c + r u' gives
  // x' = L x + (c - L c + r t) with L = B^T's linear part and t its last column.
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix<double, 3, 4> b = X.block<4, 3>(Eigen::Index(4 * node_of[i]), 0).transpose();
    AffineMap& a = result.transforms[i];
    for (int r = 0; r < 3; ++r) {
      double t = centre[std::size_t(r)] + radius * b(r, 3);
      for (int c = 0; c < 3; ++c) {
        a.m[std::size_t(4 * r + c)] = b(r, c);
        t -= b(r, c) * centre[std::size_t(c)];
      }
      a.m[std::size_t(4 * r + 3)] = t;
    }
  }
  result.deformed = WithVertices(source, current);
  return result;
}

}  // namespace hair
