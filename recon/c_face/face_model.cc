#include "recon/c_face/face_model.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/json_file.h"
#include "base/timer.h"
#include "base/file_io.h"
#include "recon/stage_runner.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::vector<std::string> kFaceModelResults{"head.obj", "head.mtl", "head_texture.png", "head.ply", "landmarks.json", "scalp_roots.ply"};

void FaceModelOptions::Check() const {
  if (!(min_face_turn >= 0 && min_face_turn <= 180)) throw ValueError("face model: min_face_turn must be in [0, 180] degrees");
  if (!(yaw_search_degrees >= 0 && yaw_search_degrees <= 90)) throw ValueError("face model: yaw_search_degrees must be in [0, 90]");
  if (!(yaw_search_step_degrees > 0 && yaw_search_step_degrees <= 90)) throw ValueError("face model: yaw_search_step_degrees must be in (0, 90]");
  fit.Check();
  texture.Check();
}

json FaceModelOptions::ToJson() const {
  return {{"enabled", enabled}, {"refine_head_frame", refine_head_frame}, {"fit_reprojected_frame", fit_reprojected_frame},
          {"fit_silhouette_frame", fit_silhouette_frame}, {"min_face_turn", min_face_turn}, {"yaw_search_degrees", yaw_search_degrees},
          {"yaw_search_step_degrees", yaw_search_step_degrees}, {"keep_levelled_up", keep_levelled_up}, {"fit", fit.ToJson()},
          {"texture", texture.ToJson()}};
}

HeadFitOptions HeadFitOptionsFor(const FaceModelOptions& options, const HeadAlignment& alignment) {
  HeadFitOptions fit = options.fit;
  if (options.keep_levelled_up && alignment.levelling_degrees > 0) fit.skin.refit_tilt = false;
  return fit;
}

FaceModelResult RunFaceModel(const HeadShapeResult& head, const Strands2dResult& strands_2d, const FaceModelOptions& options, StageRunner& runner) {
  options.Check();
  FaceModelResult r;
  if (!options.enabled) return r;
  const fs::path& output = runner.folder();
  json& report = runner.Report();
  const HeadAlignment& alignment = head.alignment;
  // The person masks per camera (they are per kept frame), for the skin fit and the texture.
  const CameraRig& rig = alignment.cameras;
  std::vector<cv::Mat> person(rig.frames.size());
  for (std::size_t c = 0; c < person.size(); ++c) {
    const cv::Mat& mask = head.masks[head.camera_frame[c]];
    const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[c]);
    if (!mask.empty() && mask.cols == k.width && mask.rows == k.height && mask.type() == CV_8U) person[c] = mask;
  }
  // A fit read back from head_fit.json is built again (about 1 s; the fit itself takes 3 to 8 s),
  // unless the non-rigid displacement is on, which the file does not hold.
  const fs::path fit_file = output / "head_fit.json";
  const auto report_fit = [&](const HeadFit& f) {
    json j = HeadFitToJson(f);
    j.erase("format");
    report["head_fit"] = j;
  };
  std::function<void()> load_fit;
  if (!options.fit.skin.non_rigid)
    load_fit = [&] {
      r.fit = HeadFitFromJson(ReadJsonFile(fit_file), fit_file.string());
      const Stopwatch clock;
      BuildFittedHead(*r.fit, options.fit);
      r.fit->seconds_build = clock.Seconds();
      report_fit(*r.fit);
    };
  // The landmarks the fit starts from: stage A's triangulated ones; or, where stage A's frame is
  // the generic head fitted to a few frames' landmarks by reprojection, the generic head's own
  // where that fit put them (the head frame's origin): they say nothing of the face's shape, and
  // hold the pose about where it was while the skin refits it.
  std::vector<int> ids = alignment.landmark_ids;
  std::vector<std::array<double, 3>> start_landmarks = alignment.landmarks;
  // Without a face at all, stage A took the face to look where skin was seen, by its colour,
  // and light hair passes for skin; the hair network tells them apart, so the direction is found
  // again from skin it does not call hair. Both are rough (profile-3 of the profile set: 2 and 9
  // degrees off), so only a disagreement of more than `min_face_turn` counts, as one of them gone
  // wrong: then the network's direction stands (when no direction 45 degrees from it scores
  // close), and the generic head turned to it starts the fit (the back of the profile set: stage
  // A 103 degrees off, the network 2).
  double turn = 0;  // Radians about the head frame's vertical through the head centre.
  // A silhouette frame turned to loosely fitting landmarks (head_alignment.h, replace_loose_fit)
  // has the face's direction from them, surer than skin's (wear-2 of the wear set: 7 degrees off,
  // skin without hair 54), and is held as a few frames' fit is.
  bool start_from_generic = (alignment.source == HeadFrameSource::kReprojected || alignment.face_direction_from_landmarks) && options.fit_reprojected_frame;
  if (start_landmarks.empty() && alignment.source == HeadFrameSource::kSilhouette && !alignment.face_direction_from_landmarks && options.fit_silhouette_frame &&
      strands_2d.hair.size() == rig.frames.size()) {
    std::vector<cv::Mat> images(rig.frames.size());
    for (std::size_t c = 0; c < images.size(); ++c) images[c] = head.images[head.camera_frame[c]];
    const FaceDirection direction = FaceDirectionFromSkin(rig, person, images, strands_2d.hair);
    report["face_direction"] = {{"azimuth_deg", direction.azimuth * 180 / std::numbers::pi}, {"from_skin", direction.from_skin}, {"clear", direction.clear}};
    if ((!direction.from_skin || direction.clear) && std::abs(direction.azimuth) > options.min_face_turn * std::numbers::pi / 180) {
      turn = direction.azimuth;
      start_from_generic = true;
      char note[240];
      std::snprintf(note, sizeof note, "the hair network's masks put the face %.0f degrees from where stage A took it to look (%s); the head is turned to it",
                    turn * 180 / std::numbers::pi, direction.from_skin ? "towards the skin it does not call hair" : "away from every camera: it sees no skin");
      runner.Warn(note);
    }
  }
  if (start_landmarks.empty() && start_from_generic) {
    static const std::vector<Landmark> generic = ProceduralHeadLandmarks(ProceduralHeadOptions().shape);
    for (const Landmark& l : generic) {
      if (l.dlib_index < 17 || l.dlib_index > 67) continue;  // The inner points, as stage A's fits use.
      ids.push_back(l.dlib_index);
      start_landmarks.push_back({l.position[0], l.position[1], l.position[2]});
    }
  }
  // The fit keeps the landmarks' rotation until the skin refits it, so a turned face is fitted in
  // a frame turned with it (the face there at +z) and moved back (FitHeadTurned). A face's
  // direction from a few frames or none is searched for (FitHeadOverTurns).
  const bool search_yaw = start_from_generic && options.yaw_search_degrees > 0 && !head.depths.empty() && options.fit.skin.enabled;
  const HeadFitOptions fit_options = HeadFitOptionsFor(options, alignment);
  json fit_inputs = {fit_options.ToJson(), ids, start_landmarks, turn};
  if (search_yaw) fit_inputs.push_back({{"yaw_search_deg", options.yaw_search_degrees}, {"step_deg", options.yaw_search_step_degrees}});
  runner.Run({"head fit", fit_inputs, {"head_fit.json"}, [&] {
                const SkinObservations skin{&rig, &head.depths, &strands_2d.hair, &person, &head.hull.mesh};
                try {
                  if (search_yaw) {
                    constexpr double kRadiansPerDegree = std::numbers::pi / 180;
                    TurnedHeadFit searched = FitHeadOverTurns(ids, start_landmarks, fit_options, skin, turn, options.yaw_search_degrees * kRadiansPerDegree,
                                                              options.yaw_search_step_degrees * kRadiansPerDegree);
                    json tried = json::array();
                    for (const auto& [by, score] : searched.tried) tried.push_back({{"turn_deg", by / kRadiansPerDegree}, {"score_m", score}});
                    report["yaw_search"] = {{"skin_points", searched.skin_points}, {"tried", tried}, {"chosen_turn_deg", searched.turn / kRadiansPerDegree},
                                           {"best_at_range_end", searched.best_at_range_end}};
                    if (searched.turn != turn) {
                      char note[200];
                      std::snprintf(note, sizeof note, "the head fitted the skin best turned %.1f degrees from where stage A took the face to look",
                                    (searched.turn - turn) / kRadiansPerDegree);
                      runner.Warn(note);
                    }
                    r.fit = std::move(searched.fit);
                  } else {
                    r.fit = FitHeadTurned(ids, start_landmarks, fit_options, head.depths.empty() ? nullptr : &skin, turn);
                  }
                } catch (const ValueError& e) {
                  runner.Warn(std::string(e.what()) + ": the generic head stands in for the person's");
                  return;
                }
                report_fit(*r.fit);
                WriteJsonFile(fit_file, HeadFitToJson(*r.fit), 1);
              }, load_fit});
  if (!r.fit) return r;
  runner.Run({"head texture", options.texture.ToJson(), {}, [&] {
                std::vector<cv::Mat> images(rig.frames.size());
                for (std::size_t c = 0; c < images.size(); ++c) images[c] = head.images[head.camera_frame[c]];
                const std::array<double, 3> centre = r.fit->pose.Apply(kHeadCentre);
                r.texture = TextureHead(r.fit->mesh, centre, rig, images, strands_2d.hair, head.depths, person, options.texture);
                report["head_texture"] = {{"frames", r.texture->frames_used}, {"seen_fraction", r.texture->seen_fraction},
                                          {"skin_linear_rgb", r.texture->skin_linear_rgb}, {"seconds", r.texture->seconds}};
                if (r.texture->seen_fraction == 0) runner.Warn("no frame sees the head's skin: its texture is a flat skin colour");
              }, kAlwaysCompute});
  // The results, last.
  const HeadFit& f = *r.fit;
  WriteTexturedHead(f.mesh, *r.texture, output);
  json landmarks = json::array();
  for (const Landmark& l : f.landmarks) landmarks.push_back({{"dlib_index", l.dlib_index}, {"position", l.position}});
  json triangulated = json::array();
  for (std::size_t i = 0; i < alignment.landmarks.size(); ++i)
    triangulated.push_back({{"dlib_index", alignment.landmark_ids[i]}, {"position", alignment.landmarks[i]}});
  WriteJsonFile(output / "landmarks.json", {{"frame", "head frame, metres"}, {"fitted", landmarks}, {"triangulated", triangulated}}, 1);
  // The scalp roots as a PLY point cloud with normals (x y z nx ny nz, binary little-endian).
  std::string ply = "ply\nformat binary_little_endian 1.0\ncomment hair-toolkit scalp roots of the fitted head (head frame, metres)\nelement vertex " +
                    std::to_string(f.roots.size() / 3) + "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n";
  for (std::size_t i = 0; i + 2 < f.roots.size(); i += 3) {
    ply.append(reinterpret_cast<const char*>(&f.roots[i]), 12);
    ply.append(reinterpret_cast<const char*>(&f.root_normals[i]), 12);
  }
  WriteFileAtomically(output / "scalp_roots.ply", ply);
  return r;
}

}  // namespace hair
