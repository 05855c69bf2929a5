// View correction (the paper, section D, "View Correction and Global Deformation"): where the
// video's views do not constrain the visual hull (azimuths outside the confident ranges of part
// A), X_h is stretched, and so is M_i' registered to it. Each vertex v_i' of M_i' gets the view
// confidence c_i of its azimuth (head_alignment.h, ViewConfidence), and the corrected mesh
// minimises the paper's energy, Laplacian mesh editing after Sorkine et al. 2004,
//   E = sum_i (1 - c_i) |L(v_i'') - L(v_i)|^2 + lambda sum_{c_i = 1} |v_i'' - x_i|^2
//       + kappa sum_i |v_i'' - v_i'|^2,
// with L the uniform Laplacian, v_i M_i's vertex before deformation, x_i the closest point of X_h
// to v_i' (v_i' itself where X_h is not near). The confident vertices take their place on X_h and
// the others M_i's shape. kappa, far below lambda, only fixes the position of a part of the mesh
// that has no confident vertex (the Laplacian alone leaves its translation free).
#pragma once

#include <vector>

#include "formats/mesh.h"
#include "formats/vec3.h"
#include "recon/d_hair_strands/deformable_registration.h"

namespace hair {

struct ViewCorrectionOptions {
  double lambda = 1e-5;  // The paper's.
  double kappa = 1e-9;

  void Check() const;
};

/// The corrected vertex positions v_i''. `original` is M_i, `registered` M_i''s vertices,
/// `confidence` c_i and `targets` x_i, one per vertex. Throws ValueError on mismatched sizes.
std::vector<Vec3> CorrectView(const TriangleMesh& original, const std::vector<Vec3>& registered, const std::vector<double>& confidence,
                              const std::vector<Vec3>& targets, const ViewCorrectionOptions& options);

/// The transforms T_i after the correction, for the strand transfer: vertex i's linear part blended
/// towards the identity by its confidence (c_i A_i + (1 - c_i) I: where the registration is not
/// trusted neither is its stretch), and the translation that takes v_i to v_i''.
std::vector<AffineMap> CorrectedTransforms(const std::vector<AffineMap>& registration, const std::vector<Vec3>& original,
                                           const std::vector<Vec3>& corrected, const std::vector<double>& confidence);

}  // namespace hair
