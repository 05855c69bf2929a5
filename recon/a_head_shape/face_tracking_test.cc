#include "recon/a_head_shape/face_tracking.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "base/errors.h"
#include "formats/camera_geometry.h"

namespace hair {
namespace {

CameraIntrinsics Intrinsics(int width, int height, double focal) {
  CameraIntrinsics k;
  k.width = width, k.height = height, k.fx = k.fy = focal, k.cx = 0.5 * (width - 1), k.cy = 0.5 * (height - 1);
  return k;
}

// Cameras 0.6 m from the generic head in the head frame, at these azimuths (degrees).
CameraRig RingAround(const std::vector<double>& azimuths) {
  CameraRig rig;
  rig.intrinsics = Intrinsics(480, 360, 494.5);
  for (double azimuth : azimuths) {
    const double g = azimuth * std::numbers::pi / 180;
    CameraFrame f;
    f.world_to_camera = LookAt({0.6 * std::sin(g), kHeadCentre[1] + 0.05, 0.6 * std::cos(g)}, kHeadCentre);
    rig.frames.push_back(f);
  }
  return rig;
}

// dlib's detection as the generic head's landmarks projected, `shift` pixels to the right.
FaceDetection DetectionOf(const CameraRig& rig, std::size_t c, const std::vector<Landmark>& generic, float shift) {
  FaceDetection face;
  for (const Landmark& l : generic) {
    const auto p = rig.Project(c, {l.position[0], l.position[1], l.position[2]});
    face.landmarks[std::size_t(l.dlib_index)] = cv::Point2f(float(p[0]) + shift, float(p[1]));
  }
  face.landmarks[60] = face.landmarks[48], face.landmarks[64] = face.landmarks[54];
  face.box = cv::Rect(180, 120, 120, 120);
  return face;
}

TEST(FaceTracking, TheHeadFramePlacesTheFaceInFramesTheDetectorMissedAndHidesTheFarSide) {
  const std::vector<double> azimuths{0, 15, 40, 60, 90, 180};
  const CameraRig rig = RingAround(azimuths);
  const std::vector<Landmark> generic = ProceduralHeadLandmarks(HeadShape());
  std::vector<std::optional<FaceDetection>> detected(azimuths.size());
  detected[0] = DetectionOf(rig, 0, generic, 3);
  detected[1] = DetectionOf(rig, 1, generic, 3);
  detected[3] = DetectionOf(rig, 3, generic, 3);  // At 60 degrees: beyond the trusted yaw.
  const auto faces = TrackFaces(rig, detected, HeadShape(), FaceTrackingOptions());
  ASSERT_EQ(faces.size(), azimuths.size());

  // Frontal and 15 degrees: dlib's own landmarks, with the detector's measured error.
  for (std::size_t c : {0, 1}) {
    ASSERT_TRUE(faces[c]);
    EXPECT_EQ(faces[c]->source, FaceSource::kDetected);
    EXPECT_EQ(faces[c]->landmarks[30], detected[c]->landmarks[30]);
    EXPECT_EQ(faces[c]->box, detected[c]->box);
    EXPECT_NEAR(faces[c]->yaw_degrees, azimuths[c], 0.5);
  }
  EXPECT_DOUBLE_EQ(faces[0]->expected_error, 0.026);
  EXPECT_DOUBLE_EQ(faces[1]->expected_error, 0.031);
  EXPECT_EQ(faces[0]->visible_count, 68);

  // 40 degrees (not detected) and 60 (detected, not trusted): the projection, whose expected
  // error is how far it lay from the trusted detections (3 pixels on a 120-pixel box).
  for (std::size_t c : {2, 3}) {
    ASSERT_TRUE(faces[c]) << c;
    EXPECT_EQ(faces[c]->source, FaceSource::kProjected);
    for (const Landmark& l : generic) {
      const auto p = rig.Project(c, {l.position[0], l.position[1], l.position[2]});
      EXPECT_NEAR(faces[c]->landmarks[std::size_t(l.dlib_index)].x, p[0], 1e-3);
      EXPECT_NEAR(faces[c]->landmarks[std::size_t(l.dlib_index)].y, p[1], 1e-3);
    }
    EXPECT_NEAR(faces[c]->expected_error, 3.0 / 120, 1e-3);
    EXPECT_TRUE(faces[c]->box.contains(cv::Point(faces[c]->landmarks[30])));
  }

  // In profile (the camera on the face's left, +x) the far side is hidden and the near side seen.
  ASSERT_TRUE(faces[4]);
  EXPECT_LT(faces[4]->visible_count, 50);
  int far_seen = 0, near_hidden = 0, far_total = 0, near_total = 0;
  for (const Landmark& l : generic) {
    const bool seen = faces[4]->visible[std::size_t(l.dlib_index)];
    if (l.position[0] < -0.03) ++far_total, far_seen += seen;
    if (l.position[0] > 0.03 && l.dlib_index >= 17) ++near_total, near_hidden += !seen;
  }
  ASSERT_GT(far_total, 5);
  ASSERT_GT(near_total, 5);
  EXPECT_EQ(far_seen, 0);
  EXPECT_EQ(near_hidden, 0);

  // From behind: no face.
  EXPECT_FALSE(faces[5]);
}

TEST(FaceTracking, WithoutATrustedDetectionTheProjectionsErrorIsUnknownAndBadInputIsRefused) {
  const CameraRig rig = RingAround({30, 50});
  const auto faces = TrackFaces(rig, {std::nullopt, std::nullopt}, HeadShape(), FaceTrackingOptions());
  ASSERT_TRUE(faces[0] && faces[1]);
  EXPECT_LT(faces[0]->expected_error, 0);
  EXPECT_THROW(TrackFaces(rig, {std::nullopt}, HeadShape(), FaceTrackingOptions()), ValueError);
  FaceTrackingOptions bad;
  bad.trusted_yaw = 120;
  EXPECT_THROW(TrackFaces(rig, {std::nullopt, std::nullopt}, HeadShape(), bad), ValueError);
}

}  // namespace
}  // namespace hair
