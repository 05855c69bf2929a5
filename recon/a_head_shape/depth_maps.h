// Depth maps D_i (the paper, section A). COLMAP's dense stereo needs CUDA, so: the visual hull's
// depth along each pixel ray (Embree), refined by photo-consistency within a band behind it (the
// hull encloses the surface, so the surface is at or behind the hull's first hit): normalised
// cross-correlation of a patch against the neighbouring frames, best depth wins where it is
// distinctive, the hull's depth stays elsewhere.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "base/progress.h"
#include "formats/cameras.h"
#include "formats/mesh.h"

namespace hair {

struct DepthOptions {
  /// The search band behind the hull, metres, and its steps. The hull cannot carve concavities
  /// (a face between curtains of long hair lies several centimetres behind it), hence 8 cm.
  double band = 0.08;
  int steps = 20;
  /// Patch half-size, pixels (a (2r+1)^2 patch), and the neighbours on each side in time.
  int patch_radius = 2;
  int neighbours = 2;
  /// Below this correlation the refinement is not trusted and the hull's depth stays.
  double min_correlation = 0.6;
  /// The search runs on every `stride`-th pixel of each row and column; the others take the
  /// offset behind the hull of the nearest searched pixel (the offset varies slowly).
  int stride = 2;

  void Check() const;
};

/// One CV_32F camera-z map (metres, 0 off the person) per camera of `rig`, from the hull mesh,
/// the frames (CV_8UC3) and the masks. Throws ValueError on mismatched inputs.
std::vector<cv::Mat> ComputeDepthMaps(const CameraRig& rig, const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks,
                                      const TriangleMesh& hull, const DepthOptions& options, const ProgressCallback& progress = {});


/// Hull-only depth of one camera (the first hit along each pixel ray), for tests and measures.
cv::Mat RenderMeshDepth(const CameraRig& rig, std::size_t frame, const TriangleMesh& mesh);
/// The same for every camera of `rig`, the mesh put in Embree once.
std::vector<cv::Mat> RenderMeshDepths(const CameraRig& rig, const TriangleMesh& mesh);

}  // namespace hair
