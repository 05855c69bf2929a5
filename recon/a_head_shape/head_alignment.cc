#include "recon/a_head_shape/head_alignment.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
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

}  // namespace

void HeadAlignmentOptions::Check() const {
  if (min_views < 2) throw ValueError("head frame: a landmark needs at least 2 views");
  if (!(min_ray_angle >= 0 && min_ray_angle < 90)) throw ValueError("head frame: min_ray_angle must be in [0, 90) degrees");
  if (!(max_reprojection_error > 0)) throw ValueError("head frame: max_reprojection_error must be positive");
  if (min_landmarks < 3) throw ValueError("head frame: at least 3 landmarks are needed");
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

HeadAlignment AlignToHead(const CameraRig& rig, const std::vector<std::optional<FaceDetection>>& faces, const std::vector<Landmark>& generic,
                          const HeadAlignmentOptions& options) {
  options.Check();
  if (faces.size() != rig.frames.size()) throw ValueError("head frame: one face entry per registered camera is needed");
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
  for (const Landmark& target : generic) {
    // The jaw contour (0 to 16) is a silhouette, not a fixed point of the face: left out.
    if (target.dlib_index < 17 || target.dlib_index > 67) continue;
    std::vector<std::size_t> views;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      if (faces[f]) views.push_back(f);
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
  if (int(model_points.size()) < options.min_landmarks) {
    throw ValueError("head frame: only " + std::to_string(model_points.size()) + " facial landmarks could be placed in 3D (at least " +
                     std::to_string(options.min_landmarks) + " are needed); the face was found in " + std::to_string(frames_with_face) + " of " +
                     std::to_string(faces.size()) + " registered frames. Film the face from the front and both sides, well lit");
  }
  // Similarity, refitted without the landmarks it fits worst (a misplaced landmark in a few frames).
  Similarity s = FitSimilarity(model_points, generic_points);
  std::vector<double> residual(model_points.size());
  for (int round = 0; round < 2; ++round) {
    for (std::size_t i = 0; i < model_points.size(); ++i) {
      const Vec3 q = s.Apply(model_points[i]);
      residual[i] = std::hypot(q[0] - generic_points[i][0], q[1] - generic_points[i][1], q[2] - generic_points[i][2]);
    }
    std::vector<double> sorted = residual;
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
    const double cut = std::max(0.004, 2.5 * sorted[sorted.size() / 2]);
    std::vector<Vec3> a, b;
    std::vector<int> kept_ids;
    for (std::size_t i = 0; i < model_points.size(); ++i) {
      if (residual[i] <= cut) a.push_back(model_points[i]), b.push_back(generic_points[i]), kept_ids.push_back(ids[i]);
    }
    if (int(a.size()) < options.min_landmarks || a.size() == model_points.size()) break;
    model_points = a, generic_points = b, ids = kept_ids;
    s = FitSimilarity(model_points, generic_points);
  }
  double levelling = 0;
  if (options.level_with_camera_arc) {
    // Camera centres in the head frame and their azimuth span.
    std::vector<Vec3> c;
    double lo = 1e9, hi = -1e9;
    for (const CameraFrame& f : rig.frames) {
      c.push_back(s.Apply(CameraCentre(f)));
      const double g = HeadAzimuth(c.back());
      lo = std::min(lo, g), hi = std::max(hi, g);
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Vec3& p : c) mean += Eigen::Vector3d(p[0], p[1], p[2]);
    mean /= double(c.size());
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const Vec3& p : c) {
      const Eigen::Vector3d d = Eigen::Vector3d(p[0], p[1], p[2]) - mean;
      scatter += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);  // Ascending eigenvalues.
    Eigen::Vector3d normal = eigen.eigenvectors().col(0);
    if (normal.y() < 0) normal = -normal;
    const double tilt = std::acos(std::clamp(normal.y(), -1.0, 1.0)) * 180 / std::numbers::pi;
    // Planar: the thinnest spread well below the others.
    const bool planar = eigen.eigenvalues()[0] < 0.3 * eigen.eigenvalues()[1];
    if ((hi - lo) * 180 / std::numbers::pi >= options.level_min_span && planar && tilt <= options.level_max_tilt && tilt > 0) {
      // The smallest rotation taking the normal to +y, applied after the fit, about the origin;
      // then scale and translation refitted with the rotation fixed.
      const Eigen::Matrix3d level = Eigen::Quaterniond::FromTwoVectors(normal, Eigen::Vector3d::UnitY()).toRotationMatrix();
      Eigen::Matrix3d rotation;
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) rotation(r, k) = s.rotation[std::size_t(3 * r + k)];
      }
      rotation = level * rotation;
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
      s.scale = numerator / denominator;
      const Eigen::Vector3d t = mean_to - s.scale * rotation * mean_from;
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) s.rotation[std::size_t(3 * r + k)] = rotation(r, k);
        s.translation[std::size_t(r)] = t[r];
      }
      levelling = tilt;
    }
  }
  HeadAlignment out;
  out.levelling_degrees = levelling;
  out.model_to_head = s;
  out.cameras = s.Apply(rig);
  out.landmark_ids = ids;
  double sum = 0;
  for (std::size_t i = 0; i < model_points.size(); ++i) {
    const Vec3 q = s.Apply(model_points[i]);
    out.landmarks.push_back(q);
    sum += std::pow(q[0] - generic_points[i][0], 2) + std::pow(q[1] - generic_points[i][1], 2) + std::pow(q[2] - generic_points[i][2], 2);
  }
  out.landmark_rms = std::sqrt(sum / double(model_points.size()));
  out.azimuth_min = 1e9, out.azimuth_max = -1e9;
  for (const CameraFrame& f : out.cameras.frames) {
    const double gamma = HeadAzimuth(CameraCentre(f));
    out.azimuths.push_back(gamma);
    out.azimuth_min = std::min(out.azimuth_min, gamma), out.azimuth_max = std::max(out.azimuth_max, gamma);
  }
  const double half_pi = std::numbers::pi / 2;
  out.confident_ranges = {out.azimuth_min - half_pi, out.azimuth_max - half_pi, out.azimuth_min + half_pi, out.azimuth_max + half_pi};
  return out;
}

}  // namespace hair
