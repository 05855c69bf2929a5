// Part A of the paper ("Input Frames to Rough Head Shape"), stage A of `hairrecon run`: video ->
// sharp frames -> faces and landmarks -> person masks -> cameras by COLMAP -> the canonical head
// frame -> visual hull -> depth maps. Every stage writes what it made into the output folder for
// inspection; the stage runner (recon/stage_runner.h) loads a stage whose outputs were made from
// the same inputs instead of redoing it.
//
// Output folder:
//   frames/frame-NNNNN.png   the kept frames;  frames.json  the frame table
//   faces.json               per kept frame: face box, score, 68 landmarks
//   masks/mask-NNNNN.png     person masks (255 person)
//   colmap/                  COLMAP's workspace and logs; colmap/model the text model
//   cameras.json             registered frames, in the head frame (formats/README.md)
//   hull.ply, hull.vdb       the visual hull (mesh; OpenVDB bool grid "hull")
//   hull.json                azimuths, confident ranges, per-vertex confidence
//   depth/depth-NNNNN.png    uint16 camera z in 0.1 mm per registered frame (0: none)
//   preview.png              the middle frame with its mask and landmarks beside the hull and cameras
//   run.json                 stages with timings, parameters, warnings, measures
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "formats/cameras.h"
#include "recon/a_head_shape/colmap_sfm.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "recon/a_head_shape/face_tracking.h"
#include "recon/a_head_shape/head_alignment.h"
#include "recon/a_head_shape/person_mask.h"
#include "recon/a_head_shape/video_frames.h"
#include "recon/a_head_shape/visual_hull.h"

namespace hair {

class StageRunner;

struct HeadShapeOptions {
  FrameSamplingOptions frames;
  FaceOptions faces;
  PersonMaskOptions masks;
  ColmapOptions colmap;
  HeadAlignmentOptions alignment;
  FaceTrackingOptions tracking;
  VisualHullOptions hull;
  DepthOptions depth;
  /// COLMAP's features are taken inside the person mask above the chin and at least this many
  /// face heights (of the frame's dlib face box) inside its outline. Off by default: a margin of
  /// 0.05 brought the focal length of a short bob selfie from 12% short to 3% (the head frame's
  /// scale from 1.16 to 1.05) but took a waist-length selfie's from 13% long to 16% and lost its
  /// true style, and changed nothing that matters on 80-frame scenes (benchmarks/RESULTS.md, "The
  /// head frame's scale").
  double feature_margin = 0;
  /// Fewer kept frames than this is an error.
  int min_frames = 8;
  /// Fewer registered frames than this (or than this fraction of the kept ones) is an error.
  int min_registered = 6;
  double min_registered_fraction = 0.3;
  /// Views spanning less than this are an error, degrees; below `warn_coverage` a warning (the
  /// paper needs 90 degrees; below it the database fills in what is unseen).
  double min_coverage = 15;
  double warn_coverage = 90;
  /// Where COLMAP registered fewer than this fraction of the kept frames, it runs again from the
  /// features on with WideBaselineColmapOptions (frames far apart: a 40-frame clip that turns all
  /// the way round has 9 degrees between frames, and only neighbours matched), and those cameras
  /// are kept, with a warning, where they register more frames. The check for too few
  /// registrations (`min_registered_fraction`) comes after it. 0: no retry; 1: a retry always.
  /// The benchmark's and the other sets' 80-frame clips register 0.86 to 1 of their frames.
  double wide_retry_below = 0.75;
  /// Where the hull's silhouettes cover less than this of the person masks (HullSilhouetteCoverage)
  /// and the head frame's own check against them failed too (the triangulated landmarks put the
  /// cranium off the person masks, HeadAlignmentOptions::min_cranium_on_person), the cameras do
  /// not explain the person's outline: COLMAP's mapper runs again on the same matches with
  /// `retry_filter_max_reproj_error` (pixels), and its cameras are kept, with a warning, where
  /// their hull covers at least `retry_min_gain` more. 0: no retry; 1: a retry whatever the head
  /// frame's check says (no hull covers every pixel). The benchmark scenes cover
  /// 0.94 to 0.99; a selfie whose last quarter of cameras folded away 0.88, and 0.92 with the
  /// retry. Coverage alone is not enough: masks that take in a board behind the head, or a real
  /// webcam's, cover 0.86 to 0.88 with right cameras, where the retry found nothing better and
  /// cost up to 89 s (benchmarks/RESULTS.md, "Cameras that fold").
  double min_hull_coverage = 0.9;
  double retry_filter_max_reproj_error = 2;
  double retry_min_gain = 0.02;
  /// Skip the depth maps (they are only needed from stage B on).
  bool depth_maps = true;

  void Check() const;
};

struct HeadShapeResult {
  FrameTable frame_table;
  std::vector<cv::Mat> images;                       // Kept frames.
  std::vector<std::optional<FaceDetection>> faces;   // Per kept frame.
  std::vector<cv::Mat> masks;                        // Per kept frame.
  std::vector<int> registered;                       // Per kept frame: 1 when COLMAP placed it.
  ColmapResult sfm;                                  // Model frame.
  HeadAlignment alignment;                           // Cameras in the head frame.
  std::vector<std::size_t> camera_frame;             // Per camera: its kept frame.
  std::vector<std::optional<TrackedFace>> tracked_faces;  // Per camera: the face placed by the head frame (faces_tracked.json).
  VisualHull hull;
  std::vector<cv::Mat> depths;                       // Per camera (empty when not computed).
  double coverage_degrees = 0;
};

/// Runs part A on `video` with `runner` (its folder is the output folder; run.json's top level).
/// Throws IoError (unreadable video, COLMAP missing or failing), FormatError (no frames),
/// ValueError (too few frames or registrations, views too narrow; no face only when
/// `alignment.few_faces` is off or not even the cameras and silhouette place the head; a head
/// frame found without triangulated landmarks is a warning), each naming the reason
/// and what would fix it; run.json is then written with the error and nothing is presented as a
/// result (cameras.json and the hull are written last).
HeadShapeResult RunRoughHeadShape(const std::filesystem::path& video, const HeadShapeOptions& options, StageRunner& runner);

}  // namespace hair
