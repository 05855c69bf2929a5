#include "recon/d_hair_strands/orientation_field.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <nlohmann/json.hpp>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/timer.h"

namespace hair {

using json = nlohmann::json;

void OrientationFieldOptions::Check() const {
  if (resolution < 8 || resolution > 256) throw ValueError("orientation field: the resolution must be in [8, 256] voxels");
  if (!(strand_weight > 0 && strand_weight < 1e6)) throw ValueError("orientation field: the strand weight w1 must be in (0, 1e6)");
  if (!(query_weight >= 0 && query_weight < 1e6)) throw ValueError("orientation field: the query weight w2 must be in [0, 1e6)");
  if (query_radius < 0 || query_radius > 8) throw ValueError("orientation field: the query radius must be in [0, 8] voxels");
  if (volume_dilation < 0 || volume_dilation > 8) throw ValueError("orientation field: the volume dilation must be in [0, 8] voxels");
  if (max_iterations < 1 || max_iterations > 100000) throw ValueError("orientation field: the iterations must be in [1, 100000]");
  if (!(tolerance > 0 && tolerance < 1)) throw ValueError("orientation field: the tolerance must be in (0, 1)");
}

json OrientationFieldOptions::ToJson() const {
  return {{"resolution", resolution},         {"strand_weight", strand_weight}, {"query_weight", query_weight},
          {"query_radius_voxels", query_radius}, {"volume_dilation_voxels", volume_dilation}, {"max_iterations", max_iterations},
          {"tolerance", tolerance}};
}

namespace {

// Calls visit(point, unit tangent) at samples `step` apart along every segment of `model`.
template <typename Visit>
void SampleSegments(const HairModel& model, double step, Visit&& visit) {
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    for (std::size_t v = model.strand_offsets[s]; v + 1 < model.strand_offsets[s + 1]; ++v) {
      const Vec3 a = VertexPosition(model, v), b = VertexPosition(model, v + 1);
      const double length = Norm(b - a);
      if (!(length > 0)) continue;
      const Vec3 tangent = Scale(b - a, 1.0 / length);
      const int samples = std::max(1, int(std::ceil(length / step)));
      for (int k = 0; k < samples; ++k) visit(a + tangent * (length * (k + 0.5) / samples), tangent);
    }
  }
}

}  // namespace

std::ptrdiff_t OrientationField::Index(int i, int j, int k) const {
  if (i < 0 || j < 0 || k < 0 || i >= dims_[0] || j >= dims_[1] || k >= dims_[2]) return -1;
  return (std::ptrdiff_t(k) * dims_[1] + j) * dims_[0] + i;
}

OrientationField::OrientationField(const HairModel& strands, const HairModel& query, const OrientationFieldOptions& options) {
  options.Check();
  const Stopwatch clock;
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
  Vec3 hi = Scale(lo, -1);
  for (const HairModel* model : {&strands, &query}) {
    for (std::size_t v = 0; v < model->num_points(); ++v) {
      const Vec3 p = VertexPosition(*model, v);
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    }
  }
  if (!(lo[0] <= hi[0])) throw ValueError("orientation field: no strand point to build the field from");
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-3});
  voxel_ = extent / options.resolution;
  const int pad = options.query_radius + options.volume_dilation + 1;
  for (int k = 0; k < 3; ++k) {
    origin_[k] = lo[k] - pad * voxel_;
    dims_[k] = int(std::ceil((hi[k] - lo[k]) / voxel_)) + 1 + 2 * pad;
  }
  const std::size_t voxels = std::size_t(dims_[0]) * dims_[1] * dims_[2];
  auto voxel_of = [&](const Vec3& p) {
    return std::array<int, 3>{int(std::lround((p[0] - origin_[0]) / voxel_)), int(std::lround((p[1] - origin_[1]) / voxel_)),
                              int(std::lround((p[2] - origin_[2]) / voxel_))};
  };

  // C: the mean tangent of the deformed strands in each voxel they pass through; Q: the query
  // strands' tangents in the voxels within the influence radius. Sampled at a third of a voxel so
  // that no voxel a segment crosses is missed.
  std::vector<Vec3> strand_sum(voxels, Vec3{0, 0, 0}), query_sum(voxels, Vec3{0, 0, 0});
  SampleSegments(strands, voxel_ / 3, [&](const Vec3& p, const Vec3& t) {
    const auto v = voxel_of(p);
    const std::ptrdiff_t at = Index(v[0], v[1], v[2]);
    if (at >= 0) strand_sum[std::size_t(at)] += t;
  });
  const int r = options.query_radius;
  if (options.query_weight > 0) {
    SampleSegments(query, voxel_ / 3, [&](const Vec3& p, const Vec3& t) {
      const auto v = voxel_of(p);
      for (int dk = -r; dk <= r; ++dk)
        for (int dj = -r; dj <= r; ++dj)
          for (int di = -r; di <= r; ++di) {
            if (di * di + dj * dj + dk * dk > r * r) continue;
            const std::ptrdiff_t at = Index(v[0] + di, v[1] + dj, v[2] + dk);
            if (at >= 0) query_sum[std::size_t(at)] += t;
          }
    });
  }
  // A voxel whose tangents cancel (strands crossing in opposite directions) constrains nothing.
  auto direction = [](const Vec3& sum) { return NormalizedOr(sum, Vec3{0, 0, 0}, 1e-9); };
  std::vector<std::uint8_t> constrained(voxels, 0);
  for (std::size_t i = 0; i < voxels; ++i) {
    if (Norm(direction(strand_sum[i])) > 0) constrained[i] |= 1, ++report_.strand_voxels;
    if (Norm(direction(query_sum[i])) > 0) constrained[i] |= 2, ++report_.query_voxels;
  }

  // The hair volume: the constrained voxels dilated (a ball of volume_dilation voxels).
  std::vector<std::uint8_t> in_volume(voxels, 0);
  const int d = options.volume_dilation;
  for (int k = 0; k < dims_[2]; ++k)
    for (int j = 0; j < dims_[1]; ++j)
      for (int i = 0; i < dims_[0]; ++i) {
        if (!constrained[std::size_t(Index(i, j, k))]) continue;
        for (int dk = -d; dk <= d; ++dk)
          for (int dj = -d; dj <= d; ++dj)
            for (int di = -d; di <= d; ++di) {
              if (di * di + dj * dj + dk * dk > d * d) continue;
              const std::ptrdiff_t at = Index(i + di, j + dj, k + dk);
              if (at >= 0) in_volume[std::size_t(at)] = 1;
            }
      }
  unknown_.assign(voxels, -1);
  std::int32_t n = 0;
  for (std::size_t i = 0; i < voxels; ++i)
    if (in_volume[i]) unknown_[i] = n++;
  report_.unknowns = std::size_t(n);

  // The normal equations (L^T L + W) v = W c per component, L the volume's umbrella Laplacian
  // (each voxel against the mean of its neighbours in the volume), W the constraint weights.
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(std::size_t(n) * 7);
  Eigen::VectorXd weight = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3), guess = Eigen::MatrixXd::Zero(n, 3);
  constexpr int kNeighbours[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int k = 0; k < dims_[2]; ++k)
    for (int j = 0; j < dims_[1]; ++j)
      for (int i = 0; i < dims_[0]; ++i) {
        const std::size_t at = std::size_t(Index(i, j, k));
        const std::int32_t u = unknown_[at];
        if (u < 0) continue;
        int degree = 0;
        std::int32_t neighbours[6];
        for (const auto& o : kNeighbours) {
          const std::ptrdiff_t b = Index(i + o[0], j + o[1], k + o[2]);
          if (b >= 0 && unknown_[std::size_t(b)] >= 0) neighbours[degree++] = unknown_[std::size_t(b)];
        }
        // The umbrella operator: the mean of the neighbours minus the voxel.
        for (int b = 0; b < degree; ++b) triplets.emplace_back(u, neighbours[b], 1.0 / degree);
        if (degree > 0) triplets.emplace_back(u, u, -1.0);
        Vec3 target{0, 0, 0};
        if (constrained[at] & 1) {
          const Vec3 c = direction(strand_sum[at]);
          weight[u] += options.strand_weight;
          target += c * options.strand_weight;
        }
        if (constrained[at] & 2) {
          const Vec3 q = direction(query_sum[at]);
          weight[u] += options.query_weight;
          target += q * options.query_weight;
        }
        for (int c = 0; c < 3; ++c) rhs(u, c) = target[c];
        if (weight[u] > 0)
          for (int c = 0; c < 3; ++c) guess(u, c) = target[c] / weight[u];
      }
  Eigen::SparseMatrix<double> laplacian(n, n);
  laplacian.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SparseMatrix<double> system = Eigen::SparseMatrix<double>(laplacian.transpose()) * laplacian;
  for (std::int32_t u = 0; u < n; ++u) system.coeffRef(u, u) += weight[u];
  system.makeCompressed();
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> solver;
  solver.setMaxIterations(options.max_iterations);
  solver.setTolerance(options.tolerance);
  solver.compute(system);
  values_.assign(std::size_t(n), Vec3{0, 0, 0});
  for (int c = 0; c < 3; ++c) {
    const Eigen::VectorXd x = solver.solveWithGuess(rhs.col(c), guess.col(c));
    report_.iterations = std::max(report_.iterations, int(solver.iterations()));
    report_.relative_residual = std::max(report_.relative_residual, solver.error());
    for (std::int32_t u = 0; u < n; ++u) values_[std::size_t(u)][std::size_t(c)] = x[u];
  }
  report_.seconds = clock.Seconds();
}

Vec3 OrientationField::Value(int i, int j, int k) const {
  const std::ptrdiff_t at = Index(i, j, k);
  if (at < 0 || unknown_[std::size_t(at)] < 0) return {0, 0, 0};
  return values_[std::size_t(unknown_[std::size_t(at)])];
}

bool OrientationField::InVolume(int i, int j, int k) const {
  const std::ptrdiff_t at = Index(i, j, k);
  return at >= 0 && unknown_[std::size_t(at)] >= 0;
}

Vec3 OrientationField::Direction(const Vec3& p) const {
  if (dims_[0] == 0) return {0, 0, 0};
  double g[3];
  int base[3];
  for (int k = 0; k < 3; ++k) {
    g[k] = (p[k] - origin_[k]) / voxel_;
    base[k] = int(std::floor(g[k]));
    g[k] -= base[k];
  }
  Vec3 sum{0, 0, 0};
  for (int corner = 0; corner < 8; ++corner) {
    const int o[3] = {corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
    const double w = (o[0] ? g[0] : 1 - g[0]) * (o[1] ? g[1] : 1 - g[1]) * (o[2] ? g[2] : 1 - g[2]);
    sum += Value(base[0] + o[0], base[1] + o[1], base[2] + o[2]) * w;
  }
  return NormalizedOr(sum, Vec3{0, 0, 0}, 1e-12);
}

bool OrientationField::Inside(const Vec3& p) const {
  if (dims_[0] == 0) return false;
  return InVolume(int(std::lround((p[0] - origin_[0]) / voxel_)), int(std::lround((p[1] - origin_[1]) / voxel_)),
                  int(std::lround((p[2] - origin_[2]) / voxel_)));
}

void OrientationField::WriteVdb(const std::filesystem::path& path, const Similarity& to_frame) const {
  openvdb::initialize();
  openvdb::Vec3SGrid::Ptr grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0, 0, 0));
  // Index (i, j, k) is the voxel centred at origin + (i, j, k) * voxel, then moved by `to_frame`
  // (OpenVDB's matrices act on row vectors: p' = p M, so M holds s R^T and t in its last row).
  openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(voxel_);
  transform->postTranslate(openvdb::Vec3d(origin_[0], origin_[1], origin_[2]));
  openvdb::Mat4d move = openvdb::Mat4d::identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) move(r, c) = to_frame.scale * to_frame.rotation[std::size_t(3 * c + r)];
    move(3, r) = to_frame.translation[std::size_t(r)];
  }
  transform->postMult(move);
  grid->setTransform(transform);
  grid->setName("orientation");
  grid->setVectorType(openvdb::VEC_INVARIANT);
  grid->insertMeta("description", openvdb::StringMetadata("hair direction (unit, root to tip), the local deformation's field"));
  openvdb::Vec3SGrid::Accessor accessor = grid->getAccessor();
  for (int k = 0; k < dims_[2]; ++k)
    for (int j = 0; j < dims_[1]; ++j)
      for (int i = 0; i < dims_[0]; ++i) {
        if (!InVolume(i, j, k)) continue;
        const Vec3 v = NormalizedOr(Value(i, j, k), Vec3{0, 0, 0}, 1e-12);
        float turned[3];  // The direction in `to_frame`: R v.
        for (std::size_t a = 0; a < 3; ++a)
          turned[a] = float(to_frame.rotation[3 * a] * v[0] + to_frame.rotation[3 * a + 1] * v[1] + to_frame.rotation[3 * a + 2] * v[2]);
        accessor.setValue(openvdb::Coord(i, j, k), openvdb::Vec3s(turned[0], turned[1], turned[2]));
      }
  AtomicOutputPath out(path);
  try {
    openvdb::io::File file(out.temporary_path().string());
    file.write({grid});
    file.close();
  } catch (const openvdb::Exception& e) {
    throw IoError(path.string() + ": cannot write the orientation field: " + e.what());
  }
  out.Commit();
}

}  // namespace hair
