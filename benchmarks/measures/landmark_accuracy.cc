#include "benchmarks/measures/landmark_accuracy.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "base/errors.h"
#include "benchmarks/measures/statistics.h"
#include "base/json_file.h"
#include "formats/camera_geometry.h"
#include "formats/cameras.h"
#include "formats/image_files.h"
#include "formats/vec3.h"
#include "synth/procedural_head.h"

namespace hair {
namespace fs = std::filesystem;
using json = nlohmann::json;

using measures::Median;

std::vector<LandmarkFrameError> MeasureLandmarks(const fs::path& scene, const FaceOptions& options) {
  const CameraRig truth = ReadCamerasJson(scene / "cameras.json");
  const fs::path landmarks_file = scene / "truth" / "landmarks.json";
  const json landmarks_json = ReadJsonFile(landmarks_file);
  std::vector<std::pair<int, Vec3>> true_landmarks;  // dlib index, metres.
  try {
    for (const json& l : landmarks_json.at("landmarks")) {
      const int index = l.at("dlib_index").get<int>();
      if (index < 0 || index >= 68) throw FormatError("dlib_index " + std::to_string(index) + " is not in 0..67");
      true_landmarks.emplace_back(index, l.at("position").get<Vec3>());
    }
  } catch (const std::exception& e) {
    throw FormatError(landmarks_file.string() + ": expected {\"landmarks\": [{\"dlib_index\", \"position\"}, ...]} (" + e.what() + ")");
  }
  std::vector<cv::Mat> images;
  for (const CameraFrame& f : truth.frames) images.push_back(ReadImageFile(scene / f.file, cv::IMREAD_COLOR));
  const std::vector<std::optional<FaceDetection>> faces = DetectFaces(images, options);
  std::vector<LandmarkFrameError> errors;
  for (std::size_t c = 0; c < truth.frames.size(); ++c) {
    LandmarkFrameError e;
    e.frame = truth.frames[c].index;
    const Vec3 centre = CameraCentre(truth.frames[c]);
    e.yaw_deg = std::atan2(centre[0] - kHeadCentre[0], centre[2] - kHeadCentre[2]) * 180 / std::numbers::pi;
    e.found = faces[c].has_value();
    if (e.found) {
      const double width = std::max(1, faces[c]->box.width);
      std::vector<double> near, far, jaw;
      double shift = 0;
      int inner = 0;
      for (const auto& [index, position] : true_landmarks) {
        const auto projected = truth.Project(c, position);
        const cv::Point2f& found = faces[c]->landmarks[std::size_t(index)];
        const double error = std::hypot(found.x - projected[0], found.y - projected[1]) / width;
        if (index >= 17) shift += (found.x - projected[0]) / width, ++inner;
        if (index < 17) {
          jaw.push_back(error);
        } else if (std::abs(position[0] - kHeadCentre[0]) < 0.005 || (position[0] - kHeadCentre[0]) * (centre[0] - kHeadCentre[0]) > 0) {
          near.push_back(error);
        } else {
          far.push_back(error);
        }
      }
      e.inner_near = Median(near), e.inner_far = Median(far), e.jaw = Median(jaw);
      e.inner_shift = inner > 0 ? shift / inner * (e.yaw_deg < 0 ? -1 : 1) : 0;
    }
    errors.push_back(e);
  }
  return errors;
}

std::vector<LandmarkYawBin> BinByYaw(const std::vector<LandmarkFrameError>& errors, const std::vector<double>& edges_deg) {
  std::vector<LandmarkYawBin> bins;
  for (std::size_t b = 0; b + 1 < edges_deg.size(); ++b) {
    LandmarkYawBin bin;
    bin.yaw_from_deg = edges_deg[b], bin.yaw_to_deg = edges_deg[b + 1];
    std::vector<double> near, far, jaw, shift;
    for (const LandmarkFrameError& e : errors) {
      const double yaw = std::abs(e.yaw_deg);
      if (yaw < bin.yaw_from_deg || yaw >= bin.yaw_to_deg) continue;
      ++bin.frames;
      if (!e.found) continue;
      ++bin.found;
      near.push_back(e.inner_near), far.push_back(e.inner_far), jaw.push_back(e.jaw), shift.push_back(e.inner_shift);
    }
    bin.inner_near = Median(near), bin.inner_far = Median(far), bin.jaw = Median(jaw), bin.inner_shift = Median(shift);
    if (bin.frames > 0) bins.push_back(bin);
  }
  return bins;
}

}  // namespace hair
