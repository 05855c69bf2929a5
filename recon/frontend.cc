#include "recon/frontend.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include "formats/checksum.h"
#include "formats/errors.h"
#include "formats/file_io.h"
#include "formats/mesh.h"
#include "indexer/procedural_head.h"
#include "recon/camera_path.h"
#include "recon/camera_summary.h"
#include "recon/image_files.h"
#include "recon/json_file.h"
#include "recon/render.h"

namespace hair {
namespace fs = std::filesystem;
using json = nlohmann::json;

void FrontEndOptions::Check() const {
  frames.Check();
  masks.Check();
  colmap.Check();
  alignment.Check();
  hull.Check();
  depth.Check();
  if (min_frames < 3) throw ValueError("run: min_frames must be at least 3");
  if (!(feature_margin >= 0 && feature_margin <= 1)) throw ValueError("run: feature_margin must be in [0, 1] face heights");
  if (min_registered < 3) throw ValueError("run: min_registered must be at least 3");
  if (!(min_registered_fraction >= 0 && min_registered_fraction <= 1)) throw ValueError("run: min_registered_fraction must be in [0, 1]");
  if (!(min_coverage >= 0 && warn_coverage >= min_coverage && warn_coverage <= 360)) throw ValueError("run: bad coverage limits");
}

namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string NumberedName(const char* stem, std::size_t i) { return NumberedPngName(stem, long(i)); }

// An image an earlier run wrote.
cv::Mat ReadImage(const fs::path& path, int flags) {
  try {
    return ReadImageFile(path, flags);
  } catch (const IoError& e) {
    throw IoError(std::string(e.what()) + " (written by an earlier run: delete the output folder to start again)");
  }
}

std::string FileChecksum(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot read");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ChecksumHex(Checksum64(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size())));
}

std::string Key(const std::string& upstream, const json& parameters) {
  const std::string text = upstream + parameters.dump();
  return ChecksumHex(Checksum64(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size())));
}

// Stage keys of an earlier run (stages.json), rewritten after each stage.
class StageKeys {
 public:
  explicit StageKeys(fs::path file) : file_(std::move(file)) {
    std::ifstream in(file_);
    if (in) {
      try {
        keys_ = json::parse(in);
      } catch (const json::exception&) {
        keys_ = json::object();  // Unreadable: every stage is redone.
      }
    }
    if (!keys_.is_object()) keys_ = json::object();
  }
  bool Matches(const std::string& stage, const std::string& key) const { return keys_.contains(stage) && keys_[stage] == key; }
  void Set(const std::string& stage, const std::string& key) {
    keys_[stage] = key;
    WriteFileAtomically(file_, keys_.dump(1));
  }
  void Forget(const std::string& stage) {
    if (keys_.erase(stage)) WriteFileAtomically(file_, keys_.dump(1));
  }

 private:
  fs::path file_;
  json keys_;
};

json FaceJson(const std::optional<FaceDetection>& face) {
  if (!face) return nullptr;
  json landmarks = json::array();
  for (const cv::Point2f& p : face->landmarks) landmarks.push_back({p.x, p.y});
  return {{"box", {face->box.x, face->box.y, face->box.width, face->box.height}}, {"score", face->score}, {"landmarks", landmarks}};
}

std::optional<FaceDetection> FaceFromJson(const json& j) {
  if (j.is_null()) return std::nullopt;
  FaceDetection face;
  const auto box = j.at("box");
  face.box = cv::Rect(box.at(0).get<int>(), box.at(1).get<int>(), box.at(2).get<int>(), box.at(3).get<int>());
  face.score = j.at("score").get<double>();
  const auto& landmarks = j.at("landmarks");
  if (landmarks.size() != 68) throw FormatError("faces.json: expected 68 landmarks per face");
  for (std::size_t k = 0; k < 68; ++k) face.landmarks[k] = cv::Point2f(landmarks[k].at(0).get<float>(), landmarks[k].at(1).get<float>());
  return face;
}

json FrameTableJson(const FrameTable& t) {
  json frames = json::array();
  for (const FrameRecord& f : t.frames) frames.push_back({{"index", f.index}, {"time", f.time}, {"sharpness", f.sharpness}, {"blurred", f.blurred}, {"file", f.file}});
  return {{"video", t.video}, {"video_fps", t.video_fps}, {"video_frames", t.video_frames}, {"width", t.width}, {"height", t.height}, {"frames", frames}};
}

FrameTable FrameTableFromJson(const json& j) {
  FrameTable t;
  t.video = j.at("video").get<std::string>();
  t.video_fps = j.at("video_fps").get<double>();
  t.video_frames = j.at("video_frames").get<int>();
  t.width = j.at("width").get<int>(), t.height = j.at("height").get<int>();
  for (const json& f : j.at("frames")) {
    FrameRecord r;
    r.index = f.at("index").get<int>(), r.time = f.at("time").get<double>(), r.sharpness = f.at("sharpness").get<double>();
    r.blurred = f.at("blurred").get<bool>(), r.file = f.at("file").get<std::string>();
    t.frames.push_back(r);
  }
  return t;
}


json OptionsJson(const FrontEndOptions& o) {
  return {{"frames", {{"fps", o.frames.fps}, {"max_frames", o.frames.max_frames}, {"blur_fraction", o.frames.blur_fraction}, {"max_width", o.frames.max_width}}},
          {"faces", {{"landmark_model", o.faces.landmark_model}, {"min_score", o.faces.min_score}}},
          {"masks", {{"work_width", o.masks.work_width}, {"iterations", o.masks.iterations}, {"propagation_band", o.masks.propagation_band}, {"network", o.masks.network}}},
          {"colmap", {{"binary", o.colmap.binary}, {"max_features", o.colmap.max_features}, {"sequential_overlap", o.colmap.sequential_overlap},
                      {"max_image_size", o.colmap.max_image_size}, {"use_masks", o.colmap.use_masks}, {"peak_threshold", o.colmap.peak_threshold},
                      {"init_min_inliers", o.colmap.init_min_inliers}, {"init_min_tri_angle", o.colmap.init_min_tri_angle},
                      {"reproducible", o.colmap.reproducible}, {"random_seed", o.colmap.random_seed}, {"focal_length", o.colmap.focal_length}}},
          {"alignment", {{"min_views", o.alignment.min_views}, {"min_ray_angle", o.alignment.min_ray_angle},
                         {"max_reprojection_error", o.alignment.max_reprojection_error}, {"min_landmarks", o.alignment.min_landmarks},
                         {"level_with_camera_arc", o.alignment.level_with_camera_arc}, {"level_min_span", o.alignment.level_min_span},
                         {"level_max_tilt", o.alignment.level_max_tilt}}},
          {"hull", {{"box_min", o.hull.box_min}, {"box_max", o.hull.box_max}, {"voxel_size", o.hull.voxel_size}, {"tolerance", o.hull.tolerance}, {"min_views", o.hull.min_views},
                    {"min_view_fraction", o.hull.min_view_fraction}, {"largest_piece", o.hull.largest_piece}}},
          {"depth", {{"enabled", o.depth_maps}, {"band", o.depth.band}, {"steps", o.depth.steps}, {"patch_radius", o.depth.patch_radius},
                     {"neighbours", o.depth.neighbours}, {"min_correlation", o.depth.min_correlation}, {"stride", o.depth.stride}}},
          {"feature_margin", o.feature_margin}, {"min_frames", o.min_frames}, {"min_registered", o.min_registered}, {"min_registered_fraction", o.min_registered_fraction},
          {"min_coverage", o.min_coverage}, {"warn_coverage", o.warn_coverage}};
}

// A picture to look at: the middle frame with its mask outline and landmarks, and the hull seen
// from above the front with the estimated camera centres (blue to red along the video).
void WritePreview(const FrontEndResult& r, const fs::path& path) {
  const std::size_t camera = r.camera_frame.size() / 2;
  cv::Mat frame = r.images[r.camera_frame[camera]].clone();
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(r.masks[r.camera_frame[camera]].clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(frame, contours, -1, cv::Scalar(60, 220, 60), 2);
  if (const auto& face = r.faces[r.camera_frame[camera]]) {
    for (const cv::Point2f& p : face->landmarks) cv::circle(frame, p, 2, cv::Scalar(40, 40, 230), cv::FILLED);
  }
  CameraIntrinsics k;
  k.width = frame.cols, k.height = frame.rows;
  k.fx = k.fy = 0.5 * k.height / std::tan(25 * std::numbers::pi / 180);
  k.cx = 0.5 * (k.width - 1), k.cy = 0.5 * (k.height - 1);
  const std::array<double, 3> centre{kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]};
  const double eye_azimuth = 0.6;
  const std::array<double, 3> eye{centre[0] + 0.95 * std::sin(eye_azimuth), centre[1] + 0.85, centre[2] + 0.95 * std::cos(eye_azimuth)};
  const auto pose = LookAt(eye, centre);
  RenderOptions options;
  options.shadows = false;
  options.room = false;
  options.skin_colour = {0.30f, 0.40f, 0.58f};
  const HairRenderer renderer(&r.hull.mesh, nullptr, options);
  cv::Mat view = renderer.Render(k, pose).image;
  CameraRig rig;
  rig.intrinsics = k;
  CameraFrame f;
  f.world_to_camera = pose;
  rig.frames.push_back(f);
  cv::Point previous(-1, -1);
  const std::size_t n = r.alignment.cameras.frames.size();
  for (std::size_t c = 0; c < n; ++c) {
    const auto p = rig.Project(0, CameraCentre(r.alignment.cameras.frames[c]));
    if (p[2] <= 0) continue;
    const cv::Point q(int(std::lround(p[0])), int(std::lround(p[1])));
    const double t = n > 1 ? double(c) / double(n - 1) : 0;
    const cv::Scalar colour(255 * (1 - t), 60, 255 * t);
    if (previous.x >= 0) cv::line(view, previous, q, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
    cv::circle(view, q, 4, colour, cv::FILLED, cv::LINE_AA);
    previous = q;
  }
  const auto head = rig.Project(0, centre);
  cv::drawMarker(view, cv::Point(int(head[0]), int(head[1])), cv::Scalar(0, 0, 0), cv::MARKER_CROSS, 10, 1);
  cv::Mat sheet;
  cv::hconcat(frame, view, sheet);
  WritePngAtomically(sheet, path);
}

}  // namespace

FrontEndResult RunFrontEnd(const fs::path& video, const fs::path& output, const FrontEndOptions& options, const FrontEndCallbacks& callbacks) {
  options.Check();
  if (!fs::is_regular_file(video)) throw IoError(video.string() + ": no such video file");
  fs::create_directories(output);
  // Results of an earlier run are withdrawn until this run completes them again.
  for (const char* name : {"cameras.json", "hull.ply", "hull.vdb", "hull.json", "preview.png", "run.json"}) fs::remove(output / name);
  FrontEndResult r;
  StageKeys keys(output / "stages.json");
  const json parameters = OptionsJson(options);
  json run{{"video", video.string()}, {"parameters", parameters}};
  auto begin = [&](const std::string& name) {
    if (callbacks.stage) callbacks.stage(name);
    return std::chrono::steady_clock::now();
  };
  auto finish = [&](const std::string& name, std::chrono::steady_clock::time_point start, bool reused) {
    r.stages.push_back({name, SecondsSince(start), reused});
  };
  auto stages_json = [&] {
    json stages = json::array();
    for (const StageRecord& s : r.stages) stages.push_back({{"name", s.name}, {"seconds", s.seconds}, {"reused", s.reused}});
    return stages;
  };
  try {
    // 1. Frames.
    auto clock = begin("frames");
    const std::string frames_key = Key(FileChecksum(video), parameters["frames"]);
    const fs::path frames_folder = output / "frames";
    bool reused = keys.Matches("frames", frames_key) && fs::exists(output / "frames.json");
    if (reused) {
      r.frame_table = FrameTableFromJson(ReadJsonFile(output / "frames.json"));
    } else {
      for (const char* stage : {"frames", "masks", "cameras", "depth"}) keys.Forget(stage);  // This stage and all after it.
      fs::remove_all(frames_folder);
      r.frame_table = ExtractFrames(video, options.frames, frames_folder, callbacks.progress);
      WriteFileAtomically(output / "frames.json", FrameTableJson(r.frame_table).dump(1));
      keys.Set("frames", frames_key);
    }
    const auto kept = r.frame_table.Kept();
    for (const FrameRecord* f : kept) r.images.push_back(ReadImage(frames_folder / f->file, cv::IMREAD_COLOR));
    finish("frames", clock, reused);
    if (int(kept.size()) < options.min_frames) {
      throw ValueError("run: only " + std::to_string(kept.size()) + " sharp frames in " + video.string() + " (at least " + std::to_string(options.min_frames) +
                       " are needed); film a longer, steadier turn of the head");
    }

    // 2. Faces and person masks.
    clock = begin("masks");
    const std::string masks_key = Key(frames_key, {parameters["faces"], parameters["masks"]});
    const fs::path masks_folder = output / "masks";
    reused = keys.Matches("masks", masks_key) && fs::exists(output / "faces.json");
    if (reused) {
      const json faces = ReadJsonFile(output / "faces.json");
      if (faces.size() != kept.size()) throw FormatError((output / "faces.json").string() + ": one entry per kept frame expected");
      for (const json& f : faces) r.faces.push_back(FaceFromJson(f));
      for (std::size_t i = 0; i < kept.size(); ++i) r.masks.push_back(ReadImage(masks_folder / NumberedName("mask", i), cv::IMREAD_GRAYSCALE));
    } else {
      for (const char* stage : {"masks", "cameras", "depth"}) keys.Forget(stage);
      r.faces = DetectFaces(r.images, options.faces);
      r.masks = ComputePersonMasks(r.images, r.faces, options.masks, callbacks.progress);
      fs::remove_all(masks_folder);
      fs::create_directories(masks_folder);
      for (std::size_t i = 0; i < r.masks.size(); ++i) WritePngAtomically(r.masks[i], masks_folder / NumberedName("mask", i));
      json faces = json::array();
      for (const auto& f : r.faces) faces.push_back(FaceJson(f));
      WriteFileAtomically(output / "faces.json", faces.dump());
      keys.Set("masks", masks_key);
    }
    finish("masks", clock, reused);
    int with_face = 0;
    for (const auto& f : r.faces) with_face += f ? 1 : 0;
    run["frames_with_face"] = with_face;

    // 3. Cameras (COLMAP).
    clock = begin("cameras");
    const std::string cameras_key = Key(masks_key, {parameters["colmap"], parameters["feature_margin"]});
    const fs::path colmap_folder = output / "colmap";
    std::vector<std::string> names;
    for (const FrameRecord* f : kept) names.push_back(f->file);
    reused = keys.Matches("cameras", cameras_key) && fs::exists(colmap_folder / "model" / "images.txt");
    if (reused) {
      r.sfm = ReadColmapTextModel(colmap_folder / "model", names);
      const json timings = ReadJsonFile(colmap_folder / "timings.json");
      r.sfm.seconds_features = timings.value("features", 0.0), r.sfm.seconds_matching = timings.value("matching", 0.0), r.sfm.seconds_mapping = timings.value("mapping", 0.0);
      r.sfm.version = timings.value("version", std::string());
    } else {
      for (const char* stage : {"cameras", "depth"}) keys.Forget(stage);
      // Features on the head only: the person mask above the chin. Shoulders and body do not turn
      // with the head, and in a fixed-camera video they would pull the solution to a still camera.
      // Frames without a face take the chin line of the nearest frame with one.
      const fs::path feature_folder = colmap_folder.parent_path() / "feature_masks";
      fs::remove_all(feature_folder);
      fs::create_directories(feature_folder);
      std::vector<fs::path> image_files, mask_files;
      for (std::size_t i = 0; i < kept.size(); ++i) {
        std::size_t nearest = i;
        for (std::size_t d = 0; d < kept.size() && !r.faces[nearest]; ++d) {
          if (i >= d && r.faces[i - d]) nearest = i - d;
          else if (i + d < kept.size() && r.faces[i + d]) nearest = i + d;
        }
        cv::Mat feature_mask = r.masks[i].clone();
        if (r.faces[nearest]) {
          const cv::Rect& box = r.faces[nearest]->box;
          const int chin = std::clamp(box.y + box.height + box.height / 6, 0, feature_mask.rows);
          feature_mask.rowRange(chin, feature_mask.rows).setTo(0);
          // Optionally not at the silhouette: a feature on the occluding contour is no fixed point of
          // the head (it slides around the outline as the head turns); see FrontEndOptions.
          const int margin = int(std::lround(options.feature_margin * box.height));
          if (margin > 0) cv::erode(feature_mask, feature_mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * margin + 1, 2 * margin + 1)));
        }
        image_files.push_back(frames_folder / kept[i]->file);
        mask_files.push_back(feature_folder / NumberedName("mask", i));
        WritePngAtomically(feature_mask, mask_files.back());
      }
      r.sfm = RunColmap(image_files, mask_files, options.colmap, colmap_folder, callbacks.progress);
      WriteFileAtomically(colmap_folder / "timings.json",
                          json{{"features", r.sfm.seconds_features}, {"matching", r.sfm.seconds_matching}, {"mapping", r.sfm.seconds_mapping}, {"version", r.sfm.version}}.dump(1));
      keys.Set("cameras", cameras_key);
    }
    r.registered = r.sfm.registered;
    finish("cameras", clock, reused);
    const int registered = int(r.sfm.rig.frames.size());
    run["registered"] = registered;
    run["registered_ratio"] = double(registered) / double(kept.size());
    run["colmap"] = {{"points", r.sfm.num_points}, {"mean_reprojection_error_px", r.sfm.mean_reprojection_error},
                     {"seconds_features", r.sfm.seconds_features}, {"seconds_matching", r.sfm.seconds_matching}, {"seconds_mapping", r.sfm.seconds_mapping},
                     {"version", r.sfm.version}};
    if (registered < options.min_registered || registered < options.min_registered_fraction * double(kept.size())) {
      throw ValueError("run: COLMAP registered only " + std::to_string(registered) + " of " + std::to_string(kept.size()) +
                       " frames; the person needs texture and the video a slow, steady turn (see " + (colmap_folder / "mapping.log").string() + ")");
    }

    // 4. The head frame.
    clock = begin("head frame");
    for (const CameraFrame& f : r.sfm.rig.frames) r.camera_frame.push_back(std::size_t(f.index));
    std::vector<std::optional<FaceDetection>> camera_faces;
    for (std::size_t c : r.camera_frame) camera_faces.push_back(r.faces[c]);
    static const std::vector<Landmark> generic = BuildProceduralHead(ProceduralHeadOptions()).landmarks;
    r.alignment = AlignToHead(r.sfm.rig, camera_faces, generic, options.alignment);
    // cameras.json: frame files, video frame numbers and times.
    for (CameraFrame& f : r.alignment.cameras.frames) {
      const FrameRecord* record = kept[std::size_t(f.index)];
      f.file = "frames/" + record->file;
      f.index = record->index;
      f.time = record->time;
    }
    r.coverage_degrees = (r.alignment.azimuth_max - r.alignment.azimuth_min) * 180 / std::numbers::pi;
    finish("head frame", clock, false);
    char span[160];
    std::snprintf(span, sizeof span, "views span %.0f degrees (%.0f to %.0f)", r.coverage_degrees, r.alignment.azimuth_min * 180 / std::numbers::pi,
                  r.alignment.azimuth_max * 180 / std::numbers::pi);
    if (r.coverage_degrees < options.min_coverage) throw ValueError("run: " + std::string(span) + "; turn the head further (at least " +
                                                                    std::to_string(int(options.min_coverage)) + " degrees, 90 or more for the best result)");
    if (r.coverage_degrees < options.warn_coverage) {
      r.warnings.push_back(std::string(span) + ", less than 90: the unseen sides and back come from the database");
    }

    // 5. Visual hull.
    clock = begin("hull");
    std::vector<cv::Mat> camera_masks;
    for (std::size_t c : r.camera_frame) camera_masks.push_back(r.masks[c]);
    r.hull = CarveVisualHull(r.alignment.cameras, camera_masks, options.hull);
    MeshVisualHull(r.hull, r.alignment.confident_ranges);
    finish("hull", clock, false);

    // 6. Depth maps.
    if (options.depth_maps) {
      clock = begin("depth");
      // Keyed on the cameras themselves too: depth is camera z, and the head frame's scale sets it.
      const std::string depth_key = Key(cameras_key, {parameters["hull"], parameters["alignment"], parameters["depth"], Key("", CamerasToJson(r.alignment.cameras))});
      const fs::path depth_folder = output / "depth";
      reused = keys.Matches("depth", depth_key);
      if (reused) {
        for (std::size_t c = 0; c < r.camera_frame.size(); ++c) r.depths.push_back(DepthFromPng16(ReadImage(depth_folder / NumberedName("depth", c), cv::IMREAD_UNCHANGED)));
      } else {
        keys.Forget("depth");
        std::vector<cv::Mat> camera_images;
        for (std::size_t c : r.camera_frame) camera_images.push_back(r.images[c]);
        r.depths = ComputeDepthMaps(r.alignment.cameras, camera_images, camera_masks, r.hull.mesh, options.depth, callbacks.progress);
        fs::remove_all(depth_folder);
        fs::create_directories(depth_folder);
        for (std::size_t c = 0; c < r.depths.size(); ++c) {
          const cv::Mat png = DepthToPng16(r.depths[c]);
          WritePngAtomically(png, depth_folder / NumberedName("depth", c));
          // What a rerun loads (0.1 mm steps), so that a resumed run gives the same hair as this one.
          r.depths[c] = DepthFromPng16(png);
        }
        keys.Set("depth", depth_key);
      }
      finish("depth", clock, reused);
    }

    if (!options.depth_maps) {
      // Depth maps of an earlier run no longer match these cameras.
      keys.Forget("depth");
      fs::remove_all(output / "depth");
    }
    // The results, last.
    WriteTriangleMesh(r.hull.mesh, output / "hull.ply");
    WriteHullVdb(r.hull, output / "hull.vdb");
    json azimuths = json::array(), confidence = json::array();
    for (double a : r.alignment.azimuths) azimuths.push_back(a * 180 / std::numbers::pi);
    for (float c : r.hull.confidence) confidence.push_back(std::round(c * 1000) / 1000);
    json landmarks = json::array();
    for (std::size_t i = 0; i < r.alignment.landmarks.size(); ++i) landmarks.push_back({{"dlib_index", r.alignment.landmark_ids[i]}, {"position", r.alignment.landmarks[i]}});
    WriteFileAtomically(output / "hull.json",
                        json{{"units", "metres, degrees"}, {"voxel_size", r.hull.voxel_size}, {"occupied_voxels", r.hull.num_occupied()},
                             {"camera_azimuths", azimuths},
                             {"confident_ranges", {r.alignment.confident_ranges[0] * 180 / std::numbers::pi, r.alignment.confident_ranges[1] * 180 / std::numbers::pi,
                                                   r.alignment.confident_ranges[2] * 180 / std::numbers::pi, r.alignment.confident_ranges[3] * 180 / std::numbers::pi}},
                             {"landmarks", landmarks}, {"vertex_confidence", confidence}}
                            .dump());
    WritePreview(r, output / "preview.png");
    WriteCamerasJson(r.alignment.cameras, output / "cameras.json");
    run["coverage_degrees"] = r.coverage_degrees;
    run["landmarks_used"] = r.alignment.landmarks.size();
    run["landmark_rms_m"] = r.alignment.landmark_rms;
    run["levelling_degrees"] = r.alignment.levelling_degrees;
    run["head_scale"] = r.alignment.model_to_head.scale;
    run["hull"] = {{"occupied_voxels", r.hull.num_occupied()}, {"vertices", r.hull.mesh.num_vertices()}, {"faces", r.hull.mesh.num_faces()}};
    run["stages"] = stages_json();
    run["warnings"] = r.warnings;
    double total = 0;
    for (const StageRecord& s : r.stages) total += s.seconds;
    run["seconds"] = total;
    WriteFileAtomically(output / "run.json", run.dump(1));
  } catch (const std::exception& e) {
    run["error"] = e.what();
    run["stages"] = stages_json();
    run["warnings"] = r.warnings;
    WriteFileAtomically(output / "run.json", run.dump(1));
    throw;
  }
  return r;
}

}  // namespace hair
