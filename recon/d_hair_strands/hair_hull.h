// X_h, the rough shape of the hair (the paper, section D: "the visual hull ... labelled as hair"):
// the visual hull's vertices whose mean hair probability over the frames that see them (by the
// depth maps) is above 0.5, and the faces whose three vertices are hair.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "formats/cameras.h"
#include "formats/mesh.h"

namespace hair {

/// `hair` and `depths` per camera of `rig` (CV_32F probability; camera z, 0 for none); cameras
/// with `used` 0 are left out. `tolerance`: a vertex is seen when within this of the depth, metres.
TriangleMesh HairHull(const TriangleMesh& hull, const CameraRig& rig, const std::vector<cv::Mat>& hair, const std::vector<int>& used,
                      const std::vector<cv::Mat>& depths, double tolerance);

/// Whether X_h reaches the bottom edge of the image (the lowest 3%) in most of the used frames:
/// the hair runs on below the frames, and its height and area bound a style from below only.
bool HairHullCutBelow(const TriangleMesh& hair_hull, const CameraRig& rig, const std::vector<int>& used);

}  // namespace hair
