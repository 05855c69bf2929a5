#include "recon/hair_stage.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>

#include "formats/errors.h"
#include "formats/file_io.h"
#include "formats/oriented_points.h"
#include "formats/strand_formats.h"
#include "recon/image_files.h"
#include "recon/json_file.h"
#include "indexer/stored_kdtree.h"
#include "retrieval/hair_index.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

void HairStageOptions::Check() const {
  segmentation.Check();
  orientation.Check();
  strands_2d.Check();
  query.Check();
  retrieval.Check();
  if (direction_votes < 0 || direction_votes > 100) throw ValueError("hair: the direction votes must be in [0, 100] styles");
  if (direction_vote_rounds < 0 || direction_vote_rounds > 20) throw ValueError("hair: the direction vote rounds must be in [0, 20]");
  if (!(min_hair_area >= 0 && min_hair_area < 1)) throw ValueError("hair: the least hair area must be in [0, 1) of the mean");
  if (!(strand_frame_step >= 1 && strand_frame_step <= 180)) throw ValueError("hair: the strand frame step must be in [1, 180] degrees");
  if (!(visibility_tolerance > 0 && visibility_tolerance < 0.2)) throw ValueError("hair: the visibility tolerance must be in (0, 0.2) metres");
}

namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The generic head's parts that seed the hair cut in a frame without a detected face.
constexpr std::array<double, 3> kCraniumCentre{0.0, 1.745, -0.01};
constexpr double kCraniumRadius = 0.095;  // Metres: the procedural head's half width above the ears.

HairCues CuesFor(const FrontEndResult& front, std::size_t camera, const std::optional<SkinColour>& skin) {
  const CameraRig& rig = front.alignment.cameras;
  const std::size_t frame = front.camera_frame[camera];
  HairCues cues;
  cues.person = front.masks[frame];
  cues.skin = skin;
  const double azimuth = std::abs(front.alignment.azimuths[camera]) * 180 / std::numbers::pi;
  const std::array<double, 3> centre = rig.Project(camera, kCraniumCentre);
  if (centre[2] > 0) {
    cues.head_centre = cv::Point2f(float(centre[0]), float(centre[1]));
    cues.head_radius = rig.IntrinsicsOf(rig.frames[camera]).fx * kCraniumRadius / centre[2];
  }
  if (front.faces[frame]) {
    cues.face.assign(front.faces[frame]->landmarks.begin(), front.faces[frame]->landmarks.end());
  }
  // Without a detected face only the head's position is used: the generic head's landmarks,
  // projected with a head frame a few degrees off, put the skin model on hair.
  cues.back_view = azimuth > 110;
  return cues;
}

// X_h: the hull's vertices whose mean hair probability over the frames that see them is above 0.5.
TriangleMesh HairHull(const FrontEndResult& front, const HairStageResult& r, double tolerance) {
  const TriangleMesh& hull = front.hull.mesh;
  const CameraRig& rig = front.alignment.cameras;
  const std::size_t n = hull.num_vertices();
  std::vector<int> hair(n, 0);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t v) {
    double sum = 0;
    int seen = 0;
    for (std::size_t c = 0; c < rig.frames.size(); ++c) {
      if (!r.used[c]) continue;
      const auto p = rig.Project(c, {hull.vertices[3 * v], hull.vertices[3 * v + 1], hull.vertices[3 * v + 2]});
      const int x = int(std::lround(p[0])), y = int(std::lround(p[1]));
      const cv::Mat& depth = front.depths[c];
      if (p[2] <= 0 || x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) continue;
      const float d = depth.at<float>(y, x);
      if (d <= 0 || p[2] > d + tolerance) continue;
      sum += r.hair[c].at<float>(y, x);
      ++seen;
    }
    hair[v] = seen > 0 && sum / seen > 0.5;
  });
  TriangleMesh out;
  std::vector<std::int64_t> remap(n, -1);
  for (std::size_t f = 0; f < hull.num_faces(); ++f) {
    const std::uint32_t* t = &hull.faces[3 * f];
    if (!hair[t[0]] || !hair[t[1]] || !hair[t[2]]) continue;
    for (int k = 0; k < 3; ++k) {
      if (remap[t[k]] < 0) {
        remap[t[k]] = std::int64_t(out.num_vertices());
        out.vertices.insert(out.vertices.end(), {hull.vertices[3 * t[k]], hull.vertices[3 * t[k] + 1], hull.vertices[3 * t[k] + 2]});
      }
      out.faces.push_back(std::uint32_t(remap[t[k]]));
    }
  }
  return out;
}

}  // namespace

HairStageResult RunHairStage(const FrontEndResult& front, const fs::path& output, const fs::path& index_path, const HairStageOptions& options,
                             const FrontEndCallbacks& callbacks) {
  options.Check();
  HairStageResult r;
  const CameraRig& rig = front.alignment.cameras;
  const std::size_t cameras = rig.frames.size();
  for (const char* name : {"hair_hull.ply", "query_strands.ply", "retrieval.json", "hair.hair", "hair.data", "hair.usda", "hair.ply"}) fs::remove(output / name);
  json report{{"parameters",
               {{"min_hair_area", options.min_hair_area}, {"strand_frame_step_degrees", options.strand_frame_step},
                {"segmentation", {{"work_width", options.segmentation.work_width}, {"network", options.segmentation.network}}},
                {"orientation", {{"filters", options.orientation.orientations}, {"sigma", options.orientation.sigma}, {"wavelength", options.orientation.wavelength}}},
                {"query", {{"target_strands", options.query.target_strands}, {"peak_distance", options.query.peak_distance}}},
                {"retrieval", {{"top_k", options.retrieval.top_k}, {"exact_candidates", options.retrieval.exact_candidates}}}}}};
  auto begin = [&](const std::string& name) {
    if (callbacks.stage) callbacks.stage(name);
    return std::chrono::steady_clock::now();
  };
  auto finish = [&](const std::string& name, std::chrono::steady_clock::time_point start) { r.stages.push_back({name, SecondsSince(start), false}); };
  auto write_report = [&] {
    json stages = json::array();
    for (const StageRecord& s : r.stages) stages.push_back({{"name", s.name}, {"seconds", s.seconds}});
    report["stages"] = stages;
    report["warnings"] = r.warnings;
    json run = json::object();
    try {
      run = ReadJsonFile(output / "run.json");
    } catch (const std::exception&) {
      // No stage A report (it failed or was removed): the hair report stands alone.
    }
    run["hair"] = report;
    WriteFileAtomically(output / "run.json", run.dump(1));
  };
  try {
    if (front.depths.size() != cameras) throw ValueError("hair: stage B needs stage A's depth maps (run without --no-depth)");

    // 1. Hair probabilities.
    auto clock = begin("hair masks");
    r.hair.resize(cameras);
    // The video's skin colour, from its surest face, for the frames without one.
    std::optional<SkinColour> skin;
    double surest = -1e9;
    for (std::size_t k = 0; k < front.faces.size(); ++k) {
      if (front.faces[k] && front.faces[k]->score > surest) {
        surest = front.faces[k]->score;
        skin = FaceSkinColour(std::vector<cv::Point2f>(front.faces[k]->landmarks.begin(), front.faces[k]->landmarks.end()), 1.0, front.images[k]);
      }
    }
    std::atomic<std::size_t> done{0};
    tbb::parallel_for(std::size_t(0), cameras, [&](std::size_t c) {
      r.hair[c] = SegmentHair(front.images[front.camera_frame[c]], CuesFor(front, c, skin), options.segmentation);
      if (callbacks.progress) callbacks.progress(++done, cameras);
    });
    fs::remove_all(output / "hair_masks");
    fs::create_directories(output / "hair_masks");
    std::vector<double> areas(cameras);
    for (std::size_t c = 0; c < cameras; ++c) {
      cv::Mat png;
      r.hair[c].convertTo(png, CV_8U, 255);
      WritePngAtomically(png, output / "hair_masks" / NumberedPngName("hair", long(c)));
      areas[c] = cv::countNonZero(r.hair[c] > 0.5f);
    }
    const double mean_area = std::accumulate(areas.begin(), areas.end(), 0.0) / double(std::max<std::size_t>(1, cameras));
    if (mean_area <= 0) throw ValueError("hair: no hair found in any frame");
    r.used.resize(cameras);
    for (std::size_t c = 0; c < cameras; ++c) r.used[c] = areas[c] >= options.min_hair_area * mean_area;
    const std::size_t dropped = std::size_t(std::count(r.used.begin(), r.used.end(), 0));
    report["frames_dropped"] = dropped;
    report["mean_hair_pixels"] = mean_area;
    finish("hair masks", clock);

    // 2. X_h.
    clock = begin("hair hull");
    r.hair_hull = HairHull(front, r, options.visibility_tolerance);
    // Cut off below when, in most frames, X_h reaches the bottom edge of the image.
    std::size_t at_bottom = 0, frames_used = 0;
    for (std::size_t c = 0; c < cameras; ++c) {
      if (!r.used[c]) continue;
      ++frames_used;
      const CameraIntrinsics& in = rig.IntrinsicsOf(rig.frames[c]);
      for (std::size_t v = 0; v < r.hair_hull.num_vertices(); v += 7) {
        const auto p = rig.Project(c, {r.hair_hull.vertices[3 * v], r.hair_hull.vertices[3 * v + 1], r.hair_hull.vertices[3 * v + 2]});
        if (p[2] > 0 && p[1] > 0.97 * in.height) {
          ++at_bottom;
          break;
        }
      }
    }
    r.hull_cut_below = 2 * at_bottom > frames_used;
    report["hair_hull"] = {{"vertices", r.hair_hull.num_vertices()}, {"faces", r.hair_hull.num_faces()}, {"area_m2", SurfaceArea(r.hair_hull)},
                           {"cut_below", r.hull_cut_below}};
    if (r.hair_hull.num_faces() == 0) r.warnings.push_back("no hull face is hair in most views that see it; X_h is empty and retrieval prunes by the strands");
    finish("hair hull", clock);

    // 3. 2D strands: one frame every pi/8 over the covered azimuths.
    clock = begin("strands 2d");
    const double step = options.strand_frame_step * std::numbers::pi / 180;
    for (double target = front.alignment.azimuth_min; target <= front.alignment.azimuth_max + 1e-9; target += step) {
      std::size_t best = cameras;
      for (std::size_t c = 0; c < cameras; ++c) {
        if (r.used[c] && (best == cameras || std::abs(front.alignment.azimuths[c] - target) < std::abs(front.alignment.azimuths[best] - target))) best = c;
      }
      if (best < cameras && std::find(r.strand_cameras.begin(), r.strand_cameras.end(), best) == r.strand_cameras.end()) r.strand_cameras.push_back(best);
    }
    fs::remove_all(output / "strands_2d");
    fs::create_directories(output / "strands_2d");
    std::vector<std::vector<Strand2d>> traced(r.strand_cameras.size());
    tbb::parallel_for(std::size_t(0), r.strand_cameras.size(), [&](std::size_t i) {
      const std::size_t c = r.strand_cameras[i];
      const cv::Mat& image = front.images[front.camera_frame[c]];
      const OrientationMap map = ComputeOrientationMap(image, options.orientation);
      traced[i] = TraceStrands2d(map, r.hair[c], options.strands_2d);
      WritePngAtomically(OrientationPicture(map, r.hair[c] > 0.5f), output / "strands_2d" / NumberedPngName("orientation", long(c)));
      WritePngAtomically(StrandsPicture(image, traced[i]), output / "strands_2d" / NumberedPngName("strands", long(c)));
    });
    for (const auto& t : traced) r.strands_2d.push_back(t.size());
    finish("strands 2d", clock);

    // 4. 3D query strands.
    clock = begin("strands 3d");
    std::vector<std::vector<std::array<double, 3>>> lifted;
    for (std::size_t i = 0; i < traced.size(); ++i) {
      auto pieces = LiftStrands(traced[i], front.depths[r.strand_cameras[i]], rig, r.strand_cameras[i], options.query);
      lifted.insert(lifted.end(), std::make_move_iterator(pieces.begin()), std::make_move_iterator(pieces.end()));
    }
    const std::size_t lifted_count = lifted.size();
    r.flipped = OrientStrands(lifted, options.query);
    r.query = MergeStrands(std::move(lifted), options.query);
    if (r.query.num_strands() == 0) throw ValueError("hair: no 3D strand could be lifted (no hair with depth in the strand frames)");
    report["strand_frames"] = r.strand_cameras;
    report["strands_2d"] = r.strands_2d;
    report["strands_lifted"] = lifted_count;
    report["strands_flipped"] = r.flipped;
    report["query_strands"] = r.query.num_strands();
    finish("strands 3d", clock);

    // 5. Retrieval.
    if (!index_path.empty()) {
      clock = begin("retrieval");
      const HairIndex index(index_path);
      RetrievalQuery query;
      query.strands = SampleStrandsByArcLength(r.query, index.sample_spacing());
      if (r.hair_hull.num_faces() > 0) query.hull = r.hair_hull;
      query.hull_cut_below = r.hull_cut_below;
      // X_h is as large as the head frame's scale says, and that scale is a few percent off (up to
      // 15% on short videos: COLMAP's focal length). The paper's bounds prune to speed the ranking
      // up, not to cut the answer short: while they leave fewer than K styles, they are widened by
      // 10% a step (up to 4 steps, about 1.46 times), and past that the query strands' own width
      // prunes instead. The widening is decided by the pruning alone (cheap), and the ranking runs
      // once.
      RetrievalOptions retrieval_options = options.retrieval;
      const std::size_t enough = std::min(std::size_t(std::max(1, options.retrieval.top_k)), index.size());
      double widened = 1;
      std::size_t kept = PruneByShape(index, query, retrieval_options).size();
      for (int step = 0; step < 4 && query.hull && kept < enough; ++step) {
        widened *= 1.1;
        retrieval_options.range_min = options.retrieval.range_min / widened;
        retrieval_options.range_max = options.retrieval.range_max * widened;
        retrieval_options.area_min = options.retrieval.area_min / widened;
        retrieval_options.area_max = options.retrieval.area_max * widened;
        kept = PruneByShape(index, query, retrieval_options).size();
      }
      if (query.hull && kept < enough) {
        r.warnings.push_back("only " + std::to_string(kept) + " styles' rough meshes are within the widened pruning bounds of X_h; pruned by the query strands instead");
        query.hull.reset();
        retrieval_options = options.retrieval;
        widened = 1;
      } else if (widened > 1) {
        r.warnings.push_back("X_h's pruning bounds were widened " + std::to_string(int(std::lround(100 * (widened - 1)))) + "% to keep " + std::to_string(kept) + " styles");
      }
      r.retrieval = Retrieve(index, query, retrieval_options, callbacks.progress);
      if (r.retrieval->ranked.empty()) throw ValueError("hair: no style of " + index_path.string() + " passed the shape pruning");
      // Directions, second opinion: the best few styles vote, point by point, whether each query
      // strand runs the way their nearest strands do (the crown-and-gravity estimate fails where
      // a style is combed against it, as short hair combed back over the crown); a strand that
      // most votes contradict is flipped and the query ranked again.
      std::size_t flipped_by_votes = 0;
      for (int round = 0; round < options.direction_vote_rounds && options.direction_votes > 0; ++round) {
        const std::size_t voters = std::min<std::size_t>(std::size_t(options.direction_votes), r.retrieval->ranked.size());
        std::vector<StoredKdTree> trees;
        std::vector<std::array<float, 3>> shifts;
        for (std::size_t v = 0; v < voters; ++v) {
          trees.emplace_back(index.ReadSamples(r.retrieval->ranked[v].index));
          shifts.push_back(r.retrieval->ranked[v].shift);
        }
        std::size_t flipped = 0;
        for (std::size_t s = 0; s < r.query.num_strands(); ++s) {
          double vote = 0;
          const std::uint32_t first = r.query.strand_offsets[s], last = r.query.strand_offsets[s + 1];
          for (std::uint32_t p = first; p + 1 < last; ++p) {
            const float* a = &r.query.points[3 * p];
            const float* b = &r.query.points[3 * (p + 1)];
            const float t[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            for (std::size_t v = 0; v < voters; ++v) {
              const float at[3] = {a[0] + shifts[v][0], a[1] + shifts[v][1], a[2] + shifts[v][2]};
              const auto nearest = trees[v].Nearest(at);
              if (nearest.index == OrientedPointKdTree::Neighbour::kNone || nearest.squared_distance > 0.01f * 0.01f) continue;
              const float* u = &trees[v].points().tangents[3 * std::size_t(nearest.index)];
              vote += (t[0] * u[0] + t[1] * u[1] + t[2] * u[2]) > 0 ? 1 : -1;
            }
          }
          if (vote < 0) {
            // Reverse the strand's vertices in place.
            for (std::uint32_t i = first, j = last - 1; i < j; ++i, --j)
              for (int k = 0; k < 3; ++k) std::swap(r.query.points[3 * i + std::size_t(k)], r.query.points[3 * j + std::size_t(k)]);
            ++flipped;
          }
        }
        flipped_by_votes += flipped;
        if (flipped == 0) break;
        query.strands = SampleStrandsByArcLength(r.query, index.sample_spacing());
        r.retrieval = Retrieve(index, query, retrieval_options, callbacks.progress);
        if (r.retrieval->ranked.empty()) throw ValueError("hair: no style of " + index_path.string() + " passed the shape pruning");
      }
      report["strands_flipped_by_votes"] = flipped_by_votes;
      const fs::path database = options.database.empty() ? fs::path(index.database()) : fs::path(options.database);
      const StyleRecord& style = index.style(r.retrieval->ranked[0].index);
      // The styles live in the generic head's frame, which stage A's head frame is aligned to.
      r.best = ReadHairModel(database / style.source_path);
      // The query was moved onto the style by `shift`: the style goes the other way into the head frame.
      const std::array<float, 3> shift = r.retrieval->ranked[0].shift;
      for (std::size_t p = 0; p < r.best.num_points(); ++p)
        for (std::size_t k = 0; k < 3; ++k) r.best.points[3 * p + k] -= shift[k];
      json ranked = json::array();
      for (const RankedStyle& s : r.retrieval->ranked) {
        ranked.push_back({{"index", s.index}, {"style_id", s.style_id}, {"source", s.source_path}, {"distance_m", s.distance}, {"mean_distance_m", s.mean_distance}, {"shift_m", s.shift}});
      }
      const json retrieval{{"index", index_path.string()}, {"styles", r.retrieval->styles}, {"candidates", r.retrieval->candidates}, {"exact", r.retrieval->exact},
                           {"query_points", r.retrieval->query_points}, {"pruned_by", query.hull ? "X_h" : "query strands"}, {"pruning_widened", widened},
                           {"ranked", ranked}};  // Its timing is in run.json: this file depends on the inputs only.
      WriteFileAtomically(output / "retrieval.json", retrieval.dump(1));
      report["retrieval"] = {{"styles", r.retrieval->styles}, {"candidates", r.retrieval->candidates}, {"best_style_id", style.style_id},
                             {"best_source", style.source_path}, {"best_mean_distance_m", r.retrieval->ranked[0].mean_distance},
                             {"seconds", r.retrieval->seconds_total}};
      finish("retrieval", clock);
    }

    // 6. Results, last.
    WriteTriangleMesh(r.hair_hull, output / "hair_hull.ply");
    WriteHairModel(r.query, output / "query_strands.ply", StrandFormat::kPly);
    if (!r.best.points.empty()) {
      WriteHairModel(r.best, output / "hair.hair", StrandFormat::kCemYukselHair);
      WriteHairModel(r.best, output / "hair.data", StrandFormat::kUscData);
      WriteHairModel(r.best, output / "hair.usda", StrandFormat::kUsda);
      WriteHairModel(r.best, output / "hair.ply", StrandFormat::kPly);
    }
    double total = 0;
    for (const StageRecord& s : r.stages) total += s.seconds;
    report["seconds"] = total;
    write_report();
  } catch (const std::exception& e) {
    report["error"] = e.what();
    write_report();
    throw;
  }
  return r;
}

}  // namespace hair
