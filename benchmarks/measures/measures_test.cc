// Unit tests of the accuracy measures that score runs against the rendered truth.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/json_file.h"
#include "benchmarks/measures/hair_accuracy.h"
#include "benchmarks/measures/landmark_accuracy.h"
#include "benchmarks/measures/scene_frames.h"
#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "synth/procedural_head.h"
#include "scenes/test_scene.h"

namespace hair {
namespace {
using json = nlohmann::json;

TEST(HairAccuracy, OrientedPointsMatchThemselvesNotAShiftedOrReversedCopy) {
  HairModel a;
  for (int i = 0; i <= 50; ++i) a.points.insert(a.points.end(), {0.0f, 1.8f - 0.004f * float(i), 0.1f});
  a.strand_offsets.push_back(51);
  PrecisionRecall same = OrientedPointScore(a, a, 0.002, 20);
  EXPECT_DOUBLE_EQ(same.precision, 1.0);
  EXPECT_DOUBLE_EQ(same.recall, 1.0);
  HairModel shifted = a, reversed = a;
  for (std::size_t i = 0; i < shifted.num_points(); ++i) shifted.points[3 * i] += 0.01f;
  for (std::size_t i = 0; i < a.num_points(); ++i)
    for (int k = 0; k < 3; ++k) reversed.points[3 * i + std::size_t(k)] = a.points[3 * (a.num_points() - 1 - i) + std::size_t(k)];
  EXPECT_DOUBLE_EQ(OrientedPointScore(shifted, a, 0.004, 40).f1, 0.0);
  EXPECT_DOUBLE_EQ(OrientedPointScore(reversed, a, 0.004, 40).f1, 0.0);
}

TEST(LandmarkAccuracy, FindsTheFrontalFaceCloseToTheTruthAndSeesAWrongTruth) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("hair_landmarks_" + std::to_string(::getpid())), scene = dir / "scene";
  fs::remove_all(dir);
  testing::TestSceneOptions options;
  options.style_index = 0;  // A buzz cut.
  options.frames = 3, options.azimuth_min = -20, options.azimuth_max = 20, options.paint_face = true;
  testing::RenderTestScene(options, scene);
  const auto errors = MeasureLandmarks(scene);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_LT(errors[0].yaw_deg, -10);
  EXPECT_NEAR(errors[1].yaw_deg, 0, 5);
  EXPECT_GT(errors[2].yaw_deg, 10);
  ASSERT_TRUE(errors[1].found);
  EXPECT_LT(errors[1].inner_near, 0.06);  // About 3 pixels on a 90-pixel face.
  const std::vector<LandmarkYawBin> bins = BinByYaw(errors, {0, 10, 90, 180});
  ASSERT_EQ(bins.size(), 2u);  // The empty bin is left out.
  EXPECT_EQ(bins[0].frames, 1);
  EXPECT_EQ(bins[0].found, 1);
  EXPECT_DOUBLE_EQ(bins[0].inner_near, errors[1].inner_near);
  EXPECT_EQ(bins[1].frames, 2);
  {
    // A run's tracked faces: frame 1 dlib's (here the truth itself, in a 90-pixel box), frame 0
    // the projection 2 pixels to the right, frame 2 none.
    const fs::path run = dir / "run";
    fs::create_directories(run);
    const CameraRig rig = ReadCamerasJson(scene / "cameras.json");
    const json truth = ReadJsonFile(scene / "truth" / "landmarks.json");
    json frames = json::array();
    for (std::size_t c = 0; c < 3; ++c) {
      json points = json::array();
      for (int k = 0; k < 68; ++k) points.push_back({0, 0, 0});
      for (const json& l : truth["landmarks"]) {
        const auto p = rig.Project(c, l["position"].get<std::array<double, 3>>());
        points[l["dlib_index"].get<std::size_t>()] = {p[0] + (c == 0 ? 2 : 0), p[1], 1};
      }
      const json face = c == 2 ? json(nullptr) : json{{"source", c == 0 ? "projected" : "detected"}, {"box", {200, 150, 90, 90}}, {"landmarks", points}};
      frames.push_back({{"index", rig.frames[c].index}, {"face", face}});
    }
    WriteJsonFile(run / "faces_tracked.json", json{{"frames", frames}}, 1);
    const TrackedLandmarks t = MeasureTrackedLandmarks(scene, run);
    ASSERT_EQ(t.errors.size(), 3u);
    EXPECT_TRUE(t.projected[0]);
    EXPECT_FALSE(t.projected[1]);
    EXPECT_FALSE(t.errors[2].found);
    EXPECT_LT(t.errors[1].inner_near, 1e-4);
    // Frame 1's box, 90 pixels, at frame 0's distance from the head.
    const double width = 90 * rig.Project(1, {kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]})[2] / rig.Project(0, {kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]})[2];
    EXPECT_NEAR(t.errors[0].inner_near, 2.0 / width, 1e-3);
    EXPECT_NEAR(t.errors[0].inner_shift, 2.0 / width * (t.errors[0].yaw_deg < 0 ? -1 : 1), 1e-3);
    frames[0]["index"] = 12345;
    WriteJsonFile(run / "faces_tracked.json", json{{"frames", frames}}, 1);
    EXPECT_THROW(MeasureTrackedLandmarks(scene, run), FormatError);
  }
  // The truth moved 2 cm sideways: the same detections are measured as that far off.
  json truth = ReadJsonFile(scene / "truth" / "landmarks.json");
  for (json& l : truth["landmarks"]) l["position"][0] = l["position"][0].get<double>() + 0.02;
  WriteJsonFile(scene / "truth" / "landmarks.json", truth, 1);
  const auto moved = MeasureLandmarks(scene);
  ASSERT_TRUE(moved[1].found);
  EXPECT_GT(moved[1].inner_near, 0.1);
  EXPECT_GT(std::abs(moved[1].inner_shift), 0.1);
  fs::remove(scene / "truth" / "landmarks.json");
  EXPECT_THROW(MeasureLandmarks(scene), IoError);
  fs::remove_all(dir);
}


// A video that holds its last rendered frame shows that frame: its truth is that frame's.
TEST(SceneFrames, AStillEndTakesTheLastRenderedFramesTruth) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("hair_scene_frames_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  WriteJsonFile(dir / "scene.json", json{{"frames", 4}, {"video_frames", 14}}, 1);
  const SceneFrames held(dir);
  EXPECT_EQ(held.TruthOf(2), 2);
  EXPECT_EQ(held.TruthOf(3), 3);
  EXPECT_EQ(held.TruthOf(4), 3);
  EXPECT_EQ(held.TruthOf(13), 3);
  EXPECT_EQ(held.TruthOf(14), 14);  // Past the video: not in the scene, as before.
  WriteJsonFile(dir / "scene.json", json{{"frames", 4}}, 1);
  EXPECT_EQ(SceneFrames(dir).TruthOf(5), 5);
  WriteJsonFile(dir / "scene.json", json{{"frames", "four"}}, 1);
  EXPECT_THROW(SceneFrames{dir}, FormatError);
  fs::remove_all(dir);
  EXPECT_THROW(SceneFrames{dir}, IoError);
}

}  // namespace
}  // namespace hair
