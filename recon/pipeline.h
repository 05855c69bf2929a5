// `hairrecon run`: a video of a person's head to its hair, the paper's parts in order, each a
// sequence of stages run by one StageRunner (recon/stage_runner.h) into one output folder:
//
//   part A, rough head shape (recon/a_head_shape/head_shape.h), run.json's top level:
//     frames -> masks -> cameras -> head frame -> hull -> depth
//   part B, images to 2D strands (recon/b_strands_2d/images_to_strands_2d.h), run.json's "hair":
//     hair masks -> strands 2d
//   part C, the face model (recon/c_face/face_model.h), run.json's "hair":
//     head fit -> head texture
//   part D, 3D hair strands (recon/d_hair_strands/hair_strands.h), run.json's "hair":
//     hair hull -> strands 3d -> retrieval -> deformation -> regrowth -> hair colour
//     in the head frame part C's fitted head implies (ImpliedHeadFrame), its files moved back into
//     stage A's head frame, which every file of the run shares
//
// and last report.html (recon/report/run_report.h), the run's files as one page.
// A rerun loads the stages whose inputs did not
// change; a failure leaves the earlier stages' outputs and a run.json that names it.
#pragma once

#include <filesystem>
#include <optional>

#include "recon/a_head_shape/head_shape.h"
#include "recon/b_strands_2d/images_to_strands_2d.h"
#include "recon/c_face/face_model.h"
#include "recon/default_index.h"
#include "recon/d_hair_strands/hair_strands.h"
#include "recon/report/run_report.h"
#include "recon/stage_runner.h"

namespace hair {

struct ReconstructionOptions {
  HeadShapeOptions head_shape;          // Part A.
  Strands2dStageOptions strands_2d;     // Part B.
  FaceModelOptions face;                // Part C.
  HairStrandsOptions hair_strands;      // Part D.
  /// The hairstyle index to retrieve from. Empty: the default procedural index when
  /// `default_index` is set (made once in the cache folder after part A succeeds), else parts B
  /// and D without retrieval.
  std::filesystem::path index;
  bool default_index = true;
  DefaultIndexOptions default_index_options;
  /// report.html, written last (also after a failure in stage B); false: not.
  bool report = true;
  RunReportOptions report_options;

  void Check() const;
};

struct ReconstructionResult {
  HeadShapeResult head_shape;
  std::vector<StageRecord> head_shape_stages;     // Part A.
  std::vector<std::string> head_shape_warnings;
  std::optional<Strands2dResult> strands_2d;      // Without depth maps, parts B, C and D do not run.
  FaceModelResult face;
  std::optional<HairStrandsResult> hair_strands;
  std::vector<StageRecord> hair_stages;           // Parts B and D (part A's are in head_shape).
  std::vector<std::string> hair_warnings;
  std::optional<RunReportResult> report;
  std::filesystem::path index;  // The index retrieval used (empty: none).
  bool default_index_made = false;
};

/// Runs the reconstruction of `video` into `output`. Throws as RunRoughHeadShape and
/// RunHairStrands do; run.json then names the error in the section of the part that failed.
ReconstructionResult RunReconstruction(const std::filesystem::path& video, const std::filesystem::path& output, const ReconstructionOptions& options,
                                       const StageCallbacks& callbacks = {});

}  // namespace hair
