#include "recon/d_hair_strands/hair_deformation.h"

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <numeric>

#include "base/errors.h"
#include "base/json_file.h"
#include "base/timer.h"
#include "formats/strand_formats.h"
#include "recon/a_head_shape/head_alignment.h"
#include "recon/d_hair_strands/surface_queries.h"
#include "retrieval/oriented_point_grid.h"
#include "retrieval/strand_distance.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

void HairDeformationOptions::Check() const {
  if (styles < 1 || styles > 1000) throw ValueError("deformation: the number of styles to deform must be in [1, 1000]");
  registration.Check();
  view.Check();
  transfer.Check();
  if (!(head_width > 0.05 && head_width < 1)) throw ValueError("deformation: the head width must be in (0.05, 1) metres");
  if (!(point_cap > 0 && point_cap < 1)) throw ValueError("deformation: the point cap must be in (0, 1) metres");
  if (!(head_clearance < 0.05)) throw ValueError("deformation: the head clearance must be below 0.05 metres");
  if (!(max_offset >= 0 && max_offset < 0.2)) throw ValueError("deformation: the largest offset must be in [0, 0.2) metres");
  if (judge_every_frames < 1) throw ValueError("deformation: the judge's frame step must be at least 1");
  if (!(orientation_confidence >= 0 && orientation_confidence < 1)) throw ValueError("deformation: the orientation maps' confidence must be in [0, 1)");
  if (!(orientation_lead >= 0 && orientation_lead <= 2)) throw ValueError("deformation: the strands' lead must be in [0, 2]");
  if (judged_styles < 1) throw ValueError("deformation: the hair masks must judge at least 1 style");
  if (!(switch_standard_errors >= 0 && switch_standard_errors < 100)) throw ValueError("deformation: the standard errors a style must win by must be in [0, 100)");
}

json HairDeformationOptions::ToJson() const {
  return {{"enabled", enabled},
          {"styles", styles},
          {"registration",
           {{"smoothness", registration.smoothness}, {"iterations_per_level", registration.iterations_per_level}, {"match_distance_m", registration.match_distance},
            {"normal_agreement", registration.normal_agreement}, {"reverse_weight", registration.reverse_weight}, {"stay_weight", registration.stay_weight}}},
          {"view_correction", {{"lambda", view.lambda}, {"kappa", view.kappa}}},
          {"transfer", {{"neighbours", transfer.neighbours}, {"alpha", transfer.alpha}, {"sigma_m", transfer.sigma}, {"reference_head_width_m", transfer.reference_head_width}}},
          {"head_width_m", head_width},
          {"point_cap_m", point_cap},
          {"rerank", rerank},
          {"head_clearance_m", head_clearance},
          {"keep_undeformed", keep_undeformed},
          {"choose_by_hair_masks", choose_by_hair_masks},
          {"judge_every_frames", judge_every_frames},
          {"judged_styles", judged_styles},
          {"switch_standard_errors", switch_standard_errors},
          {"check_orientation", check_orientation},
          {"orientation_confidence", orientation_confidence},
          {"orientation_lead", orientation_lead},
          {"measure_judged_styles", measure_judged_styles},
          {"offset_by_strands", offset_by_strands},
          {"max_offset_m", max_offset}};
}

namespace {

// Everything one style's deformation gives; the strands are transferred only for the styles written.
struct StyleDeformation {
  DeformedStyle measures;
  Vec3 shift{};  // Style frame to head frame.
  TriangleMesh rough, registered, corrected;
  std::vector<AffineMap> global, corrected_transforms;
};

double Mean(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return values.empty() ? 0 : sum / double(values.size());
}

// Whether `a` is higher than `b` by more than `standard_errors` standard errors of their paired
// differences (per frame); with one frame, whether it is higher at all.
bool BeatsBy(const std::vector<double>& a, const std::vector<double>& b, double standard_errors) {
  const std::size_t n = a.size();
  if (n == 0) return false;
  double mean = 0;
  for (std::size_t i = 0; i < n; ++i) mean += a[i] - b[i];
  mean /= double(n);
  if (n == 1) return mean > 0;
  double variance = 0;
  for (std::size_t i = 0; i < n; ++i) variance += (a[i] - b[i] - mean) * (a[i] - b[i] - mean);
  variance /= double(n - 1);
  return mean > 0 && mean > standard_errors * std::sqrt(variance / double(n));
}

void Translate(TriangleMesh& mesh, const Vec3& by) {
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) mesh.vertices[i] += float(by[i % 3]);
}
void Translate(HairModel& model, const Vec3& by) {
  for (std::size_t i = 0; i < model.points.size(); ++i) model.points[i] += float(by[i % 3]);
}

}  // namespace

std::size_t PushOutOfHead(std::vector<float>& points, const HeadDistance& head, double clearance) {
  std::atomic<std::size_t> moved{0};
  tbb::parallel_for(std::size_t(0), points.size() / 3, [&](std::size_t i) {
    float* p = &points[3 * i];
    if (head.Distance(p) >= clearance) return;
    // Beyond the level set's narrow band the distance is clamped to the band's width and the
    // normal is undefined: step by what it says, along the normal or, where that vanishes,
    // outward from the head centre, until the point is out.
    for (int step = 0; step < 32; ++step) {
      const float d = head.Distance(p);
      if (d >= clearance) break;
      float n[3];
      head.Normal(p, n);
      if (n[0] * n[0] + n[1] * n[1] + n[2] * n[2] < 0.25f) {
        const Vec3 out = Normalized(Vec3{p[0] - kHeadCentre[0], p[1] - kHeadCentre[1], p[2] - kHeadCentre[2]});
        for (std::size_t k = 0; k < 3; ++k) n[k] = float(out[k]);
      }
      for (int k = 0; k < 3; ++k) p[k] += float(clearance - d) * n[k];
    }
    ++moved;
  });
  return moved;
}

HairDeformationResult DeformRetrievedStyles(const HairIndex& index, const fs::path& database, const VideoRetrievalResult& retrieval,
                                            const TriangleMesh& hair_hull, const std::array<double, 4>& confident_ranges, const HairModel& query,
                                            const HairModel& retrieved, const HairDeformationOptions& options, const HeadDistance* head,
                                            const ProgressCallback& progress, const HairMaskJudge& judge, const HairFinisher& finish,
                                            const HairOrientationJudge& orientation) {
  options.Check();
  const Stopwatch clock;
  const std::vector<RankedStyle>& ranked = retrieval.retrieval.ranked;
  if (ranked.empty()) throw ValueError("deformation: retrieval ranked no style");
  if (hair_hull.num_faces() == 0) throw ValueError("deformation: X_h has no faces to deform towards");
  const std::size_t count = std::min<std::size_t>(std::size_t(options.styles), ranked.size());
  const double sigma = options.transfer.sigma * options.head_width / options.transfer.reference_head_width;
  const OrientedPoints query_points = SampleStrandsByArcLength(query, index.sample_spacing());
  const ClosestSurfacePoint surface(hair_hull);
  auto distance = [&](const OrientedPoints& style) {
    const OrientedPointGrid grid(style, 0.01f);
    return MeanCompatibleDistance(query_points, grid, float(options.point_cap));
  };

  // The masks' judge, where it chooses, comes after the deformation in the progress.
  const bool judging = judge && options.keep_undeformed && options.choose_by_hair_masks;
  const std::size_t judged = judging ? std::min<std::size_t>(std::size_t(options.judged_styles), count) : 0;
  const std::size_t total = count + judged;
  std::vector<StyleDeformation> deformed(count);
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stop{false};
  std::mutex progress_mutex;
  tbb::parallel_for(std::size_t(0), count, [&](std::size_t k) {
    if (stop) return;
    Stopwatch style_clock;
    const RankedStyle& r = ranked[k];
    StyleDeformation& d = deformed[k];
    d.shift = {-double(r.shift[0]), -double(r.shift[1]), -double(r.shift[2])};
    d.measures.retrieval_rank = k + 1;
    d.measures.style_id = r.style_id;
    d.measures.source_path = r.source_path;
    d.rough = index.ReadRoughMesh(r.index);
    Translate(d.rough, d.shift);
    const OrientedPoints samples = Translated(index.ReadSamples(r.index), {-r.shift[0], -r.shift[1], -r.shift[2]});
    d.measures.distance_retrieved = distance(samples);

    // 1. Global deformation, each vertex of M_i kept as far out from X_h as it lies from its own
    // strands (RegisterMesh: M_i is a dilated shell around them).
    const std::vector<Vec3> original = MeshVertices(d.rough);
    std::vector<double> offsets(original.size(), 0.0);
    if (options.offset_by_strands && samples.size() > 0) {
      std::vector<Vec3> sample_positions(samples.size());
      for (std::size_t i = 0; i < samples.size(); ++i)
        sample_positions[i] = {samples.positions[3 * i], samples.positions[3 * i + 1], samples.positions[3 * i + 2]};
      const NearestPoints nearest(sample_positions);
      std::vector<std::pair<std::size_t, double>> found;
      for (std::size_t i = 0; i < original.size(); ++i) {
        nearest.Nearest(original[i], 1, found);
        offsets[i] = found.empty() ? 0.0 : std::min(std::sqrt(found[0].second), options.max_offset);
      }
    }
    const RegistrationResult registration = RegisterMesh(d.rough, hair_hull, options.registration, offsets);
    d.measures.seconds_registration = style_clock.Lap();
    d.registered = registration.deformed;
    d.global = registration.transforms;
    d.measures.registration_rms_before = registration.rms_before;
    d.measures.registration_rms_after = registration.rms_after;
    d.measures.matched_fraction = registration.matched_fraction;
    const std::vector<Vec3> moved = MeshVertices(d.registered);
    const bool push = head && options.head_clearance >= 0;
    auto pushed = [&](OrientedPoints points) {
      if (push) PushOutOfHead(points.positions, *head, options.head_clearance);
      return points;
    };
    const StrandTransfer global(original, d.global, options.transfer.neighbours, options.transfer.alpha, sigma);
    d.measures.distance_global = distance(pushed(global.Apply(samples)));
    d.measures.seconds_transfer = style_clock.Lap();

    // 2. View correction: the confidence of M_i''s azimuths; the confident vertices go to X_h.
    std::vector<double> confidence(moved.size());
    std::vector<Vec3> targets = moved;
    std::size_t invalid = 0;
    for (std::size_t i = 0; i < moved.size(); ++i) {
      confidence[i] = ViewConfidence(confident_ranges, HeadAzimuth(moved[i]));
      if (confidence[i] < 1) {
        ++invalid;
      } else {
        const ClosestSurfacePoint::Hit hit = surface.Closest(moved[i]);
        if (hit.distance <= options.registration.match_distance) targets[i] = hit.point + hit.face_normal * offsets[i];
      }
    }
    d.measures.invalid_fraction = moved.empty() ? 0 : double(invalid) / double(moved.size());
    const std::vector<Vec3> corrected = CorrectView(d.rough, moved, confidence, targets, options.view);
    d.corrected = WithVertices(d.rough, corrected);
    d.corrected_transforms = CorrectedTransforms(d.global, original, corrected, confidence);
    d.measures.seconds_correction = style_clock.Lap();

    // 3. Strand transfer, measured on the samples.
    const StrandTransfer transfer(original, d.corrected_transforms, options.transfer.neighbours, options.transfer.alpha, sigma);
    OrientedPoints moved_samples = transfer.Apply(samples);
    if (push && samples.size() > 0)
      d.measures.pushed_fraction = double(PushOutOfHead(moved_samples.positions, *head, options.head_clearance)) / double(samples.size());
    d.measures.distance_corrected = distance(moved_samples);
    d.measures.seconds_transfer += style_clock.Lap();
    d.measures.deformed = !options.keep_undeformed || d.measures.distance_corrected <= d.measures.distance_retrieved;
    d.measures.distance_ranked = d.measures.deformed ? d.measures.distance_corrected : d.measures.distance_retrieved;
    const std::size_t finished = ++done;
    if (progress) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      if (!progress(finished, total)) stop = true;
    }
  });
  if (stop) throw ValueError("deformation: stopped before every style was deformed");

  // 4. Re-ranking by Eq. 1 after the deformation (each style deformed or, with keep_undeformed,
  // as retrieved when that is closer); ties keep retrieval's order.
  std::vector<std::size_t> order(count);
  std::iota(order.begin(), order.end(), 0);
  if (options.rerank) {
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return deformed[a].measures.distance_ranked < deformed[b].measures.distance_ranked;
    });
  }
  auto strands_of = [&](const StyleDeformation& d) {
    HairModel model = ReadHairModel(database / d.measures.source_path);
    Translate(model, d.shift);
    return model;
  };
  auto transferred = [&](const StyleDeformation& d, const std::vector<AffineMap>& transforms, const HairModel& model) {
    HairModel out = StrandTransfer(MeshVertices(d.rough), transforms, options.transfer.neighbours, options.transfer.alpha, sigma).Apply(model);
    if (head && options.head_clearance >= 0) PushOutOfHead(out.points, *head, options.head_clearance);
    return out;
  };
  // The undeformed strands of the style ranked k-th (retrieval's best is given, not read again).
  auto undeformed_of = [&](std::size_t k) { return order[k] == 0 ? retrieved : strands_of(deformed[order[k]]); };

  // 5. With the masks' judge: the first `judged` styles, each as retrieved and deformed, drawn
  // into the frames. The first goes on unless another agrees better by more than the per-frame
  // noise (switch_standard_errors); each style as retrieved or deformed by which agrees better
  // (deformed only where strictly better).
  std::vector<HairModel> judged_hair;
  std::size_t chosen = 0, preferred_rank = 0;
  double out_orientation_first = std::numeric_limits<double>::quiet_NaN(), out_orientation_preferred = std::numeric_limits<double>::quiet_NaN();
  bool kept_by_orientation = false, chosen_by_strands = false;
  double finished_preferred = std::numeric_limits<double>::quiet_NaN(), finished_first = std::numeric_limits<double>::quiet_NaN();
  bool use_deformed = deformed[order[0]].measures.deformed;
  if (judging) {
    // The strands may overrule the masks: each judged style's strands are judged by the
    // orientation maps too (where there is an orientation judge and a lead is set).
    const bool leading = orientation && options.orientation_lead > 0;
    std::vector<std::vector<double>> agreements(judged), follows(judged);  // Per style, the better version's per-frame agreements.
    if (options.measure_judged_styles) judged_hair.resize(count);
    std::atomic<std::size_t> judged_done{0};
    tbb::parallel_for(std::size_t(0), judged, [&](std::size_t k) {
      if (stop) return;
      StyleDeformation& d = deformed[order[k]];
      const HairModel undeformed = undeformed_of(k);
      HairModel deformed_version = transferred(d, d.corrected_transforms, undeformed);
      const std::vector<double> as_retrieved = judge(undeformed), as_deformed = judge(deformed_version);
      d.measures.mask_agreement_retrieved = Mean(as_retrieved);
      d.measures.mask_agreement_deformed = Mean(as_deformed);
      const bool better_deformed = d.measures.mask_agreement_deformed > d.measures.mask_agreement_retrieved;
      agreements[k] = better_deformed ? as_deformed : as_retrieved;
      if (leading || options.measure_judged_styles) {
        HairModel version = better_deformed ? std::move(deformed_version) : undeformed;
        if (orientation) {
          follows[k] = orientation(version);
          d.measures.orientation_agreement = Mean(follows[k]);
        }
        if (options.measure_judged_styles) {
          // As it would go on, regrown and trimmed, for the measures.
          if (finish) {
            version = finish(version, undeformed, d.shift);
            d.measures.finished_mask_agreement = Mean(judge(version));
            if (orientation) d.measures.finished_orientation_agreement = Mean(orientation(version));
          }
          judged_hair[d.measures.retrieval_rank - 1] = std::move(version);
        }
      }
      const std::size_t finished = count + ++judged_done;
      if (progress) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        if (!progress(finished, total)) stop = true;
      }
    });
    if (stop) throw ValueError("deformation: stopped before the hair masks had judged every style");
    double best_agreement = Mean(agreements[0]);
    for (std::size_t k = 1; k < judged; ++k) {
      if (agreements[k].size() != agreements[0].size()) throw ValueError("deformation: the hair masks' judge gave a different number of frames for another style");
      const double agreement = Mean(agreements[k]);
      if (agreement > best_agreement && BeatsBy(agreements[k], agreements[0], options.switch_standard_errors)) best_agreement = agreement, chosen = k;
    }
    // A style whose strands follow the maps better than the masks' choice's by the lead (and the
    // margin) goes on instead; of several, the one the masks and the strands together score best.
    const auto leads = [&](const std::vector<double>& a, const std::vector<double>& b) {
      if (a.size() != b.size()) throw ValueError("deformation: the orientation judge gave a different number of frames for another style");
      return Mean(a) >= Mean(b) + options.orientation_lead && BeatsBy(a, b, options.switch_standard_errors);
    };
    if (leading) {
      const std::size_t by_masks = chosen;
      double best_score = -std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < judged; ++k) {
        const double score = Mean(agreements[k]) + Mean(follows[k]);
        if (leads(follows[k], follows[by_masks]) && score > best_score) best_score = score, chosen = k;
      }
      chosen_by_strands = chosen != by_masks;
    }
    if (chosen != 0 && finish) {
      // Both finished as they would go on, and judged again: the other style must still win, by
      // the masks, or by the strands' lead where the strands chose it.
      preferred_rank = deformed[order[chosen]].measures.retrieval_rank;
      std::vector<double> finished[2], followed[2];
      const std::size_t candidates[2] = {0, chosen};
      const bool checking = orientation && (options.check_orientation || chosen_by_strands);
      tbb::parallel_for(0, 2, [&](int i) {
        const StyleDeformation& d = deformed[order[candidates[i]]];
        const HairModel undeformed = undeformed_of(candidates[i]);
        const bool as_deformed = d.measures.mask_agreement_deformed > d.measures.mask_agreement_retrieved;
        const HairModel hair = finish(as_deformed ? transferred(d, d.corrected_transforms, undeformed) : undeformed, undeformed, d.shift);
        finished[i] = judge(hair);
        if (checking) followed[i] = orientation(hair);
      });
      finished_first = Mean(finished[0]), finished_preferred = Mean(finished[1]);
      if (checking) out_orientation_first = Mean(followed[0]), out_orientation_preferred = Mean(followed[1]);
      // Finished, the other style goes on where its strands lead the first's by the lead (and the
      // margin), whichever round chose it: regrown styles of one kind fill the masks alike while
      // the strands tell them apart (bench-3, g1). Otherwise a style the strands chose stays out;
      // one the masks chose goes on where they still prefer it by the margin, unless the first's
      // strands run significantly better and the two agreements summed favour the first (on
      // bench-4 the masks' lead outweighed the strands').
      const bool strands_lead = checking && leading && leads(followed[1], followed[0]);
      if (strands_lead) {
        chosen_by_strands = true;
      } else if (chosen_by_strands) {
        chosen = 0;
      } else {
        if (!(finished_preferred > finished_first && BeatsBy(finished[1], finished[0], options.switch_standard_errors))) chosen = 0;
        // The strands inside the outline: the other style's must not run worse than the first's.
        if (checking && chosen != 0 && BeatsBy(followed[0], followed[1], options.switch_standard_errors) &&
            finished_first + out_orientation_first >= finished_preferred + out_orientation_preferred)
          chosen = 0, kept_by_orientation = true;
      }
    }
    if (chosen == 0) chosen_by_strands = false;
    DeformedStyle& m = deformed[order[chosen]].measures;
    use_deformed = m.mask_agreement_deformed > m.mask_agreement_retrieved;
    m.deformed = use_deformed;
    m.distance_ranked = use_deformed ? m.distance_corrected : m.distance_retrieved;
    std::rotate(order.begin(), order.begin() + std::ptrdiff_t(chosen), order.begin() + std::ptrdiff_t(chosen) + 1);
  }
  HairDeformationResult out;
  for (std::size_t k : order) out.styles.push_back(deformed[k].measures);

  const StyleDeformation& first = deformed[0];
  out.retrieved = retrieved;
  out.retrieved_global = transferred(first, first.global, out.retrieved);
  out.retrieved_corrected = transferred(first, first.corrected_transforms, out.retrieved);
  const StyleDeformation& best = deformed[order[0]];
  out.hair_undeformed = undeformed_of(0);
  out.hair_shift = best.shift;
  HairModel deformed_hair = order[0] == 0 ? out.retrieved_corrected : transferred(best, best.corrected_transforms, out.hair_undeformed);
  out.preferred_rank = preferred_rank;
  out.finished_agreement_preferred = finished_preferred, out.finished_agreement_first = finished_first;
  out.finished_orientation_preferred = out_orientation_preferred, out.finished_orientation_first = out_orientation_first;
  out.kept_by_orientation = kept_by_orientation;
  out.chosen_by_strands = chosen_by_strands;
  out.judged_hair = std::move(judged_hair);
  if (judging) {
    out.chosen_by = "hair masks";
    out.mask_agreement_undeformed = best.measures.mask_agreement_retrieved;
    out.mask_agreement_deformed = best.measures.mask_agreement_deformed;
  }
  out.hair = use_deformed ? std::move(deformed_hair) : out.hair_undeformed;
  out.rough = best.rough;
  out.registered = best.registered;
  out.corrected = best.corrected;
  out.seconds = clock.Seconds();
  return out;
}

namespace {

constexpr int kCacheVersion = 2;  // 2: each judged style's mask agreements.
// The strands of a result and their files in the cache.
constexpr std::pair<HairModel HairDeformationResult::*, const char*> kCachedStrands[] = {
    {&HairDeformationResult::hair, "hair.hair"},
    {&HairDeformationResult::hair_undeformed, "hair_undeformed.hair"},
    {&HairDeformationResult::retrieved, "retrieved.hair"},
    {&HairDeformationResult::retrieved_global, "retrieved_global.hair"},
    {&HairDeformationResult::retrieved_corrected, "retrieved_corrected.hair"}};

json StyleJson(const DeformedStyle& s) {
  json j = {{"retrieval_rank", s.retrieval_rank}, {"style_id", s.style_id}, {"source", s.source_path}, {"distance_retrieved", s.distance_retrieved},
          {"distance_global", s.distance_global}, {"distance_corrected", s.distance_corrected}, {"registration_rms_before", s.registration_rms_before},
          {"registration_rms_after", s.registration_rms_after}, {"matched_fraction", s.matched_fraction}, {"invalid_fraction", s.invalid_fraction},
          {"deformed", s.deformed}, {"distance_ranked", s.distance_ranked}, {"seconds_registration", s.seconds_registration},
          {"seconds_correction", s.seconds_correction}, {"seconds_transfer", s.seconds_transfer}, {"pushed_fraction", s.pushed_fraction}};
  // NaN (not judged) is not JSON: the agreements are written only where they were measured.
  if (!std::isnan(s.mask_agreement_retrieved)) j["mask_agreement_retrieved"] = s.mask_agreement_retrieved;
  if (!std::isnan(s.mask_agreement_deformed)) j["mask_agreement_deformed"] = s.mask_agreement_deformed;
  if (!std::isnan(s.orientation_agreement)) j["orientation_agreement"] = s.orientation_agreement;
  if (!std::isnan(s.finished_mask_agreement)) j["finished_mask_agreement"] = s.finished_mask_agreement, j["finished_orientation_agreement"] = s.finished_orientation_agreement;
  return j;
}

DeformedStyle StyleFromJson(const json& j) {
  DeformedStyle s;
  s.retrieval_rank = j.at("retrieval_rank").get<std::size_t>(), s.style_id = j.at("style_id").get<std::uint64_t>();
  s.source_path = j.at("source").get<std::string>();
  s.distance_retrieved = j.at("distance_retrieved").get<double>(), s.distance_global = j.at("distance_global").get<double>();
  s.distance_corrected = j.at("distance_corrected").get<double>();
  s.registration_rms_before = j.at("registration_rms_before").get<double>(), s.registration_rms_after = j.at("registration_rms_after").get<double>();
  s.matched_fraction = j.at("matched_fraction").get<double>(), s.invalid_fraction = j.at("invalid_fraction").get<double>();
  s.deformed = j.at("deformed").get<bool>(), s.distance_ranked = j.at("distance_ranked").get<double>();
  s.seconds_registration = j.at("seconds_registration").get<double>(), s.seconds_correction = j.at("seconds_correction").get<double>();
  s.seconds_transfer = j.at("seconds_transfer").get<double>(), s.pushed_fraction = j.at("pushed_fraction").get<double>();
  if (j.contains("mask_agreement_retrieved")) s.mask_agreement_retrieved = j["mask_agreement_retrieved"].get<double>();
  if (j.contains("mask_agreement_deformed")) s.mask_agreement_deformed = j["mask_agreement_deformed"].get<double>();
  if (j.contains("orientation_agreement")) s.orientation_agreement = j["orientation_agreement"].get<double>();
  if (j.contains("finished_mask_agreement"))
    s.finished_mask_agreement = j["finished_mask_agreement"].get<double>(), s.finished_orientation_agreement = j["finished_orientation_agreement"].get<double>();
  return s;
}

}  // namespace

void WriteDeformationCache(const HairDeformationResult& r, const fs::path& folder) {
  fs::create_directories(folder);
  WriteTriangleMesh(r.rough, folder / "rough.ply");
  WriteTriangleMesh(r.registered, folder / "registered.ply");
  WriteTriangleMesh(r.corrected, folder / "corrected.ply");
  json written = json::array();
  for (const auto& [member, name] : kCachedStrands) {
    if ((r.*member).num_strands() == 0) continue;
    WriteHairModel(r.*member, folder / name, StrandFormat::kCemYukselHair);
    written.push_back(name);
  }
  json styles = json::array();
  for (const DeformedStyle& s : r.styles) styles.push_back(StyleJson(s));
  json out{{"format", "hair-toolkit deformation cache"}, {"version", kCacheVersion}, {"styles", styles}, {"hair_shift", r.hair_shift},
           {"chosen_by", r.chosen_by}, {"seconds", r.seconds}, {"strands", written}};
  // NaN (no judge) is not JSON: the agreements are written only where they were measured.
  if (!std::isnan(r.mask_agreement_undeformed)) out["mask_agreement_undeformed"] = r.mask_agreement_undeformed;
  if (!std::isnan(r.mask_agreement_deformed)) out["mask_agreement_deformed"] = r.mask_agreement_deformed;
  if (r.preferred_rank > 0) {
    out["preferred"] = {{"rank", r.preferred_rank}, {"finished_agreement", r.finished_agreement_preferred}, {"finished_agreement_first", r.finished_agreement_first}};
    if (!std::isnan(r.finished_orientation_first))
      out["preferred"]["finished_orientation"] = r.finished_orientation_preferred, out["preferred"]["finished_orientation_first"] = r.finished_orientation_first,
      out["preferred"]["kept_by_orientation"] = r.kept_by_orientation, out["preferred"]["chosen_by_strands"] = r.chosen_by_strands;
  }
  WriteJsonFile(folder / "result.json", out, 1);  // Last: the folder is whole once it is there.
}

HairDeformationResult ReadDeformationCache(const fs::path& folder) {
  const fs::path file = folder / "result.json";
  const json in = ReadJsonFile(file);
  HairDeformationResult r;
  try {
    if (in.at("format") != "hair-toolkit deformation cache" || in.at("version") != kCacheVersion)
      throw FormatError(file.string() + ": expected a deformation cache of version " + std::to_string(kCacheVersion));
    for (const json& s : in.at("styles")) r.styles.push_back(StyleFromJson(s));
    r.hair_shift = in.at("hair_shift").get<Vec3>();
    r.chosen_by = in.at("chosen_by").get<std::string>();
    r.seconds = in.at("seconds").get<double>();
    if (in.contains("mask_agreement_undeformed")) r.mask_agreement_undeformed = in["mask_agreement_undeformed"].get<double>();
    if (in.contains("mask_agreement_deformed")) r.mask_agreement_deformed = in["mask_agreement_deformed"].get<double>();
    if (in.contains("preferred")) {
      const json& p = in["preferred"];
      r.preferred_rank = p.at("rank").get<std::size_t>();
      r.finished_agreement_preferred = p.at("finished_agreement").get<double>(), r.finished_agreement_first = p.at("finished_agreement_first").get<double>();
      if (p.contains("finished_orientation"))
        r.finished_orientation_preferred = p.at("finished_orientation").get<double>(), r.finished_orientation_first = p.at("finished_orientation_first").get<double>(),
        r.kept_by_orientation = p.at("kept_by_orientation").get<bool>(), r.chosen_by_strands = p.value("chosen_by_strands", false);
    }
    const std::vector<std::string> strands = in.at("strands").get<std::vector<std::string>>();
    for (const auto& [member, name] : kCachedStrands) {
      if (std::find(strands.begin(), strands.end(), name) != strands.end()) r.*member = ReadHairModel(folder / name);
    }
  } catch (const json::exception& e) {
    throw FormatError(file.string() + ": not a deformation cache (" + e.what() + ")");
  }
  if (r.styles.empty()) throw FormatError(file.string() + ": expected at least one ranked style");
  r.rough = ReadTriangleMesh(folder / "rough.ply");
  r.registered = ReadTriangleMesh(folder / "registered.ply");
  r.corrected = ReadTriangleMesh(folder / "corrected.ply");
  return r;
}

}  // namespace hair
