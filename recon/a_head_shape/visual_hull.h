// The visual hull by shape from silhouettes (the paper, section A; Laurentini 1994): voxels of a
// box around the head are kept when every view that sees them sees the person there. A few wrong
// masks are tolerated: a voxel may fall outside `tolerance` silhouettes. The voxels become an
// OpenVDB level set and its mesh; each mesh vertex gets the paper's view confidence from its
// azimuth.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "formats/cameras.h"
#include "formats/mesh.h"

namespace hair {

struct VisualHullOptions {
  /// The carved box in the head frame, metres: head and hair down to the shoulders.
  std::array<double, 3> box_min{-0.26, 1.22, -0.26}, box_max{0.26, 2.02, 0.26};
  /// Voxel edge, metres.
  double voxel_size = 0.004;
  /// A voxel may be outside this fraction of the views that see it (at least one view).
  double tolerance = 0.05;
  /// A voxel must be seen by at least this many views, and by this fraction of them (a voxel
  /// that most frames do not see, beyond the frames' edges, is not carved by them).
  int min_views = 3;
  double min_view_fraction = 0.5;
  /// Only the largest connected piece is kept (stray voxels of a wrong mask are dropped).
  bool largest_piece = true;

  void Check() const;
};

struct VisualHull {
  std::array<double, 3> origin{};  // Centre of voxel (0, 0, 0).
  double voxel_size = 0;
  std::array<int, 3> dims{};       // Voxels along x, y, z.
  std::vector<std::uint8_t> occupied;  // x fastest, then y, then z.
  TriangleMesh mesh;               // Outward winding.
  std::vector<float> confidence;   // Per mesh vertex, the view confidence in [0, 1].

  std::size_t Index(int x, int y, int z) const { return (std::size_t(z) * dims[1] + std::size_t(y)) * dims[0] + std::size_t(x); }
  std::size_t num_occupied() const;
};

/// Carves with `masks` (CV_8U, non-zero person) in the cameras of `rig` (same order). Throws
/// ValueError when nothing is left (the masks and cameras disagree).
VisualHull CarveVisualHull(const CameraRig& rig, const std::vector<cv::Mat>& masks, const VisualHullOptions& options);

/// Meshes the occupied voxels (OpenVDB level set, volumeToMesh) and sets per-vertex confidence
/// from the confident azimuth ranges (head_alignment.h).
void MeshVisualHull(VisualHull& hull, const std::array<double, 4>& confident_ranges);

/// Intersection over union of two hulls on the same grid.
double HullIoU(const VisualHull& a, const VisualHull& b);

/// How much of each person mask the hull's silhouette covers (`hull` meshed, in `rig`'s frame),
/// within the rows the silhouette spans (the body below the carved box does not count), the
/// mean over the frames; 0 with no frame to judge. The hull keeps only what the views agree on,
/// so cameras that do not explain the silhouettes (a registration folded away) carve it thin:
/// 0.94 to 0.99 on the benchmark scenes, 0.88 with a quarter of the cameras folded
/// (benchmarks/RESULTS.md, "Cameras that fold").
double HullSilhouetteCoverage(const CameraRig& rig, const std::vector<cv::Mat>& masks, const TriangleMesh& hull);

/// Writes the occupied voxels as an OpenVDB file (a bool grid named "hull"), atomically.
void WriteHullVdb(const VisualHull& hull, const std::filesystem::path& path);

}  // namespace hair
