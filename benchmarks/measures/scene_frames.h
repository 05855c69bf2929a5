// Which rendered frame is the truth of a run's frame. A run names its frames by their number in
// the video; a scene's truth has one file per rendered frame, and a video that goes on after them
// holding the last (render-set phone's long clip: scene.json `video_frames` above `frames`) shows
// that frame, so its truth is the last rendered frame's.
#pragma once

#include <filesystem>

#include "formats/cameras.h"

namespace hair {

class SceneFrames {
 public:
  /// Reads `scene`/scene.json (a scene without `video_frames` holds no frame past its last).
  /// Throws IoError or FormatError.
  explicit SceneFrames(const std::filesystem::path& scene);

  /// The rendered frame a video frame shows: itself, or the last rendered frame for a frame of the
  /// still end. A frame past the video is returned as it is (the measures then say it is not in
  /// the scene).
  int TruthOf(int video_frame) const;

  /// `run`/cameras.json with each frame's index replaced by TruthOf(index).
  CameraRig RunCameras(const std::filesystem::path& run) const;

  int rendered() const { return rendered_; }

 private:
  int rendered_ = 0, video_ = 0;
};

}  // namespace hair
