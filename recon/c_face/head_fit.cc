#include "recon/c_face/head_fit.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <map>
#include <algorithm>

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/timer.h"
#include "formats/camera_geometry.h"
#include "recon/a_head_shape/depth_maps.h"

namespace hair {

void HeadFitOptions::Check() const {
  if (!(shape_prior >= 0)) throw ValueError("head fit: shape_prior must be >= 0, got " + std::to_string(shape_prior));
  if (!(shape_range > 0 && shape_range <= 0.5)) throw ValueError("head fit: shape_range must be in (0, 0.5], got " + std::to_string(shape_range));
  if (!(robust_scale > 0)) throw ValueError("head fit: robust_scale must be > 0 metres, got " + std::to_string(robust_scale));
  if (!(max_scale >= 1)) throw ValueError("head fit: max_scale must be >= 1, got " + std::to_string(max_scale));
  if (!(voxel_size >= 0.001 && voxel_size <= 0.01)) throw ValueError("head fit: voxel_size must be in [0.001, 0.01] metres, got " + std::to_string(voxel_size));
  if (num_roots < 1) throw ValueError("head fit: num_roots must be >= 1, got " + std::to_string(num_roots));
  skin.Check();
}

nlohmann::json HeadFitOptions::ToJson() const {
  return {{"fit_shape", fit_shape}, {"fit_rotation", fit_rotation}, {"shape_prior", shape_prior}, {"shape_range", shape_range}, {"robust_scale_m", robust_scale},
          {"max_scale", max_scale}, {"voxel_size_m", voxel_size}, {"num_roots", num_roots}, {"skin", skin.ToJson()}};
}

void SkinFitOptions::Check() const {
  const auto positive = [](double v, const char* name, const char* unit) {
    if (!(v > 0)) throw ValueError(std::string("head fit: skin ") + name + " must be > 0" + unit + ", got " + std::to_string(v));
  };
  if (frame_step < 1 || pixel_step < 1) throw ValueError("head fit: skin frame_step and pixel_step must be >= 1");
  if (!(max_hair_probability >= 0 && max_hair_probability <= 1)) throw ValueError("head fit: skin max_hair_probability must be in [0, 1]");
  if (!(min_facing >= 0 && min_facing < 1)) throw ValueError("head fit: skin min_facing must be in [0, 1)");
  if (min_points < 1) throw ValueError("head fit: skin min_points must be >= 1");
  positive(max_distance, "max_distance", " metres");
  positive(cell, "cell", " metres");
  positive(point_sigma, "point_sigma", " metres");
  positive(robust_scale, "robust_scale", " metres");
  positive(effective_points, "effective_points", "");
  if (!(hull_tolerance >= 0)) throw ValueError("head fit: skin hull_tolerance must be >= 0 metres");
  positive(rbf_spacing, "rbf_spacing", " metres");
  positive(rbf_radius, "rbf_radius", " metres");
  positive(displacement_sigma, "displacement_sigma", " metres");
  positive(max_displacement, "max_displacement", " metres");
}

nlohmann::json SkinFitOptions::ToJson() const {
  return {{"enabled", enabled}, {"frame_step", frame_step}, {"pixel_step", pixel_step}, {"max_hair_probability", max_hair_probability},
          {"max_distance_m", max_distance}, {"min_facing", min_facing}, {"cell_m", cell}, {"min_points", min_points},
          {"point_sigma_m", point_sigma}, {"robust_scale_m", robust_scale}, {"refit_overall_shape", refit_overall_shape}, {"refit_scale", refit_scale}, {"refit_rotation", refit_rotation}, {"refit_tilt", refit_tilt},
          {"effective_points", effective_points}, {"hull_tolerance_m", hull_tolerance}, {"non_rigid", non_rigid}, {"rbf_spacing_m", rbf_spacing},
          {"rbf_radius_m", rbf_radius}, {"displacement_sigma_m", displacement_sigma}, {"max_displacement_m", max_displacement}};
}

namespace {

constexpr int kShapeFactors = 7;
// The landmarks' triangulation noise, metres (stage A's landmark RMS on the rendered scenes): the
// unit the other terms' weights are stated against.
constexpr double kLandmarkSigma = 0.008;
// Points below this canonical height are the neck's cut or the body under it.
constexpr double kNeckCut = 1.56;

using Point = std::array<double, 3>;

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

// The canonical point that `pose` moves to `p`.
Point Unplace(const Similarity& pose, const Point& p) {
  Point q{};
  for (int k = 0; k < 3; ++k) {
    double v = 0;
    for (int j = 0; j < 3; ++j) v += pose.rotation[std::size_t(3 * j + k)] * (p[std::size_t(j)] - pose.translation[std::size_t(j)]);
    q[std::size_t(k)] = v / pose.scale;
  }
  return q;
}

// Signed distance of head-frame point `p` to the head of `shape` placed by `pose`, metres, and
// (optionally) the outward unit normal there in the head frame.
double PlacedDistance(const HeadShape& shape, const Similarity& pose, const Point& p, Point* normal = nullptr) {
  const Point q = Unplace(pose, p);
  const double d = HeadImplicitDistance(shape, q.data()) * pose.scale;
  if (normal) {
    constexpr double h = 1e-4;
    Point g{};
    for (int k = 0; k < 3; ++k) {
      Point a = q, b = q;
      a[std::size_t(k)] += h;
      b[std::size_t(k)] -= h;
      g[std::size_t(k)] = HeadImplicitDistance(shape, a.data()) - HeadImplicitDistance(shape, b.data());
    }
    double n = 0;
    for (int k = 0; k < 3; ++k) {
      double v = 0;
      for (int j = 0; j < 3; ++j) v += pose.rotation[std::size_t(3 * k + j)] * g[std::size_t(j)];
      (*normal)[std::size_t(k)] = v;
      n += v * v;
    }
    n = std::sqrt(n);
    for (double& v : *normal) v = n > 0 ? v / n : 0.0;
  }
  return d;
}

double Distance(const Point& a, const Point& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

// The residuals of a pose and a shape: each landmark's offset and each skin point's distance to
// the surface, weighted (the outer loop's Huber weights; points also by kLandmarkSigma /
// point_sigma), and the shape prior.
struct FitResiduals {
  std::vector<int> generic_index;                 // Per landmark observation: its index in the 66.
  std::vector<Point> observed;
  std::vector<double> weight;                     // sqrt of the IRLS weight.
  std::vector<Point> points;                      // Skin points, head frame.
  std::vector<double> point_weight;
  double prior = 0;
  bool fit_shape = true;

  int NumResiduals() const { return int(3 * observed.size() + points.size()) + kShapeFactors; }

  bool operator()(double const* const* parameters, double* residuals) const {
    const HeadShape shape = fit_shape ? ShapeOf(parameters[1]) : HeadShape();
    std::vector<Landmark> canonical;
    try {
      canonical = ProceduralHeadLandmarks(shape);
    } catch (const ValueError&) {
      return false;  // A shape whose landmark rays miss the surface: Ceres steps back.
    }
    const Similarity pose = PoseOf(parameters[0]);
    for (std::size_t i = 0; i < observed.size(); ++i) {
      const Landmark& l = canonical[std::size_t(generic_index[i])];
      const auto p = pose.Apply(Point{l.position[0], l.position[1], l.position[2]});
      for (int k = 0; k < 3; ++k) residuals[3 * i + std::size_t(k)] = weight[i] * (p[std::size_t(k)] - observed[i][std::size_t(k)]);
    }
    double* r = residuals + 3 * observed.size();
    for (std::size_t i = 0; i < points.size(); ++i) r[i] = point_weight[i] * PlacedDistance(shape, pose, points[i]);
    r += points.size();
    for (int k = 0; k < kShapeFactors; ++k) r[k] = fit_shape ? prior * (parameters[1][k] - 1.0) : 0.0;
    return true;
  }
};

double Rms(const std::vector<Point>& a, const std::vector<Point>& b) {
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += Distance(a[i], b[i]) * Distance(a[i], b[i]);
  return a.empty() ? 0.0 : std::sqrt(sum / double(a.size()));
}

// Huber weights by iteratively reweighted least squares: the cost function sees every residual at
// once (one placement of the 66 landmarks per evaluation, not one per landmark).
int SolveParametric(FitResiduals& functor, double* pose, double* shape, const HeadFitOptions& options, bool hold_overall_shape = false,
                    bool hold_scale = false, bool free_rotation = false, bool free_tilt = true) {
  const double point_scale = kLandmarkSigma / options.skin.point_sigma *
                             std::sqrt(std::min(1.0, options.skin.effective_points / double(std::max<std::size_t>(1, functor.points.size()))));
  functor.weight.assign(functor.observed.size(), 1.0);
  functor.point_weight.assign(functor.points.size(), point_scale);
  int iterations = 0;
  for (int round = 0; round < 4; ++round) {
    ceres::NumericDiffOptions diff;
    diff.relative_step_size = 1e-3;  // The placement traces the surface to 1e-6 m: a step of 0.1 mm is clean.
    auto* cost = new ceres::DynamicNumericDiffCostFunction<FitResiduals, ceres::CENTRAL>(new FitResiduals(functor), ceres::TAKE_OWNERSHIP, diff);
    cost->AddParameterBlock(7);
    cost->AddParameterBlock(kShapeFactors);
    cost->SetNumResiduals(functor.NumResiduals());
    ceres::Problem problem;
    problem.AddResidualBlock(cost, nullptr, pose, shape);
    std::vector<int> held;  // Pose coordinates held: the angle-axis (0 to 2), the log scale (6).
    if (!options.fit_rotation && !free_rotation)
      for (int k = 0; k < 3; ++k) held.push_back(k);
    else if (!free_tilt)
      held.push_back(0), held.push_back(2);  // The angle-axis about y alone: a turn about the vertical.
    if (hold_scale) held.push_back(6);
    if (!held.empty()) problem.SetManifold(pose, new ceres::SubsetManifold(7, held));
    problem.SetParameterLowerBound(pose, 6, -std::log(options.max_scale));
    problem.SetParameterUpperBound(pose, 6, std::log(options.max_scale));
    if (options.fit_shape) {
      for (int k = 0; k < kShapeFactors; ++k) {
        problem.SetParameterLowerBound(shape, k, 1 - options.shape_range);
        problem.SetParameterUpperBound(shape, k, 1 + options.shape_range);
      }
      if (hold_overall_shape) problem.SetManifold(shape, new ceres::SubsetManifold(kShapeFactors, {0, 1, 2}));  // width, height, depth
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
    iterations += int(summary.iterations.size());
    const HeadShape now_shape = options.fit_shape ? ShapeOf(shape) : HeadShape();
    const std::vector<Landmark> now = ProceduralHeadLandmarks(now_shape);
    const Similarity placed = PoseOf(pose);
    for (std::size_t i = 0; i < functor.observed.size(); ++i) {
      const Landmark& l = now[std::size_t(functor.generic_index[i])];
      const double d = Distance(placed.Apply(Point{l.position[0], l.position[1], l.position[2]}), functor.observed[i]);
      functor.weight[i] = d <= options.robust_scale ? 1.0 : std::sqrt(options.robust_scale / d);
    }
    for (std::size_t i = 0; i < functor.points.size(); ++i) {
      const double d = std::abs(PlacedDistance(now_shape, placed, functor.points[i]));
      functor.point_weight[i] = point_scale * (d <= options.skin.robust_scale ? 1.0 : std::sqrt(options.skin.robust_scale / d));
    }
  }
  return iterations;
}

// One skin point's (or landmark's) normal offset from the head against the displacement field:
// (sum_j phi_j w_j - offset) / sigma over the basis functions j that reach it.
class NormalOffsetCost final : public ceres::CostFunction {
 public:
  NormalOffsetCost(std::vector<double> phi, double offset, double sigma) : phi_(std::move(phi)), offset_(offset), sigma_(sigma) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->assign(phi_.size(), 1);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    double sum = 0;
    for (std::size_t j = 0; j < phi_.size(); ++j) sum += phi_[j] * parameters[j][0];
    residuals[0] = (sum - offset_) / sigma_;
    if (jacobians)
      for (std::size_t j = 0; j < phi_.size(); ++j)
        if (jacobians[j]) jacobians[j][0] = phi_[j] / sigma_;
    return true;
  }

 private:
  std::vector<double> phi_;
  double offset_, sigma_;
};

struct DisplacementField {
  std::vector<Point> centres;
  std::vector<double> weights;
  double radius = 0.02;

  // The field's basis functions that reach `p` (within 3 radii): their indices and values.
  void Basis(const Point& p, std::vector<int>* index, std::vector<double>* phi) const {
    index->clear();
    phi->clear();
    const double reach = 3 * radius;
    for (std::size_t j = 0; j < centres.size(); ++j) {
      const double d = Distance(p, centres[j]);
      if (d < reach) {
        index->push_back(int(j));
        phi->push_back(std::exp(-0.5 * d * d / (radius * radius)));
      }
    }
  }
  double At(const Point& p) const {
    std::vector<int> index;
    std::vector<double> phi;
    Basis(p, &index, &phi);
    double sum = 0;
    for (std::size_t k = 0; k < index.size(); ++k) sum += phi[k] * weights[std::size_t(index[k])];
    return sum;
  }
};

// The non-rigid step: a smooth normal displacement of the placed head towards the skin points
// (each with its Huber weight from the parametric fit), the landmarks' normal offsets as
// constraints, a zero-mean prior on every basis weight (nothing seen: nothing moves). Linear
// least squares, by Ceres.
DisplacementField FitDisplacement(const TriangleMesh& mesh, const HeadShape& shape, const Similarity& pose, const std::vector<Point>& points,
                                  const std::vector<Point>& landmark_feet, const std::vector<Point>& landmark_observed,
                                  const std::vector<double>& landmark_weight, const SkinFitOptions& options) {
  DisplacementField field;
  field.radius = options.rbf_radius;
  {  // Centres: the first mesh vertex in each cube of rbf_spacing (deterministic).
    std::map<std::array<long, 3>, int> seen;
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
      const Point p{mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]};
      const std::array<long, 3> key{long(std::floor(p[0] / options.rbf_spacing)), long(std::floor(p[1] / options.rbf_spacing)),
                                    long(std::floor(p[2] / options.rbf_spacing))};
      if (seen.emplace(key, int(field.centres.size())).second) field.centres.push_back(p);
    }
  }
  field.weights.assign(field.centres.size(), 0.0);
  ceres::Problem problem;
  for (double& w : field.weights) problem.AddParameterBlock(&w, 1);
  std::vector<int> index;
  std::vector<double> phi;
  const auto add = [&](const Point& foot, double offset, double sigma, double huber) {
    field.Basis(foot, &index, &phi);
    if (index.empty()) return;
    std::vector<double*> blocks;
    for (int j : index) blocks.push_back(&field.weights[std::size_t(j)]);
    problem.AddResidualBlock(new NormalOffsetCost(phi, offset, sigma), new ceres::HuberLoss(huber), blocks);
  };
  for (const Point& p : points) {
    Point n;
    const double d = PlacedDistance(shape, pose, p, &n);
    const Point foot{p[0] - d * n[0], p[1] - d * n[1], p[2] - d * n[2]};
    add(foot, d, options.point_sigma, options.robust_scale / options.point_sigma);
  }
  for (std::size_t i = 0; i < landmark_feet.size(); ++i) {
    Point n;
    PlacedDistance(shape, pose, landmark_feet[i], &n);
    double offset = 0;
    for (int k = 0; k < 3; ++k) offset += (landmark_observed[i][std::size_t(k)] - landmark_feet[i][std::size_t(k)]) * n[std::size_t(k)];
    add(landmark_feet[i], offset, kLandmarkSigma / std::max(1e-3, landmark_weight[i]), 1.0);
  }
  for (double& w : field.weights) problem.AddResidualBlock(new NormalOffsetCost({1.0}, 0.0, options.displacement_sigma), nullptr, &w);
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  solver.max_num_iterations = 20;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  return field;
}

}  // namespace

std::vector<std::array<double, 3>> PlacedLandmarks(const std::vector<Landmark>& canonical, const Similarity& pose) {
  std::vector<Point> out;
  out.reserve(canonical.size());
  for (const Landmark& l : canonical) out.push_back(pose.Apply(Point{l.position[0], l.position[1], l.position[2]}));
  return out;
}

Similarity ImpliedHeadFrame(const HeadFit& fit) {
  std::map<int, Point> fitted;
  for (const Landmark& l : fit.landmarks) fitted[l.dlib_index] = {l.position[0], l.position[1], l.position[2]};
  std::vector<Point> from, to;
  for (const Landmark& l : ProceduralHeadLandmarks(HeadShape()))
    if (fitted.count(l.dlib_index)) from.push_back({l.position[0], l.position[1], l.position[2]}), to.push_back(fitted[l.dlib_index]);
  return FitSimilarity(from, to);
}

HeadFit MovedHeadFit(const HeadFit& fit, const Similarity& move) {
  HeadFit moved = fit;
  moved.pose = Compose(move, fit.pose);
  move.ApplyTo(moved.mesh);
  for (std::size_t r = 0; r + 2 < moved.roots.size(); r += 3) {
    const Point p = move.Apply(Point{moved.roots[r], moved.roots[r + 1], moved.roots[r + 2]});
    Point n{};
    for (std::size_t k = 0; k < 3; ++k)
      n[k] = move.rotation[3 * k] * moved.root_normals[r] + move.rotation[3 * k + 1] * moved.root_normals[r + 1] + move.rotation[3 * k + 2] * moved.root_normals[r + 2];
    for (std::size_t k = 0; k < 3; ++k) moved.roots[r + k] = float(p[k]), moved.root_normals[r + k] = float(n[k]);
  }
  for (Landmark& l : moved.landmarks) {
    const Point p = move.Apply(Point{l.position[0], l.position[1], l.position[2]});
    for (std::size_t k = 0; k < 3; ++k) l.position[k] = float(p[k]);
  }
  for (Point& p : moved.skin_cloud) p = move.Apply(p);
  return moved;
}

std::vector<std::array<double, 3>> GatherSkinPoints(const SkinObservations& skin, const HeadShape& shape, const Similarity& pose,
                                                    const SkinFitOptions& options) {
  options.Check();
  if (!skin.rig || !skin.depths) throw ValueError("head fit: skin observations without cameras or depth maps");
  const CameraRig& rig = *skin.rig;
  const std::size_t cameras = rig.frames.size();
  const auto check = [&](const std::vector<cv::Mat>* maps, int type, const char* what) {
    if (!maps || maps->empty()) return false;
    if (maps->size() != cameras) throw ValueError(std::string("head fit: ") + std::to_string(maps->size()) + " " + what + " for " + std::to_string(cameras) + " cameras");
    for (std::size_t c = 0; c < cameras; ++c) {
      const cv::Mat& m = (*maps)[c];
      const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[c]);
      if (!m.empty() && (m.type() != type || m.cols != k.width || m.rows != k.height))
        throw ValueError(std::string("head fit: ") + what + " of camera " + std::to_string(c) + " is not " + std::to_string(k.width) + " x " + std::to_string(k.height) +
                         " of the expected type");
    }
    return true;
  };
  check(skin.depths, CV_32F, "depth maps");
  const bool has_hair = check(skin.hair, CV_32F, "hair probability maps");
  const bool has_person = check(skin.person, CV_8U, "person masks");
  struct Cell {
    Point sum{};
    int count = 0;
  };
  std::map<std::array<long, 3>, Cell> cells;  // Ordered: the points come out in the same order every run.
  for (std::size_t c = 0; c < cameras && !skin.depths->empty(); c += std::size_t(options.frame_step)) {
    const cv::Mat& depth = (*skin.depths)[c];
    if (depth.empty()) continue;
    const CameraFrame& frame = rig.frames[c];
    const CameraIntrinsics& k = rig.IntrinsicsOf(frame);
    const auto& m = frame.world_to_camera;
    const Vec3 centre = CameraCentre(frame);
    const cv::Mat hull_depth = skin.hull ? RenderMeshDepth(rig, c, *skin.hull) : cv::Mat();
    for (int v = 0; v < depth.rows; v += options.pixel_step) {
      for (int u = 0; u < depth.cols; u += options.pixel_step) {
        const double z = depth.at<float>(v, u);
        if (!(z > 0)) continue;
        if (!hull_depth.empty() && std::abs(z - hull_depth.at<float>(v, u)) <= options.hull_tolerance) continue;
        if (has_person && !(*skin.person)[c].empty() && (*skin.person)[c].at<std::uint8_t>(v, u) == 0) continue;
        if (has_hair && !(*skin.hair)[c].empty() && (*skin.hair)[c].at<float>(v, u) > options.max_hair_probability) continue;
        const double xc[3] = {(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z};
        Point p{};
        for (int a = 0; a < 3; ++a) {
          double w = 0;
          for (int b = 0; b < 3; ++b) w += m[std::size_t(4 * b + a)] * (xc[b] - m[std::size_t(4 * b + 3)]);
          p[std::size_t(a)] = w;
        }
        if (Unplace(pose, p)[1] < kNeckCut) continue;
        Point normal;
        if (std::abs(PlacedDistance(shape, pose, p, &normal)) > options.max_distance) continue;
        const Point view{centre[0] - p[0], centre[1] - p[1], centre[2] - p[2]};
        const double view_length = std::hypot(view[0], view[1], view[2]);
        if ((normal[0] * view[0] + normal[1] * view[1] + normal[2] * view[2]) < options.min_facing * view_length) continue;
        Cell& cell = cells[{long(std::floor(p[0] / options.cell)), long(std::floor(p[1] / options.cell)), long(std::floor(p[2] / options.cell))}];
        for (int a = 0; a < 3; ++a) cell.sum[std::size_t(a)] += p[std::size_t(a)];
        ++cell.count;
      }
    }
  }
  std::vector<Point> points;
  points.reserve(cells.size());
  for (const auto& [key, cell] : cells) points.push_back({cell.sum[0] / cell.count, cell.sum[1] / cell.count, cell.sum[2] / cell.count});
  return points;
}

double SkinDistanceScore(const HeadFit& fit, const std::vector<std::array<double, 3>>& cloud, double cap) {
  if (cloud.empty()) return 0;
  double sum = 0;
  for (const Point& p : cloud) sum += std::min(std::abs(PlacedDistance(fit.shape, fit.pose, p)), cap);
  return sum / double(cloud.size());
}

Similarity TurnAboutHeadCentre(double turn) {
  Similarity s;
  s.rotation = {std::cos(turn), 0, -std::sin(turn), 0, 1, 0, std::sin(turn), 0, std::cos(turn)};
  s.translation = {kHeadCentre[0] - (s.rotation[0] * kHeadCentre[0] + s.rotation[2] * kHeadCentre[2]), 0,
                   kHeadCentre[2] - (s.rotation[6] * kHeadCentre[0] + s.rotation[8] * kHeadCentre[2])};
  return s;
}

namespace {
HeadFit FitHeadSteps(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options,
                     const SkinObservations* skin, bool build);

HeadFit FitHeadTurnedSteps(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options,
                           const SkinObservations* skin, double turn, bool build) {
  if (turn == 0) return FitHeadSteps(ids, landmarks, options, skin, build);
  const Similarity into_turned = TurnAboutHeadCentre(turn);
  CameraRig turned_rig;
  TriangleMesh turned_hull;
  SkinObservations turned;
  if (skin) {
    if (!skin->rig) throw ValueError("head fit: skin observations without cameras");
    turned = *skin;
    turned_rig = into_turned.Apply(*skin->rig);
    turned.rig = &turned_rig;
    if (skin->hull) {
      turned_hull = *skin->hull;
      into_turned.ApplyTo(turned_hull);
      turned.hull = &turned_hull;
    }
  }
  return MovedHeadFit(FitHeadSteps(ids, landmarks, options, skin ? &turned : nullptr, build), into_turned.Inverse());
}
}  // namespace

HeadFit FitHeadTurned(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options,
                      const SkinObservations* skin, double turn) {
  return FitHeadTurnedSteps(ids, landmarks, options, skin, turn, true);
}

TurnedHeadFit FitHeadOverTurns(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options,
                               const SkinObservations& skin, double turn, double range, double step) {
  if (!(range >= 0) || !(step > 0)) throw ValueError("head fit: the turns' range must be at least 0 and their step above 0");
  // One cloud for every start: the skin near the generic head where the head frame puts it.
  SkinFitOptions near = options.skin;
  near.max_distance = 0.04, near.min_facing = 0;
  const std::vector<Point> cloud = GatherSkinPoints(skin, HeadShape(), Similarity(), near);
  constexpr double kCap = 0.01;
  // Each start is scored on its fitted shape and pose alone; only the chosen one's head is built
  // (the fit is deterministic, so fitting it again gives the scored shape and pose).
  const auto score_of = [&](double by) { return SkinDistanceScore(FitHeadTurnedSteps(ids, landmarks, options, &skin, by, false), cloud, kCap); };
  TurnedHeadFit best;
  best.skin_points = cloud.size();
  best.turn = turn;
  double best_score = score_of(turn);
  best.tried.push_back({turn, best_score});
  const int steps = int(std::floor(range / step + 1e-9));
  int winner_k = 0;
  for (int k = 1; k <= steps; ++k) {  // Nearest turns first: a tie keeps the smaller turn.
    for (int sign : {-1, 1}) {
      const double by = turn + sign * k * step;
      const double score = score_of(by);
      best.tried.push_back({by, score});
      if (score < best_score) best_score = score, best.turn = by, winner_k = k;
    }
  }
  // A best turn at the range's end is no face found: the score then only falls as the head turns
  // towards where the cameras see more skin (a one-sided arc), and the start stays.
  if (winner_k == steps && steps > 0) best.turn = turn, best.best_at_range_end = true;
  best.fit = FitHeadTurned(ids, landmarks, options, &skin, best.turn);
  return best;
}

void BuildFittedHead(HeadFit& fit, const HeadFitOptions& options) {
  ProceduralHeadOptions head_options;
  head_options.shape = fit.shape;
  head_options.voxel_size = options.voxel_size;
  head_options.num_roots = options.num_roots;
  fit.head = BuildProceduralHead(head_options);
  fit.mesh = fit.head.mesh;
  fit.mesh.normals.clear();
  fit.pose.ApplyTo(fit.mesh);
  fit.roots.resize(fit.head.roots.size());
  fit.root_normals.resize(fit.head.root_normals.size());
  for (std::size_t r = 0; r < fit.head.num_roots(); ++r) {
    const auto p = fit.pose.Apply(Point{fit.head.roots[3 * r], fit.head.roots[3 * r + 1], fit.head.roots[3 * r + 2]});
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
}

nlohmann::json HeadFitToJson(const HeadFit& f) {
  const HeadShape& s = f.shape;
  return {{"format", "hair-toolkit head fit"},
          {"shape", {{"width", s.width}, {"height", s.height}, {"depth", s.depth}, {"forehead", s.forehead}, {"jaw", s.jaw}, {"chin", s.chin}, {"neck", s.neck}}},
          {"pose", {{"scale", f.pose.scale}, {"rotation", f.pose.rotation}, {"translation_m", f.pose.translation}}},
          {"landmarks", f.landmarks_used},
          {"rms_m", {{"generic", f.rms_generic}, {"fitted", f.rms_fitted}}},
          {"iterations", f.iterations},
          {"skin",
           {{"points", f.skin_points},
            {"rms_m", {{"landmark_fit", f.skin_rms_landmark_fit}, {"refitted", f.skin_rms_refitted}, {"displaced", f.skin_rms_displaced}}},
            {"signed_mean_m", f.skin_signed_mean},
            {"displacement_m", {{"rms", f.displacement_rms}, {"max", f.displacement_max}}}}},
          {"seconds", {{"fit", f.seconds_fit}, {"build", f.seconds_build}}}};
}

HeadFit HeadFitFromJson(const nlohmann::json& j, const std::string& source) {
  HeadFit f;
  try {
    if (j.at("format").get<std::string>() != "hair-toolkit head fit") throw FormatError(source + ": not a head fit (\"format\")");
    const nlohmann::json& s = j.at("shape");
    f.shape = {s.at("width").get<double>(), s.at("height").get<double>(), s.at("depth").get<double>(), s.at("forehead").get<double>(),
               s.at("jaw").get<double>(), s.at("chin").get<double>(), s.at("neck").get<double>()};
    f.shape.Check();
    const nlohmann::json& p = j.at("pose");
    f.pose.scale = p.at("scale").get<double>();
    f.pose.rotation = p.at("rotation").get<std::array<double, 9>>();
    f.pose.translation = p.at("translation_m").get<std::array<double, 3>>();
    if (!(f.pose.scale > 0) || !std::isfinite(f.pose.scale)) throw FormatError(source + ": pose.scale must be a positive number");
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b) {
        double dot = 0;
        for (std::size_t k = 0; k < 3; ++k) dot += f.pose.rotation[3 * a + k] * f.pose.rotation[3 * b + k];
        if (!(std::abs(dot - (a == b ? 1.0 : 0.0)) < 1e-6)) throw FormatError(source + ": pose.rotation must be a rotation matrix (orthonormal rows)");
      }
    f.landmarks_used = j.at("landmarks").get<std::size_t>();
    f.rms_generic = j.at("rms_m").at("generic").get<double>();
    f.rms_fitted = j.at("rms_m").at("fitted").get<double>();
    f.iterations = j.at("iterations").get<int>();
    const nlohmann::json& skin = j.at("skin");
    f.skin_points = skin.at("points").get<std::size_t>();
    f.skin_rms_landmark_fit = skin.at("rms_m").at("landmark_fit").get<double>();
    f.skin_rms_refitted = skin.at("rms_m").at("refitted").get<double>();
    f.skin_rms_displaced = skin.at("rms_m").at("displaced").get<double>();
    f.skin_signed_mean = skin.at("signed_mean_m").get<double>();
    f.displacement_rms = skin.at("displacement_m").at("rms").get<double>();
    f.displacement_max = skin.at("displacement_m").at("max").get<double>();
    f.seconds_fit = j.at("seconds").at("fit").get<double>();
    f.seconds_build = j.at("seconds").at("build").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(source + ": " + e.what());
  } catch (const ValueError& e) {
    throw FormatError(source + ": " + e.what());
  }
  return f;
}

namespace {

// FitHead; with `build` false its first two steps only (shape and pose, the skin points it fitted,
// no head built): all a turn's score needs, without the 0.4 s of building a head.
HeadFit FitHeadSteps(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options,
                     const SkinObservations* skin, bool build) {
  options.Check();
  if (ids.size() != landmarks.size()) throw ValueError("head fit: " + std::to_string(ids.size()) + " landmark numbers for " + std::to_string(landmarks.size()) + " positions");
  const Stopwatch clock;
  const std::vector<Landmark> generic = ProceduralHeadLandmarks(HeadShape());
  std::map<int, int> by_dlib;
  for (std::size_t i = 0; i < generic.size(); ++i) by_dlib[generic[i].dlib_index] = int(i);
  FitResiduals functor;
  functor.prior = options.shape_prior;
  functor.fit_shape = options.fit_shape;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const auto it = by_dlib.find(ids[i]);
    if (it == by_dlib.end()) continue;
    functor.generic_index.push_back(it->second);
    functor.observed.push_back(landmarks[i]);
  }
  if (functor.observed.size() < 6)
    throw ValueError("head fit: " + std::string(functor.observed.size() == 0 ? "no" : "only " + std::to_string(functor.observed.size())) +
                     " of the face's landmarks placed in 3D (the face was seen too little); the fit needs at least 6");

  HeadFit fit;
  fit.landmarks_used = functor.observed.size();
  {
    std::vector<Point> generic_points;
    for (int g : functor.generic_index) generic_points.push_back({generic[std::size_t(g)].position[0], generic[std::size_t(g)].position[1], generic[std::size_t(g)].position[2]});
    fit.rms_generic = Rms(generic_points, functor.observed);
  }

  // 1. The landmarks alone.
  double pose[7] = {0, 0, 0, 0, 0, 0, 0};
  double shape[kShapeFactors] = {1, 1, 1, 1, 1, 1, 1};
  fit.iterations = SolveParametric(functor, pose, shape, options);
  // 2. The landmarks and the skin near that head.
  const auto shape_now = [&] { return options.fit_shape ? ShapeOf(shape) : HeadShape(); };
  if (skin && options.skin.enabled) {
    const HeadShape first_shape = shape_now();
    const Similarity first_pose = PoseOf(pose);
    std::vector<Point> points = GatherSkinPoints(*skin, first_shape, first_pose, options.skin);
    if (points.size() >= std::size_t(options.skin.min_points)) {
      double sum = 0;
      for (const Point& p : points) sum += std::pow(PlacedDistance(first_shape, first_pose, p), 2);
      fit.skin_rms_landmark_fit = std::sqrt(sum / double(points.size()));
      functor.points = std::move(points);
      fit.skin_points = functor.points.size();
      fit.iterations += SolveParametric(functor, pose, shape, options, !options.skin.refit_overall_shape, !options.skin.refit_scale,
                                      options.skin.refit_rotation, options.skin.refit_tilt);
    }
  }
  fit.shape = shape_now();
  fit.pose = PoseOf(pose);
  if (fit.skin_points > 0) {
    double sum = 0, signed_sum = 0;
    for (const Point& p : functor.points) {
      const double d = PlacedDistance(fit.shape, fit.pose, p);
      sum += d * d;
      signed_sum += d;
    }
    fit.skin_rms_refitted = fit.skin_rms_displaced = std::sqrt(sum / double(fit.skin_points));
    fit.skin_signed_mean = signed_sum / double(fit.skin_points);
  }
  fit.seconds_fit = clock.Seconds();
  if (!build) {
    fit.skin_cloud = std::move(functor.points);
    return fit;
  }

  const Stopwatch build_clock;
  BuildFittedHead(fit, options);
  std::vector<Point> placed = PlacedLandmarks(fit.head.landmarks, fit.pose);

  // 3. The non-rigid displacement towards the skin points, the landmarks as constraints.
  if (fit.skin_points > 0 && options.skin.non_rigid) {
    std::vector<Point> feet;
    for (int g : functor.generic_index) feet.push_back(placed[std::size_t(g)]);
    const DisplacementField field = FitDisplacement(fit.mesh, fit.shape, fit.pose, functor.points, feet, functor.observed, functor.weight, options.skin);
    const double limit = options.skin.max_displacement;
    const auto move = [&](Point p, const Point& normal) {
      const double d = std::clamp(field.At(p), -limit, limit);
      for (int k = 0; k < 3; ++k) p[std::size_t(k)] += d * normal[std::size_t(k)];
      return std::make_pair(p, d);
    };
    double sum = 0;
    for (std::size_t v = 0; v < fit.mesh.num_vertices(); ++v) {
      const Point p{fit.mesh.vertices[3 * v], fit.mesh.vertices[3 * v + 1], fit.mesh.vertices[3 * v + 2]};
      Point normal;
      PlacedDistance(fit.shape, fit.pose, p, &normal);
      const auto [moved, d] = move(p, normal);
      for (int k = 0; k < 3; ++k) fit.mesh.vertices[3 * v + std::size_t(k)] = float(moved[std::size_t(k)]);
      sum += d * d;
      fit.displacement_max = std::max(fit.displacement_max, std::abs(d));
    }
    fit.displacement_rms = std::sqrt(sum / double(std::max<std::size_t>(1, fit.mesh.num_vertices())));
    for (std::size_t r = 0; r < fit.head.num_roots(); ++r) {
      const Point p{fit.roots[3 * r], fit.roots[3 * r + 1], fit.roots[3 * r + 2]};
      const Point normal{fit.root_normals[3 * r], fit.root_normals[3 * r + 1], fit.root_normals[3 * r + 2]};
      const Point moved = move(p, normal).first;
      for (int k = 0; k < 3; ++k) fit.roots[3 * r + std::size_t(k)] = float(moved[std::size_t(k)]);
    }
    for (Point& p : placed) {
      Point normal;
      PlacedDistance(fit.shape, fit.pose, p, &normal);
      p = move(p, normal).first;
    }
    double skin_sum = 0;
    for (const Point& p : functor.points) {
      Point normal;
      const double d = PlacedDistance(fit.shape, fit.pose, p, &normal);
      const Point foot{p[0] - d * normal[0], p[1] - d * normal[1], p[2] - d * normal[2]};
      skin_sum += std::pow(d - std::clamp(field.At(foot), -limit, limit), 2);
    }
    fit.skin_rms_displaced = std::sqrt(skin_sum / double(fit.skin_points));
  }
  for (std::size_t i = 0; i < placed.size(); ++i)
    for (int k = 0; k < 3; ++k) fit.landmarks[i].position[std::size_t(k)] = float(placed[i][std::size_t(k)]);
  std::vector<Point> fitted_points;
  for (int g : functor.generic_index) fitted_points.push_back(placed[std::size_t(g)]);
  fit.rms_fitted = Rms(fitted_points, functor.observed);
  fit.skin_cloud = std::move(functor.points);
  fit.seconds_build = build_clock.Seconds();
  return fit;
}

}  // namespace

HeadFit FitHead(const std::vector<int>& ids, const std::vector<std::array<double, 3>>& landmarks, const HeadFitOptions& options, const SkinObservations* skin) {
  return FitHeadSteps(ids, landmarks, options, skin, true);
}

}  // namespace hair
