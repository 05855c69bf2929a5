// Stage B of `hairrecon run` (the paper, sections B and D; issue 8), on stage A's results:
//   hair probability per registered frame (recon/hair_segmentation.h);
//   frames whose hair area is below 1/3 of the mean dropped;
//   X_h: the hull's vertices labelled by the mean hair probability of the frames that see them
//        (above 0.5: hair), the hair faces kept;
//   2D strands: one frame every pi/8 of azimuth, orientation maps, traced strands;
//   3D query strands: lifted with the depth maps, oriented, merged to about 100;
//   retrieval with an index: the top K, the best style written in the head frame.
//
// Output folder, beside stage A's:
//   hair_masks/hair-NNNNN.png       hair probability x 255 per registered frame (camera order)
//   strands_2d/orientation-NNNNN.png, strands_2d/strands-NNNNN.png   per strand frame
//   hair_hull.ply                   X_h
//   query_strands.ply               the 3D query strands (root to tip)
//   retrieval.json                  the ranked styles, distances, timings
//   hair.hair hair.data hair.usda hair.ply   the best style
//   run.json                        stage A's, with "hair" added (stages, parameters, warnings, ranks)
#pragma once

#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "recon/frontend.h"
#include "recon/hair_segmentation.h"
#include "recon/orientation_map.h"
#include "recon/query_strands.h"
#include "recon/strands_2d.h"
#include "retrieval/retrieve.h"

namespace hair {

struct HairStageOptions {
  HairSegmentationOptions segmentation;
  OrientationOptions orientation;
  Strand2dOptions strands_2d;
  QueryStrandOptions query;
  /// Retrieval with the query moved onto each candidate (6 rounds, at most 3 cm): the head frame
  /// from the landmarks is off the database's by up to centimetres. X_h's area bounds a style's
  /// rough-mesh area from below only: X_h holds only the hull the views saw and the masks call
  /// hair, so it under-measures the hair (on the end-to-end test's bob, 0.42 to 0.46 of the true
  /// style's rough-mesh area, against the paper's upper bound of 1.5), and whether the upper bound
  /// pruned the true style turned on whether X_h touched the frame's bottom edge in just over or
  /// just under half of the frames (benchmarks/RESULTS.md, "Reproducible runs").
  RetrievalOptions retrieval = [] {
    RetrievalOptions o;
    o.align_rounds = 6;
    o.area_max = std::numeric_limits<double>::infinity();
    return o;
  }();
  /// After a first retrieval, the best this many styles vote on each query strand's direction,
  /// and the query is ranked again, for up to `direction_vote_rounds` rounds (until no strand
  /// flips; 0 votes: the crown-and-gravity estimate alone). The estimate fails where hair is pulled
  /// back (ponytails, buns): on bench-6 one round took the strands pointing against the truth from
  /// 92% to 0.5%.
  int direction_votes = 5;
  int direction_vote_rounds = 3;
  /// Frames whose hair area is below this fraction of the mean are dropped (the paper: 0.33).
  double min_hair_area = 0.33;
  /// One strand frame every this many degrees of azimuth (the paper: pi/8).
  double strand_frame_step = 22.5;
  /// A hull vertex is seen by a frame when it lies within this of the frame's depth, metres.
  double visibility_tolerance = 0.01;
  /// The database folder of the index's style files (empty: the one index.json records).
  std::string database;

  void Check() const;
};

struct HairStageResult {
  std::vector<cv::Mat> hair;             // Per camera: CV_32F probability.
  std::vector<int> used;                 // Per camera: 1 unless dropped for a small hair area.
  std::vector<std::size_t> strand_cameras;
  std::vector<std::size_t> strands_2d;   // Per strand camera: traced strands.
  TriangleMesh hair_hull;                // X_h.
  bool hull_cut_below = false;           // X_h reaches the frames' bottom edge (RetrievalQuery).
  HairModel query;                       // 3D query strands.
  std::size_t flipped = 0;               // Strands the direction estimate reversed.
  std::optional<RetrievalResult> retrieval;
  HairModel best;                        // The best style (empty without an index).
  std::vector<StageRecord> stages;
  std::vector<std::string> warnings;
};

/// Runs stage B on `front` (stage A's result with depth maps) into `output`. `index` empty: no
/// retrieval. Throws ValueError (no depth maps, no hair found, no strands), IoError / FormatError
/// (index, style file); run.json then records the error.
HairStageResult RunHairStage(const FrontEndResult& front, const std::filesystem::path& output, const std::filesystem::path& index,
                             const HairStageOptions& options, const FrontEndCallbacks& callbacks = {});

}  // namespace hair
