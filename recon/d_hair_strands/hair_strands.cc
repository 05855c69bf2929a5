#include "recon/d_hair_strands/hair_strands.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <mutex>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "base/json_file.h"
#include "formats/oriented_points.h"
#include "formats/strand_formats.h"
#include "index/hair_index.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/b_strands_2d/orientation_map.h"
#include "recon/d_hair_strands/hair_hull.h"
#include "recon/d_hair_strands/hair_silhouette.h"
#include "recon/d_hair_strands/surface_queries.h"
#include "recon/stage_runner.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::vector<std::string> kHairStrandsResults{"hair_hull.ply",     "query_strands.ply",   "retrieval.json",        "hair.hair",          "hair.data",
                                                   "hair.usda",         "hair.ply",            "retrieved.hair",        "retrieved.data",     "retrieved.usda",
                                                   "retrieved.ply",     "deformation.json",    "rough_mesh.ply",        "registered_mesh.ply", "corrected_mesh.ply",
                                                   "steps/global.hair", "steps/corrected.hair", "steps/deformed.hair", "steps/local.hair", "steps/regrown.hair", "orientation_field.vdb",
                                                   "head.obj",          "head.ply"};

namespace {
// The deformation's whole result in the head frame (WriteDeformationCache), for reruns.
constexpr const char* kDeformationCache = "deformation_cache";
// In the deformation stage's key: the version of the rules that choose among the judged styles,
// raised when they change, so that a rerun with the new code chooses again instead of loading
// the old choice. 2: the finished round weighs the strands as the first round does.
constexpr int kStyleChoiceRules = 2;
}  // namespace

void HairStrandsOptions::Check() const {
  query.Check();
  retrieval.Check();
  deformation.Check();
  orientation.Check();
  colouring.Check();
  field.Check();
  regrowth.Check();
  trim.Check();
  if (!(visibility_tolerance > 0 && visibility_tolerance < 0.2)) throw ValueError("hair: the visibility tolerance must be in (0, 0.2) metres");
}

json HairStrandsOptions::ToJson() const {
  return {{"query", {{"target_strands", query.target_strands}, {"peak_distance", query.peak_distance}}},
          {"retrieval",
           {{"top_k", retrieval.retrieval.top_k},
            {"prune", retrieval.retrieval.prune},
            {"rank_every_style_up_to", retrieval.rank_every_style_up_to},
            {"exact_candidates", retrieval.retrieval.exact_candidates},
            {"exact_ratio", retrieval.retrieval.exact_ratio},
            {"point_cap_m", retrieval.retrieval.point_cap},
            {"align_rounds", retrieval.retrieval.align_rounds},
            {"direction_votes", retrieval.direction_votes},
            {"direction_vote_rounds", retrieval.direction_vote_rounds},
            {"vote_distance_m", retrieval.vote_distance}}},
          {"deformation", deformation.ToJson()},
          {"regrowth", regrow ? json{{"field", field.ToJson()}, {"strands", regrowth.ToJson()}, {"trim", trim.ToJson()}} : json(false)},
          {"colour", colour ? json{{"visibility_tolerance_m", colouring.visibility_tolerance}, {"min_hair_probability", colouring.min_hair_probability}} : json(false)}};
}

namespace {

json RetrievalJson(const VideoRetrievalResult& v, const fs::path& index_path, bool hull_cut_below) {
  json ranked = json::array();
  for (const RankedStyle& s : v.retrieval.ranked) {
    ranked.push_back({{"index", s.index}, {"style_id", s.style_id}, {"source", s.source_path}, {"distance_m", s.distance}, {"mean_distance_m", s.mean_distance}, {"shift_m", s.shift}});
  }
  // Its timing is in run.json: this file depends on the inputs only.
  return {{"index", index_path.string()}, {"styles", v.retrieval.styles}, {"candidates", v.retrieval.candidates}, {"exact", v.retrieval.exact},
          {"query_points", v.retrieval.query_points}, {"pruned_by", !v.pruned ? "nothing" : v.pruned_by_hull ? "X_h" : "query strands"}, {"pruning_widened", v.widened},
          {"pruning_kept", v.kept}, {"hull_cut_below", hull_cut_below}, {"ranked", ranked}};
}

json DeformationJson(const HairDeformationResult& d) {
  json styles = json::array();
  for (const DeformedStyle& s : d.styles) {
    styles.push_back({{"retrieval_rank", s.retrieval_rank}, {"style_id", s.style_id}, {"source", s.source_path},
                      {"mean_distance_m", {{"retrieved", s.distance_retrieved}, {"global", s.distance_global}, {"corrected", s.distance_corrected}}},
                      {"registration_rms_m", {{"before", s.registration_rms_before}, {"after", s.registration_rms_after}}},
                      {"matched_fraction", s.matched_fraction}, {"invalid_fraction", s.invalid_fraction}, {"pushed_out_of_head", s.pushed_fraction}, {"deformed", s.deformed},
                      {"ranked_by_m", s.distance_ranked}});
    if (!std::isnan(s.mask_agreement_retrieved))
      styles.back()["mask_agreement"] = {{"undeformed", s.mask_agreement_retrieved}, {"deformed", s.mask_agreement_deformed}};
    if (!std::isnan(s.orientation_agreement)) styles.back()["orientation_agreement"] = s.orientation_agreement;
    if (!std::isnan(s.finished_mask_agreement))
      styles.back()["finished"] = {{"mask_agreement", s.finished_mask_agreement}, {"orientation_agreement", s.finished_orientation_agreement}};
  }
  // Its timing is in run.json: this file depends on the inputs only.
  json out = {{"ranked", styles}, {"output_deformed", d.styles[0].deformed}, {"chosen_by", d.chosen_by}};
  if (d.chosen_by == "hair masks") out["mask_agreement"] = {{"undeformed", d.mask_agreement_undeformed}, {"deformed", d.mask_agreement_deformed}};
  if (d.preferred_rank > 0)
    out["preferred_by_masks"] = {{"retrieval_rank", d.preferred_rank}, {"went_on", d.styles[0].retrieval_rank == d.preferred_rank},
                                 {"finished_agreement", {{"preferred", d.finished_agreement_preferred}, {"first", d.finished_agreement_first}}}};
  if (d.preferred_rank > 0 && !std::isnan(d.finished_orientation_first))
    out["preferred_by_masks"]["finished_orientation"] = {{"preferred", d.finished_orientation_preferred}, {"first", d.finished_orientation_first}, {"kept_the_first", d.kept_by_orientation},
                                                         {"chosen_by_strands", d.chosen_by_strands}};
  return out;
}

TriangleMesh Moved(TriangleMesh mesh, const Vec3& by) {
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v)
    for (std::size_t k = 0; k < 3; ++k) mesh.vertices[3 * v + k] += float(by[k]);
  return mesh;
}

void WriteHairFiles(const HairModel& hair, const fs::path& output, const std::string& stem) {
  WriteHairModel(hair, output / (stem + ".hair"), StrandFormat::kCemYukselHair);
  WriteHairModel(hair, output / (stem + ".data"), StrandFormat::kUscData);
  WriteHairModel(hair, output / (stem + ".usda"), StrandFormat::kUsda);
  WriteHairModel(hair, output / (stem + ".ply"), StrandFormat::kPly);
}

}  // namespace

HairStrandsResult RunHairStrands(const HeadShapeResult& head, const Strands2dResult& strands_2d, const fs::path& index_path, const HairStrandsOptions& options,
                                 StageRunner& runner, const HeadFit* fitted_head, const Similarity* to_output_frame) {
  options.Check();
  const fs::path& output = runner.folder();
  const CameraRig& rig = head.alignment.cameras;
  json& report = runner.Report();
  HairStrandsResult r;
  // The generic head (about 0.4 s to build), built once for the stages that need it.
  std::optional<ProceduralHead> generic_head;
  auto generic = [&]() -> const ProceduralHead& {
    if (!generic_head) generic_head = BuildProceduralHead(ProceduralHeadOptions());
    return *generic_head;
  };

  // 1. X_h, the rough hair shape, and whether the frames cut it off below.
  // Under a hat the hair is not seen: the covered crown counts as hair for X_h.
  json hull_inputs = {{"visibility_tolerance", options.visibility_tolerance}};
  if (strands_2d.head_covered) hull_inputs["covered_frames"] = strands_2d.covered_frames;
  runner.Run({"hair hull", hull_inputs, {}, [&] {
                std::vector<cv::Mat> hair_or_covered = strands_2d.hair;
                for (std::size_t c = 0; c < strands_2d.covered.size(); ++c) {
                  if (strands_2d.covered[c].empty()) continue;
                  hair_or_covered[c] = strands_2d.hair[c].clone();
                  hair_or_covered[c].setTo(1.0f, strands_2d.covered[c]);
                }
                r.hair_hull = HairHull(head.hull.mesh, rig, hair_or_covered, strands_2d.used, head.depths, options.visibility_tolerance);
                r.hull_cut_below = HairHullCutBelow(r.hair_hull, rig, strands_2d.used);
                report["hair_hull"] = {{"vertices", r.hair_hull.num_vertices()}, {"faces", r.hair_hull.num_faces()}, {"area_m2", SurfaceArea(r.hair_hull)},
                                       {"cut_below", r.hull_cut_below}};
                if (r.hair_hull.num_faces() == 0) runner.Warn("no hull face is hair in most views that see it; X_h is empty and retrieval prunes by the strands");
              }, kAlwaysCompute});

  // 2. 3D query strands: lifted onto the depth maps, oriented from the crown and by gravity, merged.
  runner.Run({"strands 3d", options.ToJson()["query"], {}, [&] {
                std::vector<std::vector<std::array<double, 3>>> lifted;
                for (std::size_t i = 0; i < strands_2d.traced.size(); ++i) {
                  const std::size_t camera = strands_2d.strand_cameras[i];
                  auto pieces = LiftStrands(strands_2d.traced[i], head.depths[camera], rig, camera, options.query);
                  lifted.insert(lifted.end(), std::make_move_iterator(pieces.begin()), std::make_move_iterator(pieces.end()));
                }
                report["strands_lifted"] = lifted.size();
                r.flipped = OrientStrands(lifted, options.query);
                r.query = MergeStrands(std::move(lifted), options.query);
                if (r.query.num_strands() == 0) throw ValueError("hair: no 3D strand could be lifted (no hair with depth in the strand frames)");
                report["strands_flipped"] = r.flipped;
                report["query_strands"] = r.query.num_strands();
              }, kAlwaysCompute});

  // 3. Retrieval (Eq. 1), the best style placed in the head frame.
  std::optional<HairIndex> index;
  fs::path database;
  if (!index_path.empty()) {
    // The options are in the key: the deformation after it is reused only for the same ranking.
    runner.Run({"retrieval", {index_path.string(), options.database, options.ToJson()["retrieval"]}, {"retrieval.json"}, [&] {
                  index.emplace(index_path);
                  r.retrieval = RetrieveForVideo(*index, r.query, r.hair_hull.num_faces() > 0 ? std::optional<TriangleMesh>(r.hair_hull) : std::nullopt,
                                                 r.hull_cut_below, options.retrieval, runner.callbacks().progress);
                  for (const std::string& warning : r.retrieval->warnings) runner.Warn(warning);
                  r.query = r.retrieval->query;
                  report["strands_flipped_by_votes"] = r.retrieval->flipped_by_votes;
                  const RankedStyle& best = r.retrieval->retrieval.ranked[0];
                  database = options.database.empty() ? fs::path(index->database()) : fs::path(options.database);
                  const StyleRecord& style = index->style(best.index);
                  // The styles live in the generic head's frame, which stage A's head frame is aligned to;
                  // the query was moved onto the style by `shift`: the style goes the other way.
                  r.best = ReadHairModel(database / style.source_path);
                  for (std::size_t p = 0; p < r.best.num_points(); ++p)
                    for (std::size_t k = 0; k < 3; ++k) r.best.points[3 * p + k] -= best.shift[k];
                  r.head_shift = {-best.shift[0], -best.shift[1], -best.shift[2]};
                  WriteJsonFile(output / "retrieval.json", RetrievalJson(*r.retrieval, index_path, r.hull_cut_below), 1);
                  report["retrieval"] = {{"styles", r.retrieval->retrieval.styles}, {"candidates", r.retrieval->retrieval.candidates}, {"best_style_id", style.style_id},
                                         {"best_source", style.source_path}, {"best_mean_distance_m", best.mean_distance},
                                         {"seconds", r.retrieval->retrieval.seconds_total}};
                }, kAlwaysCompute});
  }

  // The frames the hair masks judge and trim the hair in: every n-th frame they were used in.
  auto judged_frames = [&] {
    std::vector<std::size_t> judged;
    for (std::size_t c = 0, used = 0; c < rig.frames.size(); ++c)
      if (strands_2d.used[c] && used++ % std::size_t(options.deformation.judge_every_frames) == 0) judged.push_back(c);
    return judged;
  };

  // 5 (defined here: the deformation's choice finishes its candidates with it). Local
  // deformation (the paper, section D): the orientation field from the deformed strands and the
  // query strands, and the output strands grown through it from the generic head's scalp roots,
  // where the deformed style has hair, each as long as the style's strand rooted there; then
  // their tips cut where the frames see them off the person. The generic head is where the style
  // grew: the head frame's, moved by the style's shift.
  struct Regrown {
    HairModel hair, untrimmed, local;  // untrimmed and local: with `steps` only.
    std::optional<OrientationField> field;
    json report;
    std::vector<std::string> warnings;
  };
  auto regrow = [&](const HairModel& deformed, const HairModel& undeformed, const Vec3& shift, bool steps) {
    Regrown out;
    out.field.emplace(deformed, r.query, options.field);
    const OrientationField& field = *out.field;
    const OrientationFieldReport& f = field.report();
    const ProceduralHead& generic_scalp = generic();
    // The fitted head where part C made one: the strands keep out of it.
    const HeadSurface head_surface = fitted_head ? HeadSurfaceOf(*fitted_head->head.distance, fitted_head->pose) : HeadSurfaceOf(*generic_scalp.distance, shift);
    json& regrowth_report = out.report;
    regrowth_report = {{"field", {{"dims", field.dims()}, {"voxel_m", field.voxel_size()}, {"strand_voxels", f.strand_voxels},
                                  {"query_voxels", f.query_voxels}, {"unknowns", f.unknowns}, {"iterations", f.iterations},
                                  {"relative_residual", f.relative_residual}, {"seconds", f.seconds}}}};
    auto strands_json = [&](const RegrowthReport& g, const HairModel& grown) {
      std::size_t inside = 0;
      for (std::size_t v = 0; v < grown.num_points(); ++v)
        inside += head_surface.distance({grown.points[3 * v], grown.points[3 * v + 1], grown.points[3 * v + 2]}) < 0;
      return json{{"roots", g.roots}, {"strands", g.grown}, {"vertices", grown.num_points()}, {"mean_length_m", g.mean_length},
                  {"stopped_by", {{"length", g.stopped_by_length}, {"volume", g.stopped_by_volume}, {"turn", g.stopped_by_turn}}},
                  {"steps_moved_out_of_head", g.steps_moved_out_of_head}, {"vertices_inside_head", inside}, {"seconds", g.seconds}};
    };
    if (steps) {
      RegrowthReport local;
      out.local = GrowStrands(field, RootsOfStrands(deformed), deformed, head_surface, options.regrowth, &local);
      regrowth_report["local"] = strands_json(local, out.local);
    }
    std::vector<float> roots = generic_scalp.roots;
    for (std::size_t i = 0; i < roots.size(); ++i) roots[i] += float(shift[i % 3]);
    std::vector<StrandRoot> scalp = ScalpRootsWithHair(roots, generic_scalp.root_normals, undeformed, deformed, options.regrowth);
    if (fitted_head) {
      // The generic scalp's roots moved onto the fitted head: each to the closest point of its
      // surface, leaving along the surface's normal there.
      const ClosestSurfacePoint fitted_surface(fitted_head->mesh);
      double moved = 0;
      for (StrandRoot& root : scalp) {
        const ClosestSurfacePoint::Hit hit = fitted_surface.Closest(root.position);
        moved += hit.distance;
        root.position = hit.point;
        root.normal = head_surface.normal(hit.point);
      }
      regrowth_report["roots_moved_to_fitted_head_mean_m"] = scalp.empty() ? 0.0 : moved / double(scalp.size());
    }
    regrowth_report["head"] = fitted_head ? "fitted" : "generic";
    RegrowthReport regrown;
    out.hair = GrowStrands(field, scalp, deformed, head_surface, options.regrowth, &regrown);
    regrowth_report["regrown"] = strands_json(regrown, out.hair);
    // The tips the frames see off the person, cut (seen in front of the head the strands grew on).
    const std::vector<std::size_t> judged = judged_frames();
    if (options.trim.enabled && out.hair.num_strands() > 0 && !judged.empty()) {
      const TriangleMesh grown_on = fitted_head ? fitted_head->mesh : Moved(generic_scalp.mesh, shift);
      std::vector<cv::Mat> head_depths(rig.frames.size()), person(rig.frames.size());
      for (std::size_t c : judged) {
        head_depths[c] = RenderMeshDepth(rig, c, grown_on), person[c] = head.masks[head.camera_frame[c]];
        // Where the masks see the head bare, hair hanging over it is not the person's.
        if (options.trim.bare_head_is_off)
          person[c] = PersonLessBareHead(person[c], head_depths[c], strands_2d.hair[c], c < strands_2d.covered.size() ? strands_2d.covered[c] : cv::Mat());
      }
      StrandTrimReport trim;
      HairModel trimmed = TrimStrandsToMasks(out.hair, rig, person, head_depths, judged, options.trim, &trim);
      regrowth_report["trimmed"] = {{"frames", judged.size()}, {"strands", trim.strands}, {"trimmed", trim.trimmed}, {"removed", trim.removed},
                                    {"mean_length_m", {{"before", trim.mean_length_before}, {"after", trim.mean_length_after}}},
                                    {"seconds", trim.seconds}};
      if (trimmed.num_strands() == 0) {
        out.warnings.push_back("the person masks see none of the regrown strands on the person: they are written untrimmed");
      } else {
        if (steps) out.untrimmed = std::move(out.hair);
        out.hair = std::move(trimmed);
      }
    }
    return out;
  };

  // 4. Deformation of the top styles towards X_h, re-ranking, the best one's strands transferred.
  if (r.retrieval && options.deformation.enabled) {
    if (r.hair_hull.num_faces() == 0) {
      runner.Warn("X_h is empty: the retrieved style is written undeformed");
    } else {
      // Loaded on a rerun whose inputs did not change: the earlier stages' keys, the options, and
      // the index and database the styles come from (a rebuilt index changes index.json's checksums).
      // The regrowth's options too: the choice between styles finishes them.
      json inputs = {options.deformation.ToJson(), options.ToJson()["regrowth"], ChecksumHex(Checksum64(ReadFileBytes(index_path / "index.json"))),
                     database.string(), {{"style_choice_rules", kStyleChoiceRules}}};
      if (strands_2d.head_covered) inputs.push_back({{"covered_frames", strands_2d.covered_frames}});
      if (options.deformation.check_orientation || options.deformation.orientation_lead > 0)
        inputs.push_back({{"orientation", options.orientation.ToJson()}});
      runner.Run({"deformation", inputs, {kDeformationCache + std::string("/result.json"), kDeformationCache}, [&] {
                    // The judge of the styles, deformed and as retrieved: their lines in front of
                    // the run's head (part C's, or the generic one where the style grew) against the
                    // hair masks, on every n-th frame the masks were used in; a style it prefers to
                    // retrieval's best is regrown and trimmed (the finisher) and judged again.
                    const std::vector<std::size_t> judged = judged_frames();
                    // Every judged style is drawn in front of the same head: retrieval's best
                    // style's shift places the generic one (the styles' shifts differ by millimetres).
                    std::vector<cv::Mat> head_depths(rig.frames.size());
                    if (!judged.empty()) {
                      const TriangleMesh judge_head = fitted_head ? fitted_head->mesh : Moved(generic().mesh, r.head_shift);
                      for (std::size_t c : judged) head_depths[c] = RenderMeshDepth(rig, c, judge_head);
                    }
                    // What a hat covers is neither hair nor not: left out of the judgement.
                    const HairMaskJudge judge = [&](const HairModel& hair) { return HairMaskAgreements(hair, rig, strands_2d.hair, head_depths, judged, strands_2d.covered); };
                    // And how the strands run inside the outline: the judged frames' orientation
                    // maps, computed only where a style the masks prefer is to be checked.
                    std::vector<OrientationMap> orientation_maps(rig.frames.size());
                    std::once_flag orientation_maps_made;
                    const HairOrientationJudge follows = [&](const HairModel& hair) {
                      // Isolated: a thread waiting here for the maps must not take up another
                      // candidate's judging, which would wait on this same call_once.
                      std::call_once(orientation_maps_made, [&] {
                        tbb::this_task_arena::isolate([&] {
                          tbb::parallel_for(std::size_t(0), judged.size(), [&](std::size_t i) {
                            const std::size_t c = judged[i];
                            orientation_maps[c] = ComputeOrientationMap(head.images[head.camera_frame[c]], options.orientation);
                          });
                        });
                      });
                      return HairOrientationAgreements(hair, rig, orientation_maps, strands_2d.hair, head_depths, judged, options.deformation.orientation_confidence,
                                                       strands_2d.covered);
                    };
                    generic();  // Built here, before the finisher's threads need it.
                    // The head frame is the generic head's: with a clearance the deformed strands stay out of it.
                    r.deformation = DeformRetrievedStyles(*index, database, *r.retrieval, r.hair_hull, head.alignment.confident_ranges, r.query, r.best, options.deformation,
                                                          options.deformation.head_clearance >= 0 ? generic().distance.get() : nullptr, runner.callbacks().progress,
                                                          judged.empty() ? HairMaskJudge() : judge,
                                                          options.regrow ? HairFinisher([&](const HairModel& hair, const HairModel& undeformed, const Vec3& shift) {
                                                            Regrown grown = regrow(hair, undeformed, shift, false);
                                                            return grown.hair.num_strands() > 0 ? std::move(grown.hair) : hair;
                                                          })
                                                                         : HairFinisher(),
                                                          judged.empty() ? HairOrientationJudge() : follows);
                    const HairDeformationResult& d = *r.deformation;
                    r.best = d.hair;
                    r.head_shift = d.hair_shift;
                    WriteJsonFile(output / "deformation.json", DeformationJson(d), 1);
                    const DeformedStyle& best = d.styles[0];
                    report["deformation"] = {{"styles", d.styles.size()}, {"best_style_id", best.style_id}, {"best_retrieval_rank", best.retrieval_rank},
                                             {"best_mean_distance_m", {{"retrieved", best.distance_retrieved}, {"global", best.distance_global}, {"corrected", best.distance_corrected}}},
                                             {"best_invalid_fraction", best.invalid_fraction}, {"output_deformed", best.deformed}, {"chosen_by", d.chosen_by},
                                             {"seconds", d.seconds}};
                    if (d.preferred_rank > 0)
                      report["deformation"]["preferred_by_masks"] = DeformationJson(d)["preferred_by_masks"];
                    if (d.chosen_by == "hair masks")
                      report["deformation"]["mask_agreement"] = {{"undeformed", d.mask_agreement_undeformed}, {"deformed", d.mask_agreement_deformed}, {"frames", judged.size()},
                                                                 {"styles", std::min<std::size_t>(d.styles.size(), std::size_t(options.deformation.judged_styles))}};
                    double registration = 0, correction = 0, transfer = 0;
                    for (const DeformedStyle& s : d.styles) registration += s.seconds_registration, correction += s.seconds_correction, transfer += s.seconds_transfer;
                    report["deformation"]["seconds_summed_over_styles"] = {{"registration", registration}, {"view_correction", correction}, {"transfer_and_distance", transfer}};
                    fs::create_directories(output / kDeformationCache);
                    WriteJsonFile(output / kDeformationCache / "report.json", report["deformation"], 1);
                    WriteDeformationCache(d, output / kDeformationCache);  // Its result.json last: the cache is whole.
                  },
                  [&] {
                    r.deformation = ReadDeformationCache(output / kDeformationCache);
                    r.best = r.deformation->hair;
                    r.head_shift = r.deformation->hair_shift;
                    WriteJsonFile(output / "deformation.json", DeformationJson(*r.deformation), 1);
                    report["deformation"] = ReadJsonFile(output / kDeformationCache / "report.json");
                  }});
    }
  }

  // 5. Local deformation and regrowth (`regrow` above) of the output style.
  if (r.deformation && options.regrow) {
    runner.Run({"regrowth", options.ToJson()["regrowth"], {}, [&] {
                  const HairDeformationResult& d = *r.deformation;
                  Regrown grown = regrow(d.hair, d.hair_undeformed, d.hair_shift, options.write_steps);
                  r.field = std::move(grown.field);
                  r.local = std::move(grown.local);
                  r.regrown = std::move(grown.untrimmed);
                  for (const std::string& warning : grown.warnings) runner.Warn(warning);
                  report["regrowth"] = grown.report;
                  if (grown.hair.num_strands() == 0)
                    runner.Warn("no strand could be regrown from the scalp (the deformed style is far from it): the deformed strands are the output");
                  else
                    r.best = std::move(grown.hair);
                }, kAlwaysCompute});
  }

  // 6. Hair colour: each output vertex from the frames that see it.
  if (options.colour && !r.best.points.empty()) {
    runner.Run({"hair colour", {}, {}, [&] {
                  std::vector<cv::Mat> images(rig.frames.size());
                  for (std::size_t c = 0; c < images.size(); ++c) images[c] = head.images[head.camera_frame[c]];
                  const HairColourReport colour = ColourHair(r.best, rig, images, strands_2d.hair, strands_2d.used, head.depths, options.colouring);
                  report["hair_colour"] = {{"vertices", colour.vertices}, {"seen", colour.seen}, {"mean_linear_rgb", colour.mean_linear_rgb}};
                  if (colour.seen == 0) runner.Warn("no frame sees the output hair: it keeps the style's own colour");
                }, kAlwaysCompute});
  }

  // The results, last, in the output frame.
  if (to_output_frame) {
    const Similarity& move = *to_output_frame;
    move.ApplyTo(r.hair_hull);
    move.ApplyTo(r.query);
    move.ApplyTo(r.best);
    move.ApplyTo(r.local);
    move.ApplyTo(r.regrown);
    if (r.deformation) {
      HairDeformationResult& d = *r.deformation;
      for (HairModel* hair : {&d.retrieved, &d.retrieved_global, &d.retrieved_corrected, &d.hair}) move.ApplyTo(*hair);
      for (TriangleMesh* mesh : {&d.rough, &d.registered, &d.corrected}) move.ApplyTo(*mesh);
      for (HairModel& hair : d.judged_hair) move.ApplyTo(hair);
    }
  }
  WriteTriangleMesh(r.hair_hull, output / "hair_hull.ply");
  WriteHairModel(r.query, output / "query_strands.ply", StrandFormat::kPly);
  if (r.deformation) {
    const HairDeformationResult& d = *r.deformation;
    WriteHairFiles(d.retrieved, output, "retrieved");
    WriteTriangleMesh(d.rough, output / "rough_mesh.ply");
    WriteTriangleMesh(d.registered, output / "registered_mesh.ply");
    WriteTriangleMesh(d.corrected, output / "corrected_mesh.ply");
    if (options.write_steps) {
      fs::create_directories(output / "steps");
      WriteHairModel(d.retrieved_global, output / "steps" / "global.hair", StrandFormat::kCemYukselHair);
      WriteHairModel(d.retrieved_corrected, output / "steps" / "corrected.hair", StrandFormat::kCemYukselHair);
      WriteHairModel(d.hair, output / "steps" / "deformed.hair", StrandFormat::kCemYukselHair);
      if (r.local.num_strands() > 0) WriteHairModel(r.local, output / "steps" / "local.hair", StrandFormat::kCemYukselHair);
      if (r.regrown.num_strands() > 0) WriteHairModel(r.regrown, output / "steps" / "regrown.hair", StrandFormat::kCemYukselHair);
      for (std::size_t k = 0; k < d.judged_hair.size(); ++k) {
        if (d.judged_hair[k].num_strands() == 0) continue;
        const std::string rank = std::to_string(k + 1);
        WriteHairModel(d.judged_hair[k], output / "steps" / ("judged-" + std::string(rank.size() < 2 ? "0" : "") + rank + ".hair"), StrandFormat::kCemYukselHair);
      }
    }
  }
  if (r.field) r.field->WriteVdb(output / "orientation_field.vdb", to_output_frame ? *to_output_frame : Similarity());
  if (!r.best.points.empty() && options.write_generic_head) {
    // The generic head the output hair grew on, where it sits, when part C did not fit the
    // person's: what the hair is drawn on in the report and in Blender.
    const TriangleMesh placed = Moved(generic().mesh, r.head_shift);
    WriteTriangleMesh(placed, output / "head.obj");
    WriteTriangleMesh(placed, output / "head.ply");
    report["head"] = {{"kind", "generic"}, {"shift_m", r.head_shift}, {"vertices", placed.num_vertices()}};
  }
  if (!r.best.points.empty()) WriteHairFiles(r.best, output, "hair");
  return r;
}

}  // namespace hair
