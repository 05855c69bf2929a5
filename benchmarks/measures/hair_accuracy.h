// Stage B's results against a rendered scene's truth (issue 8's measures): the benchmarks print
// them (benchmarks/hair_measure) and the end-to-end tests bound them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "recon/b_strands_2d/orientation_map.h"

namespace hair {

struct PrecisionRecall {
  double distance_mm = 0, angle_deg = 0;
  double precision = 0, recall = 0, f1 = 0;
};

struct HairAccuracy {
  /// Hair masks against the true hair masks, over the registered frames.
  double mask_iou_mean = 0, mask_iou_min = 0, mask_accuracy_mean = 0;
  std::vector<double> mask_iou;  // Per registered frame (camera order).
  /// Orientation maps of the strand frames against the true 2D orientation, over the pixels
  /// that are hair in both: mean and median error, degrees; and over the pixels whose
  /// confidence is at least 0.3.
  double orientation_mean_deg = 0, orientation_median_deg = 0, orientation_confident_mean_deg = 0;
  double orientation_confident_fraction = 0;
  /// The paper's Table 1: the output hair drawn as lines into each registered frame with the
  /// estimated cameras, IoU against the true hair mask; mean and deviation over frames.
  double table1_iou_mean = 0, table1_iou_sd = 0;
  /// The ceiling of Table 1 on this scene: the true strands drawn the same way, with the true
  /// cameras, and moved into the run's frame by the camera-centre similarity, with the run's.
  double truth_table1_iou_true_cameras = 0, truth_table1_iou_run_cameras = 0;
  /// And the true strands behind the true head, with the true cameras and (both moved by the
  /// similarity) with the run's: the ceiling of the head-hidden Table 1.
  double truth_table1_behind_head_iou = 0, truth_table1_behind_head_iou_run_cameras = 0;
  /// Whether what the person wears (the scene's truth/wear-*.ply) hid lines too, in every
  /// head-hidden measure: a hat hides the hair under it, which the true masks leave out.
  bool wear_hidden = false;
  /// Rank of the true style in retrieval.json (1 = first; 0: not in the top K or unknown).
  int true_style_rank = 0;
  /// Oriented points of the output hair against the true strands, after the similarity that
  /// maps the estimated camera centres to the true ones.
  std::vector<PrecisionRecall> strands;
  /// The same two measures (Table 1 IoU and the oriented-point scores) for each hair the run
  /// wrote, in the order the deformation makes them: "retrieved" (retrieved.hair), "global" and
  /// "corrected" (steps/, with --deform-steps), "deformed" (the output style deformed) and "local"
  /// (its strands traced through the local orientation field; both steps/), "output" (hair.hair,
  /// regrown from the scalp by default). Absent files are left out.
  struct StepScore {
    std::string step;
    double table1_iou_mean = 0, table1_iou_sd = 0;
    /// Where Table 1 loses: the fraction of the drawn pixels that are true hair, and of the true
    /// hair's pixels that are drawn (means over frames).
    double table1_precision = 0, table1_recall = 0;
    /// Table 1 with the run's head (head.ply) hiding the lines behind it, as a render of the
    /// head and its hair shows them, and its precision and recall (NaN without head.ply).
    double table1_behind_head_iou_mean = 0, table1_behind_head_precision = 0, table1_behind_head_recall = 0;
    /// The same against the run's own hair masks: what the run can see of its fit, no truth used.
    double run_masks_behind_head_iou = 0;
    /// Where the head-hidden precision goes: of the drawn pixels that are not true hair, the
    /// fraction over the true head (face, ears, neck: the truth's head.ply moved into the run's
    /// frame), over the rest of the true person (the body, what the person wears), and over the
    /// background (means over frames of each frame's fractions; NaN without head.ply).
    double behind_head_false_on_head = 0, behind_head_false_on_person = 0, behind_head_false_on_background = 0;
    std::vector<PrecisionRecall> strands;
    /// Vertices more than 2 mm inside the scene's head (the default procedural head), after the
    /// camera-centre similarity into the truth's frame.
    double inside_head_fraction = 0;
  };
  std::vector<StepScore> steps;
  /// Query strands' points within 5 mm and 30 degrees of a true strand point (direction included):
  /// how much of the query is right, and how many of its points point the wrong way.
  double query_precision = 0, query_flipped_fraction = 0;
  /// Where the query's error comes from: the strand frames' 2D strands (traced again on the
  /// run's frames and hair masks) lifted with the true depth and cameras, with the run's depth and
  /// cameras (then aligned), and the run's lift after orientation: the fraction of points within
  /// 5 mm of a true strand point with a tangent within 30 degrees either way (undirected), and
  /// directed after orienting.
  double lift_true_depth_precision = 0, lift_estimated_precision = 0, lift_estimated_directed_precision = 0;
  /// The query strands moved by the camera-centre similarity into the truth's frame: what the
  /// retrieval would see with a perfect head frame (for the oracle ablation).
  HairModel query_in_true_frame;
};

/// `scene`: a `hairrecon render` folder; `run`: `hairrecon run scene/video.mp4 --index ...`'s
/// output. `true_style`: the scene's style id in the index (the scene sets' style_index), when
/// known. `overlay_dir`, when not empty: one PNG per frame of the output's lines behind the run's
/// head against the true mask (overlay-NNNNN.png: true and drawn green, drawn only red over the true
/// head and magenta elsewhere, true only blue, the frame dimmed beneath). Throws IoError /
/// FormatError on missing or bad files.
HairAccuracy MeasureHair(const std::filesystem::path& scene, const std::filesystem::path& run, std::optional<std::uint64_t> true_style,
                         const OrientationOptions& orientation = {}, const std::filesystem::path& overlay_dir = {});

/// Oriented-point precision, recall and F1 of `estimate` against `truth` (both in one frame),
/// sampled at 2 mm; a point matches when a point of the other lies within `distance` metres with
/// a tangent within `angle` degrees (directions included).
PrecisionRecall OrientedPointScore(const HairModel& estimate, const HairModel& truth, double distance, double angle);

}  // namespace hair
