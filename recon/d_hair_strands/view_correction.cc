#include "recon/d_hair_strands/view_correction.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <cmath>

#include "base/errors.h"

namespace hair {

void ViewCorrectionOptions::Check() const {
  if (!(lambda > 0 && std::isfinite(lambda))) throw ValueError("view correction: lambda must be positive");
  if (!(kappa > 0 && kappa < lambda)) throw ValueError("view correction: kappa must be positive and below lambda");
}

std::vector<Vec3> CorrectView(const TriangleMesh& original, const std::vector<Vec3>& registered, const std::vector<double>& confidence,
                              const std::vector<Vec3>& targets, const ViewCorrectionOptions& options) {
  options.Check();
  const std::size_t n = original.num_vertices();
  if (registered.size() != n || confidence.size() != n || targets.size() != n)
    throw ValueError("view correction: one registered position, confidence and target per vertex of M_i is needed");
  if (n == 0) return {};
  const std::vector<Vec3> v = MeshVertices(original);
  const auto neighbours = VertexNeighbours(original);

  // The uniform Laplacian as a sparse matrix, rows weighted by sqrt(1 - c_i).
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> laplacian;
  Eigen::MatrixXd delta = Eigen::MatrixXd::Zero(Eigen::Index(n), 3);  // sqrt(1 - c_i) L(v_i).
  for (std::size_t i = 0; i < n; ++i) {
    const double weight = std::sqrt(std::max(0.0, 1.0 - confidence[i]));
    if (weight == 0 || neighbours[i].empty()) continue;
    const double each = 1.0 / double(neighbours[i].size());
    laplacian.emplace_back(int(i), int(i), weight);
    Vec3 l = v[i];
    for (std::uint32_t j : neighbours[i]) {
      laplacian.emplace_back(int(i), int(j), -weight * each);
      l = l - v[j] * each;
    }
    for (int k = 0; k < 3; ++k) delta(Eigen::Index(i), k) = weight * l[std::size_t(k)];
  }
  const Eigen::Index size = Eigen::Index(n);
  Eigen::SparseMatrix<double> L(size, size);
  L.setFromTriplets(laplacian.begin(), laplacian.end());

  // Normal equations: L^T L + lambda P + kappa I, with P selecting the confident vertices.
  Eigen::SparseMatrix<double> normal = L.transpose() * L;
  Eigen::MatrixXd rhs = L.transpose() * delta;
  Eigen::VectorXd diagonal = Eigen::VectorXd::Constant(Eigen::Index(n), options.kappa);
  for (std::size_t i = 0; i < n; ++i) {
    const bool confident = confidence[i] >= 1.0;
    if (confident) diagonal[Eigen::Index(i)] += options.lambda;
    for (int k = 0; k < 3; ++k)
      rhs(Eigen::Index(i), k) += options.kappa * registered[i][std::size_t(k)] + (confident ? options.lambda * targets[i][std::size_t(k)] : 0.0);
  }
  Eigen::SparseMatrix<double> diag(size, size);
  std::vector<Triplet> d;
  for (std::size_t i = 0; i < n; ++i) d.emplace_back(int(i), int(i), diagonal[Eigen::Index(i)]);
  diag.setFromTriplets(d.begin(), d.end());
  normal += diag;

  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success) throw ValueError("view correction: the normal equations are not positive definite");
  const Eigen::MatrixXd solution = solver.solve(rhs);
  std::vector<Vec3> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = {solution(Eigen::Index(i), 0), solution(Eigen::Index(i), 1), solution(Eigen::Index(i), 2)};
  return out;
}

std::vector<AffineMap> CorrectedTransforms(const std::vector<AffineMap>& registration, const std::vector<Vec3>& original,
                                           const std::vector<Vec3>& corrected, const std::vector<double>& confidence) {
  const std::size_t n = registration.size();
  if (original.size() != n || corrected.size() != n || confidence.size() != n)
    throw ValueError("view correction: one transform, position and confidence per vertex is needed");
  std::vector<AffineMap> out(n);
  const AffineMap identity;
  for (std::size_t i = 0; i < n; ++i) {
    const double c = std::clamp(confidence[i], 0.0, 1.0);
    AffineMap& t = out[i];
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) {
        const std::size_t e = std::size_t(4 * r + k);
        t.m[e] = c * registration[i].m[e] + (1 - c) * identity.m[e];
      }
    const Vec3 moved = t.ApplyLinear(original[i]);
    for (int r = 0; r < 3; ++r) t.m[std::size_t(4 * r + 3)] = corrected[i][std::size_t(r)] - moved[std::size_t(r)];
  }
  return out;
}

}  // namespace hair
