// Part D of the paper ("3D Hair Strand Estimation"), the second half of stage B of `hairrecon run`,
// on parts A and B:
//   hair hull   X_h: the hull's vertices labelled by the mean hair probability of the frames that
//               see them (above 0.5: hair), the hair faces kept (hair_hull.h);
//   strands 3d  the 2D strands lifted with the depth maps, oriented, merged to about 100
//               (query_strands.h);
//   retrieval   with an index: the top K by Eq. 1 (retrieval/video_retrieval.h);
//   deformation the top K deformed towards X_h and view-corrected; retrieval's best one's
//               strands transferred (hair_deformation.h; `--rerank`: the best by Eq. 1). Without it (`--no-deform`) the
//               retrieved style is the output.
//   regrowth    the local deformation: an orientation field from the deformed strands and the
//               query strands (orientation_field.h), and the output strands grown through it
//               from the scalp roots (regrowth.h; `--no-regrow`: the deformed strands are the
//               output): the generic head's, moved onto part C's fitted head where it was fitted.
// Output folder, beside parts A and B (written last):
//   hair_hull.ply                   X_h
//   query_strands.ply               the 3D query strands (root to tip)
//   retrieval.json                  the ranked styles and distances
//   hair.hair hair.data hair.usda hair.ply   the output hair, in the head frame
//   retrieved.hair .data .usda .ply retrieval's best style, undeformed (with the deformation)
//   deformation.json                the deformed styles (output first), with each step's distances
//   rough_mesh.ply registered_mesh.ply corrected_mesh.ply   the output style's M_i, M_i', M_i''
//   orientation_field.vdb           the local deformation's field (OpenVDB Vec3s grid "orientation")
//   steps/global.hair steps/corrected.hair   retrieval's best after each step (--deform-steps)
//   steps/deformed.hair steps/local.hair     the output style deformed, and its strands traced
//                                   through the field from their own roots (--deform-steps)
//   head.obj head.ply               without part C's fitted head: the generic head the output hair
//                                   grew on, placed under it
// The output hair's vertices are coloured from the frames (hair_colour.h; `--no-colour`: not).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "recon/a_head_shape/head_shape.h"
#include "recon/b_strands_2d/images_to_strands_2d.h"
#include "recon/c_face/head_fit.h"
#include "recon/d_hair_strands/hair_colour.h"
#include "recon/d_hair_strands/hair_deformation.h"
#include "recon/d_hair_strands/hair_silhouette.h"
#include "recon/d_hair_strands/orientation_field.h"
#include "recon/d_hair_strands/query_strands.h"
#include "recon/d_hair_strands/regrowth.h"
#include "retrieval/video_retrieval.h"

namespace hair {

class StageRunner;

struct HairStrandsOptions {
  QueryStrandOptions query;
  VideoRetrievalOptions retrieval;
  HairDeformationOptions deformation;
  /// The judged frames' orientation maps, which the styles' strands are judged against
  /// (HairDeformationOptions::check_orientation, orientation_lead): `hairrecon run` sets stage B's filters.
  OrientationOptions orientation;
  /// Write the generic head under the output hair as head.obj and head.ply (when part C did not
  /// fit the person's).
  bool write_generic_head = true;
  /// The local deformation and the regrowth from the scalp, after the deformation; false
  /// (`--no-regrow`): the deformed strands are the output.
  bool regrow = true;
  OrientationFieldOptions field;
  RegrowthOptions regrowth;
  /// The regrown strands cut where the frames see them off the person (the person masks;
  /// hair_silhouette.h), in the frames the deformation's judge looks at.
  StrandTrimOptions trim;
  /// The output hair's colour from the frames (hair_colour.h); false: the style's own, if any.
  bool colour = true;
  HairColourOptions colouring;
  /// Also write retrieval's best style after the global deformation and after the view
  /// correction (steps/), for measuring each step.
  bool write_steps = false;
  /// A hull vertex is seen by a frame when it lies within this of the frame's depth, metres.
  double visibility_tolerance = 0.01;
  /// The database folder of the index's style files (empty: the one index.json records).
  std::string database;

  void Check() const;
  /// The options as run.json's "hair" parameters record them.
  nlohmann::json ToJson() const;
};

struct HairStrandsResult {
  TriangleMesh hair_hull;                // X_h.
  bool hull_cut_below = false;           // X_h reaches the frames' bottom edge (RetrievalQuery).
  HairModel query;                       // 3D query strands (after the direction vote).
  std::size_t flipped = 0;               // Strands the direction estimate reversed.
  std::optional<VideoRetrievalResult> retrieval;
  std::optional<HairDeformationResult> deformation;
  std::optional<OrientationField> field;  // With the regrowth.
  HairModel local;                       // The deformed strands traced through the field (write_steps).
  HairModel regrown;                     // The regrown strands before the trimming (write_steps).
  HairModel best;                        // The output hair (empty without an index).
  /// Where the generic head the output hair grew on sits in the head frame (the style's shift).
  Vec3 head_shift{};
};

/// The results of part D that are written last; removed at the start of stage B.
extern const std::vector<std::string> kHairStrandsResults;

/// Runs part D on parts A and B with `runner` (current section). `index` empty: no retrieval.
/// `fitted_head` (part C's, or null): the regrowth grows from its scalp and keeps out of it
/// (null: the generic head's). `to_output_frame` (or null): `head` and `fitted_head` are in a
/// frame of their own (the refined head frame), and the results are moved by this similarity
/// into the frame the files are written in (stage A's head frame, that of cameras.json); the
/// returned result is in that frame too. Throws ValueError (no strands, no style passes the
/// pruning), IoError / FormatError (index, style file).
HairStrandsResult RunHairStrands(const HeadShapeResult& head, const Strands2dResult& strands_2d, const std::filesystem::path& index,
                                 const HairStrandsOptions& options, StageRunner& runner, const HeadFit* fitted_head = nullptr,
                                 const Similarity* to_output_frame = nullptr);

}  // namespace hair
