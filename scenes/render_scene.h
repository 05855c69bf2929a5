// A rendered scene with its truth (issue 6), written to a folder (layout in formats/README.md,
// "Rendered scenes"):
//   frames/frame-NNNNN.png        the video's frames (8-bit sRGB)
//   video.mp4                     the same frames as H.264 (OpenCV's FFmpeg writer)
//   cameras.json                  the true cameras (the formats schema)
//   truth/hair-NNNNN.png          hair mask (255 hair)
//   truth/person-NNNNN.png        person mask (head and hair)
//   truth/depth-NNNNN.png         uint16 depth in units of 0.1 mm (0: nothing)
//   truth/orientation-NNNNN.png   uint16 hair direction in the image: 0 off the hair, else
//                                 1 + round(theta / pi * 65534), theta in [0, pi), x right, y down
//   truth/strands.hair, truth/head.ply   the true hair and head, in the cameras' world frame
//   scene.json                    what was rendered, with which options, and how long it took
// The folder is written under `OUTPUT.partial` and renamed when complete; a rerun with the same
// options resumes there, keeping the frames already written.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "base/progress.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "scenes/camera_path.h"
#include "scenes/render.h"

namespace hair {

struct SceneOptions {
  CameraPathOptions path;
  /// Cameras read from a cameras.json, instead of `path`'s (its frame files are renamed).
  std::optional<CameraRig> cameras;
  RenderOptions render;
  /// Motion blur: each frame averages `blur_samples` views over the shutter time, a fraction of
  /// the interval to the next frame (a 1/60 s shutter at 10 frames a second is 1/6); 1: none.
  int blur_samples = 3;
  double shutter = 1.0 / 6.0;
  /// Exposure varies from frame to frame by up to this fraction either way (auto exposure).
  double exposure_jitter = 0.06;
  /// Sensor noise, 8-bit levels (standard deviation).
  double noise = 2.0;
  bool write_video = true;
  /// The video's frame size, pixels (0: the rendered size): frames are scaled up to it (bicubic),
  /// as a 4K phone clip of a scene rendered smaller; frames/ and the truth stay at the rendered
  /// size, so a run scored against them works at that size (`hairrecon run --max-width`).
  int video_width = 0, video_height = 0;
  /// After the last frame the video holds it for this long, seconds: a clip that goes on after
  /// the head has been filmed (issue 21's long clips; truth only for the rendered frames).
  double still_seconds = 0;

  void Check() const;
};

struct SceneReport {
  int frames = 0, frames_kept = 0;  // Rendered now, and kept from an interrupted run.
  double seconds_per_frame = 0;     // Rendering only (mean over the frames rendered now).
  std::string video_codec;          // "h264", or empty without a video.
};

/// Renders the scene into `output` (which must not exist yet, or be a previous scene folder:
/// it is replaced). Throws IoError / ValueError. Progress: frames done / total.
SceneReport RenderScene(const HairModel& hair, const TriangleMesh& head, const SceneOptions& options, const std::filesystem::path& output,
                        const ProgressCallback& progress = {});

/// preview.png in a rendered turntable scene of at least 24 frames: frames 0, 3, ..., 21 in two
/// rows of four, for a look at a model without a video player. Throws IoError / FormatError.
void WriteTurntableSheet(const std::filesystem::path& scene);

}  // namespace hair
