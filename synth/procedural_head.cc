// OpenVDB is heavy to compile: it is included in this file only.
#include "synth/procedural_head.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "base/errors.h"
#include "base/file_io.h"
#include "formats/example_model.h"

namespace hair {
namespace {

// Approximate signed distance to an axis-aligned ellipsoid (Quilez's bound; exact on the surface).
double Ellipsoid(const double p[3], const double c[3], const double r[3]) {
  const double q[3] = {(p[0] - c[0]) / r[0], (p[1] - c[1]) / r[1], (p[2] - c[2]) / r[2]};
  const double k0 = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  const double w[3] = {q[0] / r[0], q[1] / r[1], q[2] / r[2]};
  const double k1 = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  if (k1 < 1e-12) return -std::min({r[0], r[1], r[2]});
  return k0 * (k0 - 1.0) / k1;
}

// Polynomial smooth minimum: a union with a fillet of size k (metres).
double SmoothUnion(double a, double b, double k) {
  const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
  return b + (a - b) * h - k * h * (1.0 - h);
}

// Point p mapped into the default head's frame (undoing the global width/height/depth factors).
void ToDefaultFrame(const HeadShape& shape, const double p[3], double q[3]) {
  q[0] = kHeadCentre[0] + (p[0] - kHeadCentre[0]) / shape.width;
  q[1] = kHeadCentre[1] + (p[1] - kHeadCentre[1]) / shape.height;
  q[2] = kHeadCentre[2] + (p[2] - kHeadCentre[2]) / shape.depth;
}

void FromDefaultFrame(const HeadShape& shape, const double q[3], double p[3]) {
  p[0] = kHeadCentre[0] + (q[0] - kHeadCentre[0]) * shape.width;
  p[1] = kHeadCentre[1] + (q[1] - kHeadCentre[1]) * shape.height;
  p[2] = kHeadCentre[2] + (q[2] - kHeadCentre[2]) * shape.depth;
}

// Default-frame positions of the 68 dlib landmarks on the front of the face (x, y); z comes from
// projecting onto the surface. Proportions of an average adult face (interocular 63 mm).
struct LandmarkTemplate {
  double x, y;
};

std::vector<LandmarkTemplate> InnerFaceTemplate() {
  std::vector<LandmarkTemplate> t(68);
  // 17-21 right eyebrow (subject's right is -x), 22-26 left eyebrow.
  const double brow_x[5] = {-0.058, -0.047, -0.035, -0.023, -0.012};
  const double brow_y[5] = {1.742, 1.749, 1.752, 1.751, 1.747};
  for (int i = 0; i < 5; ++i) {
    t[17 + i] = {brow_x[i], brow_y[i]};
    t[26 - i] = {-brow_x[i], brow_y[i]};
  }
  // 27-30 nose bridge down to the tip; 31-35 nostrils.
  for (int i = 0; i < 4; ++i) t[27 + i] = {0.0, 1.733 - 0.0125 * i};
  const double nostril_x[5] = {-0.017, -0.009, 0.0, 0.009, 0.017};
  const double nostril_y[5] = {1.683, 1.680, 1.678, 1.680, 1.683};
  for (int i = 0; i < 5; ++i) t[31 + i] = {nostril_x[i], nostril_y[i]};
  // 36-41 right eye (outer corner, top, top, inner corner, bottom, bottom), 42-47 left eye.
  const LandmarkTemplate right_eye[6] = {{-0.046, 1.725}, {-0.038, 1.730}, {-0.027, 1.730},
                                         {-0.018, 1.724}, {-0.027, 1.720}, {-0.038, 1.720}};
  for (int i = 0; i < 6; ++i) t[36 + i] = right_eye[i];
  const int left_of[6] = {45, 44, 43, 42, 47, 46};  // Mirror of 36..41.
  for (int i = 0; i < 6; ++i) t[left_of[i]] = {-right_eye[i].x, right_eye[i].y};
  // 48-59 outer lip from the right corner over the upper lip and back under the lower lip.
  const LandmarkTemplate outer_lip[12] = {{-0.025, 1.645}, {-0.017, 1.652}, {-0.007, 1.655}, {0.0, 1.654},
                                          {0.007, 1.655},  {0.017, 1.652},  {0.025, 1.645}, {0.016, 1.637},
                                          {0.007, 1.634},  {0.0, 1.633},    {-0.007, 1.634}, {-0.016, 1.637}};
  for (int i = 0; i < 12; ++i) t[48 + i] = outer_lip[i];
  // 60-67 inner lip.
  const LandmarkTemplate inner_lip[8] = {{-0.020, 1.645}, {-0.008, 1.648}, {0.0, 1.648}, {0.008, 1.648},
                                         {0.020, 1.645},  {0.008, 1.642},  {0.0, 1.642}, {-0.008, 1.642}};
  for (int i = 0; i < 8; ++i) t[60 + i] = inner_lip[i];
  return t;
}

// Sphere-traces the implicit surface from `origin` along unit `direction`; returns false on a miss.
bool TraceSurface(const HeadShape& shape, const double origin[3], const double direction[3], double hit[3]) {
  double t = 0;
  for (int i = 0; i < 400 && t < 1.0; ++i) {
    const double p[3] = {origin[0] + t * direction[0], origin[1] + t * direction[1], origin[2] + t * direction[2]};
    const double d = HeadImplicitDistance(shape, p);
    if (std::abs(d) < 1e-6) {
      std::copy(p, p + 3, hit);
      return true;
    }
    t += std::max(d * 0.8, 1e-6);
  }
  return false;
}

std::vector<Landmark> PlaceLandmarks(const HeadShape& shape) {
  const std::vector<LandmarkTemplate> inner = InnerFaceTemplate();
  std::vector<Landmark> landmarks;
  for (int index = 0; index < 68; ++index) {
    if (index == 60 || index == 64) continue;  // Inner mouth corners: not in the paper's 66.
    double origin[3], direction[3];
    if (index < 17) {
      // Contour from the right ear (0) round the chin (8) to the left ear (16): rays outward from
      // the middle of the face, tilted forward towards the chin.
      const double phi = (-90.0 + index * 180.0 / 16.0) * std::numbers::pi / 180.0;
      const double q_origin[3] = {0.0, 1.700, 0.045};
      FromDefaultFrame(shape, q_origin, origin);
      double d[3] = {std::sin(phi) * shape.width, -std::cos(phi) * shape.height, 0.35 * std::cos(phi) * shape.depth};
      const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (int k = 0; k < 3; ++k) d[k] /= n;
      // Start outside and come back in along the ray so the hit is on the outer surface.
      double outside[3];
      for (int k = 0; k < 3; ++k) outside[k] = origin[k] + 0.3 * d[k];
      for (int k = 0; k < 3; ++k) direction[k] = -d[k];
      std::copy(outside, outside + 3, origin);
    } else {
      const double q_origin[3] = {inner[index].x, inner[index].y, 0.4};
      FromDefaultFrame(shape, q_origin, origin);
      direction[0] = 0;
      direction[1] = 0;
      direction[2] = -1;
    }
    double hit[3];
    if (!TraceSurface(shape, origin, direction, hit)) {
      throw ValueError("procedural head: landmark " + std::to_string(index) + " does not meet the surface for this shape");
    }
    landmarks.push_back({index, {float(hit[0]), float(hit[1]), float(hit[2])}});
  }
  return landmarks;
}

class VdbHeadDistance final : public HeadDistance {
 public:
  VdbHeadDistance(openvdb::FloatGrid::Ptr grid, float band) : grid_(std::move(grid)), band_(band) {}

  float Distance(const float p[3]) const override {
    // A ValueAccessor caches the path to the last leaf: one per thread keeps sampling fast and safe.
    // The cache is keyed by the instance's id, not the grid's address: a head built after another
    // is freed may get its grid at the same address, and the old accessor then reads a freed tree
    // (it crashed part C's search over turns, which builds nine heads in a row).
    thread_local std::uint64_t cached_id = 0;
    thread_local std::unique_ptr<openvdb::FloatGrid::ConstAccessor> accessor;
    if (cached_id != id_ || !accessor) {
      accessor = std::make_unique<openvdb::FloatGrid::ConstAccessor>(grid_->getConstAccessor());
      cached_id = id_;
    }
    const openvdb::Vec3d index = grid_->transform().worldToIndex(openvdb::Vec3d(p[0], p[1], p[2]));
    return openvdb::tools::BoxSampler::sample(*accessor, index);
  }

  void Normal(const float p[3], float normal[3]) const override {
    const float h = static_cast<float>(grid_->voxelSize()[0]);
    double g[3];
    for (int k = 0; k < 3; ++k) {
      float a[3] = {p[0], p[1], p[2]}, b[3] = {p[0], p[1], p[2]};
      a[k] += h;
      b[k] -= h;
      g[k] = Distance(a) - Distance(b);
    }
    const double n = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    for (int k = 0; k < 3; ++k) normal[k] = n > 0 ? static_cast<float>(g[k] / n) : (k == 1 ? 1.0f : 0.0f);
  }

  float band_width() const override { return band_; }

 private:
  static std::uint64_t NextId() {
    static std::atomic<std::uint64_t> next{0};
    return ++next;
  }

  openvdb::FloatGrid::Ptr grid_;
  float band_;
  const std::uint64_t id_ = NextId();  // Never 0, never reused.
};

// Piecewise-linear hairline height (default frame, metres above the head centre) by azimuth.
double HairlineHeight(double azimuth_abs_degrees) {
  const double at[5] = {0, 45, 90, 135, 180};
  const double height[5] = {0.078, 0.060, 0.035, -0.030, -0.072};
  for (int i = 0; i < 4; ++i) {
    if (azimuth_abs_degrees <= at[i + 1]) {
      const double t = (azimuth_abs_degrees - at[i]) / (at[i + 1] - at[i]);
      return height[i] + t * (height[i + 1] - height[i]);
    }
  }
  return height[4];
}

}  // namespace

void HeadShape::Check() const {
  const double factors[] = {width, height, depth, forehead, jaw, chin, neck};
  for (double f : factors) {
    if (!(f >= 0.5 && f <= 2.0)) throw ValueError("head shape: every factor must be in [0.5, 2], got " + std::to_string(f));
  }
}

void ProceduralHeadOptions::Check() const {
  shape.Check();
  if (!(voxel_size >= 0.0005 && voxel_size <= 0.01)) throw ValueError("procedural head: voxel size must be in [0.5, 10] mm");
  if (num_roots < 1 || num_roots > 1'000'000) throw ValueError("procedural head: roots must be in [1, 10^6]");
}

double HeadImplicitDistance(const HeadShape& shape, const double p[3]) {
  double q[3];
  ToDefaultFrame(shape, p, q);
  // Cranium: the USC head's skull spans x +-0.099, y up to 1.887, z -0.12 .. 0.11.
  const double cranium_c[3] = {kCraniumCentre[0], kCraniumCentre[1], kCraniumCentre[2]};
  const double cranium_r[3] = {kCraniumRadii[0], kCraniumRadii[1], kCraniumRadii[2] + 0.006 * (shape.forehead - 1.0) * 2.0};
  double d = Ellipsoid(q, cranium_c, cranium_r);
  // Forehead bulge in front of the cranium.
  const double forehead_c[3] = {0.0, 1.775, 0.040};
  const double forehead_r[3] = {0.075, 0.060, 0.065 * shape.forehead};
  d = SmoothUnion(d, Ellipsoid(q, forehead_c, forehead_r), 0.02);
  // Face and jaw: the chin reaches y = 1.58 at the front.
  const double face_c[3] = {0.0, 1.672 - 0.01 * (shape.chin - 1.0), 0.030};
  const double face_r[3] = {0.070 * shape.jaw, 0.090 * shape.chin, 0.082};
  d = SmoothUnion(d, Ellipsoid(q, face_c, face_r), 0.025);
  // Nose: the tip at z = 0.137.
  const double nose_c[3] = {0.0, 1.690, 0.110};
  const double nose_r[3] = {0.014, 0.030, 0.027};
  d = SmoothUnion(d, Ellipsoid(q, nose_c, nose_r), 0.008);
  // Ears: out to x = +-0.115 between y = 1.68 and 1.75.
  for (double side : {-1.0, 1.0}) {
    const double ear_c[3] = {side * 0.097, 1.712, -0.010};
    const double ear_r[3] = {0.018, 0.033, 0.019};
    d = SmoothUnion(d, Ellipsoid(q, ear_c, ear_r), 0.006);
  }
  // Neck: an elliptic cylinder from under the skull down to the cut at y = 1.548.
  const double nx = q[0] / (0.060 * shape.neck), nz = (q[2] - 0.000) / (0.055 * shape.neck);
  const double neck_radial = (std::sqrt(nx * nx + nz * nz) - 1.0) * 0.057 * shape.neck;
  const double neck = std::max(neck_radial, std::max(q[1] - 1.700, 1.548 - q[1]));
  d = SmoothUnion(d, neck, 0.02);
  // Cut flat at the bottom of the neck, as the USC head is.
  d = std::max(d, 1.548 - q[1]);
  // Back to world units: scaling by the shape factors scales distances by about their mean.
  return d * std::cbrt(shape.width * shape.height * shape.depth);
}

bool IsScalp(const HeadShape& shape, const float p[3]) {
  const double pd[3] = {p[0], p[1], p[2]};
  double q[3];
  ToDefaultFrame(shape, pd, q);
  const double x = q[0] - kHeadCentre[0], y = q[1] - kHeadCentre[1], z = q[2] - kHeadCentre[2];
  const double azimuth = std::abs(std::atan2(x, z)) * 180.0 / std::numbers::pi;
  if (y < HairlineHeight(azimuth)) return false;
  // Around the ears: no hair on and just above them.
  for (double side : {-1.0, 1.0}) {
    const double ex = x - side * 0.097, ey = y - (1.712 - kHeadCentre[1]), ez = z + 0.010;
    if (ex * ex / (0.03 * 0.03) + ey * ey / (0.048 * 0.048) + ez * ez / (0.034 * 0.034) < 1.0) return false;
  }
  return true;
}

ProceduralHead BuildProceduralHead(const ProceduralHeadOptions& options) {
  options.Check();
  openvdb::initialize();
  const HeadShape& shape = options.shape;
  const double voxel = options.voxel_size;
  // The band must hold every distance strands are kept at (the hair layer, up to 12 mm, see
  // HairstyleParameters::volume): 2 cm or 4 voxels, whichever is wider.
  const float band = static_cast<float>(std::max(0.02, 4.0 * voxel));

  // Sample the implicit function in a narrow band; the interior is filled by sign flood fill.
  auto grid = openvdb::FloatGrid::create(band);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  {
    const double lo[3] = {kHeadCentre[0] - 0.16 * shape.width, 1.50, kHeadCentre[2] - 0.18 * shape.depth};
    const double hi[3] = {kHeadCentre[0] + 0.16 * shape.width, kHeadCentre[1] + 0.22 * shape.height, kHeadCentre[2] + 0.20 * shape.depth};
    const openvdb::Coord a(int(std::floor(lo[0] / voxel)), int(std::floor(lo[1] / voxel)), int(std::floor(lo[2] / voxel)));
    const openvdb::Coord b(int(std::ceil(hi[0] / voxel)), int(std::ceil(hi[1] / voxel)), int(std::ceil(hi[2] / voxel)));
    auto accessor = grid->getAccessor();
    for (int i = a.x(); i <= b.x(); ++i) {
      for (int j = a.y(); j <= b.y(); ++j) {
        for (int k = a.z(); k <= b.z(); ++k) {
          const double p[3] = {i * voxel, j * voxel, k * voxel};
          const double d = HeadImplicitDistance(shape, p);
          if (std::abs(d) < band) accessor.setValue(openvdb::Coord(i, j, k), static_cast<float>(d));
        }
      }
    }
  }
  openvdb::tools::signedFloodFill(grid->tree());

  ProceduralHead head;
  head.shape = shape;
  {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*grid, points, quads, 0.0);
    head.mesh.vertices.reserve(3 * points.size());
    for (const auto& p : points) head.mesh.vertices.insert(head.mesh.vertices.end(), {p.x(), p.y(), p.z()});
    head.mesh.faces.reserve(6 * quads.size());
    for (const auto& q : quads) head.mesh.faces.insert(head.mesh.faces.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
    // Make the winding counter-clockwise seen from outside: the enclosed signed volume is positive.
    double volume = 0;
    for (std::size_t f = 0; f < head.mesh.num_faces(); ++f) {
      const float* a = &head.mesh.vertices[3 * head.mesh.faces[3 * f]];
      const float* b = &head.mesh.vertices[3 * head.mesh.faces[3 * f + 1]];
      const float* c = &head.mesh.vertices[3 * head.mesh.faces[3 * f + 2]];
      volume += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) - double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
                 double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) / 6.0;
    }
    if (volume < 0) {
      for (std::size_t f = 0; f < head.mesh.num_faces(); ++f) std::swap(head.mesh.faces[3 * f + 1], head.mesh.faces[3 * f + 2]);
    }
  }
  auto distance = std::make_shared<VdbHeadDistance>(grid, band);
  head.distance = distance;

  // Per-vertex normals and scalp labels.
  const std::size_t nv = head.mesh.num_vertices();
  head.mesh.normals.resize(3 * nv);
  head.scalp_vertex.resize(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    distance->Normal(&head.mesh.vertices[3 * v], &head.mesh.normals[3 * v]);
    head.scalp_vertex[v] = IsScalp(shape, &head.mesh.vertices[3 * v]) ? 1 : 0;
  }

  // Roots: uniform by area over the triangles whose three vertices are scalp.
  std::vector<std::uint32_t> scalp_faces;
  std::vector<double> cumulative_area;
  double area = 0;
  for (std::size_t f = 0; f < head.mesh.num_faces(); ++f) {
    const std::uint32_t* t = &head.mesh.faces[3 * f];
    if (!head.scalp_vertex[t[0]] || !head.scalp_vertex[t[1]] || !head.scalp_vertex[t[2]]) continue;
    const float* a = &head.mesh.vertices[3 * t[0]];
    const float* b = &head.mesh.vertices[3 * t[1]];
    const float* c = &head.mesh.vertices[3 * t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double cx = u[1] * w[2] - u[2] * w[1], cy = u[2] * w[0] - u[0] * w[2], cz = u[0] * w[1] - u[1] * w[0];
    area += 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
    scalp_faces.push_back(static_cast<std::uint32_t>(f));
    cumulative_area.push_back(area);
  }
  if (scalp_faces.empty()) throw ValueError("procedural head: the scalp is empty for this shape");
  SplitMix64 random(options.root_seed);
  head.roots.reserve(3 * options.num_roots);
  head.root_normals.reserve(3 * options.num_roots);
  for (int r = 0; r < options.num_roots; ++r) {
    const double pick = random.Uniform() * area;
    const std::size_t i = std::min<std::size_t>(
        std::lower_bound(cumulative_area.begin(), cumulative_area.end(), pick) - cumulative_area.begin(), scalp_faces.size() - 1);
    const std::uint32_t* t = &head.mesh.faces[3 * scalp_faces[i]];
    double s = random.Uniform(), u = random.Uniform();
    if (s + u > 1.0) {
      s = 1.0 - s;
      u = 1.0 - u;
    }
    float p[3];
    for (int k = 0; k < 3; ++k) {
      const float a = head.mesh.vertices[3 * t[0] + k], b = head.mesh.vertices[3 * t[1] + k], c = head.mesh.vertices[3 * t[2] + k];
      p[k] = static_cast<float>(a + s * (b - a) + u * (c - a));
    }
    float n[3];
    distance->Normal(p, n);
    head.roots.insert(head.roots.end(), p, p + 3);
    head.root_normals.insert(head.root_normals.end(), n, n + 3);
  }
  head.landmarks = PlaceLandmarks(shape);
  return head;
}

std::vector<Landmark> ProceduralHeadLandmarks(const HeadShape& shape) { return PlaceLandmarks(shape); }

void WriteProceduralHead(const ProceduralHead& head, const std::string& folder) {
  WriteTriangleMesh(head.mesh, folder + "/head.obj");
  std::string roots = "# scalp roots of the procedural head: v = position (m), vn = outward normal\n";
  char line[128];
  for (std::size_t r = 0; r < head.num_roots(); ++r) {
    const float* p = &head.roots[3 * r];
    const float* n = &head.root_normals[3 * r];
    roots.append(line, std::snprintf(line, sizeof(line), "v %.7g %.7g %.7g\nvn %.5g %.5g %.5g\n", p[0], p[1], p[2], n[0], n[1], n[2]));
  }
  WriteFileAtomically(folder + "/roots.obj", roots);
  nlohmann::json json;
  json["frame"] = "metres, y up, face towards +z, centre (0, 1.72, 0)";
  json["shape"] = {{"width", head.shape.width}, {"height", head.shape.height}, {"depth", head.shape.depth},
                   {"forehead", head.shape.forehead}, {"jaw", head.shape.jaw}, {"chin", head.shape.chin}, {"neck", head.shape.neck}};
  json["roots"] = head.num_roots();
  nlohmann::json landmarks = nlohmann::json::array();
  for (const Landmark& l : head.landmarks) landmarks.push_back({{"dlib_index", l.dlib_index}, {"position", l.position}});
  json["landmarks"] = landmarks;
  WriteFileAtomically(folder + "/head.json", json.dump(1) + "\n");
}

}  // namespace hair
