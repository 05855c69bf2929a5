#include "benchmarks/measures/scene_frames.h"

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/json_file.h"

namespace hair {

SceneFrames::SceneFrames(const std::filesystem::path& scene) {
  const nlohmann::json json = ReadJsonFile(scene / "scene.json");
  try {
    rendered_ = json.at("frames").get<int>();
    video_ = json.value("video_frames", rendered_);
  } catch (const nlohmann::json::exception& e) {
    throw FormatError((scene / "scene.json").string() + ": expected the numbers \"frames\" and \"video_frames\" (" + e.what() + ")");
  }
  if (rendered_ < 1 || video_ < 0) throw FormatError((scene / "scene.json").string() + ": \"frames\" must be at least 1 and \"video_frames\" not negative");
}

int SceneFrames::TruthOf(int video_frame) const { return video_frame >= rendered_ && video_frame < video_ ? rendered_ - 1 : video_frame; }

CameraRig SceneFrames::RunCameras(const std::filesystem::path& run) const {
  CameraRig rig = ReadCamerasJson(run / "cameras.json");
  for (CameraFrame& f : rig.frames) f.index = TruthOf(f.index);
  return rig;
}

}  // namespace hair
