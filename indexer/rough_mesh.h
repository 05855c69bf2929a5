// The rough hair mesh M_i of a style (the paper, section D, "3D Strands to Query a Hair
// Database"): voxels around every strand vertex (OpenVDB), a mesh of their boundary, Laplacian
// smoothing (OpenMesh), then the inner layer removed: a vertex whose ray from the head centre
// outward through it meets another part of the shape is inside the hair volume (Embree). What is
// left is the outer surface of the hair, the shape the visual hull's hair part X_h is compared with.
#pragma once

#include <array>

#include "formats/hair_model.h"
#include "formats/mesh.h"

namespace hair {

struct RoughMeshOptions {
  /// Voxel edge, metres: the finest used. At 6 mm, procedural styles of 10,000 strands give
  /// 6,000 (tied) to 33,000 (waist-long) vertices.
  double voxel_size = 0.006;
  /// Most vertices wanted (the paper's rough meshes have 5,000 to 7,000). Vertex counts go as the
  /// inverse square of the voxel size: a voxel surface predicted to give more after inner-layer
  /// removal is rebuilt coarser before smoothing, and a finished mesh with more is rebuilt (each up
  /// to three times). 0 keeps `voxel_size` whatever the count.
  int max_vertices = 7000;
  /// Extra voxels around each strand vertex (0 marks just the voxels the strands pass through).
  int dilation = 1;
  /// Morphological closing steps that fill gaps between strands, voxels.
  int closing_steps = 1;
  /// Jacobi Laplacian smoothing iterations.
  int smoothing_iterations = 10;
  /// Drop the inner layer (rays from `centre` outward through each vertex).
  bool remove_inner_layer = true;
  /// Where the rays start: the head centre, metres.
  std::array<double, 3> centre{0.0, 1.72, 0.0};

  void Check() const;
};

struct RoughMeshReport {
  double voxel_size = 0;  // The voxel size the mesh was built with, metres.
  std::size_t vertices_before_removal = 0;
  std::size_t inner_vertices_removed = 0;
  int attempts = 0;  // Builds done (1 + coarsenings).
  // Seconds spent per stage, summed over attempts (for the indexer's benchmarks).
  double seconds_voxelise = 0, seconds_level_set = 0, seconds_mesh = 0, seconds_smooth = 0, seconds_inner_layer = 0;
};

/// Builds M_i. An empty model gives an empty mesh.
TriangleMesh BuildRoughHairMesh(const HairModel& strands, const RoughMeshOptions& options, RoughMeshReport* report = nullptr);

}  // namespace hair
