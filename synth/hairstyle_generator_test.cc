#include "synth/hairstyle_generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "base/errors.h"
#include "formats/strand_formats.h"
#include "synth/test_head.h"

namespace hair {
namespace {

using testing::TestHead;

HairstyleParameters StraightStyle(double length) {
  HairstyleParameters s;
  s.length_front = s.length_top = s.length_sides = s.length_back = s.length_crown = length;
  s.length_jitter = 0;
  s.clumping = 0;
  s.frizz = 0;
  return s;
}

HairGrowthOptions Vertices(int n) {
  HairGrowthOptions options;
  options.vertices_per_strand = n;
  return options;
}

TEST(HairstyleGenerator, SameSeedGivesTheSameBytes) {
  const HairstyleParameters s = DefaultDatabaseStyle(3, 11);
  const std::string a = WriteCemYukselHair(GrowHairstyle(TestHead(), s, Vertices(30)));
  const std::string b = WriteCemYukselHair(GrowHairstyle(TestHead(), s, Vertices(30)));
  EXPECT_EQ(a, b);
  const std::string other = WriteCemYukselHair(GrowHairstyle(TestHead(), DefaultDatabaseStyle(4, 11), Vertices(30)));
  EXPECT_NE(a, other);
}

TEST(HairstyleGenerator, NoVertexIsInsideTheHeadInAnyCategory) {
  const ProceduralHead& head = TestHead();
  for (std::uint64_t index = 0; index < 16; ++index) {
    const HairstyleParameters s = DefaultDatabaseStyle(1, index);
    const HairModel model = GrowHairstyle(head, s, Vertices(40));
    std::size_t inside = 0;
    for (std::size_t v = 0; v < model.num_points(); ++v) inside += head.distance->Distance(model.point(v)) < -0.001f;
    EXPECT_EQ(inside, 0u) << "style " << index << " (" << s.category << ")";
  }
}

TEST(HairstyleGenerator, EveryStyleGrowsFromTheSameRootsOnTheScalp) {
  const ProceduralHead& head = TestHead();
  const HairModel a = GrowHairstyle(head, DefaultDatabaseStyle(1, 2), Vertices(20));
  const HairModel b = GrowHairstyle(head, DefaultDatabaseStyle(1, 7), Vertices(20));
  ASSERT_EQ(a.num_strands(), head.num_roots());
  ASSERT_EQ(b.num_strands(), head.num_roots());
  for (std::size_t r = 0; r < head.num_roots(); ++r) {
    const float* root = &head.roots[3 * r];
    for (const HairModel* m : {&a, &b}) {
      const float* p = m->point(m->strand_begin(r));
      const float d = std::sqrt((p[0] - root[0]) * (p[0] - root[0]) + (p[1] - root[1]) * (p[1] - root[1]) + (p[2] - root[2]) * (p[2] - root[2]));
      ASSERT_LT(d, 0.001f) << "strand " << r;
    }
  }
}

TEST(HairstyleGenerator, StraightStylesHaveTheRequestedMeanLength) {
  for (double length : {0.05, 0.2, 0.45}) {
    const HairModel model = GrowHairstyle(TestHead(), StraightStyle(length), Vertices(60));
    const HairStats stats = ComputeHairStats(model);
    EXPECT_NEAR(stats.length_mean / length, 1.0, 0.05) << "requested " << length;
  }
}

TEST(HairstyleGenerator, StrandsAreResampledToUniformArcLength) {
  const HairModel model = GrowHairstyle(TestHead(), DefaultDatabaseStyle(1, 4), Vertices(50));
  for (std::size_t s = 0; s < model.num_strands(); s += 97) {
    const double expected = StrandLength(model, s) / 49.0;
    for (std::uint32_t v = model.strand_begin(s) + 1; v < model.strand_offsets[s + 1]; ++v) {
      const float* a = model.point(v - 1);
      const float* b = model.point(v);
      const double d = std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]));
      // Chords of a uniformly resampled, then collision-nudged polyline.
      ASSERT_NEAR(d, expected, 0.25 * expected + 1e-4) << "strand " << s << " vertex " << v;
    }
  }
}

TEST(HairstyleGenerator, CurlRadiusMeasuredFromCurvatureMatchesTheRequest) {
  HairstyleParameters s = StraightStyle(0.4);
  s.curl_radius = 0.01;
  s.curl_pitch = 0.012;  // Radius of curvature of such a helix: (R^2 + (P / 2 pi)^2) / R = 1.036 R.
  s.curl_phase_noise = 0;
  const HairModel model = GrowHairstyle(TestHead(), s, Vertices(400));
  std::vector<double> radii;
  for (std::size_t strand = 0; strand < model.num_strands(); strand += 25) {
    // The lower half of the strand, well below where the curl ramps in.
    for (std::uint32_t v = model.strand_begin(strand) + 200; v + 1 < model.strand_offsets[strand + 1]; ++v) {
      const float* a = model.point(v - 1);
      const float* b = model.point(v);
      const float* c = model.point(v + 1);
      // Circumradius of three consecutive vertices.
      const double ab = std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
      const double bc = std::hypot(c[0] - b[0], c[1] - b[1], c[2] - b[2]);
      const double ca = std::hypot(a[0] - c[0], a[1] - c[1], a[2] - c[2]);
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double cross = std::hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
      if (cross > 1e-12) radii.push_back(ab * bc * ca / (2.0 * cross));
    }
  }
  ASSERT_FALSE(radii.empty());
  std::nth_element(radii.begin(), radii.begin() + radii.size() / 2, radii.end());
  const double median = radii[radii.size() / 2];
  EXPECT_NEAR(median / (1.036 * s.curl_radius), 1.0, 0.2) << "median radius of curvature " << median;
}

TEST(HairstyleGenerator, GravityMakesLongHairHangAndStiffShortHairStandOff) {
  const ProceduralHead& head = TestHead();
  HairstyleParameters hanging = StraightStyle(0.4);
  const HairModel hang = GrowHairstyle(head, hanging, Vertices(40));
  // Tips of long hair hang well below the roots.
  double drop = 0;
  for (std::size_t s = 0; s < hang.num_strands(); ++s) drop += hang.point(hang.strand_begin(s))[1] - hang.point(hang.strand_offsets[s + 1] - 1)[1];
  EXPECT_GT(drop / hang.num_strands(), 0.2);
  HairstyleParameters spiky = StraightStyle(0.04);
  spiky.gravity = 0;
  spiky.lift = 1;
  const HairModel spikes = GrowHairstyle(head, spiky, Vertices(10));
  double standoff = 0;
  for (std::size_t s = 0; s < spikes.num_strands(); ++s) standoff += head.distance->Distance(spikes.point(spikes.strand_offsets[s + 1] - 1));
  EXPECT_GT(standoff / spikes.num_strands(), 0.015);  // Band-limited distance: at least 1.5 cm out.
}

TEST(HairstyleGenerator, PonytailGathersStrandsAtTheTie) {
  HairstyleParameters s = DefaultDatabaseStyle(1, 6);
  ASSERT_EQ(s.tie, HairTie::kPonytail);
  const HairModel model = GrowHairstyle(TestHead(), s, Vertices(60));
  // Far below the tie, the tail is narrow: its tips spread less than the head is wide.
  float lo = 1e9f, hi = -1e9f;
  for (std::size_t strand = 0; strand < model.num_strands(); ++strand) {
    const float* tip = model.point(model.strand_offsets[strand + 1] - 1);
    if (tip[1] < 1.55f) lo = std::min(lo, tip[0]), hi = std::max(hi, tip[0]);
  }
  ASSERT_LT(lo, hi) << "no tips below the neck";
  EXPECT_LT(hi - lo, 0.15f);
}

TEST(HairstyleGenerator, DefaultDatabaseCoversEveryCategoryAndTexture) {
  std::set<std::string> categories;
  int curly = 0, wavy = 0, straight = 0, tied = 0, fringe = 0;
  for (std::uint64_t i = 0; i < 64; ++i) {
    const HairstyleParameters s = DefaultDatabaseStyle(1, i);
    EXPECT_NO_THROW(s.Check());
    categories.insert(s.category);
    curly += s.curl_radius > 0;
    wavy += s.wave_amplitude > 0;
    straight += s.curl_radius == 0 && s.wave_amplitude == 0;
    tied += s.tie != HairTie::kNone;
    fringe += s.fringe_length > 0;
  }
  EXPECT_EQ(categories.size(), 8u);
  EXPECT_GT(curly, 3);
  EXPECT_GT(wavy, 3);
  EXPECT_GT(straight, 10);
  EXPECT_EQ(tied, 16);
  EXPECT_GT(fringe, 2);
}

// Found by a 35,000-style run: a buzz cut's sides came out under the 2 mm minimum length.
TEST(HairstyleGenerator, EveryDefaultStyleOfALargeDatabaseHasValidParameters) {
  for (std::uint64_t seed : {1u, 2u}) {
    for (std::uint64_t i = 0; i < 40000; ++i) ASSERT_NO_THROW(DefaultDatabaseStyle(seed, i).Check()) << "seed " << seed << " style " << i;
  }
}

TEST(HairstyleGenerator, CheckRejectsOutOfRangeParameters) {
  HairstyleParameters s;
  s.volume = 0.05;
  EXPECT_THROW(s.Check(), ValueError);
  s = HairstyleParameters();
  s.length_back = 0;
  EXPECT_THROW(s.Check(), ValueError);
  HairGrowthOptions options;
  options.vertices_per_strand = 1;
  EXPECT_THROW(options.Check(), ValueError);
}

}  // namespace
}  // namespace hair
