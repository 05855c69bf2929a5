#include "scenes/render.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/errors.h"
#include "formats/camera_geometry.h"
#include "formats/example_model.h"
#include "formats/vec3.h"

namespace hair {
namespace {

// Value noise: a hash per lattice point, smoothly interpolated; a few octaves for texture.
double Hash(std::int64_t x, std::int64_t y, std::int64_t z) {
  std::uint64_t h = std::uint64_t(x) * 0x9e3779b97f4a7c15ull ^ std::uint64_t(y) * 0xc2b2ae3d27d4eb4full ^ std::uint64_t(z) * 0x165667b19e3779f9ull;
  h ^= h >> 31;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 29;
  return double(h >> 11) * (1.0 / 9007199254740992.0);
}

double ValueNoise(double x, double y, double z) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto ix = std::int64_t(fx), iy = std::int64_t(fy), iz = std::int64_t(fz);
  auto smooth = [](double t) { return t * t * (3 - 2 * t); };
  const double tx = smooth(x - fx), ty = smooth(y - fy), tz = smooth(z - fz);
  double value = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    value += (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty) * (dz ? tz : 1 - tz) * Hash(ix + dx, iy + dy, iz + dz);
  }
  return value;
}

double Fractal(double x, double y, double z) { return 0.5 * ValueNoise(x, y, z) + 0.3 * ValueNoise(2.1 * x, 2.1 * y, 2.1 * z) + 0.2 * ValueNoise(4.3 * x, 4.3 * y, 4.3 * z); }

// The room: the faces of a cube seen from inside, by the direction (it is far away): a floor of
// tiles, a ceiling, and walls with rectangles of colour (posters, shelves) over a textured plaster,
// corners and edges enough for feature matching.
Vec3 Room(const Vec3& d) {
  int axis = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(d[k]) > std::abs(d[axis])) axis = k;
  }
  const double m = std::abs(d[axis]);
  if (!(m > 0)) return {0.5, 0.5, 0.5};
  const int u_axis = axis == 0 ? 2 : 0, v_axis = axis == 1 ? 2 : 1;
  const double s = d[u_axis] / m, t = d[v_axis] / m;  // In [-1, 1] on the face.
  const int face = 2 * axis + (d[axis] > 0 ? 1 : 0);
  const double grain = 0.85 + 0.3 * Fractal(40 * s + face * 17, 40 * t, face);
  if (axis == 1 && d[1] < 0) {  // Floor: tiles.
    const int i = int(std::floor(4 * s)), j = int(std::floor(4 * t));
    const double tile = ((i + j) & 1) ? 0.55 : 0.35;
    return Scale(Vec3{tile, tile * 0.9, tile * 0.8}, grain);
  }
  if (axis == 1) return Scale(Vec3{0.8, 0.8, 0.78}, grain);  // Ceiling.
  Vec3 colour = Scale(Vec3{0.62, 0.58, 0.52}, grain);
  // Up to five rectangles per wall, placed by hash.
  for (int r = 0; r < 5; ++r) {
    const double cx = 1.6 * Hash(face, r, 1) - 0.8, cy = 1.2 * Hash(face, r, 2) - 0.6;
    const double hw = 0.08 + 0.18 * Hash(face, r, 3), hh = 0.06 + 0.15 * Hash(face, r, 4);
    if (std::abs(s - cx) < hw && std::abs(t - cy) < hh) {
      const Vec3 paint{0.15 + 0.8 * Hash(face, r, 5), 0.15 + 0.8 * Hash(face, r, 6), 0.15 + 0.8 * Hash(face, r, 7)};
      // Stripes inside some, for texture.
      const double stripes = Hash(face, r, 8) > 0.5 ? 0.75 + 0.25 * std::sin(60 * (s + t)) : 1.0;
      colour = Scale(paint, stripes * (0.9 + 0.2 * ValueNoise(90 * s, 90 * t, r)));
    }
  }
  return colour;
}

struct Pose {
  Vec3 centre;
  std::array<Vec3, 3> rows;  // Camera axes in the world: right, down, forward.
};

Pose PoseOf(const std::array<double, 16>& m) {
  Pose pose;
  for (int r = 0; r < 3; ++r) pose.rows[r] = {m[4 * r], m[4 * r + 1], m[4 * r + 2]};
  pose.centre = CameraCentre(m);
  return pose;
}

// Between two poses: centres interpolated, axes interpolated and made orthonormal again (the
// poses of one frame interval differ by a few degrees).
Pose Between(const Pose& a, const Pose& b, double t) {
  Pose p;
  p.centre = Add(Scale(a.centre, 1 - t), Scale(b.centre, t));
  const Vec3 forward = Normalized(Add(Scale(a.rows[2], 1 - t), Scale(b.rows[2], t)));
  Vec3 right = Add(Scale(a.rows[0], 1 - t), Scale(b.rows[0], t));
  right = Normalized(Sub(right, Scale(forward, Dot(right, forward))));
  p.rows[0] = right;
  p.rows[2] = forward;
  p.rows[1] = {forward[1] * right[2] - forward[2] * right[1], forward[2] * right[0] - forward[0] * right[2], forward[0] * right[1] - forward[1] * right[0]};
  return p;
}

float ToSrgb8(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
  return float(255.0 * s);
}

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};

// Painted eyes, brows, lips and nostrils around a head's landmarks. Distances are measured in 3D
// on the surface, which is close enough to the surface distance at these sizes.
struct FacePaint {
  bool valid = false;
  Vec3 eye_centre[2]{}, eye_axis[2]{};
  double eye_half_width[2]{}, eye_half_height = 0.0058, iris_radius = 0.0056;
  std::vector<std::array<Vec3, 2>> brow_segments;
  Vec3 mouth_centre{}, mouth_axis{};
  double mouth_half_width = 0, mouth_half_height = 0, mouth_line_y = 0;
  Vec3 nostril[2]{};

  FacePaint() = default;
  explicit FacePaint(const std::vector<Landmark>& landmarks) {
    std::array<std::optional<Vec3>, 68> at;
    for (const Landmark& l : landmarks) {
      if (l.dlib_index >= 0 && l.dlib_index < 68) at[l.dlib_index] = Vec3{l.position[0], l.position[1], l.position[2]};
    }
    auto have = [&](int a, int b) {
      for (int i = a; i <= b; ++i) if (!at[i]) return false;
      return true;
    };
    if (!have(17, 59) || !at[62]) return;
    for (int e = 0; e < 2; ++e) {
      const int first = e == 0 ? 36 : 42;
      Vec3 c{};
      for (int i = first; i < first + 6; ++i) c = Add(c, Scale(*at[i], 1.0 / 6));
      eye_centre[e] = c;
      const Vec3 along = Sub(*at[first + 3], *at[first]);
      eye_axis[e] = Normalized(along);
      eye_half_width[e] = 0.5 * std::sqrt(Dot(along, along));
    }
    for (int b : {17, 18, 19, 20, 22, 23, 24, 25}) brow_segments.push_back({*at[b], *at[b + 1]});
    mouth_centre = Scale(Add(Add(*at[48], *at[54]), Add(*at[51], *at[57])), 0.25);
    const Vec3 across = Sub(*at[54], *at[48]);
    mouth_axis = Normalized(across);
    mouth_half_width = 0.5 * std::sqrt(Dot(across, across));
    mouth_half_height = 0.5 * std::abs((*at[51])[1] - (*at[57])[1]);
    mouth_line_y = (*at[62])[1];
    nostril[0] = *at[32], nostril[1] = *at[34];
    valid = true;
  }

  static double SegmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab = Sub(b, a), ap = Sub(p, a);
    const double t = std::clamp(Dot(ap, ab) / std::max(1e-12, Dot(ab, ab)), 0.0, 1.0);
    const Vec3 d = Sub(ap, Scale(ab, t));
    return std::sqrt(Dot(d, d));
  }

  void Paint(const Vec3& p, Vec3& albedo) const {
    auto set = [&](double r, double g, double b) { albedo = {r, g, b}; };
    for (int e = 0; e < 2; ++e) {
      const Vec3 d = Sub(p, eye_centre[e]);
      if (Dot(d, d) > 0.03 * 0.03) continue;
      const double u = Dot(d, eye_axis[e]) / eye_half_width[e], v = d[1] / eye_half_height;
      const double r = std::sqrt(u * u + v * v);
      if (r < 1.0) {
        if (std::sqrt(Dot(d, d)) < iris_radius) return set(0.05, 0.035, 0.025);  // Iris and pupil.
        return set(0.75, 0.72, 0.70);                                              // White of the eye.
      }
      if (r < 1.35 && v > -0.2) return set(0.10, 0.06, 0.05);  // Upper lid and lashes.
    }
    // Eye sockets: the shade that face detectors key on.
    for (int e = 0; e < 2; ++e) {
      const Vec3 d = Sub(p, eye_centre[e]);
      const double r = std::sqrt(d[0] * d[0] + 1.6 * d[1] * d[1] + d[2] * d[2]) / 0.02;
      if (r < 1) albedo = Scale(albedo, 0.55 + 0.45 * r * r);
    }
    for (const auto& s : brow_segments) {
      if (SegmentDistance(p, s[0], s[1]) < 0.0045) return set(0.07, 0.045, 0.03);
    }
    const Vec3 m = Sub(p, mouth_centre);
    if (Dot(m, m) < 0.04 * 0.04) {
      const double u = Dot(m, mouth_axis) / mouth_half_width, v = m[1] / mouth_half_height;
      if (u * u + v * v < 1.0) {
        if (std::abs(p[1] - mouth_line_y) < 0.0012) return set(0.12, 0.04, 0.04);
        return set(0.55, 0.20, 0.20);
      }
    }
    for (const Vec3& n : nostril) {
      const Vec3 d = Sub(p, n);
      if (Dot(d, d) < 0.0035 * 0.0035) return set(0.10, 0.05, 0.04);
    }
  }
};

}  // namespace

void RenderOptions::Check() const {
  if (!(hair_radius > 0 && hair_radius < 0.05)) throw ValueError("render: the hair radius must be in (0, 0.05) metres");
  if (samples_per_side < 1 || samples_per_side > 8) throw ValueError("render: samples per side must be in [1, 8]");
  if (!(exposure > 0 && exposure < 100) || !(noise >= 0 && noise < 128)) throw ValueError("render: bad exposure or noise");
  if (!(light_intensity >= 0) || !(fill_intensity >= 0) || !(ambient >= 0) || jobs < 0) throw ValueError("render: bad light or jobs");
  if (!(Dot(light_direction, light_direction) > 0) || !(Dot(fill_direction, fill_direction) > 0)) throw ValueError("render: a light direction must not be zero");
  for (const WornMesh& w : wear) {
    for (float c : w.colour) {
      if (!(c >= 0 && c <= 1)) throw ValueError("render: the colour of the worn " + (w.name.empty() ? std::string("mesh") : w.name) + " must be in [0, 1]");
    }
  }
}

struct HairRenderer::Impl {
  RenderOptions options;
  std::unique_ptr<RTCDeviceTy, DeviceDeleter> device;
  std::unique_ptr<RTCSceneTy, SceneDeleter> scene;
  // A triangle mesh in Embree's scene, with smooth normals: the head, or something worn.
  struct Surface {
    unsigned geometry = RTC_INVALID_GEOMETRY_ID;
    std::vector<float> vertices, normals;
    std::vector<unsigned> faces;
    std::array<float, 3> colour{};  // Worn things' albedo.
  };
  Surface head;
  std::vector<Surface> worn;
  unsigned hair_geometry = RTC_INVALID_GEOMETRY_ID;
  std::vector<float> hair_vertices;         // x, y, z, radius.
  std::vector<unsigned> hair_segments;      // First vertex of each segment.
  std::vector<float> hair_parameter;        // Per vertex: 0 at the root, 1 at the tip.
  Vec3 light, fill;
  FacePaint face;

  struct Hit {
    enum Kind { kNone, kHead, kHair, kWorn } kind = kNone;
    std::size_t worn = 0;  // Which of `worn` (kWorn).
    double t = 0;
    Vec3 position{}, normal{}, tangent{};
    double parameter = 0;  // Along the strand (hair).
  };

  Hit Trace(const Vec3& origin, const Vec3& direction) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit ray{};
    ray.ray.org_x = float(origin[0]), ray.ray.org_y = float(origin[1]), ray.ray.org_z = float(origin[2]);
    ray.ray.dir_x = float(direction[0]), ray.ray.dir_y = float(direction[1]), ray.ray.dir_z = float(direction[2]);
    ray.ray.tnear = 0.0f;
    ray.ray.tfar = std::numeric_limits<float>::infinity();
    ray.ray.mask = 0xffffffffu;
    ray.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene.get(), &context, &ray);
    Hit hit;
    if (ray.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
    hit.t = ray.ray.tfar;
    hit.position = Add(origin, Scale(direction, hit.t));
    if (ray.hit.geomID == hair_geometry) {
      hit.kind = Hit::kHair;
      const unsigned v = hair_segments[ray.hit.primID];
      const float* a = &hair_vertices[4 * std::size_t(v)];
      const float* b = a + 4;
      hit.tangent = Normalized({double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]});
      hit.parameter = (1 - ray.hit.u) * hair_parameter[v] + ray.hit.u * hair_parameter[v + 1];
    } else {
      hit.kind = Hit::kHead;
      const Surface* surface = &head;
      for (std::size_t i = 0; i < worn.size(); ++i) {
        if (ray.hit.geomID == worn[i].geometry) hit.kind = Hit::kWorn, hit.worn = i, surface = &worn[i];
      }
      const unsigned* f = &surface->faces[3 * std::size_t(ray.hit.primID)];
      const double u = ray.hit.u, w = ray.hit.v;
      Vec3 n{};
      for (int k = 0; k < 3; ++k) {
        n[k] = (1 - u - w) * surface->normals[3 * f[0] + k] + u * surface->normals[3 * f[1] + k] + w * surface->normals[3 * f[2] + k];
      }
      n = Normalized(n);
      if (Dot(n, direction) > 0) n = Scale(n, -1);
      hit.normal = n;
    }
    return hit;
  }

  bool Occluded(const Vec3& origin, const Vec3& direction) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray{};
    ray.org_x = float(origin[0]), ray.org_y = float(origin[1]), ray.org_z = float(origin[2]);
    ray.dir_x = float(direction[0]), ray.dir_y = float(direction[1]), ray.dir_z = float(direction[2]);
    ray.tnear = 0.0f;
    ray.tfar = std::numeric_limits<float>::infinity();
    ray.mask = 0xffffffffu;
    rtcOccluded1(scene.get(), &context, &ray);
    return ray.tfar < 0;
  }

  // Linear RGB of one camera ray.
  Vec3 Shade(const Vec3& origin, const Vec3& direction, const Pose& pose) const {
    const Hit hit = Trace(origin, direction);
    if (hit.kind == Hit::kNone) {
      if (!options.room) return {0.8, 0.8, 0.8};
      // The room, in the world or in the camera's frame.
      Vec3 d = direction;
      if (options.room_follows_camera) d = {Dot(direction, pose.rows[0]), -Dot(direction, pose.rows[1]), -Dot(direction, pose.rows[2])};
      return Room(d);
    }
    const Vec3 view = Scale(direction, -1);
    double visibility = 1;
    if (options.shadows) {
      // Off the surface by more than a strand's radius, so that a strand does not shadow itself.
      const Vec3 start = Add(hit.position, Scale(hit.kind == Hit::kHair ? view : hit.normal, 2.5 * options.hair_radius + 1e-4));
      if (Occluded(start, light)) visibility = hit.kind == Hit::kHair ? 0.35 : 0.15;  // Hair lets some light through.
    }
    const double lit = options.light_intensity * visibility;
    if (hit.kind == Hit::kHair) {
      // Kajiya-Kay: diffuse by the sine between tangent and light, specular around the cone of
      // reflection (the half vector perpendicular to the tangent).
      auto kajiya_kay = [&](const Vec3& to_light, double& diffuse, double& specular) {
        const double tl = Dot(hit.tangent, to_light);
        diffuse = std::sqrt(std::max(0.0, 1 - tl * tl));
        const double th = Dot(hit.tangent, Normalized(Add(to_light, view)));
        specular = std::pow(std::sqrt(std::max(0.0, 1 - th * th)), 80.0);
      };
      double diffuse, specular, fill_diffuse, fill_specular;
      kajiya_kay(light, diffuse, specular);
      kajiya_kay(fill, fill_diffuse, fill_specular);
      Vec3 colour{};
      for (int k = 0; k < 3; ++k) {
        const double albedo = (1 - hit.parameter) * options.root_colour[k] + hit.parameter * options.tip_colour[k];
        colour[k] = albedo * (options.ambient + 0.8 * (lit * diffuse + options.fill_intensity * fill_diffuse)) +
                    0.12 * (lit * specular + options.fill_intensity * fill_specular);
      }
      return colour;
    }
    const Vec3& p = hit.position;
    if (hit.kind == Hit::kWorn) {
      // Cloth or a frame: Lambert with a fine weave, a little shine.
      const double weave = 0.85 + 0.3 * Fractal(700 * p[0], 700 * p[1], 700 * p[2]);
      const std::array<float, 3>& albedo = worn[hit.worn].colour;
      const double lambert = std::max(0.0, Dot(hit.normal, light)), fill_lambert = std::max(0.0, Dot(hit.normal, fill));
      const double shine = 0.04 * std::pow(std::max(0.0, Dot(hit.normal, Normalized(Add(light, view)))), 30.0) * lit;
      Vec3 colour{};
      for (int k = 0; k < 3; ++k) colour[k] = albedo[k] * weave * (options.ambient + lit * lambert + options.fill_intensity * fill_lambert) + shine;
      return colour;
    }
    // Skin: Lambert with a texture (pores and blotches) that features can be matched on.
    const double texture = 0.8 + 0.35 * Fractal(300 * p[0], 300 * p[1], 300 * p[2]) - (ValueNoise(900 * p[0], 900 * p[1], 900 * p[2]) > 0.82 ? 0.25 : 0.0);
    Vec3 albedo{options.skin_colour[0] * texture, options.skin_colour[1] * texture, options.skin_colour[2] * texture};
    if (face.valid) face.Paint(p, albedo);
    const double lambert = std::max(0.0, Dot(hit.normal, light)), fill_lambert = std::max(0.0, Dot(hit.normal, fill));
    Vec3 colour{};
    for (int k = 0; k < 3; ++k) colour[k] = albedo[k] * (options.ambient + lit * lambert + options.fill_intensity * fill_lambert);
    return colour;
  }
};

HairRenderer::HairRenderer(const TriangleMesh* head, const HairModel* hair, const RenderOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Check();
  Impl& m = *impl_;
  m.options = options;
  m.light = Normalized(options.light_direction);
  m.fill = Normalized(options.fill_direction);
  m.face = FacePaint(options.face_landmarks);
  m.device.reset(rtcNewDevice(nullptr));
  if (!m.device) throw IoError("render: Embree could not create a device");
  m.scene.reset(rtcNewScene(m.device.get()));
  // A mesh into the scene, with smooth normals (area-weighted face normals summed at the vertices).
  const auto add_surface = [&m](const TriangleMesh& mesh, const std::string& what) {
    Impl::Surface surface;
    surface.vertices = mesh.vertices;
    surface.faces.assign(mesh.faces.begin(), mesh.faces.end());
    for (unsigned f : surface.faces) {
      if (f >= mesh.num_vertices()) throw ValueError("render: a face of the " + what + " refers to vertex " + std::to_string(f) + " of " + std::to_string(mesh.num_vertices()));
    }
    surface.normals.assign(surface.vertices.size(), 0.0f);
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      const unsigned* v = &surface.faces[3 * f];
      const float* a = &surface.vertices[3 * v[0]];
      const float* b = &surface.vertices[3 * v[1]];
      const float* c = &surface.vertices[3 * v[2]];
      const float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      for (int corner = 0; corner < 3; ++corner) {
        for (int k = 0; k < 3; ++k) surface.normals[3 * v[corner] + k] += n[k];
      }
    }
    // Embree reads vertex buffers 16 bytes at a time: a little padding at the end.
    surface.vertices.insert(surface.vertices.end(), 4, 0.0f);
    RTCGeometry geometry = rtcNewGeometry(m.device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, surface.vertices.data(), 0, 3 * sizeof(float), mesh.num_vertices());
    rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, surface.faces.data(), 0, 3 * sizeof(unsigned), mesh.num_faces());
    rtcCommitGeometry(geometry);
    surface.geometry = rtcAttachGeometry(m.scene.get(), geometry);
    rtcReleaseGeometry(geometry);
    return surface;
  };
  if (head && head->num_faces() > 0) m.head = add_surface(*head, "head");
  for (const WornMesh& w : options.wear) {
    if (w.mesh.num_faces() == 0) continue;
    m.worn.push_back(add_surface(w.mesh, w.name.empty() ? std::string("worn mesh") : w.name));
    m.worn.back().colour = w.colour;
  }
  if (hair && hair->num_strands() > 0) {
    for (std::size_t s = 0; s < hair->num_strands(); ++s) {
      const std::uint32_t begin = hair->strand_begin(s), end = hair->strand_offsets[s + 1];
      if (end - begin < 2) continue;
      const auto first = unsigned(m.hair_vertices.size() / 4);
      for (std::uint32_t v = begin; v < end; ++v) {
        const float* p = hair->point(v);
        m.hair_vertices.insert(m.hair_vertices.end(), {p[0], p[1], p[2], float(options.hair_radius)});
        m.hair_parameter.push_back(float(v - begin) / float(end - begin - 1));
      }
      for (std::uint32_t k = 0; k + 1 < end - begin; ++k) m.hair_segments.push_back(first + k);
    }
    // Embree reads vertex buffers 16 bytes at a time: a little padding at the end.
    m.hair_vertices.insert(m.hair_vertices.end(), 4, 0.0f);
    if (!m.hair_segments.empty()) {
      RTCGeometry geometry = rtcNewGeometry(m.device.get(), RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE);
      rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, m.hair_vertices.data(), 0, 4 * sizeof(float), m.hair_vertices.size() / 4 - 1);
      rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, m.hair_segments.data(), 0, sizeof(unsigned), m.hair_segments.size());
      rtcCommitGeometry(geometry);
      m.hair_geometry = rtcAttachGeometry(m.scene.get(), geometry);
      rtcReleaseGeometry(geometry);
    }
  }
  rtcCommitScene(m.scene.get());
}

HairRenderer::~HairRenderer() = default;

RenderedFrame HairRenderer::Render(const CameraIntrinsics& k, const std::array<double, 16>& world_to_camera, const FrameSettings& frame) const {
  if (k.width < 1 || k.height < 1 || !(k.fx > 0) || !(k.fy > 0)) throw ValueError("render: the camera's intrinsics are not usable");
  const Impl& m = *impl_;
  const Pose pose = PoseOf(world_to_camera);
  std::vector<Pose> poses{pose};
  if (frame.blur_to && frame.blur_samples > 1) {
    const Pose end = PoseOf(*frame.blur_to);
    poses.clear();
    for (int b = 0; b < frame.blur_samples; ++b) poses.push_back(Between(pose, end, (b + 0.5) / frame.blur_samples));
  }
  if (!(frame.exposure > 0)) throw ValueError("render: the frame's exposure must be positive");
  RenderedFrame out;
  out.image.create(k.height, k.width, CV_8UC3);
  out.hair_mask = cv::Mat::zeros(k.height, k.width, CV_8U);
  out.person_mask = cv::Mat::zeros(k.height, k.width, CV_8U);
  out.depth = cv::Mat::zeros(k.height, k.width, CV_32F);
  out.orientation = cv::Mat(k.height, k.width, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const int n = m.options.samples_per_side;
  tbb::task_arena arena(m.options.jobs > 0 ? m.options.jobs : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(0, k.height, [&](int y) {
      SplitMix64 noise(frame.noise_seed * 0x9e3779b97f4a7c15ull + std::uint64_t(y) * 7919 + 1);
      for (int x = 0; x < k.width; ++x) {
        // The truth: one ray through the pixel centre, first pose.
        const Vec3 centre_ray = PixelRayDirection(pose.rows, k, x, y);
        const Impl::Hit hit = m.Trace(pose.centre, centre_ray);
        if (hit.kind != Impl::Hit::kNone) {
          out.person_mask.at<std::uint8_t>(y, x) = 255;
          out.depth.at<float>(y, x) = float(hit.t * Dot(centre_ray, pose.rows[2]));
        }
        if (hit.kind == Impl::Hit::kHair) {
          out.hair_mask.at<std::uint8_t>(y, x) = 255;
          // The tangent's direction in the image: the derivative of the projection along it.
          const Vec3 rel = Sub(hit.position, pose.centre);
          const double cz = Dot(rel, pose.rows[2]), cx = Dot(rel, pose.rows[0]), cy = Dot(rel, pose.rows[1]);
          const double tz = Dot(hit.tangent, pose.rows[2]), tx = Dot(hit.tangent, pose.rows[0]), ty = Dot(hit.tangent, pose.rows[1]);
          const double du = k.fx * (tx * cz - cx * tz), dv = k.fy * (ty * cz - cy * tz);
          double angle = std::atan2(dv, du);
          if (angle < 0) angle += M_PI;
          if (angle >= M_PI) angle -= M_PI;
          out.orientation.at<float>(y, x) = float(angle);
        }
        Vec3 sum{0, 0, 0};
        for (const Pose& p : poses) {
          for (int sy = 0; sy < n; ++sy) {
            for (int sx = 0; sx < n; ++sx) {
              const double u = x + (sx + 0.5) / n - 0.5, v = y + (sy + 0.5) / n - 0.5;
              sum = Add(sum, m.Shade(p.centre, PixelRayDirection(p.rows, k, u, v), p));
            }
          }
        }
        const double scale = m.options.exposure * frame.exposure / double(poses.size() * n * n);
        cv::Vec3b& pixel = out.image.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) {
          double value = ToSrgb8(sum[c] * scale);
          if (m.options.noise > 0) {
            value += m.options.noise * noise.Gaussian();
          }
          pixel[2 - c] = cv::saturate_cast<std::uint8_t>(value);  // BGR.
        }
      }
    });
  });
  return out;
}

}  // namespace hair
