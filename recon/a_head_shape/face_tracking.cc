#include "recon/a_head_shape/face_tracking.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "formats/camera_geometry.h"
#include "recon/a_head_shape/head_alignment.h"

namespace hair {
namespace {

// dlib's inner landmarks' median error by yaw, face-box widths: `landmark_measure` on the 12
// benchmark scenes, 960 frames (benchmarks/RESULTS.md, "From which yaw dlib's landmarks can be
// trusted"), the upper edge of each bin in degrees.
constexpr std::array<std::pair<double, double>, 4> kDetectedError{{{10, 0.026}, {20, 0.031}, {30, 0.035}, {45, 0.042}}};

double DetectedError(double yaw_degrees) {
  for (const auto& [upper, error] : kDetectedError) {
    if (std::abs(yaw_degrees) <= upper) return error;
  }
  return kDetectedError.back().second;
}

std::array<double, 3> Normal(const HeadShape& shape, const std::array<double, 3>& p) {
  constexpr double h = 0.001;
  std::array<double, 3> n{};
  for (int i = 0; i < 3; ++i) {
    double a[3] = {p[0], p[1], p[2]}, b[3] = {p[0], p[1], p[2]};
    a[i] += h, b[i] -= h;
    n[std::size_t(i)] = HeadImplicitDistance(shape, a) - HeadImplicitDistance(shape, b);
  }
  const double length = std::hypot(n[0], n[1], n[2]);
  for (double& v : n) v /= length > 0 ? length : 1;
  return n;
}

// Whether the head hides `p` (on its surface) from `centre`: the segment between them, from 3 mm
// off the surface, enters the head.
bool Hidden(const HeadShape& shape, const std::array<double, 3>& p, const std::array<double, 3>& centre) {
  std::array<double, 3> d{centre[0] - p[0], centre[1] - p[1], centre[2] - p[2]};
  const double length = std::hypot(d[0], d[1], d[2]);
  for (double& v : d) v /= length;
  for (double t = 0.003; t < std::min(length, 0.25); t += 0.002) {
    const double q[3] = {p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]};
    if (HeadImplicitDistance(shape, q) < 0) return true;
  }
  return false;
}

}  // namespace

void FaceTrackingOptions::Check() const {
  if (!(trusted_yaw >= 0 && trusted_yaw <= 90)) throw ValueError("face tracking: trusted_yaw must be in [0, 90] degrees");
  if (!(min_facing >= -1 && min_facing < 1)) throw ValueError("face tracking: min_facing must be in [-1, 1)");
  if (!(max_yaw > 0 && max_yaw <= 180)) throw ValueError("face tracking: max_yaw must be in (0, 180] degrees");
}

std::vector<std::optional<TrackedFace>> TrackFaces(const CameraRig& cameras, const std::vector<std::optional<FaceDetection>>& detected,
                                                   const HeadShape& shape, const FaceTrackingOptions& options) {
  options.Check();
  if (detected.size() != cameras.frames.size()) throw ValueError("face tracking: one detection entry per camera is needed");
  const std::vector<Landmark> generic = ProceduralHeadLandmarks(shape);
  // Per dlib number, the generic landmark that stands for it (the inner mouth corners 60 and 64,
  // which the generic head lacks, by the outer ones).
  std::array<int, 68> of_dlib;
  of_dlib.fill(-1);
  for (std::size_t i = 0; i < generic.size(); ++i) of_dlib[std::size_t(generic[i].dlib_index)] = int(i);
  if (of_dlib[60] < 0) of_dlib[60] = of_dlib[48];
  if (of_dlib[64] < 0) of_dlib[64] = of_dlib[54];
  std::vector<std::array<double, 3>> positions, normals;
  for (const Landmark& l : generic) {
    positions.push_back({l.position[0], l.position[1], l.position[2]});
    normals.push_back(Normal(shape, positions.back()));
  }
  std::vector<std::optional<TrackedFace>> out(cameras.frames.size());
  std::vector<double> discrepancies;  // Projected against trusted detections, face-box widths.
  for (std::size_t c = 0; c < cameras.frames.size(); ++c) {
    const Vec3 centre = CameraCentre(cameras.frames[c]);
    const double yaw = HeadAzimuth({centre[0], centre[1], centre[2]}) * 180 / std::numbers::pi;
    if (std::abs(yaw) > options.max_yaw) continue;
    TrackedFace face;
    face.yaw_degrees = yaw;
    std::array<cv::Point2f, 68> projected{};
    bool in_front = true;
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    for (std::size_t k = 0; k < 68; ++k) {
      const std::size_t g = std::size_t(of_dlib[k]);
      const std::array<double, 3> uvz = cameras.Project(c, positions[g]);
      if (!(uvz[2] > 0)) {
        in_front = false;
        break;
      }
      projected[k] = cv::Point2f(float(uvz[0]), float(uvz[1]));
      x0 = std::min(x0, projected[k].x), x1 = std::max(x1, projected[k].x), y0 = std::min(y0, projected[k].y), y1 = std::max(y1, projected[k].y);
      const std::array<double, 3>& p = positions[g];
      std::array<double, 3> to_camera{centre[0] - p[0], centre[1] - p[1], centre[2] - p[2]};
      const double length = std::hypot(to_camera[0], to_camera[1], to_camera[2]);
      const double facing = (normals[g][0] * to_camera[0] + normals[g][1] * to_camera[1] + normals[g][2] * to_camera[2]) / length;
      face.visible[k] = facing >= options.min_facing && !Hidden(shape, p, {centre[0], centre[1], centre[2]});
      face.visible_count += face.visible[k] ? 1 : 0;
    }
    if (!in_front || face.visible_count == 0) continue;
    const auto& d = detected[c];
    if (d && std::abs(yaw) <= options.trusted_yaw) {
      face.source = FaceSource::kDetected;
      face.box = d->box;
      face.landmarks = d->landmarks;
      face.expected_error = DetectedError(yaw);
      // How far the projection lies from what the detector found, over the inner points it sees.
      std::vector<double> off;
      for (std::size_t k = 17; k < 68; ++k) {
        if (face.visible[k]) off.push_back(cv::norm(projected[k] - d->landmarks[k]) / std::max(1, d->box.width));
      }
      if (!off.empty()) {
        std::nth_element(off.begin(), off.begin() + long(off.size() / 2), off.end());
        discrepancies.push_back(off[off.size() / 2]);
      }
    } else {
      face.source = FaceSource::kProjected;
      face.landmarks = projected;
      face.box = cv::Rect(cv::Point(int(std::floor(x0)), int(std::floor(y0))), cv::Point(int(std::ceil(x1)), int(std::ceil(y1))));
    }
    out[c] = face;
  }
  if (!discrepancies.empty()) {
    std::nth_element(discrepancies.begin(), discrepancies.begin() + long(discrepancies.size() / 2), discrepancies.end());
    const double projected_error = discrepancies[discrepancies.size() / 2];
    for (auto& face : out) {
      if (face && face->source == FaceSource::kProjected) face->expected_error = projected_error;
    }
  }
  return out;
}

nlohmann::json TrackedFaceJson(const std::optional<TrackedFace>& face) {
  if (!face) return nullptr;
  nlohmann::json landmarks = nlohmann::json::array();
  for (std::size_t k = 0; k < 68; ++k) {
    landmarks.push_back({std::round(face->landmarks[k].x * 100) / 100, std::round(face->landmarks[k].y * 100) / 100, face->visible[k] ? 1 : 0});
  }
  return {{"source", face->source == FaceSource::kDetected ? "detected" : "projected"},
          {"yaw_degrees", std::round(face->yaw_degrees * 10) / 10},
          {"box", {face->box.x, face->box.y, face->box.width, face->box.height}},
          {"visible_landmarks", face->visible_count},
          {"expected_error_box_widths", face->expected_error < 0 ? nlohmann::json(nullptr) : nlohmann::json(std::round(face->expected_error * 1000) / 1000)},
          {"landmarks", landmarks}};
}

}  // namespace hair
