// The local deformation's 3D orientation field V (the paper, section D, "Local Deformation", after
// Fu et al. 2007): a grid over the hair's box whose voxels hold a hair direction. Voxels that the
// deformed style's strands pass through are constrained to their mean tangent (C, weight w1), the
// voxels within a radius of the 3D query strands to the query's tangent (Q, weight w2), and the
// field minimises
//     E(v) = sum_V |Delta v_i|^2 + w1 sum_C |v_i - c_i|^2 + w2 sum_Q |v_i - q_i|^2,
// Delta the discrete (6-neighbour) Laplacian: a sparse least-squares problem, solved per
// component by conjugate gradients on its normal equations (Eigen). The unknowns are the voxels of
// the hair volume (C and Q, dilated), where the strands are regrown (regrowth.h); the Laplacian
// there counts only neighbours inside the volume, so its border is free (a constant field has
// Delta v = 0 and is reproduced from any constraints that agree with it).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "formats/hair_model.h"
#include "formats/vec3.h"
#include "recon/a_head_shape/head_alignment.h"

namespace hair {

struct OrientationFieldOptions {
  /// Voxels along the longest side of the hair's box (the paper: 80 x 80 x 80); the voxels are
  /// cubes, so the shorter sides get fewer.
  int resolution = 80;
  /// w1, the weight of the deformed style's directions (the paper: 1).
  double strand_weight = 1.0;
  /// w2, the weight of the query strands' directions (the paper: 0.1).
  double query_weight = 0.1;
  /// Voxels around each query strand sample that it constrains (the paper: 2).
  int query_radius = 2;
  /// The hair volume: the constrained voxels dilated by this many voxels.
  int volume_dilation = 2;
  /// Conjugate gradients: at most this many iterations, stopping at this relative residual.
  int max_iterations = 1000;
  double tolerance = 1e-5;

  /// Throws ValueError naming the option out of range.
  void Check() const;
  nlohmann::json ToJson() const;
};

struct OrientationFieldReport {
  std::size_t strand_voxels = 0, query_voxels = 0, unknowns = 0;
  int iterations = 0;          // The most over the three components.
  double relative_residual = 0;  // The largest over the three components.
  double seconds = 0;
};

class OrientationField {
 public:
  OrientationField() = default;
  /// Builds and solves the field over the box of `strands` and `query` (either may be empty, not
  /// both). Deterministic. Throws ValueError (options, no strand).
  OrientationField(const HairModel& strands, const HairModel& query, const OrientationFieldOptions& options);

  /// The field's unit direction at `p` (metres), trilinear over the hair volume's voxels; zero
  /// outside the volume.
  Vec3 Direction(const Vec3& p) const;
  /// Whether `p` lies in a voxel of the hair volume.
  bool Inside(const Vec3& p) const;

  const std::array<int, 3>& dims() const { return dims_; }
  double voxel_size() const { return voxel_; }
  /// Centre of voxel (0, 0, 0), metres.
  const Vec3& origin() const { return origin_; }
  const OrientationFieldReport& report() const { return report_; }
  /// The solved (unnormalised) vector of voxel (i, j, k), and whether it is in the volume.
  Vec3 Value(int i, int j, int k) const;
  bool InVolume(int i, int j, int k) const;

  /// Writes the field as an OpenVDB vector grid ("orientation", Vec3s, world-space voxels of the
  /// field's size, active over the hair volume, unit vectors), atomically. Throws IoError.
  void WriteVdb(const std::filesystem::path& path, const Similarity& to_frame = Similarity()) const;

 private:
  std::ptrdiff_t Index(int i, int j, int k) const;
  std::array<int, 3> dims_{0, 0, 0};
  Vec3 origin_{};
  double voxel_ = 0;
  std::vector<std::int32_t> unknown_;  // Per voxel: its unknown, or -1 outside the volume.
  std::vector<Vec3> values_;           // Per unknown.
  OrientationFieldReport report_;
};

}  // namespace hair
