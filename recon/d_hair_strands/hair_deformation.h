// Deformation of the retrieved styles (the paper, section D, "View Correction and Global
// Deformation"), after retrieval in stage B of `hairrecon run`. For each of the top K styles H_i
// (placed in the head frame by its retrieval shift):
//   1. global deformation: M_i registered to X_h (deformable_registration.h), giving M_i';
//   2. view correction: M_i' outside the views' confident azimuths given back M_i's shape
//      (view_correction.h), giving M_i'' and the transforms T_i;
//   3. strand transfer: H_i's strand samples moved by T_p (strand_transfer.h);
// then, with `rerank` (the paper), the K deformed styles are ranked again by Eq. 1 against the
// query strands and the best one goes on; by default retrieval's best does. Its strands are
// transferred in full: the output hair. X_h is only as good as the hair masks
// (on the CI scene their IoU is 0.51 and X_h is narrower than the hair), so a deformation can
// take a style away from the query strands; with `keep_undeformed` each style also competes
// undeformed. With a judge (`choose_by_hair_masks`), the hair masks choose the output: the first
// `judged_styles` of the ranking, each deformed and as retrieved, are drawn into the frames (their
// lines in front of the head) and the one that agrees best with the masks goes on, unless
// another's strands follow the frames' orientation maps much better (`orientation_lead`); by
// Eq. 1 without one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "base/progress.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "index/hair_index.h"
#include "recon/d_hair_strands/deformable_registration.h"
#include "recon/d_hair_strands/strand_transfer.h"
#include "recon/d_hair_strands/view_correction.h"
#include "synth/procedural_head.h"
#include "retrieval/video_retrieval.h"

namespace hair {

struct HairDeformationOptions {
  /// false (`--no-deform`): the retrieved style is the output, as before deformation existed.
  bool enabled = true;
  /// How many of the retrieved styles are deformed and ranked again (the paper: 20).
  int styles = 20;
  RegistrationOptions registration;
  ViewCorrectionOptions view;
  StrandTransferOptions transfer;
  /// The head's width in the head frame, metres: the generic head's left-right extent, ears
  /// included (the head frame is aligned to it), which the strand transfer's sigma is scaled by.
  double head_width = 0.23;
  /// Eq. 1's most per query point in the re-ranking, metres (as RetrievalOptions::point_cap).
  double point_cap = 0.05;
  /// Keep each vertex of M_i' as far out from X_h as M_i's vertex lies from the style's nearest
  /// strand sample (at most `max_offset` metres); false: M_i' on X_h itself, as the paper.
  bool offset_by_strands = true;
  double max_offset = 0.03;
  /// Deformed strand points that end up inside the head (the generic head in the head frame,
  /// given to DeformRetrievedStyles) are pushed out to this far above its surface, metres; the
  /// paper regrows the strands from the scalp instead (still to come). Negative: not pushed, the
  /// default: the person's head is not the generic head where the head frame's scale is off, and
  /// on the first benchmark scenes pushing out of it cost more than it gave (bench-0's F1 at 3 mm
  /// after the global step 0.300 -> 0.123, bench-1's 0.545 -> 0.429, while bench-2 still had 15%
  /// of its vertices inside the true head; benchmarks/RESULTS.md, "Deformation").
  double head_clearance = -1;
  /// Rank the deformed styles again by Eq. 1 and take the best (the paper); false, the default:
  /// retrieval's best goes on, deformed (the others are still deformed and measured, for
  /// deformation.json). The deformation brings nearly every style to within a few millimetres of
  /// the query strands, whose own error is larger, so the re-ranking mostly trades the retrieved
  /// style for another: on the 12 benchmark scenes it cost F1 at (3 mm, 30 deg) 0.372 -> 0.328
  /// mean (worse on 6, better on 2) and Table 1 IoU 0.540 -> 0.537 (benchmarks/RESULTS.md).
  bool rerank = false;
  /// Rank each style undeformed as well as deformed (see above); false: the paper's re-ranking
  /// of the deformed styles alone.
  bool keep_undeformed = true;
  /// With keep_undeformed and a judge given to DeformRetrievedStyles: the output style goes on
  /// deformed or as retrieved by which agrees better with the run's hair masks (the judge), not by
  /// Eq. 1. The 100 query strands rank the styles, but once each lies within a few millimetres of
  /// them Eq. 1 no longer tells whether the deformation brought the outline closer: on the 12
  /// benchmark scenes the masks chose better (benchmarks/RESULTS.md, "The hair as the frames see
  /// it"). false: by Eq. 1.
  bool choose_by_hair_masks = true;
  /// The judge looks at every n-th registered frame the hair masks were used in (4: 20 of 80).
  int judge_every_frames = 4;
  /// With choose_by_hair_masks: how many of the ranked styles (best first) the masks judge, each
  /// deformed and as retrieved (each style's better one of the two competes; deformed only where
  /// that agrees strictly better). 1: only the first style, deformed or not.
  int judged_styles = 20;
  /// A lower-ranked style replaces the first only where its agreement beats the first's by more
  /// than this many standard errors of their per-frame differences (paired over the judged
  /// frames); of those that do, the one that agrees best goes on. The agreements of the top styles
  /// differ by a hundredth or two, about one frame's noise, and a style the masks prefer by that
  /// little is as often worse as better (benchmarks/RESULTS.md, "The masks choose among the 20").
  /// 0: the one that agrees best, however little.
  double switch_standard_errors = 2;
  /// With an orientation judge given to DeformRetrievedStyles: the style the masks prefer goes on
  /// only where, finished, its strands do not follow the frames' orientation maps worse than the
  /// first's by more than switch_standard_errors, unless the masks' lead outweighs the strands'
  /// (the two agreements summed favour it). The masks see the outline, not the strands inside
  /// it, and once deformed a style whose strands run elsewhere fills the outline as well: on
  /// wear-4 the masks chose retrieval's 6th over the true style (the first), and the output's F1
  /// at (3 mm, 30 deg) fell 0.565 -> 0.147 (benchmarks/RESULTS.md, "The strands' direction checks
  /// the masks' choice"); on bench-4 the first's strands ran better by 0.027 and the masks
  /// preferred the true style by 0.051 ("The finished round weighs the strands as the first
  /// does"). With orientation_lead, the preferred style also goes on where the finished masks no
  /// longer prefer it by the margin but its strands lead the first's by the lead. false: the
  /// masks alone.
  bool check_orientation = true;
  /// The orientation maps' pixels the check looks at: those at least this confident (as
  /// hair_measure's "confident" orientation error).
  double orientation_confidence = 0.3;
  /// With an orientation judge given to DeformRetrievedStyles: every judged style's strands are
  /// judged by the orientation maps too (HairOrientationAgreements), and a style whose strands
  /// follow them better than the masks' choice's by at least this (and by the margin) goes on
  /// instead, of several the one whose masks' and strands' agreements sum highest; once finished,
  /// its strands must still lead the first's so. A style the masks chose goes on, finished, where
  /// its strands lead the first's so even if the finished masks no longer prefer it by the margin
  /// (on bench-3 and g1 the true style's strands led by 0.26 and 0.45, the masks' by 0.003 and
  /// -0.002). The masks see the outline, which on a buzz cut
  /// or a crop many styles fill: on bench-0 they ranked the true style 9th of the 20 and its
  /// strands 1st (0.765 against the first's 0.100). Among styles of one kind the strands differ
  /// by a few hundredths, less than what tells them apart (on bench-4 the 6th led the true style
  /// by 0.07, and summed with the masks it went on: F1 0.893 -> 0.523), so only a lead of a fifth
  /// of the scale counts (benchmarks/RESULTS.md, "The strands overrule the masks"). 0: the masks
  /// choose alone, checked as check_orientation says.
  double orientation_lead = 0.2;
  /// Each judged style also finished (regrown, trimmed) and judged so, and its strands kept
  /// (HairDeformationResult::judged_hair), for the measures: what each choice would have given
  /// (`--measure-judged-styles`, with `--deform-steps`: steps/judged-RR.hair). The choice is the
  /// same; 20 finishings more.
  bool measure_judged_styles = false;

  void Check() const;
  nlohmann::json ToJson() const;
};

struct DeformedStyle {
  std::size_t retrieval_rank = 0;  // 1 = retrieval's best.
  std::uint64_t style_id = 0;
  std::string source_path;
  /// Mean Eq. 1 distance of the query points (capped), metres: as retrieved, after the global
  /// deformation alone, and after the view correction (what the re-ranking orders by).
  double distance_retrieved = 0, distance_global = 0, distance_corrected = 0;
  double registration_rms_before = 0, registration_rms_after = 0, matched_fraction = 0;
  double invalid_fraction = 0;  // Vertices of M_i' with confidence below 1.
  /// Whether the style goes on deformed (false: undeformed was closer, with keep_undeformed; for
  /// the output style, undeformed agreed better with the hair masks, where they chose).
  bool deformed = true;
  /// The distance the re-ranking ordered by: distance_corrected, or distance_retrieved when the
  /// style goes on undeformed (for the output style, as the hair masks chose, where they did).
  double distance_ranked = 0;
  double seconds_registration = 0, seconds_correction = 0, seconds_transfer = 0;
  /// Of the style's strand samples after the strand transfer, the fraction pushed out of the head.
  double pushed_fraction = 0;
  /// The judge's agreement with the run's hair masks, as retrieved and deformed (NaN where the
  /// masks did not judge this style).
  double mask_agreement_retrieved = std::numeric_limits<double>::quiet_NaN(), mask_agreement_deformed = std::numeric_limits<double>::quiet_NaN();
  /// How the judged version's strands follow the orientation maps (the mean of
  /// HairOrientationAgreements; NaN where not judged so).
  double orientation_agreement = std::numeric_limits<double>::quiet_NaN();
  /// With measure_judged_styles, the same version finished (regrown, trimmed): its mask and orientation agreements.
  double finished_mask_agreement = std::numeric_limits<double>::quiet_NaN(), finished_orientation_agreement = std::numeric_limits<double>::quiet_NaN();
};

struct HairDeformationResult {
  std::vector<DeformedStyle> styles;  // Ranked again: best first.
  /// The best style after re-ranking: M_i, M_i', M_i'' and its strands (undeformed when
  /// styles[0].deformed is false).
  TriangleMesh rough, registered, corrected;
  HairModel hair;
  /// The same style undeformed, placed in the head frame (strand for strand with `hair`), and the
  /// shift that placed it (style frame to head frame: the generic head it grew on is there).
  HairModel hair_undeformed;
  Vec3 hair_shift{};
  /// Retrieval's best style, undeformed, globally deformed, and view-corrected (the steps).
  HairModel retrieved, retrieved_global, retrieved_corrected;
  /// What chose the output style and whether it goes on deformed ("query distance" or "hair
  /// masks"), and with the masks, the judge's agreement for the output style as retrieved and
  /// deformed (NaN otherwise; every judged style's are in `styles`).
  std::string chosen_by = "query distance";
  double mask_agreement_undeformed = std::numeric_limits<double>::quiet_NaN(), mask_agreement_deformed = std::numeric_limits<double>::quiet_NaN();
  /// Where the masks preferred another style to the first and a finisher was given: the rank
  /// (retrieval's, 1-based) of the style they preferred, the agreement of it and of the first as
  /// finished, and whether it went on (0 and NaN where no other style was preferred).
  std::size_t preferred_rank = 0;
  double finished_agreement_preferred = std::numeric_limits<double>::quiet_NaN(), finished_agreement_first = std::numeric_limits<double>::quiet_NaN();
  /// With the orientation judge, the same two finished styles' agreement with the frames'
  /// orientation maps (NaN where it did not judge).
  double finished_orientation_preferred = std::numeric_limits<double>::quiet_NaN(), finished_orientation_first = std::numeric_limits<double>::quiet_NaN();
  /// Whether the masks' preferred style would have gone on but for its strands' direction, and
  /// whether the style that went on led by its strands (orientation_lead), not by the masks.
  bool kept_by_orientation = false, chosen_by_strands = false;
  /// With measure_judged_styles: each judged style's judged version, finished (its strands in the
  /// head frame, not finished), by retrieval rank (1-based; empty where not judged). Not cached:
  /// `hairrecon run --deform-steps` writes them (steps/judged-RR.hair) for the measures.
  std::vector<HairModel> judged_hair;
  double seconds = 0;
};

/// How well a hair in the head frame agrees with the run's hair masks, per judged frame (higher
/// is better; the same frames, in the same order, on every call): HairMaskAgreements with the
/// run's cameras and head. Called from several threads at once.
using HairMaskJudge = std::function<std::vector<double>(const HairModel&)>;

/// How well the strands of a hair in the head frame follow the frames' orientation maps, per
/// judged frame (higher is better; HairOrientationAgreements). Called from several threads at once.
using HairOrientationJudge = std::function<std::vector<double>(const HairModel&)>;

/// The output hair as part D finishes a deformed style (its strands `deformed` in the head
/// frame, the same `undeformed`, and the shift that placed it): the regrowth from the scalp and
/// the trimming to the masks. Called from several threads at once.
using HairFinisher = std::function<HairModel(const HairModel& deformed, const HairModel& undeformed, const Vec3& shift)>;

/// Deforms `retrieval`'s top styles of `index` (style files under `database`) towards
/// `hair_hull` (X_h, with faces) and ranks them again against `query` (the head frame's query
/// strands). `confident_ranges`: part A's [R1, R2, R3, R4] (HeadAlignment). `retrieved`:
/// retrieval's best style, already placed in the head frame (its file is not read again). `head` (may be
/// null): the head the deformed strands must stay out of. `judge` (may be empty): chooses the
/// output style among the first options.judged_styles, deformed or undeformed
/// (options.choose_by_hair_masks); the chosen style is styles[0]. `finish` (may be empty): where
/// the masks prefer another style to the first, both are finished and judged again, and the other
/// goes on only where it still wins by the margin (what the masks see of the deformed strands is
/// not what the regrowth makes of them). `orientation` (may be empty): with
/// options.orientation_lead, a style whose strands run much more like the frames' goes on (chosen
/// by the masks or not, once finished); with options.check_orientation, the finished preferred
/// style stays out where its strands follow the frames significantly worse than the first's and
/// the masks' lead does not outweigh that. Deterministic.
/// Throws IoError / FormatError (a style file), ValueError (options).
HairDeformationResult DeformRetrievedStyles(const HairIndex& index, const std::filesystem::path& database, const VideoRetrievalResult& retrieval,
                                            const TriangleMesh& hair_hull, const std::array<double, 4>& confident_ranges, const HairModel& query,
                                            const HairModel& retrieved, const HairDeformationOptions& options, const HeadDistance* head = nullptr,
                                            const ProgressCallback& progress = {}, const HairMaskJudge& judge = {}, const HairFinisher& finish = {},
                                            const HairOrientationJudge& orientation = {});

/// The whole result in `folder` (created; every file written atomically), so that a rerun whose
/// inputs did not change reads it back instead of deforming again: result.json (the ranked styles,
/// the choice, the shift), the meshes as binary PLY and the strands as .hair (float32, lossless).
/// The steps' strands (retrieved_global, retrieved_corrected) only where they hold strands.
void WriteDeformationCache(const HairDeformationResult& result, const std::filesystem::path& folder);
/// Reads what WriteDeformationCache wrote, equal to what it was given. Throws IoError (a file is
/// missing or unreadable) or FormatError (naming the file and what was expected).
HairDeformationResult ReadDeformationCache(const std::filesystem::path& folder);

/// Moves every point of `points` (x y z interleaved) that lies less than `clearance` above `head`
/// (negative distance: inside) out along the head's normal to `clearance`; returns how many moved.
std::size_t PushOutOfHead(std::vector<float>& points, const HeadDistance& head, double clearance);

}  // namespace hair
