#include "benchmarks/measures/hair_accuracy.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <unordered_map>

#include "base/errors.h"
#include "benchmarks/measures/scene_frames.h"
#include "benchmarks/measures/statistics.h"
#include "base/json_file.h"
#include "formats/camera_summary.h"
#include "formats/image_files.h"
#include "formats/mesh.h"
#include "formats/oriented_points.h"
#include "formats/strand_formats.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/a_head_shape/head_alignment.h"
#include "recon/a_head_shape/person_mask.h"
#include "recon/b_strands_2d/strands_2d.h"
#include "recon/d_hair_strands/hair_silhouette.h"
#include "recon/d_hair_strands/query_strands.h"
#include "synth/procedural_head.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
using measures::Mean;
using measures::Median;


// A hash grid over oriented points for radius queries.
class PointGrid {
 public:
  PointGrid(const OrientedPoints& points, double cell) : points_(points), cell_(cell) {
    for (std::size_t i = 0; i < points.size(); ++i) cells_[Key(&points.positions[3 * i], 0, 0, 0)].push_back(std::uint32_t(i));
  }
  // True when a point lies within `distance` of p with a tangent whose dot with t is at least `min_dot`.
  bool Match(const float* p, const float* t, double distance, double min_dot) const {
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(Key(p, dx, dy, dz));
          if (it == cells_.end()) continue;
          for (std::uint32_t i : it->second) {
            const float* q = &points_.positions[3 * i];
            const float* u = &points_.tangents[3 * i];
            if (std::hypot(q[0] - p[0], q[1] - p[1], q[2] - p[2]) <= distance && u[0] * t[0] + u[1] * t[1] + u[2] * t[2] >= min_dot) return true;
          }
        }
    return false;
  }

 private:
  std::uint64_t Key(const float* p, int dx, int dy, int dz) const {
    const std::int64_t x = std::int64_t(std::floor(p[0] / cell_)) + dx, y = std::int64_t(std::floor(p[1] / cell_)) + dy, z = std::int64_t(std::floor(p[2] / cell_)) + dz;
    return (std::uint64_t(x & 0x1FFFFF) << 42) | (std::uint64_t(y & 0x1FFFFF) << 21) | std::uint64_t(z & 0x1FFFFF);
  }
  const OrientedPoints& points_;
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

double MatchedFraction(const OrientedPoints& from, const PointGrid& to, double distance, double min_dot) {
  if (from.size() == 0) return 0;
  // At most 20,000 points, evenly strided: the fraction, not every point, is wanted.
  const std::size_t stride = std::max<std::size_t>(1, from.size() / 20000);
  std::size_t matched = 0, total = 0;
  for (std::size_t i = 0; i < from.size(); i += stride, ++total) matched += to.Match(&from.positions[3 * i], &from.tangents[3 * i], distance, min_dot);
  return double(matched) / double(total);
}

// A copy of `model` moved by `s`.
HairModel Transformed(HairModel model, const Similarity& s) {
  s.ApplyTo(model);
  return model;
}

// A drawing against a mask (both non-zero inside): IoU, the fraction of the drawing on the mask
// (precision) and of the mask drawn (recall).
struct Overlap {
  double iou = 0, precision = 0, recall = 0;
};
Overlap OverlapOf(const cv::Mat& drawn, const cv::Mat& mask) {
  const double both = cv::countNonZero((drawn > 0) & (mask > 0));
  return {MaskIoU(drawn, mask), both / std::max(1, cv::countNonZero(drawn)), both / std::max(1, cv::countNonZero(mask))};
}

}  // namespace

PrecisionRecall OrientedPointScore(const HairModel& estimate, const HairModel& truth, double distance, double angle) {
  const OrientedPoints e = SampleStrandsByArcLength(estimate, 0.002), t = SampleStrandsByArcLength(truth, 0.002);
  const double min_dot = std::cos(angle * std::numbers::pi / 180);
  const PointGrid eg(e, distance), tg(t, distance);
  PrecisionRecall r;
  r.distance_mm = distance * 1000, r.angle_deg = angle;
  r.precision = MatchedFraction(e, tg, distance, min_dot);
  r.recall = MatchedFraction(t, eg, distance, min_dot);
  r.f1 = r.precision + r.recall > 0 ? 2 * r.precision * r.recall / (r.precision + r.recall) : 0;
  return r;
}

HairAccuracy MeasureHair(const fs::path& scene, const fs::path& run, std::optional<std::uint64_t> true_style, const OrientationOptions& orientation,
                         const fs::path& overlay_dir) {
  HairAccuracy a;
  const CameraRig truth = ReadCamerasJson(scene / "cameras.json");
  const SceneFrames scene_frames(scene);
  const CameraRig estimate = scene_frames.RunCameras(run);  // Frames of a still end: the last rendered frame's truth.
  const json report = ReadJsonFile(run / "run.json");
  if (!report.contains("hair")) throw FormatError((run / "run.json").string() + ": no \"hair\" section (stage B did not run)");
  const json& hair = report.at("hair");
  if (hair.contains("error")) throw FormatError((run / "run.json").string() + ": stage B failed: " + hair.at("error").get<std::string>());
  std::map<int, std::size_t> truth_of_index;
  for (std::size_t i = 0; i < truth.frames.size(); ++i) truth_of_index[truth.frames[i].index] = i;
  for (const CameraFrame& f : estimate.frames) {
    if (!truth_of_index.count(f.index)) throw FormatError((run / "cameras.json").string() + ": frame " + std::to_string(f.index) + " is not in the scene");
  }

  // Hair masks, the run's and the truth's, read once for every measure below.
  std::vector<cv::Mat> run_masks, true_masks;
  std::vector<double> iou, accuracy;
  for (std::size_t c = 0; c < estimate.frames.size(); ++c) {
    run_masks.push_back(ReadImageFile(run / "hair_masks" / NumberedPngName("hair", long(c)), cv::IMREAD_GRAYSCALE) > 127);
    true_masks.push_back(ReadImageFile(scene / "truth" / NumberedPngName("hair", estimate.frames[c].index), cv::IMREAD_GRAYSCALE) > 127);
    const cv::Mat &e = run_masks.back(), &t = true_masks.back();
    iou.push_back(MaskIoU(e, t));
    accuracy.push_back(1 - double(cv::countNonZero(e != t)) / double(t.total()));
  }
  a.mask_iou = iou;
  a.mask_iou_mean = Mean(iou), a.mask_accuracy_mean = Mean(accuracy);
  a.mask_iou_min = iou.empty() ? 0 : *std::min_element(iou.begin(), iou.end());

  // Orientation on the strand frames.
  std::vector<double> errors, confident;
  std::size_t pixels = 0;
  for (const json& jc : hair.value("strand_frames", json::array())) {
    const std::size_t c = jc.get<std::size_t>();
    const int index = estimate.frames.at(c).index;
    const cv::Mat image = ReadImageFile(run / estimate.frames[c].file, cv::IMREAD_COLOR);
    const cv::Mat true_theta = ReadImageFile(scene / "truth" / NumberedPngName("orientation", index), cv::IMREAD_UNCHANGED);
    const cv::Mat& estimate_mask = run_masks.at(c);
    if (true_theta.type() != CV_16U || true_theta.size() != image.size()) throw FormatError(scene.string() + ": truth orientation " + std::to_string(index) + " is not uint16 of the frame's size");
    const OrientationMap map = ComputeOrientationMap(image, orientation);
    for (int y = 0; y < image.rows; ++y) {
      for (int x = 0; x < image.cols; ++x) {
        const std::uint16_t t = true_theta.at<std::uint16_t>(y, x);
        if (t == 0 || estimate_mask.at<std::uint8_t>(y, x) == 0) continue;
        const double true_angle = double(t - 1) / 65534.0 * std::numbers::pi;
        const double error = OrientationDifference(map.theta.at<float>(y, x), true_angle) * 180 / std::numbers::pi;
        errors.push_back(error);
        ++pixels;
        if (map.confidence.at<float>(y, x) >= 0.3f) confident.push_back(error);
      }
    }
  }
  a.orientation_mean_deg = Mean(errors), a.orientation_median_deg = Median(errors), a.orientation_confident_mean_deg = Mean(confident);
  a.orientation_confident_fraction = pixels ? double(confident.size()) / double(pixels) : 0;

  // Retrieval rank.
  if (true_style && fs::exists(run / "retrieval.json")) {
    const json retrieval = ReadJsonFile(run / "retrieval.json");
    int rank = 0;
    for (const json& s : retrieval.at("ranked")) {
      ++rank;
      if (s.at("style_id").get<std::uint64_t>() == *true_style) {
        a.true_style_rank = rank;
        break;
      }
    }
  }

  // Alignment of the estimated head frame to the truth's, by the camera centres.
  std::vector<std::array<double, 3>> from, to;
  for (const CameraFrame& f : estimate.frames) from.push_back(CameraCentre(f)), to.push_back(CameraCentre(truth.frames[truth_of_index.at(f.index)]));
  const Similarity align = FitSimilarity(from, to);
  const HairModel true_strands = ReadHairModel(scene / "truth" / "strands.hair");
  // The run's head (head.ply, in the run's frame) hides the hair behind it in the second Table 1;
  // so does what the person wears (the scene's truth/wear-*.ply: a hat hides the hair under it,
  // which the true masks leave out), moved into the run's frame.
  TriangleMesh wear;
  for (const fs::directory_entry& e : fs::directory_iterator(scene / "truth")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("wear-", 0) == 0 && e.path().extension() == ".ply") AppendMesh(wear, ReadTriangleMesh(e.path()));
  }
  a.wear_hidden = wear.num_faces() > 0;
  TriangleMesh wear_in_run = wear;
  align.Inverse().ApplyTo(wear_in_run);
  // The nearer of two depth maps (0: nothing there).
  const auto nearer = [](cv::Mat a, const cv::Mat& b) {
    for (int y = 0; y < a.rows; ++y) {
      for (int x = 0; x < a.cols; ++x) {
        const float d = b.at<float>(y, x);
        float& e = a.at<float>(y, x);
        if (d > 0 && (e <= 0 || d < e)) e = d;
      }
    }
    return a;
  };
  std::vector<cv::Mat> run_head_depth = fs::exists(run / "head.ply") ? HeadDepths(estimate, ReadTriangleMesh(run / "head.ply")) : std::vector<cv::Mat>();
  if (a.wear_hidden) {
    for (std::size_t c = 0; c < run_head_depth.size(); ++c) run_head_depth[c] = nearer(run_head_depth[c], RenderMeshDepth(estimate, c, wear_in_run));
  }
  // The truth's head in the run's frame and the true person masks, for where the lines go wrong.
  std::vector<cv::Mat> true_head_in_run_drawn, true_person;
  if (!run_head_depth.empty()) {
    TriangleMesh head_in_run = ReadTriangleMesh(scene / "truth" / "head.ply");
    align.Inverse().ApplyTo(head_in_run);
    for (std::size_t c = 0; c < estimate.frames.size(); ++c) {
      true_head_in_run_drawn.push_back(RenderMeshDepth(estimate, c, head_in_run) > 0);
      true_person.push_back(ReadImageFile(scene / "truth" / NumberedPngName("person", estimate.frames[c].index), cv::IMREAD_GRAYSCALE) > 127);
    }
  }
  std::vector<std::pair<std::string, fs::path>> step_files = {
      {"retrieved", "retrieved.hair"}, {"global", fs::path("steps") / "global.hair"}, {"corrected", fs::path("steps") / "corrected.hair"},
      {"deformed", fs::path("steps") / "deformed.hair"}, {"local", fs::path("steps") / "local.hair"}, {"regrown", fs::path("steps") / "regrown.hair"}};
  // The styles the deformation judged, where it wrote them (--orientation-of-every-style), by rank.
  std::vector<std::string> judged;
  if (fs::is_directory(run / "steps"))
    for (const fs::directory_entry& e : fs::directory_iterator(run / "steps"))
      if (e.path().filename().string().rfind("judged-", 0) == 0 && e.path().extension() == ".hair") judged.push_back(e.path().stem().string());
  std::sort(judged.begin(), judged.end());
  for (const std::string& j : judged) step_files.emplace_back(j, fs::path("steps") / (j + ".hair"));
  step_files.emplace_back("output", "hair.hair");
  for (const auto& [step, file] : step_files) {
    if (!fs::exists(run / file)) continue;
    const HairModel output = ReadHairModel(run / file);
    HairAccuracy::StepScore score;
    score.step = step;
    // Table 1: the output hair's lines against the true masks, with the estimated cameras.
    std::vector<double> table, precision, recall, behind, behind_precision, behind_recall, behind_run;
    std::vector<double> false_on_head, false_on_person, false_on_background;
    for (std::size_t c = 0; c < estimate.frames.size(); ++c) {
      const Overlap lines = OverlapOf(DrawStrandLines(output, estimate, c), true_masks[c]);
      table.push_back(lines.iou), precision.push_back(lines.precision), recall.push_back(lines.recall);
      if (!run_head_depth.empty()) {
        const cv::Mat in_front = DrawStrandLines(output, estimate, c, run_head_depth[c]);
        const Overlap shown = OverlapOf(in_front, true_masks[c]);
        behind.push_back(shown.iou), behind_precision.push_back(shown.precision), behind_recall.push_back(shown.recall);
        behind_run.push_back(MaskIoU(in_front, run_masks[c]));  // As part D's judge sees it.
        const cv::Mat wrong = (in_front > 0) & (true_masks[c] == 0);
        if (!overlay_dir.empty() && step == "output") {
          cv::Mat frame = ReadImageFile(scene / "frames" / NumberedPngName("frame", estimate.frames[c].index), cv::IMREAD_COLOR) * 0.4;
          frame.setTo(cv::Scalar(0, 255, 0), (in_front > 0) & true_masks[c]);
          frame.setTo(cv::Scalar(255, 0, 0), (in_front == 0) & true_masks[c]);
          frame.setTo(cv::Scalar(0, 0, 255), wrong & true_head_in_run_drawn[c]);
          frame.setTo(cv::Scalar(255, 0, 255), wrong & ~true_head_in_run_drawn[c]);
          fs::create_directories(overlay_dir);
          WritePngAtomically(frame, overlay_dir / NumberedPngName("overlay", long(c)));
        }
        const double wrong_pixels = cv::countNonZero(wrong);
        if (wrong_pixels > 0) {
          const cv::Mat on_head = wrong & true_head_in_run_drawn[c];
          const cv::Mat on_person = wrong & ~true_head_in_run_drawn[c] & true_person[c];
          false_on_head.push_back(cv::countNonZero(on_head) / wrong_pixels);
          false_on_person.push_back(cv::countNonZero(on_person) / wrong_pixels);
          false_on_background.push_back(1 - false_on_head.back() - false_on_person.back());
        }
      }
    }
    score.table1_precision = Mean(precision), score.table1_recall = Mean(recall);
    const double none = std::numeric_limits<double>::quiet_NaN();
    score.table1_behind_head_iou_mean = behind.empty() ? none : Mean(behind);
    score.table1_behind_head_precision = behind.empty() ? none : Mean(behind_precision);
    score.table1_behind_head_recall = behind.empty() ? none : Mean(behind_recall);
    score.run_masks_behind_head_iou = behind.empty() ? none : Mean(behind_run);
    score.behind_head_false_on_head = false_on_head.empty() ? none : Mean(false_on_head);
    score.behind_head_false_on_person = false_on_person.empty() ? none : Mean(false_on_person);
    score.behind_head_false_on_background = false_on_background.empty() ? none : Mean(false_on_background);
    score.table1_iou_mean = Mean(table);
    double variance = 0;
    for (double v : table) variance += (v - score.table1_iou_mean) * (v - score.table1_iou_mean);
    score.table1_iou_sd = table.empty() ? 0 : std::sqrt(variance / double(table.size()));
    const HairModel aligned = Transformed(output, align);
    for (const auto& [d, angle] : std::vector<std::pair<double, double>>{{0.002, 20}, {0.003, 30}, {0.004, 40}}) score.strands.push_back(OrientedPointScore(aligned, true_strands, d, angle));
    const std::size_t stride = std::max<std::size_t>(1, aligned.num_points() / 100000);
    std::size_t inside = 0, tested = 0;
    for (std::size_t v = 0; v < aligned.num_points(); v += stride, ++tested) {
      const double p[3] = {aligned.points[3 * v], aligned.points[3 * v + 1], aligned.points[3 * v + 2]};
      inside += HeadImplicitDistance(HeadShape(), p) < -0.002;
    }
    score.inside_head_fraction = tested ? double(inside) / double(tested) : 0;
    if (step == "output") a.table1_iou_mean = score.table1_iou_mean, a.table1_iou_sd = score.table1_iou_sd, a.strands = score.strands;
    a.steps.push_back(std::move(score));
  }
  // The measure's own ceiling: the true strands drawn as lines with the true cameras (what a
  // perfect reconstruction scores: lines leave gaps between strands and show the hair the head
  // hides), and moved into the run's frame, with the run's cameras (what the run's cameras allow).
  {
    const Similarity into_run = align.Inverse();
    HairModel true_in_run = true_strands;
    into_run.ApplyTo(true_in_run);
    const TriangleMesh true_head = ReadTriangleMesh(scene / "truth" / "head.ply");
    TriangleMesh true_head_in_run = true_head;
    into_run.ApplyTo(true_head_in_run);
    std::vector<double> with_true, with_run, behind_head, behind_head_run;
    for (std::size_t c = 0; c < estimate.frames.size(); ++c) {
      const cv::Mat& true_mask = true_masks[c];
      const std::size_t t = truth_of_index.at(estimate.frames[c].index);
      with_true.push_back(MaskIoU(DrawStrandLines(true_strands, truth, t), true_mask));
      with_run.push_back(MaskIoU(DrawStrandLines(true_in_run, estimate, c), true_mask));
      cv::Mat true_depth = RenderMeshDepth(truth, t, true_head), run_depth = RenderMeshDepth(estimate, c, true_head_in_run);
      if (a.wear_hidden) true_depth = nearer(true_depth, RenderMeshDepth(truth, t, wear)), run_depth = nearer(run_depth, RenderMeshDepth(estimate, c, wear_in_run));
      behind_head.push_back(MaskIoU(DrawStrandLines(true_strands, truth, t, true_depth), true_mask));
      behind_head_run.push_back(MaskIoU(DrawStrandLines(true_in_run, estimate, c, run_depth), true_mask));
    }
    a.truth_table1_iou_true_cameras = Mean(with_true), a.truth_table1_iou_run_cameras = Mean(with_run);
    a.truth_table1_behind_head_iou = Mean(behind_head), a.truth_table1_behind_head_iou_run_cameras = Mean(behind_head_run);
  }
  // The lift, with the truth's depth and cameras and with the run's.
  {
    HairModel true_lift, estimated_lift;
    std::vector<std::vector<std::array<double, 3>>> estimated_pieces;
    auto append = [](HairModel& model, const std::vector<std::vector<std::array<double, 3>>>& pieces, const Similarity* s) {
      for (const auto& piece : pieces) {
        for (const auto& p : piece) {
          const std::array<double, 3> q = s ? s->Apply(p) : p;
          model.points.insert(model.points.end(), {float(q[0]), float(q[1]), float(q[2])});
        }
        model.strand_offsets.push_back(std::uint32_t(model.num_points()));
      }
    };
    QueryStrandOptions query_options;
    for (const json& jc : hair.value("strand_frames", json::array())) {
      const std::size_t c = jc.get<std::size_t>();
      const int index = estimate.frames.at(c).index;
      const cv::Mat image = ReadImageFile(run / estimate.frames[c].file, cv::IMREAD_COLOR);
      cv::Mat probability;
      ReadImageFile(run / "hair_masks" / NumberedPngName("hair", long(c)), cv::IMREAD_GRAYSCALE).convertTo(probability, CV_32F, 1.0 / 255);
      const std::vector<Strand2d> traced = TraceStrands2d(ComputeOrientationMap(image, orientation), probability, Strand2dOptions());
      CameraRig one_true = truth;
      one_true.frames = {truth.frames[truth_of_index.at(index)]};
      const cv::Mat true_depth = DepthFromPng16(ReadImageFile(scene / "truth" / NumberedPngName("depth", index), cv::IMREAD_UNCHANGED));
      append(true_lift, LiftStrands(traced, true_depth, one_true, 0, query_options), nullptr);
      const cv::Mat run_depth = DepthFromPng16(ReadImageFile(run / "depth" / NumberedPngName("depth", long(c)), cv::IMREAD_UNCHANGED));
      auto pieces = LiftStrands(traced, run_depth, estimate, c, query_options);
      estimated_pieces.insert(estimated_pieces.end(), pieces.begin(), pieces.end());
    }
    append(estimated_lift, estimated_pieces, &align);
    const OrientedPoints t = SampleStrandsByArcLength(true_strands, 0.002);
    const PointGrid tg(t, 0.005);
    auto undirected = [&](const HairModel& m) {
      const OrientedPoints p = SampleStrandsByArcLength(m, 0.002);
      OrientedPoints r = p;
      for (float& v : r.tangents) v = -v;
      // A point counts when it matches either way.
      std::size_t matched = 0, total = 0;
      const std::size_t stride = std::max<std::size_t>(1, p.size() / 20000);
      for (std::size_t i = 0; i < p.size(); i += stride, ++total) {
        matched += tg.Match(&p.positions[3 * i], &p.tangents[3 * i], 0.005, std::cos(std::numbers::pi / 6)) ||
                   tg.Match(&r.positions[3 * i], &r.tangents[3 * i], 0.005, std::cos(std::numbers::pi / 6));
      }
      return total ? double(matched) / double(total) : 0.0;
    };
    a.lift_true_depth_precision = undirected(true_lift);
    a.lift_estimated_precision = undirected(estimated_lift);
    OrientStrands(estimated_pieces, query_options);
    HairModel oriented;
    append(oriented, estimated_pieces, &align);
    a.lift_estimated_directed_precision = MatchedFraction(SampleStrandsByArcLength(oriented, 0.002), tg, 0.005, std::cos(std::numbers::pi / 6));
  }
  const HairModel query = Transformed(ReadHairModel(run / "query_strands.ply"), align);
  a.query_in_true_frame = query;
  const OrientedPoints q = SampleStrandsByArcLength(query, 0.002), t = SampleStrandsByArcLength(true_strands, 0.002);
  const PointGrid tg(t, 0.005);
  a.query_precision = MatchedFraction(q, tg, 0.005, std::cos(std::numbers::pi / 6));
  OrientedPoints reversed = q;
  for (float& v : reversed.tangents) v = -v;
  const double backwards = MatchedFraction(reversed, tg, 0.005, std::cos(std::numbers::pi / 6));
  a.query_flipped_fraction = a.query_precision + backwards > 0 ? backwards / (a.query_precision + backwards) : 0;
  return a;
}

}  // namespace hair
