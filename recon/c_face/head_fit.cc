#include "recon/c_face/head_fit.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <map>

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/timer.h"

namespace hair {

void HeadFitOptions::Check() const {
  if (!(shape_prior >= 0)) throw ValueError("head fit: shape_prior must be >= 0, got " + std::to_string(shape_prior));
  if (!(shape_range > 0 && shape_range <= 0.5)) throw ValueError("head fit: shape_range must be in (0, 0.5], got " + std::to_string(shape_range));
  if (!(robust_scale > 0)) throw ValueError("head fit: robust_scale must be > 0 metres, got " + std::to_string(robust_scale));
  if (!(max_scale >= 1)) throw ValueError("head fit: max_scale must be >= 1, got " + std::to_string(max_scale));
  if (!(voxel_size >= 0.001 && voxel_size <= 0.01)) throw ValueError("head fit: voxel_size must be in [0.001, 0.01] metres, got " + std::to_string(voxel_size));
  if (num_roots < 1) throw ValueError("head fit: num_roots must be >= 1, got " + std::to_string(num_roots));
}

nlohmann::json HeadFitOptions::ToJson() const {
  return {{"fit_shape", fit_shape}, {"fit_rotation", fit_rotation}, {"shape_prior", shape_prior}, {"shape_range", shape_range}, {"robust_scale_m", robust_scale},
          {"max_scale", max_scale}, {"voxel_size_m", voxel_size}, {"num_roots", num_roots}};
}

namespace {

constexpr int kShapeFactors = 7;

HeadShape ShapeOf(const double* f) { return {f[0], f[1], f[2], f[3], f[4], f[5], f[6]}; }

// pose = angle-axis (3), translation (3), log scale (1): p' = s R (p - c) + c + t, about the
// head centre c, so that a rotation does not move the head away.
Similarity PoseOf(const double* pose) {
  Similarity s;
  double r[9];
  ceres::AngleAxisToRotationMatrix(pose, ceres::RowMajorAdapter3x3(r));
  std::copy(r, r + 9, s.rotation.begin());
  s.scale = std::exp(pose[6]);
  for (int k = 0; k < 3; ++k) {
    double rc = 0;
    for (int j = 0; j < 3; ++j) rc += r[3 * k + j] * kHeadCentre[std::size_t(j)];
    s.translation[std::size_t(k)] = kHeadCentre[std::size_t(k)] - s.scale * rc + pose[3 + k];
  }
  return s;
}

// The landmarks' residuals for a pose and a shape, each weighted (the outer loop's Huber weights),
// and the shape prior.
struct LandmarkResiduals {
  std::vector<int> generic_index;                 // Per observation: its index in the 66.
  std::vector<std::array<double, 3>> observed;
  std::vector<double> weight;                     // sqrt of the IRLS weight.
  double prior = 0;
  bool fit_shape = true;

  bool operator()(double const* const* parameters, double* residuals) const {
    std::vector<Landmark> canonical;
    try {
      canonical = ProceduralHeadLandmarks(fit_shape ? ShapeOf(parameters[1]) : HeadShape());
    } catch (const ValueError&) {
      return false;  // A shape whose landmark rays miss the surface: Ceres steps back.
    }
    const Similarity pose = PoseOf(parameters[0]);
    for (std::size_t i = 0; i < observed.size(); ++i) {
      const Landmark& l = canonical[std::size_t(generic_index[i])];
      const auto p = pose.Apply(std::array<double, 3>{l.position[0], l.position[1], l.position[2]});
      for (int k = 0; k < 3; ++k) residuals[3 * i + std::size_t(k)] = weight[i] * (p[std::size_t(k)] - observed[i][std::size_t(k)]);
    }
    for (int k = 0; k < kShapeFactors; ++k) residuals[3 * observed.size() + std::size_t(k)] = fit_shape ? prior * (parameters[1][k] - 1.0) : 0.0;
    return true;
  }
};

double Rms(const std::vector<std::array<double, 3>>& a, const std::vector<std::array<double, 3>>& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) sum += (a[i][std::size_t(k)] - b[i][std::size_t(k)]) * (a[i][std::size_t(k)] - b[i][std::size_t(k)]);
  return a.empty() ? 0.0 : std::sqrt(sum / double(a.size()));
}

}  // namespace

std::vector<std::array<double, 3>> PlacedLandmarks(const std::vector<Landmark>& canonical, const Similarity& pose) {
  std::vector<std::array<double, 3>> out;
  out.reserve(canonical.size());
  for (const Landmark& l : canonical) out.push_back(pose.Apply(std::array<double, 3>{l.position[0], l.position[1], l.position[2]}));
  return out;
}

HeadFit FitHead(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options) {
  options.Check();
  if (ids.size() != landmarks.size()) throw ValueError("head fit: " + std::to_string(ids.size()) + " landmark numbers for " + std::to_string(landmarks.size()) + " positions");
  const Stopwatch clock;
  const std::vector<Landmark> generic = ProceduralHeadLandmarks(HeadShape());
  std::map<int, int> by_dlib;
  for (std::size_t i = 0; i < generic.size(); ++i) by_dlib[generic[i].dlib_index] = int(i);
  LandmarkResiduals functor;
  functor.prior = options.shape_prior;
  functor.fit_shape = options.fit_shape;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto it = by_dlib.find(ids[i]);
    if (it == by_dlib.end()) continue;
    functor.generic_index.push_back(it->second);
    functor.observed.push_back(landmarks[i]);
  }
  if (functor.observed.size() < 6)
    throw ValueError("head fit: " + std::to_string(functor.observed.size()) + " triangulated landmarks the generic head has; at least 6 are needed");
  functor.weight.assign(functor.observed.size(), 1.0);

  HeadFit fit;
  fit.landmarks_used = functor.observed.size();
  {
    std::vector<std::array<double, 3>> generic_points;
    for (int g : functor.generic_index) generic_points.push_back({generic[std::size_t(g)].position[0], generic[std::size_t(g)].position[1], generic[std::size_t(g)].position[2]});
    fit.rms_generic = Rms(generic_points, functor.observed);
  }

  double pose[7] = {0, 0, 0, 0, 0, 0, 0};
  double shape[kShapeFactors] = {1, 1, 1, 1, 1, 1, 1};
  // Huber by iteratively reweighted least squares: the cost function sees every landmark at once
  // (one placement of the 66 per evaluation, not one per landmark).
  for (int round = 0; round < 4; ++round) {
    ceres::NumericDiffOptions diff;
    diff.relative_step_size = 1e-3;  // The placement traces the surface to 1e-6 m: a step of 0.1 mm is clean.
    auto* cost = new ceres::DynamicNumericDiffCostFunction<LandmarkResiduals, ceres::CENTRAL>(new LandmarkResiduals(functor), ceres::TAKE_OWNERSHIP, diff);
    cost->AddParameterBlock(7);
    cost->AddParameterBlock(kShapeFactors);
    cost->SetNumResiduals(int(3 * functor.observed.size()) + kShapeFactors);
    ceres::Problem problem;
    problem.AddResidualBlock(cost, nullptr, pose, shape);
    if (!options.fit_rotation) problem.SetManifold(pose, new ceres::SubsetManifold(7, {0, 1, 2}));
    problem.SetParameterLowerBound(pose, 6, -std::log(options.max_scale));
    problem.SetParameterUpperBound(pose, 6, std::log(options.max_scale));
    if (options.fit_shape) {
      for (int k = 0; k < kShapeFactors; ++k) {
        problem.SetParameterLowerBound(shape, k, 1 - options.shape_range);
        problem.SetParameterUpperBound(shape, k, 1 + options.shape_range);
      }
    } else {
      problem.SetParameterBlockConstant(shape);
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = 50;
    solver.num_threads = 1;  // Reproducible, and the problem is small.
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    fit.iterations += int(summary.iterations.size());
    // Huber weights from the new residuals.
    const std::vector<Landmark> now = ProceduralHeadLandmarks(options.fit_shape ? ShapeOf(shape) : HeadShape());
    const Similarity placed = PoseOf(pose);
    for (std::size_t i = 0; i < functor.observed.size(); ++i) {
      const Landmark& l = now[std::size_t(functor.generic_index[i])];
      const auto p = placed.Apply(std::array<double, 3>{l.position[0], l.position[1], l.position[2]});
      double d = 0;
      for (int k = 0; k < 3; ++k) d += (p[std::size_t(k)] - functor.observed[i][std::size_t(k)]) * (p[std::size_t(k)] - functor.observed[i][std::size_t(k)]);
      d = std::sqrt(d);
      functor.weight[i] = d <= options.robust_scale ? 1.0 : std::sqrt(options.robust_scale / d);
    }
  }
  fit.shape = options.fit_shape ? ShapeOf(shape) : HeadShape();
  fit.pose = PoseOf(pose);
  fit.seconds_fit = clock.Seconds();

  const Stopwatch build_clock;
  ProceduralHeadOptions head_options;
  head_options.shape = fit.shape;
  head_options.voxel_size = options.voxel_size;
  head_options.num_roots = options.num_roots;
  fit.head = BuildProceduralHead(head_options);
  fit.mesh = fit.head.mesh;
  for (std::size_t v = 0; v < fit.mesh.num_vertices(); ++v) {
    const auto p = fit.pose.Apply(std::array<double, 3>{fit.mesh.vertices[3 * v], fit.mesh.vertices[3 * v + 1], fit.mesh.vertices[3 * v + 2]});
    for (int k = 0; k < 3; ++k) fit.mesh.vertices[3 * v + std::size_t(k)] = float(p[std::size_t(k)]);
  }
  fit.mesh.normals.clear();
  fit.roots.resize(fit.head.roots.size());
  fit.root_normals.resize(fit.head.root_normals.size());
  for (std::size_t r = 0; r < fit.head.num_roots(); ++r) {
    const auto p = fit.pose.Apply(std::array<double, 3>{fit.head.roots[3 * r], fit.head.roots[3 * r + 1], fit.head.roots[3 * r + 2]});
    for (int k = 0; k < 3; ++k) {
      fit.roots[3 * r + std::size_t(k)] = float(p[std::size_t(k)]);
      double n = 0;
      for (int j = 0; j < 3; ++j) n += fit.pose.rotation[std::size_t(3 * k + j)] * fit.head.root_normals[3 * r + std::size_t(j)];
      fit.root_normals[3 * r + std::size_t(k)] = float(n);
    }
  }
  fit.landmarks = fit.head.landmarks;
  const auto placed = PlacedLandmarks(fit.head.landmarks, fit.pose);
  for (std::size_t i = 0; i < placed.size(); ++i)
    for (int k = 0; k < 3; ++k) fit.landmarks[i].position[std::size_t(k)] = float(placed[i][std::size_t(k)]);
  std::vector<std::array<double, 3>> fitted_points;
  for (int g : functor.generic_index) fitted_points.push_back(placed[std::size_t(g)]);
  fit.rms_fitted = Rms(fitted_points, functor.observed);
  fit.seconds_build = build_clock.Seconds();
  return fit;
}

}  // namespace hair
