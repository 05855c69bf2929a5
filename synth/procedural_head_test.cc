#include "synth/procedural_head.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "base/errors.h"
#include "formats/example_model.h"
#include "formats/mesh.h"
#include "synth/test_head.h"

namespace hair {
namespace {

using testing::TestHead;

TEST(ProceduralHead, MeshIsWatertightAndOrientedOutward) {
  const TriangleMesh& mesh = TestHead().mesh;
  ASSERT_GT(mesh.num_faces(), 5000u);
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    for (int e = 0; e < 3; ++e) ++directed[{mesh.faces[3 * f + e], mesh.faces[3 * f + (e + 1) % 3]}];
  }
  // Closed and consistently oriented: each directed edge once, and its reverse once.
  for (const auto& [edge, count] : directed) {
    ASSERT_EQ(count, 1) << edge.first << "-" << edge.second;
    ASSERT_EQ(directed.count({edge.second, edge.first}), 1u) << "boundary edge " << edge.first << "-" << edge.second;
  }
  double volume = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const float* a = &mesh.vertices[3 * mesh.faces[3 * f]];
    const float* b = &mesh.vertices[3 * mesh.faces[3 * f + 1]];
    const float* c = &mesh.vertices[3 * mesh.faces[3 * f + 2]];
    volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
  }
  EXPECT_GT(volume, 0.002);  // A head is a few litres.
  EXPECT_LT(volume, 0.01);
}

TEST(ProceduralHead, BoundingBoxIsWithinFifteenPercentOfTheUscHead) {
  const TriangleMesh& mesh = TestHead().mesh;
  const char* env = std::getenv("HAIR_SHARED_DATA_DIR");
  const std::filesystem::path usc_path = std::filesystem::path(env ? env : HAIR_SHARED_DATA_DIR) / "heads/usc_head/head_model.obj";
  if (!std::filesystem::exists(usc_path)) GTEST_SKIP() << "../shared/data is absent";
  const TriangleMesh usc = ReadTriangleMesh(usc_path);
  auto extent = [](const TriangleMesh& m, int axis) {
    float lo = 1e9f, hi = -1e9f;
    for (std::size_t v = 0; v < m.num_vertices(); ++v) {
      lo = std::min(lo, m.vertices[3 * v + axis]);
      hi = std::max(hi, m.vertices[3 * v + axis]);
    }
    return hi - lo;
  };
  for (int axis = 0; axis < 3; ++axis) {
    const float ours = extent(mesh, axis), theirs = extent(usc, axis);
    EXPECT_NEAR(ours / theirs, 1.0, 0.15) << "axis " << axis << ": " << ours << " vs " << theirs;
  }
}

TEST(ProceduralHead, SixtySixLandmarksLieOnTheSurface) {
  const ProceduralHead& head = TestHead();
  ASSERT_EQ(head.landmarks.size(), 66u);
  for (const Landmark& l : head.landmarks) {
    EXPECT_NE(l.dlib_index, 60);
    EXPECT_NE(l.dlib_index, 64);
    const double p[3] = {l.position[0], l.position[1], l.position[2]};
    EXPECT_LT(std::abs(HeadImplicitDistance(head.shape, p)), 1e-4) << "landmark " << l.dlib_index;
    EXPECT_LT(std::abs(head.distance->Distance(l.position.data())), 0.001f) << "landmark " << l.dlib_index;
  }
  // Anatomy: eyes above the nose tip above the mouth above the chin; the right eye at -x.
  auto at = [&](int dlib) {
    for (const Landmark& l : head.landmarks) {
      if (l.dlib_index == dlib) return l.position;
    }
    return std::array<float, 3>{};
  };
  EXPECT_GT(at(36)[1], at(30)[1]);
  EXPECT_GT(at(30)[1], at(51)[1]);
  EXPECT_GT(at(51)[1], at(8)[1]);
  EXPECT_LT(at(36)[0], 0.0f);
  EXPECT_GT(at(45)[0], 0.0f);
  EXPECT_GT(at(30)[2], at(36)[2]);  // The nose tip stands out of the face.
}

TEST(ProceduralHead, RootsLieOnTheScalpWithOutwardNormals) {
  const ProceduralHead& head = TestHead();
  ASSERT_EQ(head.num_roots(), 2000u);
  for (std::size_t r = 0; r < head.num_roots(); ++r) {
    const float* p = &head.roots[3 * r];
    const float* n = &head.root_normals[3 * r];
    ASSERT_TRUE(IsScalp(head.shape, p)) << "root " << r;
    ASSERT_LT(std::abs(head.distance->Distance(p)), 0.0015f) << "root " << r;
    ASSERT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0f, 1e-4f);
    const float out[3] = {p[0] - float(kHeadCentre[0]), p[1] - float(kHeadCentre[1]), p[2] - float(kHeadCentre[2])};
    ASSERT_GT(n[0] * out[0] + n[1] * out[1] + n[2] * out[2], 0.0f) << "root " << r;
  }
}

TEST(ProceduralHead, RootsAreUniformByArea) {
  // The share of roots in a region matches the share of scalp area there.
  const ProceduralHead& head = TestHead();
  const TriangleMesh& mesh = head.mesh;
  double area_total = 0, area_front = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const std::uint32_t* t = &mesh.faces[3 * f];
    if (!head.scalp_vertex[t[0]] || !head.scalp_vertex[t[1]] || !head.scalp_vertex[t[2]]) continue;
    TriangleMesh one;
    for (int k = 0; k < 3; ++k) one.vertices.insert(one.vertices.end(), &mesh.vertices[3 * t[k]], &mesh.vertices[3 * t[k]] + 3);
    one.faces = {0, 1, 2};
    const double a = SurfaceArea(one);
    area_total += a;
    if (one.vertices[2] + one.vertices[5] + one.vertices[8] > 0) area_front += a;
  }
  std::size_t front = 0;
  for (std::size_t r = 0; r < head.num_roots(); ++r) front += head.roots[3 * r + 2] > 0;
  const double expected = area_front / area_total;
  const double observed = double(front) / head.num_roots();
  // Binomial standard deviation at 2,000 roots is about 0.011.
  EXPECT_NEAR(observed, expected, 0.04);
}

TEST(ProceduralHead, LevelSetAgreesWithTheImplicitSurfaceNearIt) {
  const ProceduralHead& head = TestHead();
  SplitMix64 random(5);
  int checked = 0;
  for (int i = 0; i < 20000 && checked < 500; ++i) {
    const float p[3] = {float(random.Uniform(-0.15, 0.15)), float(random.Uniform(1.5, 1.95)), float(random.Uniform(-0.15, 0.17))};
    const double pd[3] = {p[0], p[1], p[2]};
    const double exact = HeadImplicitDistance(head.shape, pd);
    if (std::abs(exact) > 0.004) continue;
    ++checked;
    EXPECT_NEAR(head.distance->Distance(p), exact, 0.0015) << p[0] << " " << p[1] << " " << p[2];
  }
  EXPECT_EQ(checked, 500);
}

TEST(ProceduralHead, ShapeFactorsScaleTheHead) {
  ProceduralHeadOptions options;
  options.num_roots = 100;
  options.voxel_size = 0.004;
  options.shape.width = 1.2;
  const ProceduralHead wide = BuildProceduralHead(options);
  options.shape.width = 1.0;
  const ProceduralHead normal = BuildProceduralHead(options);
  auto width = [](const TriangleMesh& m) {
    float lo = 1e9f, hi = -1e9f;
    for (std::size_t v = 0; v < m.num_vertices(); ++v) lo = std::min(lo, m.vertices[3 * v]), hi = std::max(hi, m.vertices[3 * v]);
    return hi - lo;
  };
  EXPECT_NEAR(width(wide.mesh) / width(normal.mesh), 1.2, 0.05);
  options.shape.jaw = 3.0;
  EXPECT_THROW(BuildProceduralHead(options), ValueError);
}

// Heads built and freed one after another in one thread, each sampled: each distance is its own
// head's. (The samplers' per-thread cache was once keyed on the grid's address, and part C's nine
// heads in a row crashed where a new grid took a freed one's; this loop did not happen to reuse an
// address with that code, so it guards the values, not that crash.)
TEST(ProceduralHead, EachHeadOfManyBuiltInTurnSamplesItsOwnLevelSet) {
  ProceduralHeadOptions options;
  options.num_roots = 10;
  options.voxel_size = 0.006;
  for (int i = 0; i < 8; ++i) {
    options.shape.width = 0.85 + 0.05 * i;
    const ProceduralHead head = BuildProceduralHead(options);
    // Beside the head on its widest axis, near the surface: the distance follows the width.
    int checked = 0;
    for (int k = 0; k <= 120; ++k) {
      const float p[3] = {0.04f + 0.001f * float(k), 1.72f, 0.0f};
      const double pd[3] = {p[0], p[1], p[2]};
      const double exact = HeadImplicitDistance(head.shape, pd);
      if (std::abs(exact) > 0.004) continue;
      ++checked;
      EXPECT_NEAR(head.distance->Distance(p), exact, 0.002) << "width " << options.shape.width << ", x " << p[0];
    }
    EXPECT_GT(checked, 3) << "width " << options.shape.width;
  }
}

TEST(ProceduralHead, IsDeterministic) {
  ProceduralHeadOptions options;
  options.num_roots = 300;
  options.voxel_size = 0.004;
  const ProceduralHead a = BuildProceduralHead(options);
  const ProceduralHead b = BuildProceduralHead(options);
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_EQ(a.roots, b.roots);
}

}  // namespace
}  // namespace hair
