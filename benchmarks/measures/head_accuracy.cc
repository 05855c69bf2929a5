#include "benchmarks/measures/head_accuracy.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "benchmarks/measures/scene_frames.h"
#include "base/errors.h"
#include "base/json_file.h"
#include "formats/camera_geometry.h"
#include "formats/cameras.h"
#include "formats/image_files.h"
#include "formats/mesh.h"
#include "formats/strand_formats.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/a_head_shape/head_alignment.h"
#include "recon/c_face/head_texture.h"
#include "recon/d_hair_strands/surface_queries.h"
#include "synth/procedural_head.h"

namespace hair {

namespace fs = std::filesystem;

namespace {

// Distances of `mesh`'s vertices (moved by `align`) to the truth, split into the face (within
// 7 cm of the inner face landmarks' centroid, in front of the ears) and the head above the chin.
void Score(const TriangleMesh& mesh, const Similarity& align, const ClosestSurfacePoint& truth, const Vec3& face_centre, double chin_y, SurfaceDistance* face,
           SurfaceDistance* head) {
  std::vector<double> on_face, on_head;
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const Vec3 p = align.Apply(std::array<double, 3>{mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]});
    if (p[1] < chin_y - 0.01) continue;  // The neck: the generic head's ends where it was cut.
    const double d = truth.Closest(p).distance * 1000;
    on_head.push_back(d);
    if (Norm(Sub(p, face_centre)) < 0.07 && p[2] > face_centre[2] - 0.03) on_face.push_back(d);
  }
  auto summarise = [](std::vector<double>& d, SurfaceDistance* s) {
    s->points = d.size();
    if (d.empty()) return;
    double sum = 0;
    for (double x : d) sum += x;
    s->mean_mm = sum / double(d.size());
    std::sort(d.begin(), d.end());
    s->p95_mm = d[std::min(d.size() - 1, std::size_t(0.95 * double(d.size())))];
  };
  summarise(on_face, face);
  summarise(on_head, head);
}

}  // namespace

namespace {

// A run's per-camera maps from FOLDER/PREFIX-NNNNN.png (empty where a file is missing).
std::vector<cv::Mat> ReadCameraMaps(const fs::path& folder, const std::string& prefix, std::size_t count, bool depth) {
  std::vector<cv::Mat> maps(count);
  for (std::size_t c = 0; c < count; ++c) {
    const fs::path file = folder / NumberedPngName(prefix.c_str(), long(c));
    if (!fs::exists(file)) continue;
    const cv::Mat png = ReadImageFile(file, depth ? cv::IMREAD_UNCHANGED : cv::IMREAD_GRAYSCALE);
    if (depth) {
      maps[c] = DepthFromPng16(png);
    } else {
      png.convertTo(maps[c], CV_32F, 1.0 / 255);
    }
  }
  return maps;
}

// Person masks are per kept frame: camera c's frame file frames/frame-K.png has masks/mask-K.png.
std::vector<cv::Mat> ReadPersonMasks(const fs::path& run, const CameraRig& rig) {
  std::vector<cv::Mat> person(rig.frames.size());
  for (std::size_t c = 0; c < person.size(); ++c) {
    std::string name = fs::path(rig.frames[c].file).filename().string();
    if (name.rfind("frame-", 0) == 0) name.replace(0, 6, "mask-");
    if (fs::exists(run / "masks" / name)) person[c] = ReadImageFile(run / "masks" / name, cv::IMREAD_GRAYSCALE);
  }
  return person;
}

}  // namespace

HeadAccuracy MeasureHead(const fs::path& scene, const fs::path& run, const HeadFitOptions* refit, bool refit_skin) {
  const CameraRig truth = ReadCamerasJson(scene / "cameras.json");
  const SceneFrames scene_frames(scene);
  const CameraRig estimate = scene_frames.RunCameras(run);  // Frames of a still end: the last rendered frame's truth.
  std::map<int, std::size_t> truth_of_index;
  for (std::size_t i = 0; i < truth.frames.size(); ++i) truth_of_index[truth.frames[i].index] = i;
  std::vector<std::array<double, 3>> from, to;
  for (const CameraFrame& f : estimate.frames) {
    if (!truth_of_index.count(f.index)) throw FormatError((run / "cameras.json").string() + ": frame " + std::to_string(f.index) + " is not in the scene");
    from.push_back(CameraCentre(f));
    to.push_back(CameraCentre(truth.frames[truth_of_index.at(f.index)]));
  }
  const Similarity align = FitSimilarity(from, to);
  HeadAccuracy a;
  a.alignment_scale = align.scale;
  const TriangleMesh true_head = ReadTriangleMesh(scene / "truth" / "head.ply");
  const ClosestSurfacePoint truth_surface(true_head);
  const nlohmann::json landmarks = ReadJsonFile(scene / "truth" / "landmarks.json");
  Vec3 face_centre{0, 0, 0};
  int inner = 0;
  double chin_y = 1e9;
  for (const nlohmann::json& l : landmarks.at("landmarks")) {
    const int id = l.at("dlib_index").get<int>();
    const auto p = l.at("position").get<std::array<double, 3>>();
    if (id == 8) chin_y = p[1];
    if (id >= 17) face_centre = Add(face_centre, p), ++inner;
  }
  if (inner == 0 || chin_y > 1e8) throw FormatError((scene / "truth" / "landmarks.json").string() + ": expected the chin (8) and the inner face landmarks");
  face_centre = Scale(face_centre, 1.0 / inner);

  const TriangleMesh generic = BuildProceduralHead(ProceduralHeadOptions()).mesh;
  Score(generic, align, truth_surface, face_centre, chin_y, &a.generic_face, &a.generic_head);
  std::optional<HeadFit> fit;
  if (refit) {
    const nlohmann::json run_landmarks = ReadJsonFile(run / "landmarks.json");
    std::vector<int> ids;
    std::vector<std::array<double, 3>> points;
    for (const nlohmann::json& l : run_landmarks.at("triangulated"))
      ids.push_back(l.at("dlib_index").get<int>()), points.push_back(l.at("position").get<std::array<double, 3>>());
    std::vector<cv::Mat> depths, hair, person;
    TriangleMesh hull;
    SkinObservations skin;
    if (refit_skin) {
      const std::size_t n = estimate.frames.size();
      depths = ReadCameraMaps(run / "depth", "depth", n, true);
      hair = ReadCameraMaps(run / "hair_masks", "hair", n, false);
      person = ReadPersonMasks(run, estimate);
      skin.rig = &estimate;
      skin.depths = &depths;
      skin.hair = &hair;
      skin.person = &person;
      if (fs::exists(run / "hull.ply")) {
        hull = ReadTriangleMesh(run / "hull.ply");
        skin.hull = &hull;
      }
    }
    fit = FitHead(ids, points, *refit, refit_skin ? &skin : nullptr);
    a.skin_points = fit->skin_cloud.size();
    a.refit_shape = fit->shape;
    a.refit_scale = fit->pose.scale;
    double sum = 0, abs_sum = 0;
    for (const auto& p : fit->skin_cloud) {
      const Vec3 q = align.Apply(p);
      const ClosestSurfacePoint::Hit hit = truth_surface.Closest(q);
      const double d = Dot(Sub(q, hit.point), hit.face_normal) < 0 ? -hit.distance : hit.distance;
      sum += d, abs_sum += std::abs(d);
    }
    if (a.skin_points > 0) a.skin_truth_signed_mm = 1000 * sum / double(a.skin_points), a.skin_truth_abs_mm = 1000 * abs_sum / double(a.skin_points);
  }
  const TriangleMesh run_head = fit ? fit->mesh : ReadTriangleMesh(run / "head.ply");
  Score(run_head, align, truth_surface, face_centre, chin_y, &a.run_face, &a.run_head);

  // The output hair against the run's head: a vertex is inside when it lies behind the closest
  // face (the head is closed and its faces wind outwards).
  if (fs::exists(run / "hair.hair")) {
    const HairModel hair = ReadHairModel(run / "hair.hair");
    const ClosestSurfacePoint run_surface(run_head);
    std::size_t inside = 0, deep = 0;
    for (std::size_t v = 0; v < hair.num_points(); ++v) {
      const Vec3 p{hair.points[3 * v], hair.points[3 * v + 1], hair.points[3 * v + 2]};
      const ClosestSurfacePoint::Hit hit = run_surface.Closest(p);
      if (Dot(Sub(p, hit.point), hit.face_normal) < 0) {
        ++inside;
        deep += hit.distance >= 0.002;
      }
    }
    if (hair.num_points() > 0) a.hair_inside_fraction = double(inside) / double(hair.num_points()), a.hair_inside_2mm_fraction = double(deep) / double(hair.num_points());
  }

  // The head frame: the truth's head sits at the canonical pose, so `align` itself is the
  // estimate's error (its rotation, and where it takes the head centre); with the fit, the head
  // is at align o pose.
  const Vec3 centre{kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]};
  a.frame_rotation_deg = align.RotationDegrees();
  a.frame_position_mm = Norm(Sub(align.Apply(centre), centre)) * 1000;
  a.fitted_rotation_deg = a.frame_rotation_deg;
  a.fitted_position_mm = a.frame_position_mm;
  const nlohmann::json run_json = ReadJsonFile(run / "run.json");
  // The head frame the fitted head implies (ImpliedHeadFrame), from the refit or from the run's
  // landmarks.json.
  std::optional<Similarity> implied;
  if (fit) {
    implied = ImpliedHeadFrame(*fit);
  } else if (run_json.contains("hair") && run_json["hair"].contains("head_fit") && fs::exists(run / "landmarks.json")) {
    HeadFit from_file;
    const nlohmann::json run_landmarks = ReadJsonFile(run / "landmarks.json");
    for (const nlohmann::json& l : run_landmarks.at("fitted")) {
      Landmark landmark;
      landmark.dlib_index = l.at("dlib_index").get<int>();
      const auto p = l.at("position").get<std::array<double, 3>>();
      for (std::size_t k = 0; k < 3; ++k) landmark.position[k] = float(p[k]);
      from_file.landmarks.push_back(landmark);
    }
    implied = ImpliedHeadFrame(from_file);
  }
  if (implied) {
    a.fitted = true;
    a.fitted_rotation_deg = Compose(align, *implied).RotationDegrees();
    a.fitted_position_mm = Norm(Sub(align.Apply(implied->Apply(centre)), centre)) * 1000;
  }
  return a;
}

TextureAccuracy MeasureHeadTexture(const fs::path& run) {
  const CameraRig rig = ReadCamerasJson(run / "cameras.json");
  const TriangleMesh head = ReadTriangleMesh(run / "head.ply");
  const std::vector<std::uint8_t> colours = ReadHeadVertexColours(run / "head.ply", head.num_vertices());
  if (colours.empty()) throw FormatError((run / "head.ply").string() + ": expected part C's textured head (vertex colours); the run has the generic head");
  const nlohmann::json report = ReadJsonFile(run / "run.json");
  const nlohmann::json& hair_section = report.at("hair");
  const auto skin_linear = hair_section.at("head_texture").at("skin_linear_rgb").get<std::array<double, 3>>();
  const int frame_step = hair_section.at("parameters").at("face").at("texture").at("frame_step").get<int>();
  std::array<double, 3> flat{};
  for (int k = 0; k < 3; ++k) {
    const double c = std::clamp(skin_linear[std::size_t(k)], 0.0, 1.0);
    flat[std::size_t(k)] = 255 * (c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055);
  }
  // Vertex normals, area-weighted.
  std::vector<Vec3> normals(head.num_vertices(), Vec3{0, 0, 0});
  const auto vertex = [&](std::uint32_t v) { return Vec3{head.vertices[3 * v], head.vertices[3 * v + 1], head.vertices[3 * v + 2]}; };
  for (std::size_t f = 0; f < head.num_faces(); ++f) {
    const std::uint32_t* t = &head.faces[3 * f];
    const Vec3 n = Cross(Sub(vertex(t[1]), vertex(t[0])), Sub(vertex(t[2]), vertex(t[0])));
    for (int k = 0; k < 3; ++k) normals[t[k]] = Add(normals[t[k]], n);
  }
  const std::vector<cv::Mat> hair = ReadCameraMaps(run / "hair_masks", "hair", rig.frames.size(), false);
  const std::vector<cv::Mat> person = ReadPersonMasks(run, rig);
  TextureAccuracy a;
  double squared = 0, absolute = 0, flat_squared = 0, flat_absolute = 0;
  for (std::size_t c = 0; c < rig.frames.size(); ++c) {
    if (frame_step > 1 && c % std::size_t(frame_step) == 0) continue;  // The texture's own frames.
    if (frame_step <= 1) break;  // Every frame made the texture: nothing is held out.
    const cv::Mat frame = ReadImageFile(run / rig.frames[c].file, cv::IMREAD_COLOR);
    const cv::Mat depth = RenderMeshDepth(rig, c, head);
    if (frame.size() != depth.size()) throw FormatError((run / rig.frames[c].file).string() + ": not the size cameras.json gives");
    const Vec3 centre = CameraCentre(rig.frames[c]);
    std::size_t seen = 0;
    for (std::size_t v = 0; v < head.num_vertices(); ++v) {
      const Vec3 p = vertex(std::uint32_t(v));
      const auto uvz = rig.Project(c, p);
      const int x = int(std::lround(uvz[0])), y = int(std::lround(uvz[1]));
      if (uvz[2] <= 0 || x < 0 || y < 0 || x >= frame.cols || y >= frame.rows) continue;
      const float d = depth.at<float>(y, x);
      if (!(d > 0) || uvz[2] > d + 0.003) continue;
      const Vec3 view = Sub(centre, p);
      const double nl = Norm(normals[v]), vl = Norm(view);
      if (nl == 0 || Dot(normals[v], view) < 0.5 * nl * vl) continue;
      if (!person[c].empty() && person[c].at<std::uint8_t>(y, x) == 0) continue;
      if (!hair[c].empty() && hair[c].at<float>(y, x) > 0.3f) continue;
      const cv::Vec3b bgr = frame.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) {
        const double observed = bgr[2 - k];
        const double e = double(colours[3 * v + std::size_t(k)]) - observed, f = flat[std::size_t(k)] - observed;
        squared += e * e, absolute += std::abs(e), flat_squared += f * f, flat_absolute += std::abs(f);
      }
      ++seen;
    }
    a.samples += seen;
    a.frames += seen > 0;
  }
  if (a.samples == 0) return a;
  const double n = 3.0 * double(a.samples);
  a.mean_abs_error = absolute / n, a.flat_mean_abs_error = flat_absolute / n;
  a.psnr_db = 10 * std::log10(255.0 * 255.0 / std::max(1e-9, squared / n));
  a.flat_psnr_db = 10 * std::log10(255.0 * 255.0 / std::max(1e-9, flat_squared / n));
  return a;
}

}  // namespace hair
