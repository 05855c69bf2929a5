#include "scenes/wear.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "base/errors.h"
#include "formats/camera_geometry.h"
#include "scenes/render.h"
#include "scenes/scene_set.h"
#include "synth/hairstyle_generator.h"

namespace hair {
namespace {

const ProceduralHead& Head() {
  static const ProceduralHead head = [] {
    ProceduralHeadOptions options;
    options.num_roots = 3000;
    return BuildProceduralHead(options);
  }();
  return head;
}

HairModel Crop() {
  HairGrowthOptions growth;
  growth.vertices_per_strand = 12;
  return GrowHairstyle(Head(), DefaultDatabaseStyle(1, 1), growth);  // Style 1: a crop.
}

CameraIntrinsics Camera(int size) {
  CameraIntrinsics k;
  k.width = k.height = size;
  k.fx = k.fy = size * 1.2;
  k.cx = k.cy = 0.5 * (size - 1);
  return k;
}

double Fraction(const cv::Mat& mask, const cv::Mat& within) {
  const int total = cv::countNonZero(within);
  return total ? double(cv::countNonZero(mask & within)) / total : 0;
}

TEST(Wear, AHatCoversTheCrownClearOfTheHairAndIsPersonNotHair) {
  const HairModel hair = Crop();
  const TriangleMesh hat = HatMesh(Head(), hair);
  EXPECT_NO_THROW(hat.Validate("hat"));
  ASSERT_GT(hat.num_faces(), 1000u);
  const std::array<float, 6> hat_box = MeshBounds(hat), hair_box = MeshBounds(hair.points.empty() ? TriangleMesh() : TriangleMesh{hair.points, {}, {}, {}});
  // Over the top of the hair by the clearance, and its rim above the eyes.
  EXPECT_GE(hat_box[4], hair_box[4] + 0.003);
  float eyes = 0;
  for (const Landmark& l : Head().landmarks) {
    if (l.dlib_index >= 36 && l.dlib_index <= 47) eyes += l.position[1] / 12;
  }
  float lowest_in_front = 1e9f;
  for (std::size_t v = 0; v < hat.num_vertices(); ++v) {
    if (hat.vertices[3 * v + 2] > 0.05f) lowest_in_front = std::min(lowest_in_front, hat.vertices[3 * v + 1]);
  }
  EXPECT_GT(lowest_in_front, eyes + 0.02);

  // Seen from above, the hat hides the crop entirely; without it, the crop is most of the view.
  const CameraIntrinsics k = Camera(96);
  const auto above = LookAt({0.0, 2.3, 0.05}, {0.0, 1.75, 0.0});
  RenderOptions options;
  options.samples_per_side = 1;
  const RenderedFrame bare = HairRenderer(&Head().mesh, &hair, options).Render(k, above);
  options.wear.push_back({"hat", hat, {0.05f, 0.1f, 0.6f}});
  const RenderedFrame covered = HairRenderer(&Head().mesh, &hair, options).Render(k, above);
  EXPECT_GT(Fraction(bare.hair_mask, bare.person_mask), 0.5);
  EXPECT_LT(Fraction(covered.hair_mask, covered.person_mask), 0.02);
  EXPECT_GE(cv::countNonZero(covered.person_mask), cv::countNonZero(bare.person_mask));  // The hat is the person's.
  const cv::Vec3b centre = covered.image.at<cv::Vec3b>(48, 48);  // BGR: the hat's blue.
  EXPECT_GT(centre[0], centre[1] + 20);
  EXPECT_GT(centre[0], centre[2] + 20);

  HatOptions bad;
  bad.rim_tilt = 80;
  EXPECT_THROW(HatMesh(Head(), hair, bad), ValueError);
  bad = HatOptions();
  bad.rings = 4;
  EXPECT_THROW(HatMesh(Head(), hair, bad), ValueError);
}

TEST(Wear, GlassesSitBeforeTheEyesOffTheHead) {
  const TriangleMesh glasses = GlassesMesh(Head());
  EXPECT_NO_THROW(glasses.Validate("glasses"));
  float eye_z = 0;
  for (const Landmark& l : Head().landmarks) {
    if (l.dlib_index >= 36 && l.dlib_index <= 47) eye_z += l.position[2] / 12;
  }
  EXPECT_GT(MeshBounds(glasses)[5], eye_z + 0.01);  // The rims stand before the eyes.
  // The frame's centre line is kept a radius and a millimetre off the head, so its surface is out.
  int inside = 0;
  for (std::size_t v = 0; v < glasses.num_vertices(); ++v) inside += Head().distance->Distance(&glasses.vertices[3 * v]) < -0.0005f;
  EXPECT_EQ(inside, 0);
  // Seen from the front, they darken pixels across the eyes and are not hair.
  RenderOptions options;
  options.samples_per_side = 1;
  options.wear.push_back({"glasses", glasses, {0.02f, 0.02f, 0.02f}});
  const RenderedFrame frame = HairRenderer(&Head().mesh, nullptr, options).Render(Camera(128), LookAt({0.0, 1.74, 0.45}, {0.0, 1.74, 0.0}));
  EXPECT_EQ(cv::countNonZero(frame.hair_mask), 0);
  cv::Mat grey;
  cv::cvtColor(frame.image, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey(cv::Rect(30, 40, 68, 40)) < 40), 20);

  ProceduralHead faceless = Head();
  faceless.landmarks.clear();
  EXPECT_THROW(GlassesMesh(faceless), ValueError);
  EXPECT_THROW(GlassesMesh(Head(), 0.02), ValueError);
}

TEST(Wear, ATubeIsClosedRoundItsCurveAndFacesOutwards) {
  const std::vector<std::array<double, 3>> square{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const TriangleMesh ring = TubeMesh(square, 0.1, true, 6), open = TubeMesh(square, 0.1, false, 6);
  EXPECT_EQ(ring.num_vertices(), 24u);
  EXPECT_EQ(ring.num_faces(), 48u);  // 4 segments of 6 quads.
  EXPECT_EQ(open.num_faces(), 36u);  // 3 segments.
  for (std::size_t f = 0; f < ring.num_faces(); ++f) {
    const std::uint32_t* v = &ring.faces[3 * f];
    const auto at = [&](std::uint32_t i) { return Vec3{ring.vertices[3 * i], ring.vertices[3 * i + 1], ring.vertices[3 * i + 2]}; };
    const Vec3 a = at(v[0]), b = at(v[1]), c = at(v[2]);
    const Vec3 axis = Scale(Add(square[v[0] / 6], square[v[2] / 6]), 0.5);
    EXPECT_GT(Dot(Cross(Sub(b, a), Sub(c, a)), Sub(Scale(Add(Add(a, b), c), 1.0 / 3), axis)), 0);
  }
  EXPECT_THROW(TubeMesh({{0, 0, 0}}, 0.1, false), ValueError);
  EXPECT_THROW(TubeMesh(square, 0, false), ValueError);
}

TEST(SceneSet, TheWearSetDressesItsPeople) {
  const std::vector<SceneSpec> set = SceneSet("wear");
  ASSERT_EQ(set.size(), 5u);
  int hats = 0, glasses = 0;
  for (const SceneSpec& s : set) hats += s.hat, glasses += s.glasses;
  EXPECT_EQ(hats, 3);
  EXPECT_EQ(glasses, 2);
  // The last is the glasses scene without them: the same style, path and colours.
  EXPECT_TRUE(set[2].glasses && !set[4].glasses && !set[4].hat);
  EXPECT_EQ(set[2].style_index, set[4].style_index);
  EXPECT_EQ(set[2].root_colour, set[4].root_colour);
  EXPECT_EQ(set[2].Options().path.seed, set[4].Options().path.seed);
}

}  // namespace
}  // namespace hair
