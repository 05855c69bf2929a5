// Unit tests of the accuracy measures that score runs against the rendered truth.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/json_file.h"
#include "benchmarks/measures/hair_accuracy.h"
#include "benchmarks/measures/landmark_accuracy.h"
#include "formats/hair_model.h"
#include "scenes/render_scene.h"
#include "synth/hairstyle_generator.h"
#include "synth/test_head.h"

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
  const ProceduralHead& head = testing::TestHead(2000);
  HairGrowthOptions growth;
  growth.vertices_per_strand = 16;
  const HairModel hair = GrowHairstyle(head, DefaultDatabaseStyle(1, 0), growth);  // A buzz cut.
  SceneOptions options;
  options.path.frames = 3;
  options.path.width = 320, options.path.height = 240;
  options.path.azimuth_min = -20, options.path.azimuth_max = 20;
  options.write_video = false;
  options.render.face_landmarks = head.landmarks;
  RenderScene(hair, head.mesh, options, scene);
  const auto errors = MeasureLandmarks(scene);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_LT(errors[0].yaw_deg, -10);
  EXPECT_NEAR(errors[1].yaw_deg, 0, 5);
  EXPECT_GT(errors[2].yaw_deg, 10);
  ASSERT_TRUE(errors[1].found);
  EXPECT_LT(errors[1].inner_near, 0.06);  // About 3 pixels on a 90-pixel face.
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

}  // namespace
}  // namespace hair
