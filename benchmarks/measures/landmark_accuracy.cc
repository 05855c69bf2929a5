#include "benchmarks/measures/landmark_accuracy.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <functional>
#include <map>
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

namespace {

// The scene's true 3D landmarks: dlib index, metres.
std::vector<std::pair<int, Vec3>> TrueLandmarks(const fs::path& scene) {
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
  return true_landmarks;
}

// `found` (per dlib index) against the truth projected by camera `c` of `truth`, over the
// landmarks `counts` accepts; `width` pixels make one face-box width.
void Score(const CameraRig& truth, std::size_t c, const std::vector<std::pair<int, Vec3>>& true_landmarks, const std::array<cv::Point2f, 68>& found,
           const std::function<bool(int)>& counts, double width, LandmarkFrameError& e) {
  const Vec3 centre = CameraCentre(truth.frames[c]);
  std::vector<double> near, far, jaw;
  double shift = 0;
  int inner = 0;
  for (const auto& [index, position] : true_landmarks) {
    if (!counts(index)) continue;
    const auto projected = truth.Project(c, position);
    const cv::Point2f& p = found[std::size_t(index)];
    const double error = std::hypot(p.x - projected[0], p.y - projected[1]) / width;
    if (index >= 17) shift += (p.x - projected[0]) / width, ++inner;
    if (index < 17) {
      jaw.push_back(error);
    } else if (std::abs(position[0] - kHeadCentre[0]) < 0.005 || (position[0] - kHeadCentre[0]) * (centre[0] - kHeadCentre[0]) > 0) {
      near.push_back(error);
    } else {
      far.push_back(error);
    }
  }
  // NaN where no landmark of a group counts (the far side of a profile).
  const auto median = [](const std::vector<double>& v) { return v.empty() ? std::nan("") : Median(v); };
  e.inner_near = median(near), e.inner_far = median(far), e.jaw = median(jaw);
  e.inner_shift = inner > 0 ? shift / inner * (e.yaw_deg < 0 ? -1 : 1) : std::nan("");
}

double YawOf(const CameraFrame& frame) {
  const Vec3 centre = CameraCentre(frame);
  return std::atan2(centre[0] - kHeadCentre[0], centre[2] - kHeadCentre[2]) * 180 / std::numbers::pi;
}

}  // namespace

std::vector<LandmarkFrameError> MeasureLandmarks(const fs::path& scene, const FaceOptions& options) {
  const CameraRig truth = ReadCamerasJson(scene / "cameras.json");
  const std::vector<std::pair<int, Vec3>> true_landmarks = TrueLandmarks(scene);
  std::vector<cv::Mat> images;
  for (const CameraFrame& f : truth.frames) images.push_back(ReadImageFile(scene / f.file, cv::IMREAD_COLOR));
  const std::vector<std::optional<FaceDetection>> faces = DetectFaces(images, options);
  std::vector<LandmarkFrameError> errors;
  for (std::size_t c = 0; c < truth.frames.size(); ++c) {
    LandmarkFrameError e;
    e.frame = truth.frames[c].index;
    e.yaw_deg = YawOf(truth.frames[c]);
    e.found = faces[c].has_value();
    if (e.found) Score(truth, c, true_landmarks, faces[c]->landmarks, [](int) { return true; }, std::max(1, faces[c]->box.width), e);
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
      for (auto [value, into] : {std::pair{e.inner_near, &near}, {e.inner_far, &far}, {e.jaw, &jaw}, {e.inner_shift, &shift}}) {
        if (std::isfinite(value)) into->push_back(value);
      }
    }
    const auto median = [](const std::vector<double>& v) { return v.empty() ? std::nan("") : Median(v); };
    bin.inner_near = median(near), bin.inner_far = median(far), bin.jaw = median(jaw), bin.inner_shift = median(shift);
    if (bin.frames > 0) bins.push_back(bin);
  }
  return bins;
}

TrackedLandmarks MeasureTrackedLandmarks(const fs::path& scene, const fs::path& run) {
  const CameraRig truth = ReadCamerasJson(scene / "cameras.json");
  const std::vector<std::pair<int, Vec3>> true_landmarks = TrueLandmarks(scene);
  std::map<int, std::size_t> camera_of_frame;
  for (std::size_t c = 0; c < truth.frames.size(); ++c) camera_of_frame[truth.frames[c].index] = c;
  const fs::path file = run / "faces_tracked.json";
  const json tracked = ReadJsonFile(file);
  struct Entry {
    std::size_t camera;
    bool projected;
    cv::Rect box;
    std::array<cv::Point2f, 68> landmarks{};
    std::array<bool, 68> visible{};
  };
  std::vector<Entry> entries;
  std::vector<std::size_t> without;  // Registered frames with no face placed.
  try {
    for (const json& frame : tracked.at("frames")) {
      const int index = frame.at("index").get<int>();
      const auto camera = camera_of_frame.find(index);
      if (camera == camera_of_frame.end()) throw FormatError("frame " + std::to_string(index) + " is not one of the scene's");
      const json& face = frame.at("face");
      if (face.is_null()) {
        without.push_back(camera->second);
        continue;
      }
      Entry e;
      e.camera = camera->second;
      e.projected = face.at("source").get<std::string>() == "projected";
      const json& box = face.at("box");
      e.box = cv::Rect(box.at(0).get<int>(), box.at(1).get<int>(), box.at(2).get<int>(), box.at(3).get<int>());
      const json& points = face.at("landmarks");
      if (points.size() != 68) throw FormatError("expected 68 landmarks per face");
      for (std::size_t k = 0; k < 68; ++k) {
        e.landmarks[k] = cv::Point2f(points[k].at(0).get<float>(), points[k].at(1).get<float>());
        e.visible[k] = points[k].at(2).get<int>() != 0;
      }
      entries.push_back(e);
    }
  } catch (const FormatError& e) {
    throw FormatError(file.string() + ": " + e.what());
  } catch (const std::exception& e) {
    throw FormatError(file.string() + ": expected {\"frames\": [{\"index\", \"face\": null or {\"source\", \"box\", \"landmarks\"}}]} (" + e.what() + ")");
  }
  // One face-box width at the head's distance: dlib's box width times the head centre's depth over
  // the focal length, the median over the frames whose landmarks are dlib's.
  const auto depth_of_head = [&](std::size_t c) { return truth.Project(c, {kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]})[2]; };
  std::vector<double> widths;
  for (const Entry& e : entries) {
    if (!e.projected) widths.push_back(e.box.width * depth_of_head(e.camera) / truth.IntrinsicsOf(truth.frames[e.camera]).fx);
  }
  const double box_metres = widths.empty() ? 0.16 : Median(widths);  // 0.16: dlib's box on the generic head, frontal, when no frame has one.
  TrackedLandmarks out;
  for (const Entry& entry : entries) {
    LandmarkFrameError e;
    e.frame = truth.frames[entry.camera].index;
    e.yaw_deg = YawOf(truth.frames[entry.camera]);
    e.found = true;
    const double width = box_metres * truth.IntrinsicsOf(truth.frames[entry.camera]).fx / depth_of_head(entry.camera);
    Score(truth, entry.camera, true_landmarks, entry.landmarks, [&](int k) { return entry.visible[std::size_t(k)]; }, width, e);
    out.errors.push_back(e);
    out.projected.push_back(entry.projected);
  }
  for (std::size_t c : without) {
    LandmarkFrameError e;
    e.frame = truth.frames[c].index;
    e.yaw_deg = YawOf(truth.frames[c]);
    out.errors.push_back(e);
    out.projected.push_back(false);
  }
  return out;
}

}  // namespace hair
