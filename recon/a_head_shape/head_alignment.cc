#include "recon/a_head_shape/head_alignment.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>

#include "base/errors.h"
#include "formats/camera_summary.h"
#include "formats/vec3.h"

namespace hair {
namespace {

Eigen::Matrix<double, 3, 4> ProjectionOf(const CameraRig& rig, std::size_t f) {
  const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[f]);
  Eigen::Matrix3d K;
  K << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1;
  Eigen::Matrix<double, 3, 4> pose;
  const auto& m = rig.frames[f].world_to_camera;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) pose(r, c) = m[std::size_t(4 * r + c)];
  }
  return K * pose;
}

// Linear triangulation (DLT) of one point from several views.
Vec3 Triangulate(const std::vector<Eigen::Matrix<double, 3, 4>>& projections, const std::vector<cv::Point2f>& points) {
  Eigen::MatrixXd a(2 * projections.size(), 4);
  for (std::size_t i = 0; i < projections.size(); ++i) {
    a.row(Eigen::Index(2 * i)) = points[i].x * projections[i].row(2) - projections[i].row(0);
    a.row(Eigen::Index(2 * i + 1)) = points[i].y * projections[i].row(2) - projections[i].row(1);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  return {x[0] / x[3], x[1] / x[3], x[2] / x[3]};
}

double ReprojectionError(const Eigen::Matrix<double, 3, 4>& projection, const Vec3& p, const cv::Point2f& observed) {
  const Eigen::Vector3d x = projection * Eigen::Vector4d(p[0], p[1], p[2], 1);
  if (x[2] <= 0) return 1e9;
  return std::hypot(x[0] / x[2] - observed.x, x[1] / x[2] - observed.y);
}

double AngleBetween(const Vec3& a, const Vec3& b) {
  const double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const double n = std::sqrt((a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]));
  return std::acos(std::clamp(d / std::max(n, 1e-300), -1.0, 1.0));
}


Eigen::Matrix3d RotationOf(const CameraFrame& frame) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = frame.world_to_camera[std::size_t(4 * i + k)];
  }
  return r;
}

Eigen::Vector3d TranslationOf(const CameraFrame& frame) {
  return {frame.world_to_camera[3], frame.world_to_camera[7], frame.world_to_camera[11]};
}

Eigen::Vector3d ToEigen(const Vec3& v) { return {v[0], v[1], v[2]}; }

Similarity SimilarityOf(double scale, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  Similarity s;
  s.scale = scale;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) s.rotation[std::size_t(3 * r + k)] = rotation(r, k);
    s.translation[std::size_t(r)] = translation[r];
  }
  return s;
}

Eigen::Matrix3d RotationOf(const Similarity& s) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = s.rotation[std::size_t(3 * i + k)];
  }
  return r;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The direction normal to every camera's x axis (turned by `to_frame`), or none when the axes do
// not span a plane: a camera held upright keeps its x axis level however it pitches or how far it is.
std::optional<Eigen::Vector3d> NormalToCameraAxes(const CameraRig& rig, const Eigen::Matrix3d& to_frame) {
  Eigen::Matrix3d rights = Eigen::Matrix3d::Zero();
  for (const CameraFrame& f : rig.frames) {
    const Eigen::Vector3d x = to_frame * RotationOf(f).row(0).transpose();
    rights += x * x.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(rights);  // Ascending eigenvalues.
  if (!(axes.eigenvalues()[1] > 0.05 * double(rig.frames.size()))) return std::nullopt;
  return Eigen::Vector3d(axes.eigenvectors().col(0));
}

// The rotation that levels a head frame with the cameras' arc (HeadAlignmentOptions), or none.
std::optional<std::pair<Eigen::Matrix3d, double>> ArcLevelling(const CameraRig& rig, const Similarity& s, const HeadAlignmentOptions& options) {
  std::vector<Vec3> c;
  double lo = 1e9, hi = -1e9;
  for (const CameraFrame& f : rig.frames) {
    c.push_back(s.Apply(CameraCentre(f)));
    const double g = HeadAzimuth(c.back());
    lo = std::min(lo, g), hi = std::max(hi, g);
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Vec3& p : c) mean += ToEigen(p);
  mean /= double(c.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Vec3& p : c) {
    const Eigen::Vector3d d = ToEigen(p) - mean;
    scatter += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);  // Ascending eigenvalues.
  Eigen::Vector3d normal = eigen.eigenvectors().col(0);
  // Planar: the thinnest spread well below the others.
  bool planar = eigen.eigenvalues()[0] < 0.3 * eigen.eigenvalues()[1];
  if (options.level_by_camera_axes) {
    // Up is normal to every camera's x axis (in the head frame).
    const std::optional<Eigen::Vector3d> axes_normal = NormalToCameraAxes(rig, RotationOf(s));
    planar = axes_normal.has_value();
    if (axes_normal) normal = *axes_normal;
  }
  if (normal.y() < 0) normal = -normal;
  const double tilt = std::acos(std::clamp(normal.y(), -1.0, 1.0)) * 180 / std::numbers::pi;
  if ((hi - lo) * 180 / std::numbers::pi >= options.level_min_span && planar && tilt <= options.level_max_tilt && tilt > 0) {
    return std::make_pair(Eigen::Matrix3d(Eigen::Quaterniond::FromTwoVectors(normal, Eigen::Vector3d::UnitY()).toRotationMatrix()), tilt);
  }
  return std::nullopt;
}

// Where the cameras' optical axes pass closest to, in least squares (a video of a head keeps it
// in view; for a head turning in place before a fixed camera, the centre it turns about), or
// none when the axes are near parallel.
std::optional<Eigen::Vector3d> AimPoint(const CameraRig& rig) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const CameraFrame& f : rig.frames) {
    const Eigen::Vector3d axis = RotationOf(f).row(2).transpose();
    const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - axis * axis.transpose();
    a += across;
    b += across * ToEigen(CameraCentre(f));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> spread(a);
  if (rig.frames.empty() || spread.eigenvalues()[0] < 0.01 * double(rig.frames.size())) return std::nullopt;
  return Eigen::Vector3d(a.ldlt().solve(b));
}

// The generic head's landmarks (model: x_model = scale * R * x_head + t) projected into a camera.
struct LandmarkReprojection {
  LandmarkReprojection(const CameraFrame& frame, const CameraIntrinsics& k, const Vec3& head_point, const cv::Point2f& observed)
      : k_(k), head_(head_point), observed_(observed) {
    for (int i = 0; i < 12; ++i) pose_[i] = frame.world_to_camera[std::size_t(i)];
  }
  template <typename T>
  bool operator()(const T* angle_axis, const T* translation, const T* log_scale, T* residual) const {
    const T head[3] = {T(head_[0]), T(head_[1]), T(head_[2])};
    T rotated[3];
    ceres::AngleAxisRotatePoint(angle_axis, head, rotated);
    const T scale = exp(log_scale[0]);
    T model[3], camera[3];
    for (int i = 0; i < 3; ++i) model[i] = scale * rotated[i] + translation[i];
    for (int i = 0; i < 3; ++i) camera[i] = T(pose_[4 * i]) * model[0] + T(pose_[4 * i + 1]) * model[1] + T(pose_[4 * i + 2]) * model[2] + T(pose_[4 * i + 3]);
    if (camera[2] <= T(0)) return false;
    residual[0] = T(k_.fx) * camera[0] / camera[2] + T(k_.cx) - T(observed_.x);
    residual[1] = T(k_.fy) * camera[1] / camera[2] + T(k_.cy) - T(observed_.y);
    return true;
  }

 private:
  CameraIntrinsics k_;
  Vec3 head_;
  cv::Point2f observed_;
  double pose_[12];
};

// The head-to-model similarity of a landmark fit's parameters (LandmarkReprojection's).
Similarity HeadToModelOf(const double angle_axis[3], const double translation[3], double log_scale) {
  const double angle = std::sqrt(angle_axis[0] * angle_axis[0] + angle_axis[1] * angle_axis[1] + angle_axis[2] * angle_axis[2]);
  const Eigen::Matrix3d rotation =
      angle > 0 ? Eigen::AngleAxisd(angle, Eigen::Vector3d(angle_axis[0], angle_axis[1], angle_axis[2]) / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  return SimilarityOf(std::exp(log_scale), rotation, Eigen::Vector3d(translation[0], translation[1], translation[2]));
}

struct LogScalePrior {
  double target, weight;
  template <typename T>
  bool operator()(const T* log_scale, T* residual) const {
    residual[0] = T(weight) * (log_scale[0] - T(target));
    return true;
  }
};

// The few-faces head frame (issue 21): each frame's landmarks against the generic head's by PnP
// (OpenCV), a scale from the sparse points inside the face box, then one pose fitted to every
// accepted frame's landmarks at once (Ceres, Huber loss) with that scale as a prior. Returns the
// model-to-head similarity, or none when no frame's landmarks fit.
// `why`: why this fit and not the triangulation, for the warning (empty: too few frames).
std::optional<Similarity> ReprojectedHeadFrame(const CameraRig& rig, const std::vector<std::optional<FaceDetection>>& faces, const std::vector<Landmark>& generic,
                                               const HeadAlignmentOptions& options, const HeadFrameEvidence& evidence, HeadAlignment& out,
                                               const std::string& why = "") {
  std::vector<cv::Point3f> object;
  std::vector<int> ids;
  for (const Landmark& l : generic) {
    if (l.dlib_index < 17 || l.dlib_index > 67) continue;  // Not the jaw's contour (a silhouette).
    object.emplace_back(float(l.position[0]), float(l.position[1]), float(l.position[2]));
    ids.push_back(l.dlib_index);
  }
  if (object.size() < 6) return std::nullopt;
  cv::Point3f centroid(0, 0, 0);
  for (const cv::Point3f& p : object) centroid += p * (1.0f / float(object.size()));
  struct View {
    std::size_t camera;
    std::vector<cv::Point2f> image;  // Per landmark of `object`.
    double rms = 0;
    Eigen::Matrix3d rotation;     // Head to camera.
    Eigen::Vector3d translation;  // Metres.
    std::optional<double> scale;  // Model units per metre, from the sparse points.
  };
  std::vector<View> views;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (!faces[f]) continue;
    View v;
    v.camera = f;
    for (int id : ids) v.image.push_back(faces[f]->landmarks[std::size_t(id)]);
    const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[f]);
    const cv::Matx33d camera_matrix(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(object, v.image, camera_matrix, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_EPNP)) continue;
    cv::solvePnP(object, v.image, camera_matrix, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
    std::vector<cv::Point2f> projected;
    cv::projectPoints(object, rvec, tvec, camera_matrix, cv::noArray(), projected);
    double squares = 0;
    for (std::size_t i = 0; i < projected.size(); ++i) squares += std::pow(cv::norm(projected[i] - v.image[i]), 2);
    v.rms = std::sqrt(squares / double(projected.size()));
    cv::Matx33d r;
    cv::Rodrigues(rvec, r);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) v.rotation(i, j) = r(i, j);
      v.translation[i] = tvec.at<double>(i);
    }
    // The far side of a turned face is kept here (unlike in the triangulation): one view's pose
    // on the near half alone turned the head frame further, 19 degrees against 6 on the profile
    // set's side scene.
    const double centroid_depth = (v.rotation * Eigen::Vector3d(centroid.x, centroid.y, centroid.z) + v.translation).z();
    if (!(centroid_depth > 0) || v.rms > options.max_pnp_error * faces[f]->box.width) continue;
    if (evidence.sparse_points) {
      // The face's depth in model units: the sparse points that project into the face box.
      const Eigen::Matrix3d rc = RotationOf(rig.frames[f]);
      const Eigen::Vector3d tc = TranslationOf(rig.frames[f]);
      std::vector<double> depths;
      for (const auto& p : *evidence.sparse_points) {
        const Eigen::Vector3d c = rc * Eigen::Vector3d(p[0], p[1], p[2]) + tc;
        if (c.z() <= 0) continue;
        const cv::Point2f pixel(float(k.fx * c.x() / c.z() + k.cx), float(k.fy * c.y() / c.z() + k.cy));
        if (faces[f]->box.contains(cv::Point(int(pixel.x), int(pixel.y)))) depths.push_back(c.z());
      }
      if (depths.size() >= 5) v.scale = Median(depths) / centroid_depth;
    }
    views.push_back(v);
  }
  if (views.empty()) return std::nullopt;
  std::vector<double> scales;
  for (const View& v : views) {
    if (v.scale) scales.push_back(*v.scale);
  }
  // One view alone fixes no scale; several views spanning an angle do, through the cameras.
  if (scales.empty() && views.size() < 2) return std::nullopt;
  const bool has_prior = !scales.empty();
  const double prior_scale = has_prior ? Median(scales) : 0;
  // Start from the surest view; a fixed scale guess when the sparse points give none.
  const View& start = *std::min_element(views.begin(), views.end(), [](const View& a, const View& b) { return a.rms < b.rms; });
  const double scale0 = has_prior ? prior_scale : 1.0 / start.translation.norm();
  const Eigen::Matrix3d rc = RotationOf(rig.frames[start.camera]);
  const Eigen::Vector3d tc = TranslationOf(rig.frames[start.camera]);
  // x_model = rc^T (scale * (R x_head + t) - tc).
  const Eigen::Matrix3d rotation0 = rc.transpose() * start.rotation;
  const Eigen::Vector3d translation0 = rc.transpose() * (scale0 * start.translation - tc);
  double angle_axis[3], translation[3] = {translation0[0], translation0[1], translation0[2]}, log_scale = std::log(scale0);
  const Eigen::AngleAxisd aa(rotation0);
  for (int i = 0; i < 3; ++i) angle_axis[i] = aa.angle() * aa.axis()[i];
  // One pose fitted to the views' landmarks at once; false where Ceres finds none.
  std::size_t observations = 0;
  const auto fit = [&](const std::vector<View>& fitted) {
    ceres::Problem problem;
    observations = 0;
    for (const View& v : fitted) {
      const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[v.camera]);
      for (std::size_t i = 0; i < object.size(); ++i) {
        const Vec3 head{object[i].x, object[i].y, object[i].z};
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<LandmarkReprojection, 2, 3, 3, 1>(new LandmarkReprojection(rig.frames[v.camera], k, head, v.image[i])),
            new ceres::HuberLoss(3.0), angle_axis, translation, &log_scale);
        ++observations;
      }
    }
    if (has_prior) {
      // As sure as every observation put together being off by a pixel at a 10% scale error.
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<LogScalePrior, 1, 1>(new LogScalePrior{std::log(prior_scale), std::sqrt(double(observations)) / 0.1}), nullptr,
          &log_scale);
    }
    ceres::Solver::Options solver;
    solver.max_num_iterations = 100;
    solver.num_threads = 1;  // Reproducible.
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    return summary.IsSolutionUsable();
  };
  if (!fit(views)) return std::nullopt;
  double sum = 0;
  for (const View& v : views) {
    const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[v.camera]);
    for (std::size_t i = 0; i < object.size(); ++i) {
      const LandmarkReprojection r(rig.frames[v.camera], k, Vec3{object[i].x, object[i].y, object[i].z}, v.image[i]);
      double residual[2] = {1e3, 1e3};
      r(angle_axis, translation, &log_scale, residual);
      sum += residual[0] * residual[0] + residual[1] * residual[1];
    }
  }
  out.reprojection_rms = std::sqrt(sum / double(observations));
  out.frames_with_landmarks = int(views.size());
  const Similarity head_to_model = HeadToModelOf(angle_axis, translation, log_scale);
  // A few frames' landmarks are trusted only where the head they place lies where the cameras
  // aim: a frontal landmark model thrown by a turned or hidden face places it elsewhere.
  if (const std::optional<Eigen::Vector3d> aim = AimPoint(rig)) {
    const double off = (ToEigen(head_to_model.Apply(kHeadCentre)) - *aim).norm() / head_to_model.scale;
    if (off > options.max_aim_offset) {
      char note[300];
      std::snprintf(note, sizeof note, "the landmarks of %d registered frames placed the head %.0f mm from where the cameras aim; they were not used",
                    int(views.size()), off * 1000);
      out.warning = note;
      return std::nullopt;
    }
  }
  // ...and where the head they place lies within the person's outline (as a triangulation must).
  if (options.min_cranium_on_person > 0 && evidence.masks) {
    if (const std::optional<double> on = CraniumOnPersonMasks(head_to_model.Inverse().Apply(rig), *evidence.masks)) {
      out.cranium_on_person = *on;
      if (*on < options.min_cranium_on_person) {
        char note[300];
        std::snprintf(note, sizeof note, "the landmarks of %d registered frames placed %.0f%% of the head inside the person's outline; they were not used",
                      int(views.size()), 100 * *on);
        out.warning = note;
        return std::nullopt;
      }
    }
  }
  char note[400];
  if (why.empty()) {
    std::snprintf(note, sizeof note,
                  "the face's landmarks were found in %d registered frames, too few to triangulate (%d or more): the head frame is the generic head "
                  "fitted to them (%.1f px RMS; scale %s)",
                  out.frames_with_landmarks, options.min_triangulation_frames, out.reprojection_rms,
                  has_prior ? "from the sparse points on the face" : "from the cameras alone");
  } else {
    std::snprintf(note, sizeof note, "%s: the head frame is the generic head fitted to the landmarks of %d registered frames (%.1f px RMS; scale %s)", why.c_str(),
                  out.frames_with_landmarks, out.reprojection_rms, has_prior ? "from the sparse points on the face" : "from the cameras alone");
  }
  out.warning = note;
  return head_to_model.Inverse();
}

// The triangulation's similarity refitted by reprojection (HeadAlignmentOptions::
// refine_by_reprojection): the generic head's landmarks against the detections the triangulation
// kept (within max_reprojection_error of the triangulated points, under the yaw rules), in pixels,
// so that depth, which rays a few degrees apart fix poorly, weighs as little as it is known.
// `model_to_head` is the triangulation's; the result keeps its scale as a prior (10%).
Similarity RefinedByReprojection(const CameraRig& rig, const std::vector<std::optional<FaceDetection>>& faces, const std::vector<Vec3>& generic_points,
                                 const std::vector<int>& ids, const std::vector<Vec3>& model_points, const std::vector<Eigen::Matrix<double, 3, 4>>& projections,
                                 const Similarity& model_to_head, const HeadAlignmentOptions& options) {
  const Similarity start = model_to_head.Inverse();
  const Eigen::Matrix3d rotation0 = RotationOf(start);
  const Eigen::AngleAxisd aa(rotation0);
  double angle_axis[3], translation[3] = {start.translation[0], start.translation[1], start.translation[2]}, log_scale = std::log(start.scale);
  for (int i = 0; i < 3; ++i) angle_axis[i] = aa.angle() * aa.axis()[i];
  const double limit = options.far_side_yaw > 0 ? options.far_side_yaw * std::numbers::pi / 180 : 1e9;
  const double most = options.max_landmark_yaw * std::numbers::pi / 180;
  ceres::Problem problem;
  std::size_t observations = 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (!faces[f]) continue;
    const double yaw = HeadAzimuth(model_to_head.Apply(CameraCentre(rig.frames[f])));
    if (std::abs(yaw) > most) continue;
    const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[f]);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const Vec3& g = generic_points[i];
      if (std::abs(yaw) > limit && !((yaw > 0 ? g[0] : -g[0]) > -0.01)) continue;  // The far side.
      const cv::Point2f& observed = faces[f]->landmarks[std::size_t(ids[i])];
      if (ReprojectionError(projections[f], model_points[i], observed) > options.max_reprojection_error) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<LandmarkReprojection, 2, 3, 3, 1>(new LandmarkReprojection(rig.frames[f], k, g, observed)),
                               new ceres::HuberLoss(3.0), angle_axis, translation, &log_scale);
      ++observations;
    }
  }
  if (observations < 12) return model_to_head;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<LogScalePrior, 1, 1>(new LogScalePrior{std::log(start.scale), std::sqrt(double(observations)) / 0.1}),
                           nullptr, &log_scale);
  ceres::Solver::Options solver;
  solver.max_num_iterations = 100;
  solver.num_threads = 1;  // Reproducible.
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  if (!summary.IsSolutionUsable()) return model_to_head;
  return HeadToModelOf(angle_axis, translation, log_scale).Inverse();
}

// Skin in BGR pixels: the classic YCrCb box (Chai and Ngan 1999).
bool IsSkin(const cv::Vec3b& bgr) {
  const double b = bgr[0], g = bgr[1], r = bgr[2];
  const double y = 0.299 * r + 0.587 * g + 0.114 * b;
  const double cr = 128 + 0.713 * (r - y), cb = 128 + 0.564 * (b - y);
  return y > 40 && cr >= 133 && cr <= 173 && cb >= 77 && cb <= 127;
}

struct HeadInView {
  std::size_t camera;
  int px, py, left, right, top;  // The projected centre and the silhouette's extent, pixels.
};

// Where the head stands in each frame whose mask holds the projected `centre`, its silhouette
// whole across it; with `scales`, each such frame's scale (model units per metre) from how far
// the silhouette's top lies above the centre, taken to be `head_top` metres.
std::vector<HeadInView> HeadsInView(const CameraRig& rig, const Eigen::Vector3d& centre, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>* images,
                                    double head_top, std::vector<double>* scales) {
  std::vector<HeadInView> heads;
  for (std::size_t f = 0; f < rig.frames.size(); ++f) {
    const cv::Mat& mask = masks[f];
    const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[f]);
    const Eigen::Vector3d c = RotationOf(rig.frames[f]) * centre + TranslationOf(rig.frames[f]);
    if (mask.empty() || mask.type() != CV_8U || c.z() <= 0) continue;
    const int px = int(std::lround(k.fx * c.x() / c.z() + k.cx)), py = int(std::lround(k.fy * c.y() / c.z() + k.cy));
    if (px < 0 || py < 0 || px >= mask.cols || py >= mask.rows || !mask.at<std::uint8_t>(py, px)) continue;
    int left = px, right = px;
    while (left > 0 && mask.at<std::uint8_t>(py, left - 1)) --left;
    while (right + 1 < mask.cols && mask.at<std::uint8_t>(py, right + 1)) ++right;
    if (left == 0 || right + 1 == mask.cols) continue;  // Cut by the frame's edge: no width.
    const double width = right - left + 1;
    // The silhouette's top above the centre, over the middle half of the head's width.
    int top = py;
    for (int x = px - int(width / 4); x <= px + int(width / 4); ++x) {
      if (x < 0 || x >= mask.cols) continue;
      for (int y = 0; y < top; ++y) {
        if (mask.at<std::uint8_t>(y, x)) {
          top = y;
          break;
        }
      }
    }
    if (scales && top > 0) scales->push_back((py - top) * c.z() / k.fy / head_top);  // 0: cut by the frame's edge.
    if (images && images->size() == rig.frames.size() && (*images)[f].type() == CV_8UC3 && (*images)[f].size() == mask.size())
      heads.push_back({f, px, py, left, right, top});
  }
  return heads;
}

struct SkinDirection {
  double phi = 0;  // The face's direction: cos(phi) e1 + sin(phi) e2.
  bool from_skin = false;
  double best = -1e300, second = -1e300;  // The direction's score, and the best more than 45 degrees from it.
};

// The face towards where skin is seen (no face found): each frame's skin to one side of the head
// says the face turns that way, and frames that see more skin look at it more from the front; with
// no skin, the face looks away from every camera. `e1`, `e2`: the plane normal to up. Skin is the
// YCrCb box and not hair: with `hair` (the network's probability per camera), not above 0.3 there;
// without, not the crown's colours.
SkinDirection DirectionFromSkin(const CameraRig& rig, const Eigen::Vector3d& centre, const Eigen::Vector3d& e1, const Eigen::Vector3d& e2,
                                const std::vector<HeadInView>& heads, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& images,
                                const std::vector<cv::Mat>* hair) {
  const std::size_t n = rig.frames.size();
  std::vector<double> skin_fraction(n, 0), skin_offset(n, 0);
  // Without the network: hair of a light brown or blond falls in the skin's box, so the crown
  // (the silhouette's top tenth, hair on nearly every head) gives the hair's colours (per Lab
  // channel, the median and a robust deviation over every frame), and a pixel within 3 of those
  // deviations is not skin. On a bald head the crown is skin, nothing counts, and the face is
  // taken to be where no camera was. Hair lighter at its tips than at the crown still passes for
  // skin: the warning says how clear the direction was.
  std::vector<cv::Mat> lab(n);
  std::array<std::vector<double>, 3> crown_colours;
  for (const HeadInView& h : heads) {
    if (hair) continue;
    cv::cvtColor(images[h.camera], lab[h.camera], cv::COLOR_BGR2Lab);
    const cv::Mat& mask = masks[h.camera];
    const int half_width = (h.right - h.left) / 4;
    for (int y = h.top; y <= h.top + (h.py - h.top) / 10; ++y) {
      for (int x = std::max(0, h.px - half_width); x <= std::min(mask.cols - 1, h.px + half_width); ++x) {
        if (!mask.at<std::uint8_t>(y, x)) continue;
        const cv::Vec3b v = lab[h.camera].at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) crown_colours[std::size_t(c)].push_back(v[c]);
      }
    }
  }
  std::array<double, 3> hair_median{}, hair_deviation{};
  const bool hair_model = crown_colours[0].size() >= 50;
  for (std::size_t c = 0; hair_model && c < 3; ++c) {
    hair_median[c] = Median(crown_colours[c]);
    std::vector<double> deviation;
    for (double v : crown_colours[c]) deviation.push_back(std::abs(v - hair_median[c]));
    hair_deviation[c] = std::max(2.0, 1.4826 * Median(deviation));
  }
  for (const HeadInView& h : heads) {
    const cv::Mat& mask = masks[h.camera];
    const cv::Mat& image = images[h.camera];
    const cv::Mat* probability = hair && (*hair)[h.camera].type() == CV_32F && (*hair)[h.camera].size() == mask.size() ? &(*hair)[h.camera] : nullptr;
    if (hair && !probability) continue;
    const double width = h.right - h.left + 1;
    const int half = int(width / 2);
    double count = 0, skin = 0, skin_x = 0;
    for (int y = std::max(0, h.py - half); y <= std::min(mask.rows - 1, h.py + half); ++y) {
      for (int x = h.left; x <= h.right; ++x) {
        if (!mask.at<std::uint8_t>(y, x)) continue;
        ++count;
        if (!IsSkin(image.at<cv::Vec3b>(y, x))) continue;
        if (probability) {
          if (probability->at<float>(y, x) > 0.3f) continue;
        } else if (hair_model) {
          const cv::Vec3b v = lab[h.camera].at<cv::Vec3b>(y, x);
          double d2 = 0;
          for (std::size_t c = 0; c < 3; ++c) d2 += std::pow((v[int(c)] - hair_median[c]) / hair_deviation[c], 2);
          if (d2 < 9) continue;
        }
        ++skin, skin_x += x;
      }
    }
    if (count > 0 && skin > 0) {
      skin_fraction[h.camera] = skin / count;
      skin_offset[h.camera] = (skin_x / skin - 0.5 * (h.left + h.right)) / (0.5 * width);
    }
  }
  auto horizontal = [&](const Eigen::Vector3d& v) { return Eigen::Vector2d(v.dot(e1), v.dot(e2)).normalized(); };
  double mean_fraction = 0;
  for (double s : skin_fraction) mean_fraction += s / double(n);
  Eigen::Vector2d away = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> towards(n), right(n);
  for (std::size_t f = 0; f < n; ++f) {
    towards[f] = horizontal(ToEigen(CameraCentre(rig.frames[f])) - centre);
    right[f] = horizontal(RotationOf(rig.frames[f]).row(0).transpose());
    away -= towards[f];
  }
  SkinDirection out;
  out.phi = std::atan2(away.y(), away.x());
  if (mean_fraction > 0.01) {
    std::vector<double> score(360);
    for (int d = 0; d < 360; ++d) {
      const double phi = d * std::numbers::pi / 180;
      const Eigen::Vector2d face(std::cos(phi), std::sin(phi));
      double e = 0;
      for (std::size_t f = 0; f < n; ++f) e += skin_fraction[f] * skin_offset[f] * face.dot(right[f]) + (skin_fraction[f] - mean_fraction) * face.dot(towards[f]);
      score[std::size_t(d)] = e;
    }
    const auto top = std::max_element(score.begin(), score.end());
    out.best = *top;
    out.phi = double(top - score.begin()) * std::numbers::pi / 180;
    for (int d = 0; d < 360; ++d) {
      const int gap = std::abs(d - int(top - score.begin()));
      if (std::min(gap, 360 - gap) > 45) out.second = std::max(out.second, score[std::size_t(d)]);
    }
    out.from_skin = true;
  }
  return out;
}

// The no-face head frame (issue 21): the head centre where the cameras' optical axes meet (a
// video of a head keeps it in view), up from the cameras' level x axes (footage is filmed upright), the
// scale from the silhouette's top above the centre, and the face towards where skin is seen.
// `why`: why not from the landmarks, for the warning.
// With `face_direction` (model frame), the face looks that way about up rather than towards skin.
Similarity SilhouetteHeadFrame(const CameraRig& rig, const HeadAlignmentOptions& options, const HeadFrameEvidence& evidence, HeadAlignment& out,
                               const std::string& why = "no face was found in any registered frame",
                               const std::optional<Eigen::Vector3d>& face_direction = std::nullopt) {
  const std::size_t n = rig.frames.size();
  if (!evidence.masks || evidence.masks->size() != n) throw ValueError("head frame: no face was found and no person masks were given to place the head without one");
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  for (const CameraFrame& f : rig.frames) up -= RotationOf(f).row(1).transpose();
  up.normalize();
  // Up is normal to every camera's x axis once they span the horizontal (the cameras' mean up
  // leans back by their pitch); the mean up only picks its sign.
  if (const std::optional<Eigen::Vector3d> normal = NormalToCameraAxes(rig, Eigen::Matrix3d::Identity())) {
    up = normal->dot(up) >= 0 ? *normal : Eigen::Vector3d(-*normal);
  }
  const std::optional<Eigen::Vector3d> aim = AimPoint(rig);
  if (!aim) {
    throw ValueError("head frame: no face was found in any registered frame, and the cameras do not turn around the head enough to place it without one (" +
                     std::to_string(n) + " frames). Film the face in a few frames");
  }
  const Eigen::Vector3d centre = *aim;
  // Scale: the silhouette's height above the projected centre.
  std::vector<double> scales;
  const std::vector<HeadInView> heads = HeadsInView(rig, centre, *evidence.masks, evidence.images, options.silhouette_head_top, &scales);
  if (scales.empty()) throw ValueError("head frame: no face was found, and the top of the person's head is out of every registered frame");
  const double scale = Median(scales);  // Model units per metre.
  // The face's direction, in the plane normal to up.
  const Eigen::Vector3d e1 = (std::abs(up.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ()).cross(up).normalized(), e2 = up.cross(e1);
  // Without images no frame is in `heads`, and the face looks away from every camera.
  static const std::vector<cv::Mat> no_images;
  SkinDirection direction;
  if (!face_direction) direction = DirectionFromSkin(rig, centre, e1, e2, heads, *evidence.masks, evidence.images ? *evidence.images : no_images, nullptr);
  const Eigen::Vector3d face = face_direction && (*face_direction - face_direction->dot(up) * up).norm() > 0.1
                                   ? Eigen::Vector3d((*face_direction - face_direction->dot(up) * up).normalized())
                                   : Eigen::Vector3d((std::cos(direction.phi) * e1 + std::sin(direction.phi) * e2).normalized());
  const Eigen::Vector3d x_axis = up.cross(face).normalized();
  Eigen::Matrix3d rotation;  // Model to head: rows are the head's axes.
  rotation.row(0) = x_axis.transpose();
  rotation.row(1) = up.transpose();
  rotation.row(2) = face.transpose();
  const Eigen::Vector3d head_centre(kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]);
  const Similarity s = SimilarityOf(1 / scale, rotation, head_centre - rotation * centre / scale);
  char note[500];
  if (face_direction) {
    std::snprintf(note, sizeof note,
                  "%s: the head frame comes from where the cameras aim, the silhouette's top (taken as %.0f mm above the head centre; a bun or high hair "
                  "makes the head too small) and the landmarks' direction of the face; it may be a few centimetres and 10 to 20%% in scale off",
                  why.c_str(), options.silhouette_head_top * 1000);
    out.warning = note;
    return s;
  }
  std::snprintf(note, sizeof note,
                "%s: the head frame comes from where the cameras aim, the silhouette's top (taken as %.0f mm "
                "above the head centre; a bun or high hair makes the head too small) and the face's direction %s%s; the face's direction may be wrong by tens of degrees",
                why.c_str(), options.silhouette_head_top * 1000, direction.from_skin ? "towards where skin was seen" : "opposite the cameras (no skin was seen)",
                direction.from_skin ? (direction.second > 0.8 * direction.best ? ", with a close second direction" : ", clearly ahead of others") : "");
  out.warning = note;
  return s;
}
}  // namespace

std::optional<double> CraniumOnPersonMasks(const CameraRig& cameras, const std::vector<cv::Mat>& masks) {
  if (masks.size() != cameras.frames.size()) throw ValueError("head frame: one person mask per camera is needed to place the cranium");
  // The generic head's cranium (its skull's ellipsoid), 400 points spread evenly over it (a
  // Fibonacci lattice).
  constexpr int kPoints = 400;
  std::vector<Vec3> surface;
  for (int i = 0; i < kPoints; ++i) {
    const double y = 1 - 2 * (i + 0.5) / kPoints, r = std::sqrt(1 - y * y), phi = i * std::numbers::pi * (3 - std::sqrt(5.0));
    surface.push_back({kCraniumCentre[0] + kCraniumRadii[0] * r * std::cos(phi), kCraniumCentre[1] + kCraniumRadii[1] * y,
                       kCraniumCentre[2] + kCraniumRadii[2] * r * std::sin(phi)});
  }
  double sum = 0;
  int seen_by = 0;
  for (std::size_t c = 0; c < cameras.frames.size(); ++c) {
    const cv::Mat& mask = masks[c];
    if (mask.empty()) continue;
    if (mask.type() != CV_8U) throw ValueError("head frame: camera " + std::to_string(c) + "'s person mask is not CV_8U");
    int inside = 0, on = 0;
    for (const Vec3& p : surface) {
      const auto q = cameras.Project(c, p);
      if (q[2] <= 0) continue;
      const int x = int(std::lround(q[0])), y = int(std::lround(q[1]));
      if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows) continue;  // Out of the frame: it cannot tell.
      ++inside;
      on += mask.at<std::uint8_t>(y, x) > 127;
    }
    if (inside == 0) continue;
    sum += double(on) / double(inside);
    ++seen_by;
  }
  if (seen_by == 0) return std::nullopt;
  return sum / double(seen_by);
}

const char* HeadFrameSourceName(HeadFrameSource source) {
  switch (source) {
    case HeadFrameSource::kTriangulated: return "triangulated landmarks";
    case HeadFrameSource::kReprojected: return "landmarks of few frames";
    case HeadFrameSource::kSilhouette: return "silhouette and cameras";
  }
  return "?";
}

HeadFrameSource ParseHeadFrameSource(const std::string& name) {
  if (name == "landmarks") return HeadFrameSource::kTriangulated;
  if (name == "few") return HeadFrameSource::kReprojected;
  if (name == "silhouette") return HeadFrameSource::kSilhouette;
  throw ValueError("head frame: unknown source '" + name + "' (expected landmarks, few or silhouette)");
}

void HeadAlignmentOptions::Check() const {
  if (min_views < 2) throw ValueError("head frame: a landmark needs at least 2 views");
  if (!(min_ray_angle >= 0 && min_ray_angle < 90)) throw ValueError("head frame: min_ray_angle must be in [0, 90) degrees");
  if (!(max_reprojection_error > 0)) throw ValueError("head frame: max_reprojection_error must be positive");
  if (min_landmarks < 3) throw ValueError("head frame: at least 3 landmarks are needed");
  if (!(far_side_yaw >= 0 && far_side_yaw < 90)) throw ValueError("head frame: far_side_yaw must be in [0, 90) degrees");
  if (!(max_landmark_yaw > 0 && max_landmark_yaw <= 90)) throw ValueError("head frame: max_landmark_yaw must be in (0, 90] degrees");
  if (!(isolated_face_gap >= 0 && isolated_face_gap < 180)) throw ValueError("head frame: isolated_face_gap must be in [0, 180) degrees");
  if (!(warn_landmark_rms > 0)) throw ValueError("head frame: warn_landmark_rms must be positive");
  if (min_triangulation_frames < 1) throw ValueError("head frame: min_triangulation_frames must be at least 1");
  if (!(max_aim_offset > 0)) throw ValueError("head frame: max_aim_offset must be positive (metres)");
  if (!(min_cranium_on_person >= 0 && min_cranium_on_person <= 1)) throw ValueError("head frame: min_cranium_on_person must be in [0, 1]");
  if (!(max_pnp_error > 0)) throw ValueError("head frame: max_pnp_error must be positive (face-box widths)");
  if (!(silhouette_head_top > 0.05 && silhouette_head_top < 0.5)) throw ValueError("head frame: silhouette_head_top must be in (0.05, 0.5) metres");
}

std::array<double, 3> Similarity::Apply(const std::array<double, 3>& p) const {
  Vec3 q{};
  for (int r = 0; r < 3; ++r) q[r] = scale * (rotation[3 * r] * p[0] + rotation[3 * r + 1] * p[1] + rotation[3 * r + 2] * p[2]) + translation[r];
  return q;
}

CameraRig Similarity::Apply(const CameraRig& rig) const {
  // x_cam = Rc X + tc with X = R^T (X' - t) / s; times s: R' = Rc R^T, t' = s tc - Rc R^T t.
  CameraRig out = rig;
  for (CameraFrame& f : out.frames) {
    const auto& m = f.world_to_camera;
    std::array<double, 16> n{};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        double v = 0;
        for (int k = 0; k < 3; ++k) v += m[std::size_t(4 * r + k)] * rotation[std::size_t(3 * c + k)];
        n[std::size_t(4 * r + c)] = v;
      }
      n[std::size_t(4 * r + 3)] = scale * m[std::size_t(4 * r + 3)] - (n[std::size_t(4 * r)] * translation[0] + n[std::size_t(4 * r + 1)] * translation[1] + n[std::size_t(4 * r + 2)] * translation[2]);
    }
    n[15] = 1;
    f.world_to_camera = n;
  }
  return out;
}

void Similarity::ApplyTo(TriangleMesh& mesh) const {
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const auto p = Apply(std::array<double, 3>{mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]});
    for (std::size_t k = 0; k < 3; ++k) mesh.vertices[3 * v + k] = float(p[k]);
  }
  for (std::size_t v = 0; v + 2 < mesh.normals.size(); v += 3) {
    float n[3];
    for (std::size_t r = 0; r < 3; ++r)
      n[r] = float(rotation[3 * r] * mesh.normals[v] + rotation[3 * r + 1] * mesh.normals[v + 1] + rotation[3 * r + 2] * mesh.normals[v + 2]);
    std::copy(n, n + 3, mesh.normals.begin() + std::ptrdiff_t(v));
  }
}

void Similarity::ApplyTo(HairModel& hair) const {
  for (std::size_t v = 0; v < hair.num_points(); ++v) {
    const auto p = Apply(std::array<double, 3>{hair.points[3 * v], hair.points[3 * v + 1], hair.points[3 * v + 2]});
    for (std::size_t k = 0; k < 3; ++k) hair.points[3 * v + k] = float(p[k]);
  }
}

Similarity Similarity::Inverse() const {
  // x = R^T (x' - t) / s: scale 1/s, rotation R^T, translation -R^T t / s.
  Similarity inverse;
  inverse.scale = 1 / scale;
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t c = 0; c < 3; ++c) inverse.rotation[3 * r + c] = rotation[3 * c + r];
  for (std::size_t r = 0; r < 3; ++r) {
    double v = 0;
    for (std::size_t k = 0; k < 3; ++k) v += inverse.rotation[3 * r + k] * translation[k];
    inverse.translation[r] = -v / scale;
  }
  return inverse;
}

double Similarity::RotationDegrees() const {
  const double c = std::clamp((rotation[0] + rotation[4] + rotation[8] - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / std::numbers::pi;
}

Similarity Compose(const Similarity& outer, const Similarity& inner) {
  Similarity c;
  c.scale = outer.scale * inner.scale;
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t k = 0; k < 3; ++k) {
      double v = 0;
      for (std::size_t j = 0; j < 3; ++j) v += outer.rotation[3 * r + j] * inner.rotation[3 * j + k];
      c.rotation[3 * r + k] = v;
    }
  c.translation = outer.Apply(inner.translation);
  return c;
}

Similarity FitSimilarity(const std::vector<std::array<double, 3>>& from, const std::vector<std::array<double, 3>>& to) {
  if (from.size() != to.size() || from.size() < 3) throw ValueError("similarity: at least three point pairs are needed");
  Eigen::Matrix3Xd a(3, Eigen::Index(from.size())), b(3, Eigen::Index(to.size()));
  for (std::size_t i = 0; i < from.size(); ++i) {
    a.col(Eigen::Index(i)) = Eigen::Vector3d(from[i][0], from[i][1], from[i][2]);
    b.col(Eigen::Index(i)) = Eigen::Vector3d(to[i][0], to[i][1], to[i][2]);
  }
  const Eigen::Matrix4d t = Eigen::umeyama(a, b, true);
  Similarity s;
  const Eigen::Matrix3d sr = t.topLeftCorner<3, 3>();
  s.scale = std::cbrt(sr.determinant());
  if (!(s.scale > 0) || !std::isfinite(s.scale)) throw ValueError("similarity: the points are degenerate (collinear or coincident)");
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s.rotation[std::size_t(3 * r + c)] = sr(r, c) / s.scale;
    s.translation[std::size_t(r)] = t(r, 3);
  }
  return s;
}

double HeadAzimuth(const std::array<double, 3>& p) { return std::atan2(p[0] - kHeadCentre[0], p[2] - kHeadCentre[2]); }

std::vector<std::optional<FaceDetection>> DropIsolatedFaces(const CameraRig& rig, const std::vector<std::optional<FaceDetection>>& faces, double gap_degrees,
                                                            int* dropped) {
  if (dropped) *dropped = 0;
  if (faces.size() != rig.frames.size()) throw ValueError("isolated faces: one face entry per registered camera is needed");
  std::vector<std::optional<FaceDetection>> kept = faces;
  const std::optional<Eigen::Vector3d> aim = AimPoint(rig);
  if (!(gap_degrees > 0) || !aim) return kept;
  Eigen::Vector3d up;
  if (const std::optional<Eigen::Vector3d> normal = NormalToCameraAxes(rig, Eigen::Matrix3d::Identity())) {
    up = *normal;
  } else {
    up = Eigen::Vector3d::Zero();
    for (const CameraFrame& f : rig.frames) up -= RotationOf(f).row(1).transpose();
    if (!(up.norm() > 0)) return kept;
    up.normalize();
  }
  const Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  const auto azimuth_of = [&](std::size_t f) {
    const Eigen::Vector3d d = ToEigen(CameraCentre(rig.frames[f])) - *aim;
    return std::atan2(d.dot(e2), d.dot(e1)) * 180 / std::numbers::pi;
  };
  // Frames far apart (a whole turn in 40 frames: 9 degrees) miss a face in a frame or two within
  // the arc: the gap is at least three of the views' median steps.
  std::vector<double> all;
  for (std::size_t f = 0; f < rig.frames.size(); ++f) all.push_back(azimuth_of(f));
  std::sort(all.begin(), all.end());
  std::vector<double> steps;
  for (std::size_t i = 1; i < all.size(); ++i) steps.push_back(all[i] - all[i - 1]);
  if (!steps.empty()) gap_degrees = std::max(gap_degrees, 3 * Median(steps));
  std::vector<std::pair<double, std::size_t>> around;  // Azimuth (degrees), view.
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (faces[f]) around.emplace_back(azimuth_of(f), f);
  }
  if (around.size() < 2) return kept;
  std::sort(around.begin(), around.end());
  // Groups along the circle: start after the widest gap (the one across +-180 included).
  const std::size_t n = around.size();
  std::size_t start = 0;
  double widest = -1;
  for (std::size_t i = 0; i < n; ++i) {
    const double next = i + 1 < n ? around[i + 1].first : around[0].first + 360;
    if (next - around[i].first > widest) widest = next - around[i].first, start = (i + 1) % n;
  }
  if (widest <= gap_degrees) return kept;
  std::vector<std::vector<std::size_t>> groups(1);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = (start + j) % n;
    if (j > 0) {
      const std::size_t previous = (start + j - 1) % n;
      const double step = std::remainder(around[i].first - around[previous].first, 360.0);
      if (std::abs(step) > gap_degrees) groups.emplace_back();
    }
    groups.back().push_back(around[i].second);
  }
  if (groups.size() < 2) return kept;
  std::sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  if (groups[0].size() == groups[1].size()) return kept;  // No arc stands out.
  for (std::size_t g = 1; g < groups.size(); ++g) {
    for (std::size_t f : groups[g]) kept[f].reset();
    if (dropped) *dropped += int(groups[g].size());
  }
  return kept;
}

FaceDirection FaceDirectionFromSkin(const CameraRig& cameras, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& images,
                                    const std::vector<cv::Mat>& hair) {
  const std::size_t n = cameras.frames.size();
  if (masks.size() != n || images.size() != n || hair.size() != n) throw ValueError("head frame: one mask, image and hair probability per camera is needed");
  const Eigen::Vector3d centre(kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]);
  const std::vector<HeadInView> heads = HeadsInView(cameras, centre, masks, &images, 1, nullptr);
  // In the head frame: up is +y, and cos(phi) e1 + sin(phi) e2 = (sin phi, 0, cos phi), so phi is
  // the azimuth as HeadAzimuth measures it.
  const SkinDirection d = DirectionFromSkin(cameras, centre, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), heads, masks, images, &hair);
  FaceDirection out;
  out.azimuth = std::remainder(d.phi, 2 * std::numbers::pi);
  out.from_skin = d.from_skin;
  out.clear = d.from_skin && !(d.second > 0.8 * d.best);
  return out;
}

double ViewConfidence(const std::array<double, 4>& ranges, double gamma) {
  auto wrap = [](double a) { return std::remainder(a, 2 * std::numbers::pi); };
  double nearest = 1e9;
  for (int j = 0; j < 4; j += 2) {
    const double lo = ranges[std::size_t(j)], hi = ranges[std::size_t(j + 1)];
    const double from_lo = wrap(gamma - lo), width = hi - lo;
    if (from_lo >= 0 && from_lo <= width) return 1.0;
    nearest = std::min({nearest, std::abs(wrap(gamma - lo)), std::abs(wrap(gamma - hi))});
  }
  const double sigma = std::numbers::pi / 18;
  return std::exp(-nearest * nearest / (2 * sigma * sigma));
}

HeadAlignment AlignToHead(const CameraRig& rig, const std::vector<std::optional<FaceDetection>>& detected, const std::vector<Landmark>& generic,
                          const HeadAlignmentOptions& options, const HeadFrameEvidence& evidence) {
  options.Check();
  if (detected.size() != rig.frames.size()) throw ValueError("head frame: one face entry per registered camera is needed");
  int isolated = 0;
  const std::vector<std::optional<FaceDetection>> faces = DropIsolatedFaces(rig, detected, options.isolated_face_gap, &isolated);
  std::vector<Eigen::Matrix<double, 3, 4>> projections;
  std::vector<Vec3> centres;
  for (std::size_t f = 0; f < rig.frames.size(); ++f) {
    projections.push_back(ProjectionOf(rig, f));
    centres.push_back(CameraCentre(rig.frames[f]));
  }
  int frames_with_face = 0;
  for (const auto& face : faces) frames_with_face += face ? 1 : 0;
  std::vector<Vec3> model_points, generic_points;
  std::vector<int> ids;
  // Every landmark seen in enough frames, triangulated; `seen` says whether a frame's detection
  // of a landmark counts.
  const auto triangulate = [&](const std::function<bool(std::size_t, const Landmark&)>& seen) {
    model_points.clear(), generic_points.clear(), ids.clear();
    for (const Landmark& target : generic) {
      // The jaw contour (0 to 16) is a silhouette, not a fixed point of the face: left out.
      if (target.dlib_index < 17 || target.dlib_index > 67) continue;
      std::vector<std::size_t> views;
      for (std::size_t f = 0; f < faces.size(); ++f) {
        if (faces[f] && seen(f, target)) views.push_back(f);
      }
      if (int(views.size()) < options.min_views) continue;
      const auto k = std::size_t(target.dlib_index);
      // RANSAC over pairs of views: a wrong detection in some frames (a face found in the hair, a
      // landmark model thrown by a turned head) must not drag the point. The pair whose point most
      // views agree with wins; the point is then triangulated from all of them.
      auto inliers_of = [&](const Vec3& point) {
        std::vector<std::size_t> in;
        for (std::size_t f : views) {
          if (ReprojectionError(projections[f], point, faces[f]->landmarks[k]) <= options.max_reprojection_error) in.push_back(f);
        }
        return in;
      };
      auto widest_angle = [&](const std::vector<std::size_t>& in, const Vec3& point) {
        double widest = 0;
        for (std::size_t a : in) {
          for (std::size_t b : in) {
            const Vec3 ra{centres[a][0] - point[0], centres[a][1] - point[1], centres[a][2] - point[2]};
            const Vec3 rb{centres[b][0] - point[0], centres[b][1] - point[1], centres[b][2] - point[2]};
            widest = std::max(widest, AngleBetween(ra, rb));
          }
        }
        return widest * 180 / std::numbers::pi;
      };
      std::vector<std::size_t> best;
      // Every pair when there are few views, otherwise a fixed sample of pairs (deterministic).
      const std::size_t n = views.size(), pairs = n * (n - 1) / 2, step = std::max<std::size_t>(1, pairs / 600);
      std::size_t pair = 0;
      for (std::size_t a = 0; a < n; ++a) {
        for (std::size_t b = a + 1; b < n; ++b, ++pair) {
          if (pair % step != 0) continue;
          const Vec3 point = Triangulate({projections[views[a]], projections[views[b]]}, {faces[views[a]]->landmarks[k], faces[views[b]]->landmarks[k]});
          if (widest_angle({views[a], views[b]}, point) < options.min_ray_angle) continue;
          std::vector<std::size_t> in = inliers_of(point);
          if (in.size() > best.size()) best = std::move(in);
        }
      }
      if (int(best.size()) < options.min_views) continue;
      std::vector<Eigen::Matrix<double, 3, 4>> p;
      std::vector<cv::Point2f> x;
      for (std::size_t f : best) p.push_back(projections[f]), x.push_back(faces[f]->landmarks[k]);
      const Vec3 point = Triangulate(p, x);
      const std::vector<std::size_t> in = inliers_of(point);
      if (int(in.size()) < options.min_views || widest_angle(in, point) < options.min_ray_angle) continue;
      model_points.push_back(point);
      generic_points.push_back({target.position[0], target.position[1], target.position[2]});
      ids.push_back(target.dlib_index);
      }
  };
  triangulate([](std::size_t, const Landmark&) { return true; });
  HeadAlignment out;
  const bool enough_landmarks = int(model_points.size()) >= options.min_landmarks;
  // Landmarks from few frames triangulate poorly (rays a few degrees apart put a 2D error of a few
  // pixels centimetres deep); the generic head fitted to their detections directly is surer
  // there (benchmarks/RESULTS.md, "Few frames with a face"). The triangulation stays where that fit fails.
  std::optional<Similarity> few;
  const std::string shortfall = "only " + std::to_string(model_points.size()) + " facial landmarks could be placed in 3D (at least " +
                                std::to_string(options.min_landmarks) + " are needed); the face was found in " + std::to_string(frames_with_face) + " of " +
                                std::to_string(faces.size()) + " registered frames";
  bool another_way = !enough_landmarks;  // The head frame found otherwise than by triangulation.
  if (options.source) {
    if (*options.source == HeadFrameSource::kTriangulated && !enough_landmarks)
      throw ValueError("head frame: the triangulated landmarks were asked for, but " + shortfall);
    another_way = *options.source != HeadFrameSource::kTriangulated;
  } else if (options.few_faces && enough_landmarks && frames_with_face < options.min_triangulation_frames) {
    few = ReprojectedHeadFrame(rig, faces, generic, options, evidence, out);
    if (few) {
      out.source = HeadFrameSource::kReprojected;
      another_way = true;
    } else {
      out = HeadAlignment();
    }
  }
  // A triangulation that fits the generic head loosely (glasses or hair over the face mislead
  // dlib's landmarks alike in every frame: 35 degrees and a scale 1.8 off on the wear set's bob
  // with glasses) is replaced by the few-frames fit where the cameras' aim agrees with it, and
  // otherwise by the silhouette's frame with the landmarks' direction of the face.
  std::optional<Eigen::Vector3d> loose_face_direction;
  std::string loose;
  std::optional<HeadAlignment> triangulated;  // Kept where neither other way succeeds.
  if (!another_way) {
    // Similarity, refitted without the landmarks it fits worst (a misplaced landmark in a few frames).
    const auto fit = [&] {
      Similarity s = FitSimilarity(model_points, generic_points);
      std::vector<double> residual(model_points.size());
      for (int round = 0; round < 2; ++round) {
        for (std::size_t i = 0; i < model_points.size(); ++i) {
          const Vec3 q = s.Apply(model_points[i]);
          residual[i] = std::hypot(q[0] - generic_points[i][0], q[1] - generic_points[i][1], q[2] - generic_points[i][2]);
        }
        const double cut = std::max(0.004, 2.5 * Median(residual));
        std::vector<Vec3> a, b;
        std::vector<int> kept_ids;
        for (std::size_t i = 0; i < model_points.size(); ++i) {
          if (residual[i] <= cut) a.push_back(model_points[i]), b.push_back(generic_points[i]), kept_ids.push_back(ids[i]);
        }
        if (int(a.size()) < options.min_landmarks || a.size() == model_points.size()) break;
        model_points = a, generic_points = b, ids = kept_ids;
        s = FitSimilarity(model_points, generic_points);
      }
    return s;
    };
    Similarity s = fit();
    if (options.far_side_yaw > 0 || options.max_landmark_yaw < 90) {
      // A frame turned beyond far_side_yaw hides the far side of the face behind the nose; dlib's
      // shape model still places those landmarks, pulled towards a frontal face, which turns the
      // head frame towards the camera. They are left out, and the frame found again; so is every
      // landmark of a frame turned beyond max_landmark_yaw.
      std::vector<double> yaw(rig.frames.size());
      for (std::size_t f = 0; f < rig.frames.size(); ++f) yaw[f] = HeadAzimuth(s.Apply(CameraCentre(rig.frames[f])));
      const double limit = options.far_side_yaw > 0 ? options.far_side_yaw * std::numbers::pi / 180 : 1e9;
      const double most = options.max_landmark_yaw * std::numbers::pi / 180;
      const std::vector<Vec3> all_points = model_points, all_generic = generic_points;
      const std::vector<int> all_ids = ids;
      triangulate([&](std::size_t f, const Landmark& l) {
        if (std::abs(yaw[f]) > most) return false;
        return std::abs(yaw[f]) <= limit || (yaw[f] > 0 ? l.position[0] : -l.position[0]) > -0.01;
      });
      if (int(model_points.size()) >= options.min_landmarks) {
        s = fit();
      } else {
        model_points = all_points, generic_points = all_generic, ids = all_ids;
      }
    }
    // The levelling applied after the fit, about the origin; then scale and translation refitted
    // to the 3D landmarks with the rotation fixed.
    const auto level_fit = [&](const Similarity& fit, double* degrees) {
      *degrees = 0;
      const auto level = options.level_with_camera_arc ? ArcLevelling(rig, fit, options) : std::nullopt;
      if (!level) return fit;
      const Eigen::Matrix3d rotation = level->first * RotationOf(fit);
      Eigen::Vector3d mean_from = Eigen::Vector3d::Zero(), mean_to = Eigen::Vector3d::Zero();
      for (std::size_t i = 0; i < model_points.size(); ++i) {
        mean_from += Eigen::Vector3d(model_points[i][0], model_points[i][1], model_points[i][2]);
        mean_to += Eigen::Vector3d(generic_points[i][0], generic_points[i][1], generic_points[i][2]);
      }
      mean_from /= double(model_points.size()), mean_to /= double(model_points.size());
      double numerator = 0, denominator = 0;
      for (std::size_t i = 0; i < model_points.size(); ++i) {
        const Eigen::Vector3d a = rotation * (Eigen::Vector3d(model_points[i][0], model_points[i][1], model_points[i][2]) - mean_from);
        const Eigen::Vector3d b = Eigen::Vector3d(generic_points[i][0], generic_points[i][1], generic_points[i][2]) - mean_to;
        numerator += a.dot(b), denominator += a.dot(a);
      }
      *degrees = level->second;
      return SimilarityOf(numerator / denominator, rotation, mean_to - numerator / denominator * rotation * mean_from);
    };
    double levelling = 0;
    // The triangulation's own frame: what the loose-fit and outline checks below judge the
    // landmarks by.
    const Similarity landmarks_fit = level_fit(s, &levelling);
    Similarity kept = landmarks_fit;
    if (options.refine_by_reprojection && options.level_with_camera_arc) {
      // The refit is kept only where the cameras' arc levels it: the levelling then sets its tilt
      // and roll and refits scale and position to the 3D landmarks, so what it adds is its turn
      // about the vertical, which the 28 scenes it was measured on gained from. On a short arc
      // nothing levels it, and its tilt would rest on the generic face's proportions alone (the
      // real webcam video: 16 degrees from the triangulation's, and part C's skin pulled it half
      // way back); the triangulation's frame stays there.
      double refit_levelling = 0;
      const Similarity levelled_refit =
          level_fit(RefinedByReprojection(rig, faces, generic_points, ids, model_points, projections, s, options), &refit_levelling);
      if (refit_levelling > 0) kept = levelled_refit, levelling = refit_levelling;  // ArcLevelling applies only at a tilt above 0.
    }
    s = kept;
    out.levelling_degrees = levelling;
    out.model_to_head = s;
    out.cameras = s.Apply(rig);
    out.landmark_ids = ids;
    // The residual is the triangulation's own (its least-squares similarity, levelled): how well
    // the triangulated landmarks agree with the generic head's shape, which the refit, fitting
    // them in pixels, leaves as it was (it fits them looser in metres by design).
    double sum = 0;
    for (std::size_t i = 0; i < model_points.size(); ++i) {
      out.landmarks.push_back(s.Apply(model_points[i]));
      const Vec3 q = landmarks_fit.Apply(model_points[i]);
      sum += std::pow(q[0] - generic_points[i][0], 2) + std::pow(q[1] - generic_points[i][1], 2) + std::pow(q[2] - generic_points[i][2], 2);
    }
    out.landmark_rms = std::sqrt(sum / double(model_points.size()));
    out.frames_with_landmarks = frames_with_face;
    if (out.landmark_rms > options.warn_landmark_rms) {
      char note[320];
      std::snprintf(note, sizeof note,
                    "the triangulated landmarks fit the generic head loosely (%.1f mm RMS, above %.1f): glasses, hair over the face or an expression may have "
                    "misled the landmark detector, and the head frame may be tens of degrees off",
                    1000 * out.landmark_rms, 1000 * options.warn_landmark_rms);
      out.warning += (out.warning.empty() ? "" : "; ") + std::string(note);
    }
    // The cranium this frame places must lie within the person's outline, which hair and
    // shoulders only widen: landmarks misled alike in every frame can fit the generic head well
    // and still put the frame far off (the wear set's bob with glasses: 12 mm RMS, 39 degrees).
    // Like the residual, it judges the triangulation's own frame: the refit can pull a misled
    // triangulation inside the outline without mending it (that bob: 87% -> above 90%, the frame
    // then 60 mm and 42% in scale off).
    bool off_person = false;
    if (options.min_cranium_on_person > 0 && evidence.masks) {
      if (const std::optional<double> on = CraniumOnPersonMasks(landmarks_fit.Apply(rig), *evidence.masks)) {
        out.cranium_on_person = *on;
        if (*on < options.min_cranium_on_person) {
          off_person = true;
          char note[320];
          std::snprintf(note, sizeof note,
                        "the head frame from the triangulated landmarks puts %.0f%% of the head inside the person's outline (at least %.0f%% expected): the "
                        "landmark detector may have been misled (glasses, hair over the face), and the frame may be tens of degrees off",
                        100 * *on, 100 * options.min_cranium_on_person);
          out.warning += (out.warning.empty() ? "" : "; ") + std::string(note);
        }
      }
    }
    const bool loose_rms = out.landmark_rms > options.warn_landmark_rms;
    if (!options.source && options.few_faces && options.replace_loose_fit && (loose_rms || off_person)) {
      char note[200];
      if (loose_rms) {
        std::snprintf(note, sizeof note, "the triangulated landmarks fit the generic head loosely (%.1f mm RMS, above %.1f)", 1000 * out.landmark_rms,
                      1000 * options.warn_landmark_rms);
      } else {
        std::snprintf(note, sizeof note, "the triangulated landmarks put %.0f%% of the head inside the person's outline (at least %.0f%% expected)",
                      100 * out.cranium_on_person, 100 * options.min_cranium_on_person);
      }
      loose = note;
      loose_face_direction = RotationOf(out.model_to_head).row(2).transpose();
      triangulated = std::move(out);
      out = HeadAlignment();
      another_way = true;
    }
  }
  if (another_way) {
    if (!options.few_faces && !options.source) throw ValueError("head frame: " + shortfall + ". Film the face from the front and both sides, well lit");
    // Issue 21: a head frame from what there is, with a warning that says what it rests on.
    const bool asked_few = options.source == HeadFrameSource::kReprojected;
    if (!few && frames_with_face > 0 && options.source != HeadFrameSource::kSilhouette)
      few = ReprojectedHeadFrame(rig, faces, generic, options, evidence, out, asked_few ? "as asked (the landmarks of few frames)" : loose);
    if (few) {
      out.source = HeadFrameSource::kReprojected;
    } else {
      if (asked_few)
        throw ValueError("head frame: the landmarks of few frames were asked for, but " +
                         (out.warning.empty() ? "the face was found in " + std::to_string(frames_with_face) + " registered frames and no frame's landmarks fit the generic head" : out.warning));
      const std::string rejected = out.warning;
      out = HeadAlignment();
      try {
        if (options.source == HeadFrameSource::kSilhouette) {
          few = SilhouetteHeadFrame(rig, options, evidence, out, "as asked (the silhouette)");
        } else if (!loose.empty()) {
          few = SilhouetteHeadFrame(rig, options, evidence, out, loose, loose_face_direction);
          out.face_direction_from_landmarks = true;
        } else {
          few = SilhouetteHeadFrame(rig, options, evidence, out);
        }
        if (!rejected.empty()) out.warning = rejected + "; " + out.warning;
        out.source = HeadFrameSource::kSilhouette;
      } catch (const ValueError& e) {
        if (options.source) throw ValueError(std::string(e.what()) + " (the silhouette's head frame was asked for)");
        if (!triangulated) throw ValueError(std::string(e.what()) + " (" + shortfall + ")");
        few.reset();  // The loose triangulation stays, with its warning.
      }
    }
  }
  if (another_way && !few) {
    out = std::move(*triangulated);
  } else if (another_way) {
    if (triangulated) out.replaced_landmark_rms = triangulated->landmark_rms, out.replaced_cranium_on_person = triangulated->cranium_on_person;
    Similarity s = *few;
    if (options.level_with_camera_arc) {
      if (const auto level = ArcLevelling(rig, s, options)) {
        // Turned about the head centre, which stays where it was.
        const Eigen::Vector3d centre(kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]);
        const Eigen::Matrix3d rotation = level->first * RotationOf(s);
        const Eigen::Vector3d centre_model = ToEigen(s.Inverse().Apply(kHeadCentre));
        s = SimilarityOf(s.scale, rotation, centre - s.scale * rotation * centre_model);
        out.levelling_degrees = level->second;
      }
    }
    out.model_to_head = s;
    out.cameras = s.Apply(rig);
  }
  out.azimuth_min = 1e9, out.azimuth_max = -1e9;
  for (const CameraFrame& f : out.cameras.frames) {
    const double gamma = HeadAzimuth(CameraCentre(f));
    out.azimuths.push_back(gamma);
    out.azimuth_min = std::min(out.azimuth_min, gamma), out.azimuth_max = std::max(out.azimuth_max, gamma);
  }
  const double half_pi = std::numbers::pi / 2;
  out.confident_ranges = {out.azimuth_min - half_pi, out.azimuth_max - half_pi, out.azimuth_min + half_pi, out.azimuth_max + half_pi};
  out.isolated_faces_dropped = isolated;
  return out;
}

}  // namespace hair
