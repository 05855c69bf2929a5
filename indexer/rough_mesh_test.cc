#include "indexer/rough_mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "base/errors.h"

namespace hair {
namespace {

constexpr double kPi = std::numbers::pi;

// Latitude rings on a sphere about the head centre, vertices `spacing` apart: hair lying on a shell.
HairModel SphereShell(double radius, double spacing) {
  HairModel model;
  const int rings = int(kPi * radius / spacing);
  for (int i = 1; i < rings; ++i) {
    const double polar = kPi * i / rings;
    const double ring_radius = radius * std::sin(polar);
    const int n = std::max(3, int(2 * kPi * ring_radius / spacing));
    std::vector<float> xyz;
    for (int k = 0; k <= n; ++k) {
      const double azimuth = 2 * kPi * k / n;
      xyz.insert(xyz.end(), {float(ring_radius * std::cos(azimuth)), float(1.72 + radius * std::cos(polar)), float(ring_radius * std::sin(azimuth))});
    }
    model.AddStrand(xyz);
  }
  return model;
}

HairModel Merge(const HairModel& a, const HairModel& b) {
  HairModel out = a;
  for (std::size_t s = 0; s < b.num_strands(); ++s) out.AddStrand(std::span<const float>(b.point(b.strand_begin(s)), 3 * b.strand_size(s)));
  return out;
}

RoughMeshOptions FineOptions() {
  RoughMeshOptions options;
  options.voxel_size = 0.003;
  options.dilation = 0;
  options.max_vertices = 0;  // Keep the fine voxels: these tests measure geometry.
  return options;
}

TEST(RoughMesh, SphereShellGivesTheSphereArea) {
  const double radius = 0.15;
  RoughMeshReport report;
  const TriangleMesh mesh = BuildRoughHairMesh(SphereShell(radius, 0.002), FineOptions(), &report);
  const double analytic = 4 * kPi * radius * radius;
  EXPECT_NEAR(SurfaceArea(mesh) / analytic, 1.0, 0.05) << "area " << SurfaceArea(mesh) << " vs " << analytic;
  // The shell's inner face was removed: about half the vertices went.
  EXPECT_GT(report.inner_vertices_removed, report.vertices_before_removal / 3);
}

TEST(RoughMesh, ConcentricShellsKeepOnlyTheOuterSurface) {
  const double inner_radius = 0.12, outer_radius = 0.16;
  const HairModel shells = Merge(SphereShell(inner_radius, 0.002), SphereShell(outer_radius, 0.002));
  RoughMeshOptions keep = FineOptions();
  keep.remove_inner_layer = false;
  const double all_area = SurfaceArea(BuildRoughHairMesh(shells, keep));
  const TriangleMesh mesh = BuildRoughHairMesh(shells, FineOptions());
  const double outer_area = 4 * kPi * outer_radius * outer_radius;
  // Without removal: both faces of both shells.
  EXPECT_NEAR(all_area / (2 * outer_area + 2 * 4 * kPi * inner_radius * inner_radius), 1.0, 0.06);
  EXPECT_NEAR(SurfaceArea(mesh) / outer_area, 1.0, 0.05);
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const float* p = &mesh.vertices[3 * v];
    const double r = std::sqrt(p[0] * p[0] + (p[1] - 1.72) * (p[1] - 1.72) + p[2] * p[2]);
    ASSERT_GT(r, outer_radius - 0.003) << "vertex " << v << " at radius " << r;
  }
}

TEST(RoughMesh, TooManyVerticesAreRebuiltWithCoarserVoxelsNearTheLimit) {
  RoughMeshOptions options;
  options.voxel_size = 0.003;
  options.dilation = 0;
  options.max_vertices = 3000;
  RoughMeshReport report;
  const TriangleMesh mesh = BuildRoughHairMesh(SphereShell(0.15, 0.002), options, &report);
  EXPECT_GT(report.voxel_size, 0.003);
  EXPECT_LE(mesh.num_vertices(), 3000u * 1.1);
  EXPECT_GE(mesh.num_vertices(), 3000u / 2);
  // The boundary of the voxels a thin shell marks lies half a voxel outside it.
  const double outer = 0.15 + 0.5 * report.voxel_size;
  EXPECT_NEAR(SurfaceArea(mesh) / (4 * kPi * outer * outer), 1.0, 0.05) << "voxel " << report.voxel_size;
}

TEST(RoughMesh, EmptyInputGivesAnEmptyMeshAndBadOptionsAreRejected) {
  EXPECT_EQ(BuildRoughHairMesh(HairModel(), RoughMeshOptions()).num_vertices(), 0u);
  RoughMeshOptions options;
  options.voxel_size = 0;
  EXPECT_THROW(BuildRoughHairMesh(SphereShell(0.1, 0.01), options), ValueError);
}

}  // namespace
}  // namespace hair
