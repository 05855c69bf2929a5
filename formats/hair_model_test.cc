#include "formats/hair_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "base/errors.h"
#include "formats/example_model.h"

namespace hair {
namespace {

HairModel TwoStraightStrands() {
  HairModel model;
  const float a[] = {0, 0, 0, 0, 1, 0, 0, 3, 0};  // Length 3.
  const float b[] = {1, 0, 0, 1, 0, 2};            // Length 2.
  model.AddStrand(a);
  model.AddStrand(b);
  return model;
}

TEST(HairModel, StatsMatchClosedForms) {
  const HairModel model = TwoStraightStrands();
  const HairStats stats = ComputeHairStats(model);
  EXPECT_EQ(stats.num_strands, 2u);
  EXPECT_EQ(stats.num_points, 5u);
  EXPECT_DOUBLE_EQ(stats.length_min, 2.0);
  EXPECT_DOUBLE_EQ(stats.length_max, 3.0);
  EXPECT_DOUBLE_EQ(stats.length_mean, 2.5);
  EXPECT_DOUBLE_EQ(stats.length_median, 2.5);
  EXPECT_DOUBLE_EQ(stats.length_total, 5.0);
  EXPECT_EQ(stats.points_min, 2u);
  EXPECT_EQ(stats.points_max, 3u);
  EXPECT_EQ(stats.bounds.min, (std::array<float, 3>{0, 0, 0}));
  EXPECT_EQ(stats.bounds.max, (std::array<float, 3>{1, 3, 2}));
}

TEST(HairModel, SingleVertexStrandsAreCountedAsPlaceholders) {
  HairModel model = TwoStraightStrands();
  const float root[] = {5, 5, 5};
  model.AddStrand(root);
  const HairStats stats = ComputeHairStats(model);
  EXPECT_EQ(stats.num_single_vertex_strands, 1u);
  EXPECT_DOUBLE_EQ(stats.length_mean, 2.5);
}

TEST(HairModel, ValidateRejectsBrokenInvariants) {
  HairModel model = TwoStraightStrands();
  EXPECT_NO_THROW(model.Validate("m"));
  HairModel bad_offsets = model;
  bad_offsets.strand_offsets.back() = 4;
  EXPECT_THROW(bad_offsets.Validate("m"), ValueError);
  HairModel bad_colours = model;
  bad_colours.colors = {1, 2};
  EXPECT_THROW(bad_colours.Validate("m"), ValueError);
  HairModel nan = model;
  nan.points[4] = std::nanf("");
  EXPECT_THROW(nan.Validate("m"), ValueError);
}

TEST(HairModel, ScaleMultipliesPositionsAndThickness) {
  HairModel model = TwoStraightStrands();
  model.thickness.assign(model.num_points(), 2.0f);
  model.Scale(0.001f);
  EXPECT_FLOAT_EQ(model.points[7], 0.003f);
  EXPECT_FLOAT_EQ(model.thickness[0], 0.002f);
}

TEST(ExampleModel, IsDeterministicForASeedAndDiffersAcrossSeeds) {
  ExampleModelOptions options;
  options.num_strands = 50;
  const HairModel a = MakeExampleHairModel(options);
  const HairModel b = MakeExampleHairModel(options);
  EXPECT_EQ(a.points, b.points);
  options.seed = 2;
  const HairModel c = MakeExampleHairModel(options);
  EXPECT_NE(a.points, c.points);
  EXPECT_EQ(a.num_strands(), 50u);
  EXPECT_EQ(a.num_points(), 50u * options.vertices_per_strand);
  EXPECT_NO_THROW(a.Validate("example"));
}

TEST(ExampleModel, StrandsStayOutsideTheHeadSphere) {
  ExampleModelOptions options;
  options.num_strands = 200;
  const HairModel model = MakeExampleHairModel(options);
  for (std::size_t v = 0; v < model.num_points(); ++v) {
    const float* p = model.point(v);
    const float r = std::sqrt(p[0] * p[0] + (p[1] - 1.72f) * (p[1] - 1.72f) + p[2] * p[2]);
    ASSERT_GE(r, options.head_radius * 0.999f) << "vertex " << v;
  }
}

TEST(ExampleModel, CheckRejectsBadOptions) {
  ExampleModelOptions options;
  options.vertices_per_strand = 1;
  EXPECT_THROW(options.Check(), ValueError);
}

}  // namespace
}  // namespace hair
