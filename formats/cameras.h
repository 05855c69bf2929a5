// cameras.json: intrinsics and per-frame world-to-camera poses, OpenCV convention (x right,
// y down, z forward; the centre of the top-left pixel is (0, 0)). The renderer's ground truth and
// the reconstruction's estimates share this schema, so any result can be scored against any
// truth by frame index. Schema in formats/README.md.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace hair {

struct CameraIntrinsics {
  int width = 0, height = 0;          // Pixels.
  double fx = 0, fy = 0;              // Focal lengths, pixels.
  double cx = 0, cy = 0;              // Principal point, pixels.
};

struct CameraFrame {
  std::string file;                   // Image file, relative to the cameras.json folder.
  int index = 0;                      // 0-based frame number in the source video at its native rate.
  double time = 0;                    // Seconds from the start of the video.
  std::array<double, 16> world_to_camera{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // Row-major 4x4.
  std::optional<CameraIntrinsics> intrinsics;  // Overrides the rig's when present.
};

struct CameraRig {
  CameraIntrinsics intrinsics;
  std::vector<CameraFrame> frames;

  const CameraIntrinsics& IntrinsicsOf(const CameraFrame& frame) const {
    return frame.intrinsics ? *frame.intrinsics : intrinsics;
  }
  /// Projects world point `p` (metres) with frame f: pixel (u, v) and depth z (metres).
  std::array<double, 3> Project(std::size_t f, const std::array<double, 3>& p) const;
};

/// Parses cameras.json text; throws FormatError naming `source_name` and the field.
CameraRig ParseCamerasJson(std::string_view text, const std::string& source_name);
CameraRig ReadCamerasJson(const std::filesystem::path& path);

std::string CamerasToJson(const CameraRig& rig);
void WriteCamerasJson(const CameraRig& rig, const std::filesystem::path& path);

}  // namespace hair
