#include "benchmarks/measures/frontend_accuracy.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>

#include "base/errors.h"
#include "benchmarks/measures/scene_frames.h"
#include "benchmarks/measures/statistics.h"
#include "base/json_file.h"
#include "formats/camera_summary.h"
#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/image_files.h"
#include "formats/mesh.h"
#include "formats/strand_formats.h"
#include "formats/vec3.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/a_head_shape/head_alignment.h"
#include "recon/a_head_shape/person_mask.h"
#include "recon/a_head_shape/visual_hull.h"
#include "synth/procedural_head.h"

namespace hair {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
using measures::Mean;
using measures::Quantile;

// Angle of R_a R_b^T, degrees.
double RotationAngle(const std::array<double, 16>& a, const std::array<double, 16>& b) {
  double trace = 0;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) trace += a[std::size_t(4 * r + k)] * b[std::size_t(4 * r + k)];
  }
  return std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0)) * 180 / std::numbers::pi;
}

CameraAccuracy CompareCameras(const CameraRig& estimate, const CameraRig& truth, const std::map<int, std::size_t>& truth_of_index) {
  std::vector<double> position, rotation;
  for (const CameraFrame& f : estimate.frames) {
    const CameraFrame& t = truth.frames[truth_of_index.at(f.index)];
    const Vec3 a = CameraCentre(f), b = CameraCentre(t);
    position.push_back(std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) * 1000);
    rotation.push_back(RotationAngle(f.world_to_camera, t.world_to_camera));
  }
  return {Mean(position), Quantile(position, 0.95), Mean(rotation), Quantile(rotation, 0.95)};
}



DepthAccuracy Summarise(const std::vector<double>& errors) { return {Quantile(errors, 0.5), Mean(errors), errors.size()}; }

}  // namespace

FrontEndAccuracy MeasureFrontEnd(const fs::path& scene, const fs::path& run) {
  FrontEndAccuracy a;
  const CameraRig truth = ReadCamerasJson(scene / "cameras.json");
  const SceneFrames scene_frames(scene);
  const CameraRig estimate = scene_frames.RunCameras(run);  // Frames of a still end: the last rendered frame's truth.
  const json run_json = ReadJsonFile(run / "run.json"), frames_json = ReadJsonFile(run / "frames.json");
  std::map<int, std::size_t> truth_of_index;
  for (std::size_t i = 0; i < truth.frames.size(); ++i) truth_of_index[truth.frames[i].index] = i;
  std::vector<int> kept_index;
  for (const json& f : frames_json.at("frames")) {
    if (!f.at("blurred").get<bool>()) kept_index.push_back(scene_frames.TruthOf(f.at("index").get<int>()));
  }
  a.sampled = int(frames_json.at("frames").size()), a.kept = int(kept_index.size()), a.registered = int(estimate.frames.size());
  a.frames_with_face = run_json.value("frames_with_face", 0);
  for (const CameraFrame& f : estimate.frames) {
    if (!truth_of_index.count(f.index)) throw FormatError((run / "cameras.json").string() + ": frame " + std::to_string(f.index) + " is not in the scene");
  }
  CameraRig true_registered = truth;
  true_registered.frames.clear();
  for (const CameraFrame& f : estimate.frames) true_registered.frames.push_back(truth.frames[truth_of_index.at(f.index)]);
  const CameraSummary es = SummarizeCameras(estimate, kHeadCentre), ts = SummarizeCameras(true_registered, kHeadCentre);
  a.azimuth_min_deg = es.azimuth_min * 180 / std::numbers::pi, a.azimuth_max_deg = es.azimuth_max * 180 / std::numbers::pi;
  a.true_azimuth_min_deg = ts.azimuth_min * 180 / std::numbers::pi, a.true_azimuth_max_deg = ts.azimuth_max * 180 / std::numbers::pi;
  a.head_frame = CompareCameras(estimate, truth, truth_of_index);
  std::vector<Vec3> from, to;
  for (std::size_t c = 0; c < estimate.frames.size(); ++c) from.push_back(CameraCentre(estimate.frames[c])), to.push_back(CameraCentre(true_registered.frames[c]));
  const Similarity align = FitSimilarity(from, to);
  a.aligned = CompareCameras(align.Apply(estimate), truth, truth_of_index);
  a.alignment_scale = align.scale;
  a.frame_rotation_deg = align.RotationDegrees();
  // The estimated face direction (+z) in the true frame.
  const std::array<double, 9>& r = align.rotation;
  a.frame_yaw_deg = std::atan2(r[2], r[8]) * 180 / std::numbers::pi;
  a.frame_tilt_deg = std::acos(std::clamp(r[4], -1.0, 1.0)) * 180 / std::numbers::pi;
  const Vec3 centre = align.Apply(kHeadCentre);
  a.frame_centre_mm = 1000 * std::hypot(centre[0] - kHeadCentre[0], centre[1] - kHeadCentre[1], centre[2] - kHeadCentre[2]);

  std::vector<double> mask_iou;
  for (std::size_t i = 0; i < kept_index.size(); ++i) {
    mask_iou.push_back(MaskIoU(ReadImageFile(run / "masks" / NumberedPngName("mask", long(i)), cv::IMREAD_UNCHANGED), ReadImageFile(scene / "truth" / NumberedPngName("person", kept_index[i]), cv::IMREAD_UNCHANGED)));
  }
  a.mask_iou_mean = Mean(mask_iou), a.mask_iou_p10 = Quantile(mask_iou, 0.1);
  a.mask_iou_min = mask_iou.empty() ? 0 : *std::min_element(mask_iou.begin(), mask_iou.end());

  // The hulls on one grid, with the run's parameters.
  VisualHullOptions o;
  const json& h = run_json.at("parameters").at("hull");
  o.voxel_size = h.at("voxel_size").get<double>(), o.tolerance = h.at("tolerance").get<double>(), o.min_views = h.at("min_views").get<int>();
  o.min_view_fraction = h.at("min_view_fraction").get<double>(), o.largest_piece = h.at("largest_piece").get<bool>();
  o.box_min = h.at("box_min").get<std::array<double, 3>>(), o.box_max = h.at("box_max").get<std::array<double, 3>>();
  std::vector<cv::Mat> masks, true_masks;
  for (const CameraFrame& f : estimate.frames) {
    const auto kept_position = std::find(kept_index.begin(), kept_index.end(), f.index) - kept_index.begin();
    masks.push_back(ReadImageFile(run / "masks" / NumberedPngName("mask", long(kept_position)), cv::IMREAD_UNCHANGED));
    true_masks.push_back(ReadImageFile(scene / "truth" / NumberedPngName("person", f.index), cv::IMREAD_UNCHANGED));
  }
  a.cranium_on_person = CraniumOnPersonMasks(estimate, masks).value_or(-1.0);
  VisualHull estimated = CarveVisualHull(estimate, masks, o), true_mask_hull = CarveVisualHull(true_registered, true_masks, o);
  // How well the cameras explain the silhouettes (the check the run makes itself).
  a.hull_silhouette_coverage = HullSilhouetteCoverage(estimate, masks, ReadTriangleMesh(run / "hull.ply"));
  // The true volume: inside the procedural head, or within a voxel of a strand.
  VisualHull volume = true_mask_hull;
  std::fill(volume.occupied.begin(), volume.occupied.end(), 0);
  const double v = volume.voxel_size;
  auto mark = [&](double x, double y, double z) {
    const int ix = int(std::lround((x - volume.origin[0]) / v)), iy = int(std::lround((y - volume.origin[1]) / v)), iz = int(std::lround((z - volume.origin[2]) / v));
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int p = ix + dx, q = iy + dy, r = iz + dz;
          if (p >= 0 && q >= 0 && r >= 0 && p < volume.dims[0] && q < volume.dims[1] && r < volume.dims[2]) volume.occupied[volume.Index(p, q, r)] = 1;
        }
      }
    }
  };
  const HairModel hair = ReadHairModel(scene / "truth" / "strands.hair");
  for (std::size_t s = 0; s < hair.num_strands(); ++s) {
    for (std::uint32_t p = hair.strand_begin(s); p + 1 < hair.strand_offsets[s + 1]; ++p) {
      const float* x = hair.point(p);
      const float* y = hair.point(p + 1);
      const int steps = 1 + int(std::hypot(y[0] - x[0], y[1] - x[1], y[2] - x[2]) / (0.5 * v));
      for (int k = 0; k <= steps; ++k) {
        const double t = double(k) / steps;
        mark(x[0] + t * (y[0] - x[0]), x[1] + t * (y[1] - x[1]), x[2] + t * (y[2] - x[2]));
      }
    }
  }
  const HeadShape shape;
  constexpr double kChin = 1.58;
  for (int z = 0; z < volume.dims[2]; ++z) {
    for (int y = 0; y < volume.dims[1]; ++y) {
      for (int x = 0; x < volume.dims[0]; ++x) {
        const double p[3] = {volume.origin[0] + x * v, volume.origin[1] + y * v, volume.origin[2] + z * v};
        if (HeadImplicitDistance(shape, p) < 0) volume.occupied[volume.Index(x, y, z)] = 1;
        if (p[1] < kChin) {
          for (VisualHull* hull : {&estimated, &true_mask_hull, &volume}) hull->occupied[hull->Index(x, y, z)] = 0;
        }
      }
    }
  }
  a.hull_iou_true_mask_hull = HullIoU(estimated, true_mask_hull);
  a.hull_iou_true_volume = HullIoU(estimated, volume);
  a.true_mask_hull_iou_true_volume = HullIoU(true_mask_hull, volume);

  if (fs::exists(run / "depth")) {
    std::vector<double> hair_error, skin_error, hair_scaled, skin_scaled;
    for (std::size_t c = 0; c < estimate.frames.size(); ++c) {
      const cv::Mat d = DepthFromPng16(ReadImageFile(run / "depth" / NumberedPngName("depth", long(c)), cv::IMREAD_UNCHANGED));
      const int index = estimate.frames[c].index;
      const cv::Mat td = DepthFromPng16(ReadImageFile(scene / "truth" / NumberedPngName("depth", index), cv::IMREAD_UNCHANGED));
      const cv::Mat hair_mask = ReadImageFile(scene / "truth" / NumberedPngName("hair", index), cv::IMREAD_UNCHANGED), person = ReadImageFile(scene / "truth" / NumberedPngName("person", index), cv::IMREAD_UNCHANGED);
      for (int y = 0; y < d.rows; y += 2) {
        for (int x = 0; x < d.cols; x += 2) {
          const float e = d.at<float>(y, x), t = td.at<float>(y, x);
          if (e <= 0 || t <= 0 || !person.at<unsigned char>(y, x)) continue;
          const bool on_hair = hair_mask.at<unsigned char>(y, x) != 0;
          (on_hair ? hair_error : skin_error).push_back(std::abs(e - t) * 1000);
          (on_hair ? hair_scaled : skin_scaled).push_back(std::abs(e * align.scale - t) * 1000);
        }
      }
    }
    a.hair_depth = Summarise(hair_error), a.skin_depth = Summarise(skin_error);
    a.hair_depth_scaled = Summarise(hair_scaled), a.skin_depth_scaled = Summarise(skin_scaled);
  }
  return a;
}

}  // namespace hair
