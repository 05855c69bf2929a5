// Measures stage A of the reconstruction (issue 7) against a rendered scene's truth:
//   frontend_measure SCENE RUN      (RUN: the output folder of `hairrecon run SCENE/video.mp4`)
// Prints the registered-frame ratio; camera position and rotation errors, as estimated (head
// frame from the landmarks) and after a similarity alignment to the true centres; person-mask
// IoU; visual-hull IoU against the hull carved from the true masks and cameras, and against the
// true head and hair volume; depth errors on hair and skin pixels; stage times (run.json).
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>

#include "benchmarks/measure_support.h"
#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/strand_formats.h"
#include "indexer/procedural_head.h"
#include "recon/camera_summary.h"
#include "recon/depth_maps.h"
#include "recon/head_alignment.h"
#include "recon/person_mask.h"
#include "recon/visual_hull.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace hair;

namespace {

using Vec3 = std::array<double, 3>;

double RotationAngleDegrees(const std::array<double, 16>& a, const std::array<double, 16>& b) {
  // Angle of R_a R_b^T.
  double trace = 0;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) trace += a[std::size_t(4 * r + k)] * b[std::size_t(4 * r + k)];
  }
  return std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0)) * 180 / std::numbers::pi;
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}

void CameraErrors(const char* label, const CameraRig& estimate, const CameraRig& truth, const std::map<int, std::size_t>& truth_of_index) {
  std::vector<double> position, rotation;
  for (const CameraFrame& f : estimate.frames) {
    const CameraFrame& t = truth.frames[truth_of_index.at(f.index)];
    const Vec3 a = CameraCentre(f), b = CameraCentre(t);
    position.push_back(std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) * 1000);
    rotation.push_back(RotationAngleDegrees(f.world_to_camera, t.world_to_camera));
  }
  std::printf("  cameras %-22s position mean %.1f mm, p95 %.1f mm; rotation mean %.2f deg, p95 %.2f deg\n", label, Mean(position), Percentile(position, 0.95),
              Mean(rotation), Percentile(rotation, 0.95));
}

cv::Mat ReadGrey(const fs::path& p) {
  cv::Mat m = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) throw std::runtime_error(p.string() + ": cannot read");
  return m;
}

std::string Numbered(const char* stem, long i) {
  char name[48];
  std::snprintf(name, sizeof name, "%s-%05ld.png", stem, i);
  return name;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: frontend_measure SCENE RUN\n");
    return 2;
  }
  try {
    const fs::path scene = argv[1], run = argv[2];
    const CameraRig truth = ReadCamerasJson(scene / "cameras.json");
    const CameraRig estimate = ReadCamerasJson(run / "cameras.json");
    json run_json;
    std::ifstream(run / "run.json") >> run_json;
    std::map<int, std::size_t> truth_of_index;
    for (std::size_t i = 0; i < truth.frames.size(); ++i) truth_of_index[truth.frames[i].index] = i;
    std::printf("%s\n", scene.string().c_str());
    json frames_json;
    std::ifstream(run / "frames.json") >> frames_json;
    std::vector<int> kept_index;
    for (const json& f : frames_json["frames"]) {
      if (!f["blurred"].get<bool>()) kept_index.push_back(f["index"].get<int>());
    }
    std::printf("  frames %zu kept of %zu sampled; registered %zu (ratio %.3f); faces in %d\n", kept_index.size(), frames_json["frames"].size(),
                estimate.frames.size(), double(estimate.frames.size()) / double(kept_index.size()), run_json.value("frames_with_face", 0));
    const CameraSummary es = SummarizeCameras(estimate, kHeadCentre), ts = SummarizeCameras(truth, kHeadCentre);
    std::printf("  azimuths estimated %.1f to %.1f deg, true %.1f to %.1f deg\n", es.azimuth_min * 180 / std::numbers::pi, es.azimuth_max * 180 / std::numbers::pi,
                ts.azimuth_min * 180 / std::numbers::pi, ts.azimuth_max * 180 / std::numbers::pi);
    CameraErrors("(head frame)", estimate, truth, truth_of_index);
    // Similarity of the estimated centres onto the true ones.
    std::vector<Vec3> from, to;
    for (const CameraFrame& f : estimate.frames) from.push_back(CameraCentre(f)), to.push_back(CameraCentre(truth.frames[truth_of_index.at(f.index)]));
    const Similarity align = FitSimilarity(from, to);
    const CameraRig aligned = align.Apply(estimate);
    CameraErrors("(after similarity)", aligned, truth, truth_of_index);
    std::printf("  head-frame scale error %.2f%% (similarity scale %.4f)\n", (align.scale - 1) * 100, align.scale);

    // Person masks.
    std::vector<double> mask_iou;
    for (std::size_t i = 0; i < kept_index.size(); ++i) {
      const cv::Mat m = ReadGrey(run / "masks" / Numbered("mask", long(i)));
      const cv::Mat t = ReadGrey(scene / "truth" / Numbered("person", kept_index[i]));
      mask_iou.push_back(MaskIoU(m, t));
    }
    std::printf("  person-mask IoU mean %.4f, min %.4f, p10 %.4f\n", Mean(mask_iou), *std::min_element(mask_iou.begin(), mask_iou.end()), Percentile(mask_iou, 0.1));

    // Hulls on one grid: estimated (masks, estimated cameras), from the true masks and cameras, the true volume.
    VisualHullOptions hull_options;
    const json& h = run_json["parameters"]["hull"];
    hull_options.voxel_size = h["voxel_size"].get<double>(), hull_options.tolerance = h["tolerance"].get<double>(), hull_options.min_views = h["min_views"].get<int>();
    hull_options.box_min = h["box_min"].get<std::array<double, 3>>(), hull_options.box_max = h["box_max"].get<std::array<double, 3>>();
    std::vector<cv::Mat> masks, true_masks;
    CameraRig true_registered = truth;
    true_registered.frames.clear();
    for (const CameraFrame& f : estimate.frames) {
      const auto kept_position = std::size_t(std::find(kept_index.begin(), kept_index.end(), f.index) - kept_index.begin());
      masks.push_back(ReadGrey(run / "masks" / Numbered("mask", long(kept_position))));
      true_masks.push_back(ReadGrey(scene / "truth" / Numbered("person", f.index)));
      true_registered.frames.push_back(truth.frames[truth_of_index.at(f.index)]);
    }
    const VisualHull estimated_hull = CarveVisualHull(estimate, masks, hull_options);
    const VisualHull true_mask_hull = CarveVisualHull(true_registered, true_masks, hull_options);
    // The true volume: inside the head, or within 2 voxels of a strand (closed by one voxel).
    const HairModel hair = ReadHairModel(scene / "truth" / "strands.hair");
    VisualHull volume = true_mask_hull;
    std::fill(volume.occupied.begin(), volume.occupied.end(), 0);
    const double v = volume.voxel_size;
    auto mark = [&](double x, double y, double z) {
      const int ix = int(std::lround((x - volume.origin[0]) / v)), iy = int(std::lround((y - volume.origin[1]) / v)), iz = int(std::lround((z - volume.origin[2]) / v));
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int a = ix + dx, b = iy + dy, c = iz + dz;
            if (a >= 0 && b >= 0 && c >= 0 && a < volume.dims[0] && b < volume.dims[1] && c < volume.dims[2]) volume.occupied[volume.Index(a, b, c)] = 1;
          }
    };
    for (std::size_t s = 0; s < hair.num_strands(); ++s) {
      for (std::uint32_t p = hair.strand_begin(s); p + 1 < hair.strand_offsets[s + 1]; ++p) {
        const float* a = hair.point(p);
        const float* b = hair.point(p + 1);
        const int steps = 1 + int(std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]) / (0.5 * v));
        for (int k = 0; k <= steps; ++k) {
          const double t = double(k) / steps;
          mark(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]));
        }
      }
    }
    const HeadShape shape;
    for (int z = 0; z < volume.dims[2]; ++z)
      for (int y = 0; y < volume.dims[1]; ++y)
        for (int x = 0; x < volume.dims[0]; ++x) {
          const double p[3] = {volume.origin[0] + x * v, volume.origin[1] + y * v, volume.origin[2] + z * v};
          if (HeadImplicitDistance(shape, p) < 0) volume.occupied[volume.Index(x, y, z)] = 1;
        }
    // Above the chin only: below it the person mask holds the neck, which the true volume cuts off.
    const double chin = 1.58;
    auto above_chin = [&](VisualHull hull) {
      for (int z = 0; z < hull.dims[2]; ++z)
        for (int y = 0; y < hull.dims[1]; ++y)
          for (int x = 0; x < hull.dims[0]; ++x) {
            if (hull.origin[1] + y * v < chin) hull.occupied[hull.Index(x, y, z)] = 0;
          }
      return hull;
    };
    const VisualHull e = above_chin(estimated_hull), t = above_chin(true_mask_hull), tv = above_chin(volume);
    std::printf("  hull IoU: against the true-mask hull %.4f (all %.4f); against the true volume %.4f (true-mask hull against it %.4f), above y = %.2f\n",
                HullIoU(e, t), HullIoU(estimated_hull, true_mask_hull), HullIoU(e, tv), HullIoU(t, tv), chin);
    std::printf("  hull voxels: estimated %zu, true-mask hull %zu, true volume %zu (above the chin)\n", e.num_occupied(), t.num_occupied(), tv.num_occupied());

    // Depth on hair and skin pixels, as estimated and with the similarity's scale.
    if (fs::exists(run / "depth")) {
      std::vector<double> hair_error, skin_error, hair_scaled, skin_scaled;
      for (std::size_t c = 0; c < estimate.frames.size(); ++c) {
        const cv::Mat d = DepthFromPng16(ReadGrey(run / "depth" / Numbered("depth", long(c))));
        const int index = estimate.frames[c].index;
        const cv::Mat td = DepthFromPng16(ReadGrey(scene / "truth" / Numbered("depth", index)));
        const cv::Mat hair_mask = ReadGrey(scene / "truth" / Numbered("hair", index)), person = ReadGrey(scene / "truth" / Numbered("person", index));
        for (int y = 0; y < d.rows; y += 2) {
          for (int x = 0; x < d.cols; x += 2) {
            const float a = d.at<float>(y, x), b = td.at<float>(y, x);
            if (a <= 0 || b <= 0 || !person.at<unsigned char>(y, x)) continue;
            const double error = std::abs(a - b) * 1000, scaled = std::abs(a * align.scale - b) * 1000;
            (hair_mask.at<unsigned char>(y, x) ? hair_error : skin_error).push_back(error);
            (hair_mask.at<unsigned char>(y, x) ? hair_scaled : skin_scaled).push_back(scaled);
          }
        }
      }
      std::printf("  depth error hair: median %.1f mm, mean %.1f mm (scale corrected: median %.1f, mean %.1f); skin: median %.1f, mean %.1f (%.1f, %.1f)\n",
                  Percentile(hair_error, 0.5), Mean(hair_error), Percentile(hair_scaled, 0.5), Mean(hair_scaled), Percentile(skin_error, 0.5), Mean(skin_error),
                  Percentile(skin_scaled, 0.5), Mean(skin_scaled));
    }
    std::printf("  stages:");
    for (const json& s : run_json["stages"]) std::printf(" %s %.1f s%s;", s["name"].get<std::string>().c_str(), s["seconds"].get<double>(), s["reused"].get<bool>() ? " (reused)" : "");
    std::printf(" total %.1f s\n", run_json.value("seconds", 0.0));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "frontend_measure: %s\n", e.what());
    return 1;
  }
  return 0;
}
