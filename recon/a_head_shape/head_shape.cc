#include "recon/a_head_shape/head_shape.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "base/json_file.h"
#include "formats/camera_geometry.h"
#include "formats/camera_summary.h"
#include "formats/image_files.h"
#include "formats/mesh.h"
#include "recon/stage_runner.h"
#include "scenes/render.h"
#include "synth/procedural_head.h"

namespace hair {
namespace fs = std::filesystem;
using json = nlohmann::json;

void HeadShapeOptions::Check() const {
  frames.Check();
  masks.Check();
  colmap.Check();
  alignment.Check();
  tracking.Check();
  hull.Check();
  depth.Check();
  if (min_frames < 3) throw ValueError("run: min_frames must be at least 3");
  if (!(feature_margin >= 0 && feature_margin <= 1)) throw ValueError("run: feature_margin must be in [0, 1] face heights");
  if (min_registered < 3) throw ValueError("run: min_registered must be at least 3");
  if (!(min_registered_fraction >= 0 && min_registered_fraction <= 1)) throw ValueError("run: min_registered_fraction must be in [0, 1]");
  if (!(min_coverage >= 0 && warn_coverage >= min_coverage && warn_coverage <= 360)) throw ValueError("run: bad coverage limits");
  if (!(min_hull_coverage >= 0 && min_hull_coverage <= 1)) throw ValueError("run: min_hull_coverage must be in [0, 1]");
  if (!(wide_retry_below >= 0 && wide_retry_below <= 1)) throw ValueError("run: wide_retry_below must be in [0, 1]");
  if (!(retry_filter_max_reproj_error >= 0.5 && retry_filter_max_reproj_error <= 20)) throw ValueError("run: retry_filter_max_reproj_error must be in [0.5, 20] pixels");
  if (!(retry_min_gain >= 0 && retry_min_gain <= 1)) throw ValueError("run: retry_min_gain must be in [0, 1]");
}

namespace {

std::string NumberedName(const char* stem, std::size_t i) { return NumberedPngName(stem, long(i)); }

// An image an earlier run wrote.
cv::Mat ReadImage(const fs::path& path, int flags) {
  try {
    return ReadImageFile(path, flags);
  } catch (const IoError& e) {
    throw IoError(std::string(e.what()) + " (written by an earlier run: delete the output folder to start again)");
  }
}

std::string FileChecksum(const fs::path& path) { return ChecksumHex(Checksum64(ReadFileBytes(path))); }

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
  return {{"video", t.video}, {"video_fps", t.video_fps}, {"video_frames", t.video_frames}, {"duration", t.duration},
          {"timestamps_from_video", t.timestamps_from_video}, {"sample_step", t.sample_step}, {"samples", t.samples},
          {"width", t.width}, {"height", t.height}, {"frames", frames}};
}

FrameTable FrameTableFromJson(const json& j) {
  FrameTable t;
  t.video = j.at("video").get<std::string>();
  t.video_fps = j.at("video_fps").get<double>();
  t.video_frames = j.at("video_frames").get<int>();
  t.width = j.at("width").get<int>(), t.height = j.at("height").get<int>();
  t.duration = j.value("duration", 0.0), t.timestamps_from_video = j.value("timestamps_from_video", false);
  t.sample_step = j.value("sample_step", 0.0), t.samples = j.value("samples", 0);
  for (const json& f : j.at("frames")) {
    FrameRecord r;
    r.index = f.at("index").get<int>(), r.time = f.at("time").get<double>(), r.sharpness = f.at("sharpness").get<double>();
    r.blurred = f.at("blurred").get<bool>(), r.file = f.at("file").get<std::string>();
    t.frames.push_back(r);
  }
  return t;
}


json OptionsJson(const HeadShapeOptions& o) {
  json j = {{"frames", {{"fps", o.frames.fps}, {"max_frames", o.frames.max_frames}, {"blur_fraction", o.frames.blur_fraction}, {"max_width", o.frames.max_width},
                      {"spread_by_motion", o.frames.spread_by_motion}, {"still_fraction", o.frames.still_fraction}}},
          {"faces", {{"landmark_model", o.faces.landmark_model}, {"min_score", o.faces.min_score}}},
          {"masks", {{"work_width", o.masks.work_width}, {"iterations", o.masks.iterations}, {"propagation_band", o.masks.propagation_band}, {"network", o.masks.network}, {"seed_without_face", o.masks.seed_without_face},
                     {"hair_network", o.masks.hair_network}, {"hair_network_checksum", NetworkChecksum(o.masks.hair_network)},
                     {"hair_input", o.masks.hair_input}, {"hair_class", o.masks.hair_class}, {"sure_hair", o.masks.sure_hair}}},
          {"colmap", {{"binary", o.colmap.binary}, {"max_features", o.colmap.max_features}, {"sequential_overlap", o.colmap.sequential_overlap},
                      {"max_image_size", o.colmap.max_image_size}, {"use_masks", o.colmap.use_masks}, {"peak_threshold", o.colmap.peak_threshold},
                      {"init_min_inliers", o.colmap.init_min_inliers}, {"init_min_tri_angle", o.colmap.init_min_tri_angle},
                      {"reproducible", o.colmap.reproducible}, {"random_seed", o.colmap.random_seed}, {"focal_length", o.colmap.focal_length},
                      {"focal_refit_trusted_fraction", o.colmap.focal_refit.trusted_fraction}}},
          {"alignment", {{"min_views", o.alignment.min_views}, {"min_ray_angle", o.alignment.min_ray_angle},
                         {"max_reprojection_error", o.alignment.max_reprojection_error}, {"min_landmarks", o.alignment.min_landmarks}, {"min_triangulation_frames", o.alignment.min_triangulation_frames}, {"far_side_yaw", o.alignment.far_side_yaw}, {"max_landmark_yaw", o.alignment.max_landmark_yaw},
                         {"level_with_camera_arc", o.alignment.level_with_camera_arc}, {"level_min_span", o.alignment.level_min_span},
                         {"level_max_tilt", o.alignment.level_max_tilt}, {"level_by_camera_axes", o.alignment.level_by_camera_axes}, {"few_faces", o.alignment.few_faces}, {"max_pnp_error", o.alignment.max_pnp_error}, {"isolated_face_gap", o.alignment.isolated_face_gap}, {"refine_by_reprojection", o.alignment.refine_by_reprojection}, {"max_aim_offset", o.alignment.max_aim_offset},
                         {"silhouette_head_top", o.alignment.silhouette_head_top}, {"min_cranium_on_person", o.alignment.min_cranium_on_person}}},
          {"tracking", {{"trusted_yaw", o.tracking.trusted_yaw}, {"min_facing", o.tracking.min_facing}, {"max_yaw", o.tracking.max_yaw}}},
          {"hull", {{"box_min", o.hull.box_min}, {"box_max", o.hull.box_max}, {"voxel_size", o.hull.voxel_size}, {"tolerance", o.hull.tolerance}, {"min_views", o.hull.min_views},
                    {"min_view_fraction", o.hull.min_view_fraction}, {"largest_piece", o.hull.largest_piece}}},
          {"depth", {{"enabled", o.depth_maps}, {"band", o.depth.band}, {"steps", o.depth.steps}, {"patch_radius", o.depth.patch_radius},
                     {"neighbours", o.depth.neighbours}, {"min_correlation", o.depth.min_correlation}, {"stride", o.depth.stride}}},
          {"feature_margin", o.feature_margin}, {"min_frames", o.min_frames}, {"min_registered", o.min_registered}, {"min_registered_fraction", o.min_registered_fraction},
          {"min_coverage", o.min_coverage}, {"warn_coverage", o.warn_coverage}};
  // Only when chosen, so that the stage keys of runs that leave the choice here stay as they were.
  if (o.min_hull_coverage != HeadShapeOptions().min_hull_coverage) j["min_hull_coverage"] = o.min_hull_coverage;
  if (o.colmap.filter_max_reproj_error > 0) j["colmap"]["filter_max_reproj_error"] = o.colmap.filter_max_reproj_error;
  j["colmap_retry"] = {{"filter_max_reproj_error", o.retry_filter_max_reproj_error}};
  if (o.wide_retry_below != HeadShapeOptions().wide_retry_below) j["wide_retry_below"] = o.wide_retry_below;
  const ColmapOptions wide = WideBaselineColmapOptions(o.colmap);
  j["colmap_wide"] = {{"wide_baseline_features", wide.wide_baseline_features}, {"peak_threshold", wide.peak_threshold},
                      {"abs_pose_min_inliers", wide.abs_pose_min_inliers}, {"abs_pose_min_inlier_ratio", wide.abs_pose_min_inlier_ratio},
                      {"loop_overlap", wide.loop_overlap}};
  if (o.alignment.source) j["alignment"]["source"] = HeadFrameSourceName(*o.alignment.source);
  if (!o.alignment.replace_loose_fit) j["alignment"]["replace_loose_fit"] = false;
  return j;
}

// A picture to look at: the middle frame with its mask outline and landmarks, and the hull seen
// from above the front with the estimated camera centres (blue to red along the video).
void WritePreview(const HeadShapeResult& r, const fs::path& path) {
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


// Stage A's results, written last (after every stage) so that a failed run presents none.
const std::vector<std::string> kHeadShapeResults{"cameras.json", "hull.ply", "hull.vdb", "hull.json", "preview.png", "faces_tracked.json"};

void WriteHeadShapeResults(const HeadShapeResult& r, const fs::path& output) {
  WriteTriangleMesh(r.hull.mesh, output / "hull.ply");
  WriteHullVdb(r.hull, output / "hull.vdb");
  json azimuths = json::array(), confidence = json::array();
  for (double a : r.alignment.azimuths) azimuths.push_back(a * 180 / std::numbers::pi);
  for (float c : r.hull.confidence) confidence.push_back(std::round(c * 1000) / 1000);
  json landmarks = json::array();
  for (std::size_t i = 0; i < r.alignment.landmarks.size(); ++i) landmarks.push_back({{"dlib_index", r.alignment.landmark_ids[i]}, {"position", r.alignment.landmarks[i]}});
  WriteJsonFile(output / "hull.json",
                json{{"units", "metres, degrees"}, {"voxel_size", r.hull.voxel_size}, {"occupied_voxels", r.hull.num_occupied()},
                     {"camera_azimuths", azimuths},
                     {"confident_ranges", {r.alignment.confident_ranges[0] * 180 / std::numbers::pi, r.alignment.confident_ranges[1] * 180 / std::numbers::pi,
                                           r.alignment.confident_ranges[2] * 180 / std::numbers::pi, r.alignment.confident_ranges[3] * 180 / std::numbers::pi}},
                     {"landmarks", landmarks}, {"vertex_confidence", confidence}});
  WritePreview(r, output / "preview.png");
  json tracked = json::array();
  for (std::size_t c = 0; c < r.tracked_faces.size(); ++c) {
    json entry = TrackedFaceJson(r.tracked_faces[c]);
    const CameraFrame& frame = r.alignment.cameras.frames[c];
    tracked.push_back({{"frame", frame.file}, {"index", frame.index}, {"face", entry}});
  }
  WriteJsonFile(output / "faces_tracked.json",
                json{{"format", "hair-toolkit tracked faces"},
                     {"about", "per registered frame (cameras.json's order): the face detected by dlib where its landmarks are trusted, else the "
                               "generic head's landmarks projected by the head frame; landmarks as x, y, visible"},
                     {"head_frame_source", HeadFrameSourceName(r.alignment.source)},
                     {"frames", tracked}},
                1);
  WriteCamerasJson(r.alignment.cameras, output / "cameras.json");
}

// Features on the head only: the person mask above the chin. Shoulders and body do not turn with
// the head, and in a fixed-camera video they would pull the solution to a still camera. Frames
// without a face take the chin line of the nearest frame with one.
std::vector<fs::path> WriteFeatureMasks(const HeadShapeResult& r, double feature_margin, const fs::path& folder) {
  fs::create_directories(folder);
  std::vector<fs::path> files;
  const std::size_t n = r.masks.size();
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t nearest = i;
    for (std::size_t d = 0; d < n && !r.faces[nearest]; ++d) {
      if (i >= d && r.faces[i - d]) nearest = i - d;
      else if (i + d < n && r.faces[i + d]) nearest = i + d;
    }
    cv::Mat feature_mask = r.masks[i].clone();
    if (r.faces[nearest]) {
      const cv::Rect& box = r.faces[nearest]->box;
      const int chin = std::clamp(box.y + box.height + box.height / 6, 0, feature_mask.rows);
      feature_mask.rowRange(chin, feature_mask.rows).setTo(0);
      // Optionally not at the silhouette: a feature on the occluding contour is no fixed point of
      // the head (it slides around the outline as the head turns); see HeadShapeOptions.
      const int margin = int(std::lround(feature_margin * box.height));
      if (margin > 0) cv::erode(feature_mask, feature_mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * margin + 1, 2 * margin + 1)));
    }
    files.push_back(folder / NumberedName("mask", i));
    WritePngAtomically(feature_mask, files.back());
  }
  return files;
}

// Part A's stages, each a Stage for the runner: what it computes, what it writes, how it loads.
// The checks between stages (enough frames, registrations and coverage) are the sequence's.
class HeadShapeStages {
 public:
  HeadShapeStages(const fs::path& video, const HeadShapeOptions& options, const StageRunner& runner, HeadShapeResult& r)
      : video_(video), options_(options), parameters_(OptionsJson(options)), output_(runner.folder()), progress_(runner.callbacks().progress), r_(r) {}

  const json& parameters() const { return parameters_; }
  // The person masks of the registered frames, in camera order.
  std::vector<cv::Mat> CameraMasks() const {
    std::vector<cv::Mat> masks;
    for (std::size_t c : r_.camera_frame) masks.push_back(r_.masks[c]);
    return masks;
  }
  std::size_t kept_frames() const { return kept_.size(); }

  // 1. The sharp frames of the video (video_frames.h).
  Stage SharpFrames() {
    return {"frames", {FileChecksum(video_), parameters_["frames"]}, {"frames", "frames.json"},
            [this] {
              r_.frame_table = ExtractFrames(video_, options_.frames, output_ / "frames", progress_);
              WriteJsonFile(output_ / "frames.json", FrameTableJson(r_.frame_table), 1);
              ReadKeptFrames();
            },
            [this] {
              r_.frame_table = FrameTableFromJson(ReadJsonFile(output_ / "frames.json"));
              ReadKeptFrames();
            }};
  }

  // 2. Faces with their 68 landmarks (face_landmarks.h) and person masks (person_mask.h).
  Stage FacesAndPersonMasks() {
    return {"masks", {parameters_["faces"], parameters_["masks"]}, {"masks", "faces.json"},
            [this] {
              r_.faces = DetectFaces(r_.images, options_.faces);
              r_.masks = ComputePersonMasks(r_.images, r_.faces, options_.masks, progress_);
              fs::create_directories(output_ / "masks");
              for (std::size_t i = 0; i < r_.masks.size(); ++i) WritePngAtomically(r_.masks[i], output_ / "masks" / NumberedName("mask", i));
              json faces = json::array();
              for (const auto& f : r_.faces) faces.push_back(FaceJson(f));
              WriteJsonFile(output_ / "faces.json", faces);
            },
            [this] {
              const json faces = ReadJsonFile(output_ / "faces.json");
              if (faces.size() != kept_.size()) throw FormatError((output_ / "faces.json").string() + ": one entry per kept frame expected");
              for (const json& f : faces) r_.faces.push_back(FaceFromJson(f));
              for (std::size_t i = 0; i < kept_.size(); ++i) r_.masks.push_back(ReadImage(output_ / "masks" / NumberedName("mask", i), cv::IMREAD_GRAYSCALE));
            }};
  }

  // 3. Camera poses by COLMAP from features on the head (colmap_sfm.h, feature_matching.h).
  Stage CamerasByColmap() { return ColmapStage("cameras", "colmap", options_.colmap, {parameters_["colmap"], parameters_["feature_margin"]}, true); }

  // 3a. COLMAP again from the features on, with features that survive wider baselines and the
  // loop closed: where too few frames were registered (HeadShapeOptions::wide_retry_below).
  Stage CamerasWideBaseline() {
    return ColmapStage("cameras, wide-baseline features", "colmap_wide", WideBaselineColmapOptions(options_.colmap),
                       {parameters_["colmap"], parameters_["feature_margin"], parameters_["colmap_wide"]}, false);
  }
  // Where the cameras in use came from (colmap/ or colmap_wide/): the stricter mapping reads its matches.
  void UseColmapFolder(const std::string& folder) { colmap_folder_ = folder; }

  // 3b. The mapper again on the same matches with a stricter filter (colmap_sfm.h): where the
  // first cameras do not explain the person's outline (HeadShapeOptions::min_hull_coverage).
  Stage CamerasRemapped() {
    const fs::path colmap = output_ / "colmap_strict";
    json key = {parameters_["colmap"], parameters_["feature_margin"], parameters_["colmap_retry"]};
    if (colmap_folder_ != "colmap") key.push_back(parameters_["colmap_wide"]);  // Mapped from the wide-baseline matches.
    return {"cameras, stricter", key, {"colmap_strict"},
            [this, colmap] {
              ColmapOptions strict = options_.colmap;
              strict.filter_max_reproj_error = options_.retry_filter_max_reproj_error;
              r_.sfm = RemapColmap(KeptNames(), output_ / colmap_folder_, strict, colmap);
              WriteJsonFile(colmap / "timings.json", json{{"mapping", r_.sfm.seconds_mapping}, {"version", r_.sfm.version}}, 1);
            },
            [this, colmap] {
              r_.sfm = ReadColmapTextModel(colmap / "model", KeptNames());
              const json timings = ReadJsonFile(colmap / "timings.json");
              r_.sfm.seconds_mapping = timings.value("mapping", 0.0), r_.sfm.version = timings.value("version", std::string());
            }};
  }

  // 4. The canonical head frame: the generic head's landmarks fitted to the triangulated ones (head_alignment.h).
  Stage HeadFrame(const std::string& name = "head frame") {
    return {name, parameters_["alignment"], {},
            [this] {
              r_.camera_frame.clear();  // Computed again after a retry of the cameras.
              for (const CameraFrame& f : r_.sfm.rig.frames) r_.camera_frame.push_back(std::size_t(f.index));
              std::vector<std::optional<FaceDetection>> camera_faces;
              for (std::size_t c : r_.camera_frame) camera_faces.push_back(r_.faces[c]);
              static const std::vector<Landmark> generic = BuildProceduralHead(ProceduralHeadOptions()).landmarks;
              const std::vector<cv::Mat> camera_masks = CameraMasks();
              std::vector<cv::Mat> camera_images;
              for (std::size_t c : r_.camera_frame) camera_images.push_back(r_.images[c]);
              HeadFrameEvidence evidence;
              evidence.sparse_points = &r_.sfm.points;
              evidence.masks = &camera_masks;
              evidence.images = &camera_images;
              r_.alignment = AlignToHead(r_.sfm.rig, camera_faces, generic, options_.alignment, evidence);
              // cameras.json: frame files, video frame numbers and times.
              for (CameraFrame& f : r_.alignment.cameras.frames) {
                const FrameRecord* record = kept_[std::size_t(f.index)];
                f.file = "frames/" + record->file;
                f.index = record->index;
                f.time = record->time;
              }
              r_.coverage_degrees = (r_.alignment.azimuth_max - r_.alignment.azimuth_min) * 180 / std::numbers::pi;
              // The face in every registered frame, by the head frame (face_tracking.h).
              // The isolated detections that the head frame left out are not trusted here either.
              r_.tracked_faces = TrackFaces(r_.alignment.cameras, DropIsolatedFaces(r_.sfm.rig, camera_faces, options_.alignment.isolated_face_gap),
                                            HeadShape(), options_.tracking);
            },
            kAlwaysCompute};
  }

  // 5. The visual hull of the person masks (visual_hull.h).
  Stage CarveHull(const std::string& name = "hull") {
    return {name, parameters_["hull"], {},
            [this] {
              r_.hull = CarveVisualHull(r_.alignment.cameras, CameraMasks(), options_.hull);
              MeshVisualHull(r_.hull, r_.alignment.confident_ranges);
            },
            kAlwaysCompute};
  }

  // 6. Depth maps behind the hull by photo-consistency (depth_maps.h). Keyed on the cameras
  // themselves too: depth is camera z, and the head frame's scale sets it.
  Stage DepthMaps() {
    const fs::path folder = output_ / "depth";
    return {"depth", {parameters_["depth"], CamerasToJson(r_.alignment.cameras)}, {"depth"},
            [this, folder] {
              std::vector<cv::Mat> camera_images;
              for (std::size_t c : r_.camera_frame) camera_images.push_back(r_.images[c]);
              r_.depths = ComputeDepthMaps(r_.alignment.cameras, camera_images, CameraMasks(), r_.hull.mesh, options_.depth, progress_);
              fs::create_directories(folder);
              for (std::size_t c = 0; c < r_.depths.size(); ++c) {
                const cv::Mat png = DepthToPng16(r_.depths[c]);
                WritePngAtomically(png, folder / NumberedName("depth", c));
                // What a rerun loads (0.1 mm steps), so that a resumed run gives the same hair as this one.
                r_.depths[c] = DepthFromPng16(png);
              }
            },
            [this, folder] {
              for (std::size_t c = 0; c < r_.camera_frame.size(); ++c)
                r_.depths.push_back(DepthFromPng16(ReadImage(folder / NumberedName("depth", c), cv::IMREAD_UNCHANGED)));
            }};
  }

 private:
  // COLMAP from the frames in `folder` with `colmap`; the feature masks written where
  // `write_feature_masks`, else those of the first run read.
  Stage ColmapStage(const std::string& name, const std::string& folder, const ColmapOptions& colmap, const json& key, bool write_feature_masks) {
    const fs::path work = output_ / folder;
    std::vector<std::string> outputs = {folder};
    if (write_feature_masks) outputs.push_back("feature_masks");
    return {name, key, outputs,
            [this, work, colmap, write_feature_masks] {
              std::vector<fs::path> image_files;
              for (const FrameRecord* f : kept_) image_files.push_back(output_ / "frames" / f->file);
              std::vector<fs::path> mask_files;
              if (write_feature_masks) {
                mask_files = WriteFeatureMasks(r_, options_.feature_margin, output_ / "feature_masks");
              } else {
                for (std::size_t i = 0; i < kept_.size(); ++i) mask_files.push_back(output_ / "feature_masks" / NumberedName("mask", i));
              }
              r_.sfm = RunColmap(image_files, mask_files, colmap, work, progress_);
              WriteJsonFile(work / "timings.json",
                            json{{"features", r_.sfm.seconds_features}, {"matching", r_.sfm.seconds_matching}, {"mapping", r_.sfm.seconds_mapping}, {"version", r_.sfm.version}}, 1);
            },
            [this, work] {
              r_.sfm = ReadColmapTextModel(work / "model", KeptNames());
              const json timings = ReadJsonFile(work / "timings.json");
              r_.sfm.seconds_features = timings.value("features", 0.0), r_.sfm.seconds_matching = timings.value("matching", 0.0);
              r_.sfm.seconds_mapping = timings.value("mapping", 0.0), r_.sfm.version = timings.value("version", std::string());
            }};
  }

  void ReadKeptFrames() {
    kept_ = r_.frame_table.Kept();
    for (const FrameRecord* f : kept_) r_.images.push_back(ReadImage(output_ / "frames" / f->file, cv::IMREAD_COLOR));
  }
  std::vector<std::string> KeptNames() const {
    std::vector<std::string> names;
    for (const FrameRecord* f : kept_) names.push_back(f->file);
    return names;
  }

  const fs::path& video_;
  const HeadShapeOptions& options_;
  const json parameters_;
  const fs::path output_;
  const ProgressCallback progress_;
  HeadShapeResult& r_;
  std::vector<const FrameRecord*> kept_;
  std::string colmap_folder_ = "colmap";
};

}  // namespace

HeadShapeResult RunRoughHeadShape(const fs::path& video, const HeadShapeOptions& options, StageRunner& runner) {
  options.Check();
  if (!fs::is_regular_file(video)) throw IoError(video.string() + ": no such video file");
  HeadShapeResult r;
  HeadShapeStages stages(video, options, runner, r);
  runner.Withdraw(kHeadShapeResults);
  runner.BeginSection("", stages.parameters());
  json& run = runner.Report();
  run["video"] = video.string();
  try {
    runner.Run(stages.SharpFrames());
    const std::size_t kept = stages.kept_frames();
    if (int(kept) < options.min_frames) {
      throw ValueError("run: only " + std::to_string(kept) + " sharp frames in " + video.string() + " (at least " + std::to_string(options.min_frames) +
                       " are needed); film a longer, steadier turn of the head");
    }
    runner.Run(stages.FacesAndPersonMasks());
    run["frames_with_face"] = std::count_if(r.faces.begin(), r.faces.end(), [](const auto& f) { return f.has_value(); });
    if (run["frames_with_face"] == 0) runner.Warn("no face was found in any frame: the person masks are cut from the middle frame's centre outwards");

    // The cameras and the head frame: checked, and reported, for the first cameras and for a retry.
    const auto too_few_registered = [&]() -> std::optional<std::string> {
      const int registered = int(r.sfm.rig.frames.size());
      if (registered >= options.min_registered && registered >= options.min_registered_fraction * double(kept)) return std::nullopt;
      return "COLMAP registered only " + std::to_string(registered) + " of " + std::to_string(kept) + " frames";
    };
    const auto span_of = [&] {
      char span[160];
      std::snprintf(span, sizeof span, "views span %.0f degrees (%.0f to %.0f)", r.coverage_degrees, r.alignment.azimuth_min * 180 / std::numbers::pi,
                    r.alignment.azimuth_max * 180 / std::numbers::pi);
      return std::string(span);
    };
    const auto report_cameras = [&](const std::string& folder) {
      r.registered = r.sfm.registered;
      const int registered = int(r.sfm.rig.frames.size());
      run["registered"] = registered;
      run["registered_ratio"] = double(registered) / double(kept);
      run["colmap"] = {{"points", r.sfm.num_points}, {"mean_reprojection_error_px", r.sfm.mean_reprojection_error},
                       {"seconds_features", r.sfm.seconds_features}, {"seconds_matching", r.sfm.seconds_matching}, {"seconds_mapping", r.sfm.seconds_mapping},
                       {"version", r.sfm.version}, {"folder", folder}};
      // The focal length's refit on the points that fit best (focal_refit.h), read back on a rerun too.
      if (const fs::path refit = runner.folder() / folder / "focal_refit.json"; fs::exists(refit)) run["colmap"]["focal_refit"] = ReadJsonFile(refit);
    };
    const auto report_head_frame = [&] {
      if (!r.alignment.warning.empty()) runner.Warn(r.alignment.warning);
      run["head_frame_source"] = HeadFrameSourceName(r.alignment.source);
      if (r.alignment.face_direction_from_landmarks) run["face_direction_from_landmarks"] = true;
      int detected = 0, projected = 0;
      for (const auto& face : r.tracked_faces) detected += face && face->source == FaceSource::kDetected, projected += face && face->source == FaceSource::kProjected;
      run["faces_tracked"] = {{"detected", detected}, {"projected", projected}, {"none", int(r.tracked_faces.size()) - detected - projected}};
      run["frames_with_landmarks_used"] = r.alignment.frames_with_landmarks;
      if (r.coverage_degrees < options.warn_coverage) runner.Warn(span_of() + ", less than 90: the unseen sides and back come from the database");
    };

    // A first mapping that made no model is retried too; if the retry makes none either, its error stands.
    std::exception_ptr first_failure;
    try {
      runner.Run(stages.CamerasByColmap());
      report_cameras("colmap");
    } catch (const StoppedError&) {
      throw;  // Asked to stop: no retry.
    } catch (const std::runtime_error&) {
      if (options.wide_retry_below <= 0) throw;
      first_failure = std::current_exception();
    }
    // Frames too far apart for neighbours alone to chain them: COLMAP again from the features on.
    const int first_registered = first_failure ? 0 : int(r.sfm.rig.frames.size());
    std::string colmap_folder = "colmap";
    if (first_failure || (options.wide_retry_below > 0 && (first_registered < options.wide_retry_below * double(kept) || options.wide_retry_below >= 1))) {
      const ColmapResult first = r.sfm;
      std::string outcome;
      try {
        runner.Run(stages.CamerasWideBaseline());
      } catch (const StoppedError&) {
        throw;
      } catch (const std::runtime_error& e) {  // No model, a failed step: the first cameras stand.
        if (first_failure) std::rethrow_exception(first_failure);
        outcome = e.what();  // The first cameras are put back below.
      }
      const int retried = outcome.empty() ? int(r.sfm.rig.frames.size()) : -1;
      const bool better = retried > first_registered;
      std::string warning = first_failure ? "COLMAP made no model of the " + std::to_string(kept) + " frames"
                                          : "COLMAP registered " + std::to_string(first_registered) + " of " + std::to_string(kept) + " frames";
      warning += "; again with wide-baseline features and the loop closed: ";
      warning += retried >= 0 ? std::to_string(retried) + " registered, " + (better ? "these cameras kept" : "the first cameras kept")
                              : "nothing (" + outcome + "), the first cameras kept";
      runner.Warn(warning);
      run["colmap_wide_retry"] = {{"registered_before", first_registered}, {"registered_after", retried}, {"kept", better}};
      if (first_failure) run["colmap_wide_retry"]["first_mapping_failed"] = true;
      if (better) {
        colmap_folder = "colmap_wide";
        stages.UseColmapFolder(colmap_folder);
        report_cameras(colmap_folder);
      } else {
        r.sfm = first;
      }
    }
    if (const auto few = too_few_registered()) {
      throw ValueError("run: " + *few + "; the person needs texture and the video a slow, steady turn (see " + (runner.folder() / colmap_folder / "mapping.log").string() + ")");
    }
    runner.Run(stages.HeadFrame());
    if (r.coverage_degrees < options.min_coverage) {
      report_head_frame();
      throw ValueError("run: " + span_of() + "; turn the head further (at least " + std::to_string(int(options.min_coverage)) + " degrees, 90 or more for the best result)");
    }
    runner.Run(stages.CarveHull());

    // Cameras that do not explain the person's outline carve the hull thin and put the
    // triangulated head off the masks: the mapper again on the same matches, with a stricter
    // filter, and the cameras whose hull covers more kept.
    if (options.min_hull_coverage > 0) {
      const double coverage = HullSilhouetteCoverage(r.alignment.cameras, stages.CameraMasks(), r.hull.mesh);
      run["hull_silhouette_coverage"] = coverage;
      const bool head_frame_doubted = r.alignment.replaced_cranium_on_person >= 0 || options.min_hull_coverage >= 1;
      if (coverage < options.min_hull_coverage && head_frame_doubted) {
        HeadShapeResult first = r;
        std::string outcome;
        double retried = -1;
        try {
          runner.Run(stages.CamerasRemapped());
          if (const auto few = too_few_registered()) {
            outcome = *few;
          } else {
            runner.Run(stages.HeadFrame("head frame, stricter cameras"));
            if (r.coverage_degrees < options.min_coverage) {
              outcome = span_of();
            } else {
              runner.Run(stages.CarveHull("hull, stricter cameras"));
              retried = HullSilhouetteCoverage(r.alignment.cameras, stages.CameraMasks(), r.hull.mesh);
            }
          }
        } catch (const std::runtime_error& e) {  // No model, a failed step: the first cameras stand.
          outcome = e.what();
        }
        const bool better = retried >= coverage + options.retry_min_gain;
        char text[400];
        std::snprintf(text, sizeof text,
                      "the hull's silhouettes covered %.1f%% of the person masks (below %.0f%%: the cameras may not explain the outline); "
                      "COLMAP's mapper again with a %.1f px filter",
                      100 * coverage, 100 * options.min_hull_coverage, options.retry_filter_max_reproj_error);
        std::string warning = text;
        if (retried >= 0) {
          std::snprintf(text, sizeof text, ": %d frames registered, %.1f%% covered, %s", int(r.sfm.rig.frames.size()), 100 * retried,
                        better ? "these cameras kept" : "the first cameras kept");
          warning += text;
        } else {
          warning += " gave nothing better (" + outcome + "): the first cameras kept";
        }
        runner.Warn(warning);
        run["colmap_retry"] = {{"coverage_before", coverage}, {"coverage_after", retried}, {"kept", better}, {"min_gain", options.retry_min_gain},
                              {"filter_max_reproj_error_px", options.retry_filter_max_reproj_error}};
        if (better) {
          run["hull_silhouette_coverage"] = retried;
          report_cameras("colmap_strict");
        } else {
          r = std::move(first);
        }
      }
    }
    report_head_frame();
    if (options.depth_maps) runner.Run(stages.DepthMaps());

    // The results, last.
    WriteHeadShapeResults(r, runner.folder());
    run["coverage_degrees"] = r.coverage_degrees;
    run["landmarks_used"] = r.alignment.landmarks.size();
    run["landmark_rms_m"] = r.alignment.landmark_rms;
    if (r.alignment.replaced_landmark_rms > 0) run["replaced_landmark_rms_m"] = r.alignment.replaced_landmark_rms;
    if (r.alignment.source == HeadFrameSource::kReprojected) run["reprojection_rms_px"] = r.alignment.reprojection_rms;
    run["isolated_faces_dropped"] = r.alignment.isolated_faces_dropped;
    if (r.alignment.cranium_on_person >= 0) run["cranium_on_person_masks"] = r.alignment.cranium_on_person;
    if (r.alignment.replaced_cranium_on_person >= 0) run["replaced_cranium_on_person_masks"] = r.alignment.replaced_cranium_on_person;
    run["levelling_degrees"] = r.alignment.levelling_degrees;
    run["head_scale"] = r.alignment.model_to_head.scale;
    run["hull"] = {{"occupied_voxels", r.hull.num_occupied()}, {"vertices", r.hull.mesh.num_vertices()}, {"faces", r.hull.mesh.num_faces()}};
    runner.WriteReport();
  } catch (const std::exception& e) {
    runner.WriteFailure(e.what());
    throw;
  }
  return r;
}

}  // namespace hair
