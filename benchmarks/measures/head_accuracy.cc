#include "benchmarks/measures/head_accuracy.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "base/json_file.h"
#include "formats/camera_geometry.h"
#include "formats/cameras.h"
#include "formats/mesh.h"
#include "formats/strand_formats.h"
#include "recon/a_head_shape/head_alignment.h"
#include "recon/d_hair_strands/surface_queries.h"
#include "synth/procedural_head.h"

namespace hair {

namespace fs = std::filesystem;

namespace {

double RotationAngleDeg(const std::array<double, 9>& r) {
  const double c = std::clamp((r[0] + r[4] + r[8] - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / std::numbers::pi;
}

std::array<double, 9> Multiply(const std::array<double, 9>& a, const std::array<double, 9>& b) {
  std::array<double, 9> m{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) m[std::size_t(3 * r + c)] += a[std::size_t(3 * r + k)] * b[std::size_t(3 * k + c)];
  return m;
}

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

HeadAccuracy MeasureHead(const fs::path& scene, const fs::path& run, const HeadFitOptions* refit) {
  const CameraRig truth = ReadCamerasJson(scene / "cameras.json");
  const CameraRig estimate = ReadCamerasJson(run / "cameras.json");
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
    fit = FitHead(ids, points, *refit);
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
  a.frame_rotation_deg = RotationAngleDeg(align.rotation);
  a.frame_position_mm = Norm(Sub(align.Apply(centre), centre)) * 1000;
  a.fitted_rotation_deg = a.frame_rotation_deg;
  a.fitted_position_mm = a.frame_position_mm;
  const nlohmann::json run_json = ReadJsonFile(run / "run.json");
  if (fit) {
    a.fitted = true;
    a.fitted_rotation_deg = RotationAngleDeg(Multiply(align.rotation, fit->pose.rotation));
    a.fitted_position_mm = Norm(Sub(align.Apply(fit->pose.Apply(centre)), centre)) * 1000;
  } else if (run_json.contains("hair") && run_json["hair"].contains("head_fit") && fs::exists(run / "landmarks.json")) {
    a.fitted = true;
    // The fit's pose from its landmarks: the similarity from the generic head's to the fitted head's.
    const std::vector<Landmark> generic_landmarks = ProceduralHeadLandmarks(HeadShape());
    std::map<int, std::array<double, 3>> fitted;
    const nlohmann::json run_landmarks = ReadJsonFile(run / "landmarks.json");
    for (const nlohmann::json& l : run_landmarks.at("fitted")) fitted[l.at("dlib_index").get<int>()] = l.at("position").get<std::array<double, 3>>();
    std::vector<std::array<double, 3>> g, f;
    for (const Landmark& l : generic_landmarks)
      if (fitted.count(l.dlib_index)) g.push_back({l.position[0], l.position[1], l.position[2]}), f.push_back(fitted[l.dlib_index]);
    const Similarity pose = FitSimilarity(g, f);
    a.fitted_rotation_deg = RotationAngleDeg(Multiply(align.rotation, pose.rotation));
    a.fitted_position_mm = Norm(Sub(align.Apply(pose.Apply(centre)), centre)) * 1000;
  }
  return a;
}

}  // namespace hair
