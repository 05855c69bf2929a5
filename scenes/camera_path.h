// Camera paths for rendered scenes (issue 6): the views a video of a head gives, in the head frame
// (metres, y up, the face looking along +z), as a cameras.json rig (OpenCV convention).
//   interview: a fixed camera and a head that turns through a yaw range with a little nodding,
//              rendered as the equivalent camera motion around a still head;
//   selfie:    a phone at arm's length swept in an arc in front of the face, with hand shake and
//              a distance that varies;
//   turntable: a full circle at a fixed distance (previews).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "formats/camera_geometry.h"
#include "formats/cameras.h"

namespace hair {

enum class CameraPathKind { kInterview, kSelfie, kTurntable };

/// "interview", "selfie" or "turntable"; throws ValueError naming the choices otherwise.
CameraPathKind CameraPathKindFromName(const std::string& name);
const char* CameraPathKindName(CameraPathKind kind);

struct CameraPathOptions {
  CameraPathKind kind = CameraPathKind::kSelfie;
  int frames = 80;
  int width = 640, height = 480;    // Pixels.
  double vertical_fov = 40;         // Degrees.
  /// Azimuths swept, degrees (0: in front of the face, positive towards +x). Interview and
  /// selfie; the turntable goes round.
  double azimuth_min = -75, azimuth_max = 75;
  /// Degrees. Interview: the nodding's amplitude; selfie and turntable: the camera's elevation
  /// above the head centre (phones are held a little high).
  double pitch = 5;
  /// Distance from the head centre, metres; a selfie varies it by `distance_jitter` either way.
  double distance = 0.6, distance_jitter = 0.08;
  /// Selfie hand shake: standard deviation of the aim's wobble, degrees.
  double shake = 1.0;
  /// Where the camera looks: the head centre, metres.
  std::array<double, 3> target{0.0, 1.72, 0.0};
  double fps = 10;  // Frame times in cameras.json.
  std::uint64_t seed = 1;

  void Check() const;
};

/// One camera per frame, looking at the target. Frame files are named frame-00000.png and so on.
CameraRig MakeCameraPath(const CameraPathOptions& options);


}  // namespace hair
