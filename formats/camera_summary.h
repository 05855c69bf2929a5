// Camera centres and azimuths of a cameras.json, in the canonical head frame (y up, face towards
// +z): the azimuth gamma of a camera is the angle of its centre about the vertical axis through
// the head centre, 0 in front of the face, positive towards +x (the paper, section A).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "formats/camera_geometry.h"
#include "formats/cameras.h"

namespace hair {

struct CameraSummary {
  std::size_t num_frames = 0;
  std::vector<std::array<double, 3>> centres;  // Metres, world frame.
  std::vector<double> azimuths;                // Radians, in (-pi, pi].
  double azimuth_min = 0, azimuth_max = 0;     // Radians.
  double distance_min = 0, distance_max = 0;   // Metres from the head centre.
};

/// @param head_centre  metres; the canonical head centre is (0, 1.72, 0).
CameraSummary SummarizeCameras(const CameraRig& rig, const std::array<double, 3>& head_centre);

std::string FormatCameraSummary(const CameraRig& rig, const CameraSummary& summary, bool json);

}  // namespace hair
