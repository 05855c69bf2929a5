#include "formats/camera_summary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace hair {
namespace {

// A camera on a circle of radius r around the head centre at azimuth a, looking at the centre.
CameraFrame CameraAtAzimuth(double azimuth, double radius) {
  const double cy = 1.72;
  const double c[3] = {radius * std::sin(azimuth), cy, radius * std::cos(azimuth)};
  // Camera z axis points from the camera to the head centre; y is down (world -y).
  const double z[3] = {-std::sin(azimuth), 0, -std::cos(azimuth)};
  const double y[3] = {0, -1, 0};
  const double x[3] = {y[1] * z[2] - y[2] * z[1], y[2] * z[0] - y[0] * z[2], y[0] * z[1] - y[1] * z[0]};
  CameraFrame frame;
  const double* rows[3] = {x, y, z};
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) frame.world_to_camera[4 * r + k] = rows[r][k];
    frame.world_to_camera[4 * r + 3] = -(rows[r][0] * c[0] + rows[r][1] * c[1] + rows[r][2] * c[2]);
  }
  return frame;
}

TEST(CameraSummary, RecoversCentresAndAzimuths) {
  CameraRig rig;
  rig.intrinsics = {640, 480, 500, 500, 319.5, 239.5};
  const double azimuths[] = {-std::numbers::pi / 3, 0.0, std::numbers::pi / 4};
  for (double a : azimuths) rig.frames.push_back(CameraAtAzimuth(a, 0.8));
  const CameraSummary summary = SummarizeCameras(rig, {0, 1.72, 0});
  ASSERT_EQ(summary.azimuths.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(summary.azimuths[i], azimuths[i], 1e-12);
  EXPECT_NEAR(summary.azimuth_min, -std::numbers::pi / 3, 1e-12);
  EXPECT_NEAR(summary.azimuth_max, std::numbers::pi / 4, 1e-12);
  EXPECT_NEAR(summary.distance_min, 0.8, 1e-12);
  EXPECT_NEAR(summary.distance_max, 0.8, 1e-12);
  // The head centre projects to the principal point in every frame.
  for (std::size_t f = 0; f < 3; ++f) {
    const auto p = rig.Project(f, {0, 1.72, 0});
    EXPECT_NEAR(p[0], 319.5, 1e-9);
    EXPECT_NEAR(p[1], 239.5, 1e-9);
  }
}

}  // namespace
}  // namespace hair
