// The hair as the frames see it: the strands drawn as lines into a camera, the head hiding what
// lies behind it (the paper's Table 1 draws the hair "as lines onto the images"; a render of the
// head and its hair hides the lines behind the head), and how well that agrees with a set of hair
// masks. The measures score the output against the true masks with it; part D chooses the output
// style with it against the run's own masks. And trimming strands to masks: part D cuts the
// regrown strands where the frames see them off the person.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "recon/b_strands_2d/orientation_map.h"

namespace hair {

/// The strands of `model` as 1-pixel 8-connected lines into camera `c` of `rig`: CV_8U, 255 on
/// the lines. Vertices behind the camera are skipped. With `head_depth` (CV_32F camera depth of
/// a head in that camera, 0 off it) a line's pixels at or behind the head are left out. Throws
/// ValueError on a depth map of another size or type.
cv::Mat DrawStrandLines(const HairModel& model, const CameraRig& rig, std::size_t c, const cv::Mat& head_depth = {});

/// The head's camera depth in every camera of `rig` (CV_32F, 0 off it), for DrawStrandLines.
std::vector<cv::Mat> HeadDepths(const CameraRig& rig, const TriangleMesh& head);

/// For each of the cameras `cameras` of `rig`, the IoU between the strands' lines in front of
/// the head (`head_depths`: one per camera of `rig`, or empty for no head) and `masks` (one per
/// camera of `rig`; CV_8U or CV_32F, hair above half its range). `ignored`: empty, or one CV_8U
/// mask per camera of `rig` (each may be empty) whose non-zero pixels count for neither (what a
/// hat covers). Throws ValueError on mismatched inputs.
std::vector<double> HairMaskAgreements(const HairModel& model, const CameraRig& rig, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& head_depths,
                                       const std::vector<std::size_t>& cameras, const std::vector<cv::Mat>& ignored = {});
/// Their mean (0 without cameras).
double HairMaskAgreement(const HairModel& model, const CameraRig& rig, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& head_depths,
                         const std::vector<std::size_t>& cameras);

/// The direction of the strands a camera sees in front: per pixel, the 2D orientation of the
/// nearest strand segment drawn there (radians in [0, pi), x right, y down, as
/// OrientationMap::theta), NaN where no strand is drawn or only behind the head (`head_depth` as
/// in DrawStrandLines). CV_32F of the frame's size. Throws ValueError as DrawStrandLines.
cv::Mat DrawStrandOrientation(const HairModel& model, const CameraRig& rig, std::size_t c, const cv::Mat& head_depth = {});

/// For each of the cameras `cameras` of `rig`: how well the strands seen in front
/// (DrawStrandOrientation) follow the frame's orientation map (`orientation`, one per camera of
/// `rig`; those of `cameras` computed from their images) where the map is confident (at least
/// `min_confidence`) and `masks` (as in HairMaskAgreements) is hair: the mean of cos(2 d) over
/// those pixels, d the angle between the two; 1 where they run alike, 0 for unrelated directions,
/// -1 crosswise; 0 in a frame without such a pixel. The masks see a hair's outline; this sees how
/// its strands run inside it. `ignored` as in HairMaskAgreements. Throws ValueError on mismatched
/// inputs.
std::vector<double> HairOrientationAgreements(const HairModel& model, const CameraRig& rig, const std::vector<OrientationMap>& orientation, const std::vector<cv::Mat>& masks,
                                              const std::vector<cv::Mat>& head_depths, const std::vector<std::size_t>& cameras, double min_confidence,
                                              const std::vector<cv::Mat>& ignored = {});

/// Trimming strands to masks of where they may be: a strand's tip that most frames seeing it put
/// off their mask is hair the person does not have. Part D trims to the person masks, not the
/// hair masks: a database style longer than the person's hair or strands the deformation left
/// beyond X_h stand out against the background, while hair the network misses over the body
/// would be cut by the hair masks (on the waist-length bench-5 that cost 0.09 of Table 1 IoU
/// behind the head; benchmarks/RESULTS.md, "Trimming and the masks' choice among the 20").
struct StrandTrimOptions {
  /// false (`--no-trim`): the strands as regrown.
  bool enabled = true;
  /// A vertex is off where at least this fraction of the frames that see it (inside the frame,
  /// in front of the head) put it off their mask. A third, not a majority: a strand over the
  /// cheek in the side views lies over hair in the frontal and back ones, so half the frames
  /// rarely agree on it; one frame's mistake still does not cut (one of three is under 0.34).
  /// Measured 0.5 -> 0.34 on the 12 benchmark scenes and on 9 held-out ones (benchmarks/
  /// RESULTS.md, "Hair over a head the masks see bare").
  double off_fraction = 0.34;
  /// The masks are grown by this many pixels first: their edges, the cameras and the head frame
  /// are each a pixel or two off, and the lines are one pixel wide.
  int tolerance_pixels = 3;
  /// A strand that keeps less than this, metres, is removed.
  double min_length = 0.002;
  /// Part D: a vertex is off too where it lies over the head's outline and the hair masks leave
  /// it out (PersonLessBareHead): the frames see the face, the ears or the forehead bare there, so
  /// a style's strands that hang over them are not the person's hair. Below the head (over the
  /// body, where the network misses hanging hair) only the person mask counts. false
  /// (`--no-bare-head-trim`): the person masks alone.
  bool bare_head_is_off = true;

  void Check() const;
  nlohmann::json ToJson() const;
};

struct StrandTrimReport {
  std::size_t strands = 0;   // Given.
  std::size_t trimmed = 0;   // Shortened (and kept).
  std::size_t removed = 0;   // Off the masks from the root on, or shorter than min_length once trimmed.
  double mean_length_before = 0, mean_length_after = 0;  // Metres, over the strands given / kept.
  double seconds = 0;
};

/// `person` (CV_8U) less the bare head: the pixels over the head (`head_depth` > 0, CV_32F) that
/// neither `hair` (a probability or a mask, as HairMaskAgreements' masks) nor `covered` (CV_8U,
/// may be empty: what a hat covers counts as hair) holds. All of one size, else ValueError.
cv::Mat PersonLessBareHead(const cv::Mat& person, const cv::Mat& head_depth, const cv::Mat& hair, const cv::Mat& covered);

/// `hair` with each strand cut after its last vertex that is not off the masks (StrandTrimOptions)
/// in the cameras `cameras` of `rig`; `masks` (where strands may be) and `head_depths` as in
/// HairMaskAgreement. A vertex
/// no camera sees counts as hair. Each kept strand keeps its vertex count, resampled evenly along
/// what is left (per-vertex colours, widths and opacities with it). Deterministic. Throws
/// ValueError on mismatched inputs or options.
HairModel TrimStrandsToMasks(const HairModel& hair, const CameraRig& rig, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& head_depths,
                                 const std::vector<std::size_t>& cameras, const StrandTrimOptions& options, StrandTrimReport* report = nullptr);

}  // namespace hair
