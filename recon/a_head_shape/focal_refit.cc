#include "recon/a_head_shape/focal_refit.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <numeric>
#include <sstream>

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/timer.h"

namespace hair {
namespace fs = std::filesystem;

namespace {

// A COLMAP text file's lines with their numbers, comments left out.
struct NumberedLines {
  std::vector<std::string> text;
  std::vector<int> number;
};

NumberedLines ReadModelFile(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path.string() + ": cannot open the COLMAP model file");
  NumberedLines lines;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') continue;
    lines.text.push_back(line);
    lines.number.push_back(n);
  }
  return lines;
}

bool Undistorted(const std::string& model) { return model == "SIMPLE_PINHOLE" || model == "PINHOLE"; }

// The projection of a SIMPLE_PINHOLE or PINHOLE camera: fx, fy, cx, cy from its parameters.
std::array<double, 4> PinholeOf(const ColmapSparseModel::Camera& c) {
  if (c.model == "SIMPLE_PINHOLE") return {c.params[0], c.params[0], c.params[1], c.params[2]};
  return {c.params[0], c.params[1], c.params[2], c.params[3]};
}

// One observation's reprojection residual, pixels: the world point `xyz` through the pose
// (quaternion w x y z, translation) and a focal length f (cx, cy fixed).
struct PinholeReprojection {
  PinholeReprojection(double x, double y, double cx, double cy) : x(x), y(y), cx(cx), cy(cy) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* xyz, const T* f, T* residual) const {
    T p[3];
    ceres::UnitQuaternionRotatePoint(q, xyz, p);
    p[0] += t[0], p[1] += t[1], p[2] += t[2];
    residual[0] = f[0] * p[0] / p[2] + cx - x;
    residual[1] = f[0] * p[1] / p[2] + cy - y;
    return true;
  }
  double x, y, cx, cy;
};

// Bundle adjustment of every image's pose, the points marked in `use` and the focal length
// (`refine_focal`), over the observations of those points. The first image's pose is held (the
// gauge; the scale stays free, which Levenberg-Marquardt's damping tolerates).
bool Adjust(ColmapSparseModel& model, const std::vector<char>& use, bool refine_focal, int max_iterations) {
  ColmapSparseModel::Camera& camera = model.cameras.front();
  double focal = camera.params[0];
  const double cx = camera.params[1], cy = camera.params[2];
  std::map<long, std::size_t> point_index;
  for (std::size_t i = 0; i < model.points.size(); ++i) point_index[model.points[i].id] = i;
  ceres::Problem problem;  // Owns the cost functions and the manifold (shared by the blocks).
  std::vector<char> pose_used(model.images.size(), 0);
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    ColmapSparseModel::Image& image = model.images[i];
    for (const ColmapSparseModel::Observation& o : image.observations) {
      if (o.point < 0) continue;
      const auto found = point_index.find(o.point);
      if (found == point_index.end() || !use[found->second]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PinholeReprojection, 2, 4, 3, 3, 1>(new PinholeReprojection(o.x, o.y, cx, cy)), nullptr,
                               image.q.data(), image.t.data(), model.points[found->second].xyz.data(), &focal);
      pose_used[i] = 1;
    }
  }
  if (problem.NumResidualBlocks() == 0) return false;
  // The gauge: the first image's pose held, and the scale by one coordinate of the translation
  // of the image farthest from it, along which a change of scale would move it (without it the
  // reduced camera system is singular).
  ceres::Manifold* unit_quaternion = new ceres::QuaternionManifold;
  std::size_t held = model.images.size();
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    if (!pose_used[i]) continue;
    problem.SetManifold(model.images[i].q.data(), unit_quaternion);
    if (held == model.images.size()) {
      problem.SetParameterBlockConstant(model.images[i].q.data());
      problem.SetParameterBlockConstant(model.images[i].t.data());
      held = i;
    }
  }
  auto centre = [&](const ColmapSparseModel::Image& image) {
    const double inverse[4] = {image.q[0], -image.q[1], -image.q[2], -image.q[3]};
    double c[3];
    ceres::UnitQuaternionRotatePoint(inverse, image.t.data(), c);
    return std::array<double, 3>{-c[0], -c[1], -c[2]};
  };
  const std::array<double, 3> held_centre = centre(model.images[held]);
  std::size_t far = held;
  double far_distance = 0;
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    if (!pose_used[i] || i == held) continue;
    const std::array<double, 3> c = centre(model.images[i]);
    const double d = std::hypot(c[0] - held_centre[0], c[1] - held_centre[1], c[2] - held_centre[2]);
    if (d > far_distance) far = i, far_distance = d;
  }
  if (far != held) {
    // The baseline in that camera's frame: the direction its translation moves in with the scale.
    const ColmapSparseModel::Image& image = model.images[far];
    const std::array<double, 3> c = centre(image);
    const double baseline[3] = {held_centre[0] - c[0], held_centre[1] - c[1], held_centre[2] - c[2]};
    double d[3];
    ceres::UnitQuaternionRotatePoint(image.q.data(), baseline, d);
    const int k = int(std::max_element(d, d + 3, [](double a, double b) { return std::abs(a) < std::abs(b); }) - d);
    problem.SetManifold(model.images[far].t.data(), new ceres::SubsetManifold(3, {k}));
  }
  if (!refine_focal) problem.SetParameterBlockConstant(&focal);
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_SCHUR;
  solver.num_threads = 1;  // Reproducible: the same model gives the same cameras.
  solver.max_num_iterations = max_iterations;
  solver.function_tolerance = 1e-8;  // Ceres's default 1e-6 stops a pixel's hundredth early on 80 frames.
  ceres::Solver::Summary summary;
  {
    // A library does not print: Ceres warns through glog where Levenberg-Marquardt retries a
    // step (frames that stood still make near-singular systems), which it recovers from.
    const int log_level = FLAGS_minloglevel;
    FLAGS_minloglevel = google::GLOG_ERROR;
    ceres::Solve(solver, &problem, &summary);
    FLAGS_minloglevel = log_level;
  }
  if (!summary.IsSolutionUsable() || !std::isfinite(focal) || focal <= 0) return false;
  camera.params[0] = focal;
  return true;
}

}  // namespace

ColmapSparseModel ReadColmapSparseModel(const fs::path& folder) {
  ColmapSparseModel model;
  {
    const fs::path file = folder / "cameras.txt";
    const NumberedLines lines = ReadModelFile(file);
    for (std::size_t i = 0; i < lines.text.size(); ++i) {
      if (lines.text[i].empty()) continue;
      std::istringstream s(lines.text[i]);
      ColmapSparseModel::Camera c;
      if (!(s >> c.id >> c.model >> c.width >> c.height) || c.width <= 0 || c.height <= 0) {
        throw FormatError(file.string() + ":" + std::to_string(lines.number[i]) + ": expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS");
      }
      for (double p; s >> p;) c.params.push_back(p);
      const std::size_t needed = c.model == "SIMPLE_PINHOLE" ? 3 : c.model == "PINHOLE" ? 4 : 3;
      if (c.params.size() < needed) throw FormatError(file.string() + ":" + std::to_string(lines.number[i]) + ": too few parameters for " + c.model);
      if (!std::all_of(c.params.begin(), c.params.end(), [](double v) { return std::isfinite(v); }) || !(c.params[0] > 0)) {
        throw FormatError(file.string() + ":" + std::to_string(lines.number[i]) + ": the parameters must be finite and the focal length positive");
      }
      model.cameras.push_back(std::move(c));
    }
    if (model.cameras.empty()) throw FormatError(file.string() + ": no camera");
  }
  {
    const fs::path file = folder / "images.txt";
    const NumberedLines lines = ReadModelFile(file);
    for (std::size_t i = 0; i < lines.text.size(); i += 2) {
      if (lines.text[i].empty() && i + 1 == lines.text.size()) break;  // A trailing empty line.
      std::istringstream s(lines.text[i]);
      ColmapSparseModel::Image image;
      if (!(s >> image.id >> image.q[0] >> image.q[1] >> image.q[2] >> image.q[3] >> image.t[0] >> image.t[1] >> image.t[2] >> image.camera >> image.name)) {
        throw FormatError(file.string() + ":" + std::to_string(lines.number[i]) + ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
      }
      const double norm = std::sqrt(image.q[0] * image.q[0] + image.q[1] * image.q[1] + image.q[2] * image.q[2] + image.q[3] * image.q[3]);
      if (!(norm > 0.5 && norm < 2) || !std::all_of(image.t.begin(), image.t.end(), [](double v) { return std::isfinite(v); })) {
        throw FormatError(file.string() + ":" + std::to_string(lines.number[i]) + ": expected a unit quaternion and a finite translation");
      }
      for (double& v : image.q) v /= norm;
      if (i + 1 < lines.text.size()) {
        std::istringstream p(lines.text[i + 1]);
        for (ColmapSparseModel::Observation o; p >> o.x;) {
          if (!(p >> o.y >> o.point) || !std::isfinite(o.x) || !std::isfinite(o.y)) {
            throw FormatError(file.string() + ":" + std::to_string(lines.number[i + 1]) + ": expected X Y POINT3D_ID triples, finite");
          }
          image.observations.push_back(o);
        }
      }
      model.images.push_back(std::move(image));
    }
  }
  {
    const fs::path file = folder / "points3D.txt";
    const NumberedLines lines = ReadModelFile(file);
    for (std::size_t i = 0; i < lines.text.size(); ++i) {
      if (lines.text[i].empty()) continue;
      std::istringstream s(lines.text[i]);
      ColmapSparseModel::Point p;
      if (!(s >> p.id >> p.xyz[0] >> p.xyz[1] >> p.xyz[2] >> p.rgb[0] >> p.rgb[1] >> p.rgb[2] >> p.error)) {
        throw FormatError(file.string() + ":" + std::to_string(lines.number[i]) + ": expected POINT3D_ID X Y Z R G B ERROR TRACK");
      }
      if (!std::all_of(p.xyz.begin(), p.xyz.end(), [](double v) { return std::isfinite(v); }) || !std::isfinite(p.error)) {
        throw FormatError(file.string() + ":" + std::to_string(lines.number[i]) + ": the point and its error must be finite");
      }
      std::getline(s >> std::ws, p.track);
      model.points.push_back(std::move(p));
    }
  }
  return model;
}

void WriteColmapSparseModel(const ColmapSparseModel& model, const fs::path& folder) {
  fs::create_directories(folder);
  std::ostringstream cameras, images, points;
  cameras << std::setprecision(17) << "# Camera list: CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  for (const ColmapSparseModel::Camera& c : model.cameras) {
    cameras << c.id << ' ' << c.model << ' ' << c.width << ' ' << c.height;
    for (double p : c.params) cameras << ' ' << p;
    cameras << '\n';
  }
  images << std::setprecision(17) << "# Image list: IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME; then POINTS2D[] as (X, Y, POINT3D_ID)\n";
  for (const ColmapSparseModel::Image& image : model.images) {
    images << image.id << ' ' << image.q[0] << ' ' << image.q[1] << ' ' << image.q[2] << ' ' << image.q[3] << ' ' << image.t[0] << ' ' << image.t[1] << ' '
           << image.t[2] << ' ' << image.camera << ' ' << image.name << '\n';
    for (std::size_t k = 0; k < image.observations.size(); ++k) {
      const ColmapSparseModel::Observation& o = image.observations[k];
      images << (k ? " " : "") << o.x << ' ' << o.y << ' ' << o.point;
    }
    images << '\n';
  }
  points << std::setprecision(17) << "# 3D point list: POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  for (const ColmapSparseModel::Point& p : model.points) {
    points << p.id << ' ' << p.xyz[0] << ' ' << p.xyz[1] << ' ' << p.xyz[2] << ' ' << p.rgb[0] << ' ' << p.rgb[1] << ' ' << p.rgb[2] << ' ' << p.error << ' '
           << p.track << '\n';
  }
  WriteFileAtomically(folder / "cameras.txt", cameras.str());
  WriteFileAtomically(folder / "images.txt", images.str());
  WriteFileAtomically(folder / "points3D.txt", points.str());
}

double UpdateReprojectionErrors(ColmapSparseModel& model) {
  std::map<int, const ColmapSparseModel::Camera*> cameras;
  for (const ColmapSparseModel::Camera& c : model.cameras) cameras[c.id] = &c;
  std::map<long, std::size_t> point_index;
  for (std::size_t i = 0; i < model.points.size(); ++i) point_index[model.points[i].id] = i;
  std::vector<double> sum(model.points.size(), 0);
  std::vector<int> count(model.points.size(), 0);
  for (const ColmapSparseModel::Image& image : model.images) {
    const auto camera = cameras.find(image.camera);
    if (camera == cameras.end() || !Undistorted(camera->second->model)) continue;
    const std::array<double, 4> k = PinholeOf(*camera->second);
    for (const ColmapSparseModel::Observation& o : image.observations) {
      const auto found = point_index.find(o.point);
      if (o.point < 0 || found == point_index.end()) continue;
      double p[3];
      ceres::UnitQuaternionRotatePoint(image.q.data(), model.points[found->second].xyz.data(), p);
      p[0] += image.t[0], p[1] += image.t[1], p[2] += image.t[2];
      if (!(p[2] > 0)) continue;
      sum[found->second] += std::hypot(k[0] * p[0] / p[2] + k[2] - o.x, k[1] * p[1] / p[2] + k[3] - o.y);
      ++count[found->second];
    }
  }
  double total = 0;
  for (std::size_t i = 0; i < model.points.size(); ++i) {
    if (count[i] > 0) model.points[i].error = sum[i] / count[i];
    total += model.points[i].error;
  }
  return model.points.empty() ? 0 : total / double(model.points.size());
}

void FocalRefitOptions::Check() const {
  if (!(trusted_fraction >= 0 && trusted_fraction <= 1)) throw ValueError("focal refit: the trusted fraction must be in [0, 1]");
  if (min_trusted_points < 10) throw ValueError("focal refit: at least 10 trusted points are needed");
  if (!(max_change > 1)) throw ValueError("focal refit: the largest change must be a factor above 1");
  if (max_iterations < 1) throw ValueError("focal refit: at least one iteration");
}

nlohmann::json FocalRefitReport::ToJson() const {
  nlohmann::json j = {{"refitted", refitted}, {"focal_before_px", focal_before}, {"focal_after_px", focal_after}, {"points", points},
                      {"trusted_points", trusted_points}, {"trusted_error_threshold_px", trusted_error_threshold},
                      {"mean_error_before_px", mean_error_before}, {"mean_error_after_px", mean_error_after}, {"seconds", seconds}};
  if (!why_not.empty()) j["why_not"] = why_not;
  return j;
}

FocalRefitReport RefitFocalOnTrustedPoints(ColmapSparseModel& model, const FocalRefitOptions& options) {
  options.Check();
  const Stopwatch start;
  FocalRefitReport report;
  report.points = int(model.points.size());
  auto not_refitted = [&](const std::string& why) {
    report.why_not = why;
    report.focal_after = report.focal_before;
    report.mean_error_after = report.mean_error_before;
    report.seconds = start.Seconds();
    return report;
  };
  if (model.cameras.size() != 1 || model.cameras.front().model != "SIMPLE_PINHOLE") return not_refitted("the model has not one SIMPLE_PINHOLE camera");
  report.focal_before = model.cameras.front().params[0];
  report.mean_error_before = UpdateReprojectionErrors(model);
  if (options.trusted_fraction <= 0 || options.trusted_fraction >= 1) return not_refitted("off");
  // The trusted points: the lowest errors, ties by id (the order is the model's own).
  std::vector<std::size_t> order(model.points.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return model.points[a].error != model.points[b].error ? model.points[a].error < model.points[b].error : model.points[a].id < model.points[b].id;
  });
  const std::size_t trusted = std::size_t(std::llround(options.trusted_fraction * double(order.size())));
  report.trusted_points = int(trusted);
  if (int(trusted) < options.min_trusted_points) return not_refitted("too few sparse points");
  std::vector<char> use(model.points.size(), 0);
  for (std::size_t i = 0; i < trusted; ++i) use[order[i]] = 1;
  report.trusted_error_threshold = model.points[order[trusted - 1]].error;

  ColmapSparseModel refit = model;
  if (!Adjust(refit, use, true, options.max_iterations)) return not_refitted("the adjustment on the trusted points failed");
  const double focal = refit.cameras.front().params[0];
  if (!(focal < report.focal_before * options.max_change && focal > report.focal_before / options.max_change)) {
    return not_refitted("the trusted points moved the focal length too far (" + std::to_string(focal) + " px)");
  }
  // Every point again, the focal length held: the points left out follow the new cameras.
  std::vector<char> all(model.points.size(), 1);
  if (!Adjust(refit, all, false, options.max_iterations)) return not_refitted("the adjustment of every point failed");
  model = std::move(refit);
  report.refitted = true;
  report.focal_after = model.cameras.front().params[0];
  report.mean_error_after = UpdateReprojectionErrors(model);
  report.seconds = start.Seconds();
  return report;
}

}  // namespace hair
