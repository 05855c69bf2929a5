// The camera maths every layer uses, on the poses of formats/cameras.h (row-major 4x4
// world-to-camera matrices, OpenCV axes: x right, y down, z forward): centres, pixel rays and
// look-at poses. CameraRig::Project is the forward direction.
#pragma once

#include <array>

#include "formats/cameras.h"
#include "formats/vec3.h"

namespace hair {

/// The camera centre -R^T t of a world-to-camera pose.
Vec3 CameraCentre(const CameraFrame& frame);
/// The same from a row-major world-to-camera matrix: -R^T t.
Vec3 CameraCentre(const std::array<double, 16>& world_to_camera);

/// The unit direction in the world of the ray through image point (u, v) of a camera whose axes
/// in the world are `axes` (right, down, forward: the rotation's rows).
Vec3 PixelRayDirection(const std::array<Vec3, 3>& axes, const CameraIntrinsics& intrinsics, double u, double v);

/// The pixel ray of camera (intrinsics, world_to_camera) through image point (u, v): origin and
/// unit direction in the world. The inverse of CameraRig::Project.
std::array<double, 6> PixelRay(const CameraIntrinsics& intrinsics, const std::array<double, 16>& world_to_camera, double u, double v);

/// A world-to-camera matrix (row-major 4x4, OpenCV axes) for a camera at `eye` looking at
/// `target`, with the world's +y up in the image; `roll` degrees about the view axis. Throws
/// ValueError when `eye` is `target`.
std::array<double, 16> LookAt(const Vec3& eye, const Vec3& target, double roll = 0);

}  // namespace hair
