#include "recon/c_face/face_model.h"

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/json_file.h"
#include "base/file_io.h"
#include "recon/stage_runner.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::vector<std::string> kFaceModelResults{"head.obj", "head.mtl", "head_texture.png", "head.ply", "landmarks.json", "scalp_roots.ply"};

void FaceModelOptions::Check() const {
  fit.Check();
  texture.Check();
}

json FaceModelOptions::ToJson() const { return {{"enabled", enabled}, {"fit", fit.ToJson()}, {"texture", texture.ToJson()}}; }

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
  runner.Run({"head fit", options.fit.ToJson(), {}, [&] {
                SkinObservations skin;
                skin.rig = &rig;
                skin.depths = &head.depths;
                skin.hair = &strands_2d.hair;
                skin.person = &person;
                skin.hull = &head.hull.mesh;
                try {
                  r.fit = FitHead(alignment.landmark_ids, alignment.landmarks, options.fit, head.depths.empty() ? nullptr : &skin);
                } catch (const ValueError& e) {
                  runner.Warn(std::string(e.what()) + ": the generic head stands in for the person's");
                  return;
                }
                const HeadFit& f = *r.fit;
                report["head_fit"] = {{"landmarks", f.landmarks_used},
                                      {"rms_m", {{"generic", f.rms_generic}, {"fitted", f.rms_fitted}}},
                                      {"shape", {{"width", f.shape.width}, {"height", f.shape.height}, {"depth", f.shape.depth}, {"forehead", f.shape.forehead},
                                                 {"jaw", f.shape.jaw}, {"chin", f.shape.chin}, {"neck", f.shape.neck}}},
                                      {"scale", f.pose.scale},
                                      {"skin", {{"points", f.skin_points},
                                                {"rms_m", {{"landmark_fit", f.skin_rms_landmark_fit}, {"refitted", f.skin_rms_refitted}, {"displaced", f.skin_rms_displaced}}},
                                                {"signed_mean_m", f.skin_signed_mean},
                                                {"displacement_m", {{"rms", f.displacement_rms}, {"max", f.displacement_max}}}}},
                                      {"iterations", f.iterations},
                                      {"seconds", {{"fit", f.seconds_fit}, {"build", f.seconds_build}}}};
              }, kAlwaysCompute});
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
