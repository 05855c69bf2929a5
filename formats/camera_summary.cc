#include "formats/camera_summary.h"

#include "formats/camera_geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <nlohmann/json.hpp>

namespace hair {

CameraSummary SummarizeCameras(const CameraRig& rig, const std::array<double, 3>& head_centre) {
  CameraSummary summary;
  summary.num_frames = rig.frames.size();
  for (const CameraFrame& frame : rig.frames) {
    const auto c = CameraCentre(frame);
    summary.centres.push_back(c);
    const double dx = c[0] - head_centre[0], dy = c[1] - head_centre[1], dz = c[2] - head_centre[2];
    summary.azimuths.push_back(std::atan2(dx, dz));
    const double distance = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (summary.centres.size() == 1) summary.distance_min = summary.distance_max = distance;
    summary.distance_min = std::min(summary.distance_min, distance);
    summary.distance_max = std::max(summary.distance_max, distance);
  }
  if (!summary.azimuths.empty()) {
    const auto [lo, hi] = std::minmax_element(summary.azimuths.begin(), summary.azimuths.end());
    summary.azimuth_min = *lo;
    summary.azimuth_max = *hi;
  }
  return summary;
}

std::string FormatCameraSummary(const CameraRig& rig, const CameraSummary& summary, bool json) {
  constexpr double kDegrees = 180.0 / std::numbers::pi;
  if (json) {
    nlohmann::json out{{"frames", summary.num_frames},
                       {"width", rig.intrinsics.width},
                       {"height", rig.intrinsics.height},
                       {"fx", rig.intrinsics.fx},
                       {"fy", rig.intrinsics.fy},
                       {"azimuth_deg", {{"min", summary.azimuth_min * kDegrees}, {"max", summary.azimuth_max * kDegrees}}},
                       {"distance_m", {{"min", summary.distance_min}, {"max", summary.distance_max}}}};
    return out.dump(2) + "\n";
  }
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer),
                "frames        %zu\nimage         %d x %d, fx %.6g fy %.6g, cx %.6g cy %.6g\n"
                "azimuth       %.1f .. %.1f degrees (span %.1f)\ndistance      %.4g .. %.4g m from the head centre\n",
                summary.num_frames, rig.intrinsics.width, rig.intrinsics.height, rig.intrinsics.fx, rig.intrinsics.fy,
                rig.intrinsics.cx, rig.intrinsics.cy, summary.azimuth_min * kDegrees, summary.azimuth_max * kDegrees,
                (summary.azimuth_max - summary.azimuth_min) * kDegrees, summary.distance_min, summary.distance_max);
  return buffer;
}

}  // namespace hair
