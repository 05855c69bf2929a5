#include "formats/cameras.h"

#include <gtest/gtest.h>

#include <cmath>

#include "base/errors.h"

namespace hair {
namespace {

CameraRig SampleRig() {
  CameraRig rig;
  rig.intrinsics = {640, 480, 500, 500, 319.5, 239.5};
  CameraFrame frame;
  frame.file = "frames/000000.png";
  frame.index = 0;
  frame.time = 0;
  // Camera at (0, 1.72, 1) looking along -z: world_to_camera = rotation 180 degrees about y.
  frame.world_to_camera = {-1, 0, 0, 0, 0, 1, 0, -1.72, 0, 0, -1, 1, 0, 0, 0, 1};
  rig.frames.push_back(frame);
  frame.index = 3;
  frame.time = 0.1;
  frame.intrinsics = CameraIntrinsics{320, 240, 250, 250, 159.5, 119.5};
  rig.frames.push_back(frame);
  return rig;
}

TEST(Cameras, JsonRoundTripKeepsEveryField) {
  const CameraRig rig = SampleRig();
  const CameraRig back = ParseCamerasJson(CamerasToJson(rig), "c.json");
  ASSERT_EQ(back.frames.size(), 2u);
  EXPECT_EQ(back.intrinsics.width, 640);
  EXPECT_EQ(back.frames[1].index, 3);
  EXPECT_DOUBLE_EQ(back.frames[1].time, 0.1);
  EXPECT_EQ(back.frames[0].world_to_camera, rig.frames[0].world_to_camera);
  ASSERT_TRUE(back.frames[1].intrinsics.has_value());
  EXPECT_EQ(back.frames[1].intrinsics->width, 320);
  EXPECT_FALSE(back.frames[0].intrinsics.has_value());
}

TEST(Cameras, ProjectsTheHeadCentreToThePrincipalPoint) {
  const CameraRig rig = SampleRig();
  const auto p = rig.Project(0, {0, 1.72, 0});
  EXPECT_NEAR(p[0], 319.5, 1e-9);
  EXPECT_NEAR(p[1], 239.5, 1e-9);
  EXPECT_NEAR(p[2], 1.0, 1e-9);
  // +x in the world is to the camera's left when it faces the face (image u decreases).
  EXPECT_LT(rig.Project(0, {0.1, 1.72, 0})[0], 319.5);
  // Per-frame intrinsics override the rig's.
  EXPECT_NEAR(rig.Project(1, {0, 1.72, 0})[0], 159.5, 1e-9);
}

TEST(Cameras, RejectsMissingFieldsWithTheirPlace) {
  try {
    ParseCamerasJson(R"({"width": 640, "height": 480, "fx": 500, "fy": 500, "cx": 1, "cy": 1, "frames": [{"file": "a.png", "index": 0}]})", "c.json");
    FAIL() << "expected a FormatError";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()), "c.json: frames[0]: missing \"time\" (a number)");
  }
}

TEST(Cameras, RejectsMalformedJsonNonRotationsAndBadIntrinsics) {
  EXPECT_THROW(ParseCamerasJson("{\"width\": ", "c.json"), FormatError);
  EXPECT_THROW(ParseCamerasJson("[]", "c.json"), FormatError);
  // Found by fuzz_cameras_json: nlohmann::json reports number overflow as out_of_range.
  EXPECT_THROW(ParseCamerasJson(R"({"width": 4, "height": 4, "fx": 2e664})", "c.json"), FormatError);
  std::string text = CamerasToJson(SampleRig());
  const std::string scaled = [&] {
    CameraRig rig = SampleRig();
    rig.frames[0].world_to_camera[0] = -2;  // Not orthonormal.
    return CamerasToJson(rig);
  }();
  EXPECT_THROW(ParseCamerasJson(scaled, "c.json"), FormatError);
  CameraRig mirrored = SampleRig();
  mirrored.frames[0].world_to_camera[0] = 1;  // Determinant -1.
  EXPECT_THROW(ParseCamerasJson(CamerasToJson(mirrored), "c.json"), FormatError);
  CameraRig zero_focal = SampleRig();
  zero_focal.intrinsics.fx = 0;
  EXPECT_THROW(ParseCamerasJson(CamerasToJson(zero_focal), "c.json"), FormatError);
  EXPECT_NO_THROW(ParseCamerasJson(text, "c.json"));
}

TEST(Cameras, AcceptsAFlatSixteenNumberPose) {
  const char* text = R"({"width": 4, "height": 4, "fx": 2, "fy": 2, "cx": 1.5, "cy": 1.5,
    "frames": [{"file": "f.png", "index": 0, "time": 0, "world_to_camera": [1,0,0,0, 0,1,0,0, 0,0,1,2, 0,0,0,1]}]})";
  const CameraRig rig = ParseCamerasJson(text, "flat.json");
  EXPECT_DOUBLE_EQ(rig.frames[0].world_to_camera[11], 2.0);
}

}  // namespace
}  // namespace hair
