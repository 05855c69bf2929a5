#include "formats/camera_geometry.h"

#include <cmath>

#include "base/errors.h"

namespace hair {

Vec3 CameraCentre(const CameraFrame& frame) { return CameraCentre(frame.world_to_camera); }

Vec3 CameraCentre(const std::array<double, 16>& m) {
  Vec3 c{};
  for (int k = 0; k < 3; ++k) c[k] = -(m[0 + k] * m[3] + m[4 + k] * m[7] + m[8 + k] * m[11]);
  return c;
}

Vec3 PixelRayDirection(const std::array<Vec3, 3>& axes, const CameraIntrinsics& k, double u, double v) {
  const Vec3 c{(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0};
  return Normalized(Add(Add(Scale(axes[0], c[0]), Scale(axes[1], c[1])), Scale(axes[2], c[2])));
}

std::array<double, 6> PixelRay(const CameraIntrinsics& intrinsics, const std::array<double, 16>& m, double u, double v) {
  const std::array<Vec3, 3> axes{Vec3{m[0], m[1], m[2]}, Vec3{m[4], m[5], m[6]}, Vec3{m[8], m[9], m[10]}};
  const Vec3 centre = CameraCentre(m);
  const Vec3 d = PixelRayDirection(axes, intrinsics, u, v);
  return {centre[0], centre[1], centre[2], d[0], d[1], d[2]};
}

namespace {

// Unit length by division (not by a reciprocal, as Normalized does): the poses of the rendered
// scenes were made so, and their truth files stay the same.
Vec3 Direction(const Vec3& a) {
  const double n = std::sqrt(Dot(a, a));
  if (!(n > 0)) throw ValueError("look-at: the camera sits on its target");
  return {a[0] / n, a[1] / n, a[2] / n};
}

}  // namespace

std::array<double, 16> LookAt(const Vec3& eye, const Vec3& target, double roll) {
  const Vec3 forward = Direction(Sub(target, eye));
  Vec3 right = Cross(forward, {0.0, 1.0, 0.0});
  if (Dot(right, right) < 1e-12) right = {1.0, 0.0, 0.0};  // Looking straight up or down.
  right = Direction(right);
  Vec3 down = Cross(forward, right);
  if (roll != 0) {
    const double c = std::cos(roll * M_PI / 180.0), s = std::sin(roll * M_PI / 180.0);
    const Vec3 r = right, d = down;
    for (int k = 0; k < 3; ++k) right[k] = c * r[k] + s * d[k], down[k] = -s * r[k] + c * d[k];
  }
  const Vec3 rows[3] = {right, down, forward};
  std::array<double, 16> m{};
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) m[4 * r + k] = rows[r][k];
    m[4 * r + 3] = -Dot(rows[r], eye);
  }
  m[15] = 1;
  return m;
}

}  // namespace hair
