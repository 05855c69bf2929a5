// The hair as the frames see it: the strands drawn as lines into a camera, the head hiding what
// lies behind it (the paper's Table 1 draws the hair "as lines onto the images"; a render of the
// head and its hair hides the lines behind the head), and how well that agrees with a set of hair
// masks. The measures score the output against the true masks with it; part D chooses between the
// deformed and the undeformed style with it against the run's own masks.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <vector>

#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"

namespace hair {

/// The strands of `model` as 1-pixel 8-connected lines into camera `c` of `rig`: CV_8U, 255 on
/// the lines. Vertices behind the camera are skipped. With `head_depth` (CV_32F camera depth of
/// a head in that camera, 0 off it) a line's pixels at or behind the head are left out. Throws
/// ValueError on a depth map of another size or type.
cv::Mat DrawStrandLines(const HairModel& model, const CameraRig& rig, std::size_t c, const cv::Mat& head_depth = {});

/// The head's camera depth in every camera of `rig` (CV_32F, 0 off it), for DrawStrandLines.
std::vector<cv::Mat> HeadDepths(const CameraRig& rig, const TriangleMesh& head);

/// Mean over the cameras `cameras` of `rig` of the IoU between the strands' lines in front of
/// the head (`head_depths`: one per camera of `rig`, or empty for no head) and `masks` (one per
/// camera of `rig`; CV_8U or CV_32F, hair above half its range). Throws ValueError on mismatched
/// inputs.
double HairMaskAgreement(const HairModel& model, const CameraRig& rig, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& head_depths,
                         const std::vector<std::size_t>& cameras);

}  // namespace hair
