#include "scenes/camera_path.h"

#include <cmath>
#include <cstdio>

#include "base/errors.h"
#include "formats/camera_geometry.h"
#include "formats/example_model.h"

namespace hair {
namespace {

double Radians(double degrees) { return degrees * M_PI / 180.0; }

// A point on the sphere of `distance` around `target` at azimuth and elevation (degrees).
Vec3 Orbit(const Vec3& target, double distance, double azimuth, double elevation) {
  const double a = Radians(azimuth), e = Radians(elevation);
  return {target[0] + distance * std::cos(e) * std::sin(a), target[1] + distance * std::sin(e), target[2] + distance * std::cos(e) * std::cos(a)};
}

}  // namespace

CameraPathKind CameraPathKindFromName(const std::string& name) {
  if (name == "interview") return CameraPathKind::kInterview;
  if (name == "selfie") return CameraPathKind::kSelfie;
  if (name == "turntable") return CameraPathKind::kTurntable;
  throw ValueError("camera path \"" + name + "\": expected interview, selfie or turntable");
}

const char* CameraPathKindName(CameraPathKind kind) {
  switch (kind) {
    case CameraPathKind::kInterview: return "interview";
    case CameraPathKind::kSelfie: return "selfie";
    case CameraPathKind::kTurntable: return "turntable";
  }
  return "?";
}

void CameraPathOptions::Check() const {
  if (frames < 1 || frames > 100'000) throw ValueError("camera path: frames must be in [1, 100000]");
  if (width < 8 || height < 8 || width > 16384 || height > 16384) throw ValueError("camera path: image size must be 8 to 16384 pixels a side");
  if (!(vertical_fov > 1 && vertical_fov < 170)) throw ValueError("camera path: the vertical field of view must be in (1, 170) degrees");
  if (!(azimuth_min <= azimuth_max) || azimuth_min < -360 || azimuth_max > 360) throw ValueError("camera path: azimuths must satisfy -360 <= min <= max <= 360");
  if (!(std::abs(pitch) < 80)) throw ValueError("camera path: pitch must be within 80 degrees");
  if (!(distance > 0.05 && distance < 100) || !(distance_jitter >= 0 && distance_jitter < distance / 2)) throw ValueError("camera path: bad distance or distance jitter");
  if (!(shake >= 0 && shake < 20) || !(fps > 0)) throw ValueError("camera path: bad shake or fps");
}

CameraRig MakeCameraPath(const CameraPathOptions& options) {
  options.Check();
  CameraRig rig;
  rig.intrinsics.width = options.width;
  rig.intrinsics.height = options.height;
  rig.intrinsics.fy = rig.intrinsics.fx = 0.5 * options.height / std::tan(Radians(options.vertical_fov) / 2);
  rig.intrinsics.cx = 0.5 * (options.width - 1);
  rig.intrinsics.cy = 0.5 * (options.height - 1);
  // The hand's wobble: a few slow sinusoids with random phases (smooth, as a hand is).
  SplitMix64 random(options.seed * 0x9e3779b97f4a7c15ull + 3);
  double phase[6];
  for (double& p : phase) p = random.Uniform(0, 2 * M_PI);
  for (int i = 0; i < options.frames; ++i) {
    const double s = options.frames > 1 ? double(i) / (options.frames - 1) : 0.5;
    Vec3 eye{}, target = options.target;
    double roll = 0;
    switch (options.kind) {
      case CameraPathKind::kInterview: {
        const double azimuth = options.azimuth_min + (options.azimuth_max - options.azimuth_min) * s;
        eye = Orbit(options.target, options.distance, azimuth, options.pitch * std::sin(4 * M_PI * s));
        break;
      }
      case CameraPathKind::kSelfie: {
        const double azimuth = options.azimuth_min + (options.azimuth_max - options.azimuth_min) * s;
        const double distance = options.distance + options.distance_jitter * std::sin(2 * M_PI * 1.3 * s + phase[0]);
        const double wobble_a = options.shake * (std::sin(2 * M_PI * 3.1 * s + phase[1]) + 0.5 * std::sin(2 * M_PI * 7.3 * s + phase[2]));
        const double wobble_e = options.shake * (std::sin(2 * M_PI * 2.7 * s + phase[3]) + 0.5 * std::sin(2 * M_PI * 6.1 * s + phase[4]));
        eye = Orbit(options.target, distance, azimuth + wobble_a, options.pitch + wobble_e);
        // The aim wobbles too: the target moves by the same angles at the camera's distance.
        const double aim = Radians(options.shake) * distance * std::sin(2 * M_PI * 4.2 * s + phase[5]);
        target = {target[0] + 0.3 * aim, target[1] + 0.3 * aim, target[2]};
        roll = 2 * options.shake * std::sin(2 * M_PI * 1.7 * s + phase[2]);
        break;
      }
      case CameraPathKind::kTurntable:
        eye = Orbit(options.target, options.distance, 360.0 * i / options.frames, options.pitch);
        break;
    }
    CameraFrame frame;
    char name[32];
    std::snprintf(name, sizeof name, "frame-%05d.png", i);
    frame.file = name;
    frame.index = i;
    frame.time = i / options.fps;
    frame.world_to_camera = LookAt(eye, target, roll);
    rig.frames.push_back(frame);
  }
  return rig;
}

}  // namespace hair
