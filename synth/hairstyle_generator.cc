#include "synth/hairstyle_generator.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <vector>

#include "base/errors.h"
#include "formats/example_model.h"
#include "formats/vec3.h"

namespace hair {
namespace {

// Unit length, or `fallback` for a (near) zero vector: strands keep going where a step degenerates.
Vec3 Unit(const Vec3& v, const Vec3& fallback = {0, -1, 0}) { return NormalizedOr(v, fallback, 1e-12); }

Vec3 Load(const float* p) { return {p[0], p[1], p[2]}; }

double Smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Neck below the head mesh and shoulders: strands drape over these.
double AnalyticBodyDistance(const Vec3& p) {
  // Neck column continuing the head's neck down into the torso.
  const double nx = p[0] / 0.060, nz = p[2] / 0.055;
  const double neck = std::max((std::sqrt(nx * nx + nz * nz) - 1.0) * 0.057, std::max(p[1] - 1.60, 1.30 - p[1]));
  // Shoulders and upper torso: a wide, flat ellipsoid whose top is at y = 1.47.
  const double r[3] = {0.21, 0.11, 0.12};
  const double q[3] = {p[0] / r[0], (p[1] - 1.36) / r[1], (p[2] + 0.01) / r[2]};
  const double k0 = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  const double w[3] = {q[0] / r[0], q[1] / r[1], q[2] / r[2]};
  const double k1 = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  const double torso = k1 > 1e-12 ? k0 * (k0 - 1.0) / k1 : -0.1;
  const double h = std::clamp(0.5 + 0.5 * (torso - neck) / 0.04, 0.0, 1.0);
  return torso + (neck - torso) * h - 0.04 * h * (1.0 - h);
}

struct Collider {
  const ProceduralHead& head;
  double Distance(const Vec3& p) const {
    const float f[3] = {float(p[0]), float(p[1]), float(p[2])};
    return BodyDistance(head, f);
  }
  Vec3 Normal(const Vec3& p) const {
    const double h = 0.001;
    // Where the gradient vanishes (deep inside, past the band) point away from the head centre.
    const Vec3 away = Unit(p - Vec3{kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]}, {0, 1, 0});
    return Unit(Vec3{Distance(p + Vec3{h, 0, 0}) - Distance(p - Vec3{h, 0, 0}), Distance(p + Vec3{0, h, 0}) - Distance(p - Vec3{0, h, 0}),
                     Distance(p + Vec3{0, 0, h}) - Distance(p - Vec3{0, 0, h})},
                away);
  }
  // A vertex that follows `previous` (outside) and must not be inside: pushed out along the
  // gradient when it is near the surface; when it is deep inside, where the level set has no
  // gradient, the outside part of the segment from `previous` is kept (bisection).
  Vec3 Settle(const Vec3& previous, Vec3 point, double skin, double deep) const {
    double d = Distance(point);
    if (d >= skin) return point;
    if (d > deep) {
      point = PushOut(point, skin);
      d = Distance(point);
      if (d >= skin * 0.5) return point;
    }
    double outside = 0, inside = 1;
    const Vec3 segment = point - previous;
    for (int i = 0; i < 24; ++i) {
      const double mid = 0.5 * (outside + inside);
      (Distance(previous + segment * mid) >= skin ? outside : inside) = mid;
    }
    return PushOut(previous + segment * outside, skin);
  }
  // Moves p out to at least `margin` from the body (a few Newton steps along the gradient).
  Vec3 PushOut(Vec3 p, double margin) const {
    for (int i = 0; i < 4; ++i) {
      const double d = Distance(p);
      if (d >= margin) break;
      p += Normal(p) * (margin - d + 1e-5);
    }
    return p;
  }
};

// Region weights of a root (head-local coordinates relative to the head centre).
double RegionLength(const HairstyleParameters& s, const Vec3& q) {
  const double azimuth = std::atan2(q[0], q[2]);
  const double c = std::cos(azimuth), sn = std::sin(azimuth);
  const double horizontal = s.length_front * std::pow(std::max(c, 0.0), 2) + s.length_back * std::pow(std::max(-c, 0.0), 2) +
                            s.length_sides * sn * sn;
  const double top = Smoothstep(0.08, 0.13, q[1]);
  double length = horizontal + (s.length_top - horizontal) * top;
  const Vec3 crown{0.0, 0.135, -0.06};
  const double crown_weight = std::exp(-std::pow(Norm(q - crown) / 0.035, 2));
  return length + (s.length_crown - length) * crown_weight;
}

Vec3 ProjectToTangent(const Vec3& v, const Vec3& normal) { return v - normal * Dot(v, normal); }

// Uniform arc-length resampling of a polyline to `count` points.
void Resample(const std::vector<Vec3>& path, int count, float* out) {
  std::vector<double> arc(path.size(), 0.0);
  for (std::size_t i = 1; i < path.size(); ++i) arc[i] = arc[i - 1] + Norm(path[i] - path[i - 1]);
  const double total = arc.back();
  std::size_t segment = 0;
  for (int v = 0; v < count; ++v) {
    const double target = total * v / (count - 1);
    while (segment + 2 < path.size() && arc[segment + 1] < target) ++segment;
    const double span = arc[segment + 1] - arc[segment];
    const double t = span > 0 ? std::clamp((target - arc[segment]) / span, 0.0, 1.0) : 0.0;
    const Vec3 p = path[segment] + (path[segment + 1] - path[segment]) * t;
    out[3 * v] = float(p[0]);
    out[3 * v + 1] = float(p[1]);
    out[3 * v + 2] = float(p[2]);
  }
}

// Grows the centre line of one strand (before curl, clumping and frizz).
std::vector<Vec3> GrowPath(const Collider& collider, const HairstyleParameters& s, const Vec3& root, const Vec3& normal, double length,
                           bool fringe, int steps, SplitMix64& random) {
  const Vec3 centre{kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]};
  const Vec3 q = root - centre;
  // Flow on the scalp: away from the parting on top, away from the crown elsewhere.
  Vec3 flow = ProjectToTangent(q - Vec3{0.0, 0.135, -0.06}, normal);
  if (s.parting != Parting::kNone && q[1] > 0.05 && q[2] > -0.07) {
    const double px = s.parting == Parting::kCentre ? 0.0 : s.parting_offset;
    const double side = q[0] >= px ? 1.0 : -1.0;
    const double near_parting = Smoothstep(0.0, 0.03, std::abs(q[0] - px));
    flow = flow * (1.0 - near_parting) + ProjectToTangent(Vec3{side, -0.25, 0.0}, normal) * (near_parting + 0.5);
  }
  if (fringe) {
    flow = ProjectToTangent(Vec3{0.0, -0.35, 1.0}, normal);
  } else {
    // Without a fringe, hair at the front is combed aside and back, clear of the face.
    const double front = Smoothstep(-0.1, 0.6, std::cos(std::atan2(q[0], q[2])));
    flow = Unit(flow) + Unit(ProjectToTangent(Vec3{q[0] >= 0 ? 1.0 : -1.0, 0.0, -0.7}, normal)) * (3.0 * front);
  }
  flow = Unit(Unit(flow) + Vec3{s.combing[0], s.combing[1], s.combing[2]});
  flow = Unit(ProjectToTangent(flow, normal), Unit(ProjectToTangent({0, -1, 0}, normal), {0, 0, -1}));
  Vec3 direction = Unit(normal * s.lift + flow * (1.0 - s.lift));

  const double ds = length / steps;
  // Bending towards gravity per metre grown: limp hair bends within centimetres.
  const double bend = s.gravity * (1.15 - s.stiffness) * 35.0;
  const Vec3 tie{s.tie_position[0], s.tie_position[1], s.tie_position[2]};
  const bool tied = s.tie != HairTie::kNone && !fringe;
  bool reached_tie = false;
  Vec3 bun_e1, bun_e2, bun_centre;
  double bun_angle = 0;
  const double bun_radius = 0.032;
  std::vector<Vec3> path;
  path.reserve(steps + 1);
  Vec3 p = root + normal * 0.0005;
  path.push_back(p);
  for (int i = 1; i <= steps; ++i) {
    const double grown = i * ds;
    if (tied && !reached_tie) {
      // Combed towards the tie, close to the scalp.
      direction = Unit(direction + Unit(tie - p) * 0.6);
      if (Norm(tie - p) < 0.012) {
        reached_tie = true;
        if (s.tie == HairTie::kBun) {
          const Vec3 out = collider.Normal(tie);
          bun_centre = tie + out * bun_radius;
          bun_e1 = out * -1.0;
          const Vec3 random_axis = Vec3{random.Uniform(-1, 1), random.Uniform(-1, 1), random.Uniform(-1, 1)};
          bun_e2 = Unit(ProjectToTangent(random_axis, bun_e1), {1, 0, 0});
        } else {
          direction = Unit(Vec3{0.0, -1.0, -0.5} + Vec3{random.Uniform(-0.3, 0.3), 0.0, random.Uniform(-0.2, 0.2)});
          // Gather the strands into a tight tail: jump onto a disc of 8 mm at the tie.
          p = tie + Vec3{random.Uniform(-0.008, 0.008), random.Uniform(-0.008, 0.008), -0.004};
        }
      }
    } else if (tied && s.tie == HairTie::kBun) {
      // Coil round the bun's sphere.
      bun_angle += ds / bun_radius;
      const Vec3 target = bun_centre + (bun_e1 * std::cos(bun_angle) + bun_e2 * std::sin(bun_angle)) * bun_radius;
      direction = Unit(target - p, direction);
      bun_e2 = Unit(bun_e2 + Cross(bun_e1, bun_e2) * 0.02, bun_e2);  // Precess so coils spread.
    } else {
      direction = Unit(direction + Vec3{0.0, -1.0, 0.0} * (bend * ds));
    }
    Vec3 next = p + direction * ds;
    // Keep the hair layer's thickness off the body, reached over the first 2 cm.
    const double margin = 0.001 + s.volume * std::min(1.0, grown / 0.02);
    const double d = collider.Distance(next);
    if (d < margin) {
      next = collider.PushOut(next, margin);
      direction = Unit(next - p, direction);
    }
    p = next;
    path.push_back(p);
  }
  return path;
}

// Adds curl (a helix about the path) and waves (a planar sine) to a path.
std::vector<Vec3> AddCurlAndWaves(const std::vector<Vec3>& path, const HairstyleParameters& s, const Vec3& root_normal, SplitMix64& random) {
  if (s.curl_radius <= 0 && s.wave_amplitude <= 0) return path;
  std::vector<Vec3> out(path.size());
  Vec3 tangent = Unit(path[1] - path[0]);
  // Parallel-transported frame (u, v) perpendicular to the tangent.
  Vec3 u = Unit(ProjectToTangent(root_normal, tangent), Unit(ProjectToTangent({1, 0, 0}, tangent), {0, 0, 1}));
  double phase = random.Uniform(0, 2 * std::numbers::pi);
  const double wave_phase = random.Uniform(0, 2 * std::numbers::pi);
  double arc = 0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (i > 0) {
      const Vec3 step = path[i] - path[i - 1];
      const double ds = Norm(step);
      arc += ds;
      const Vec3 next_tangent = Unit(step, tangent);
      u = Unit(ProjectToTangent(u, next_tangent), u);
      tangent = next_tangent;
      if (s.curl_radius > 0) phase += 2 * std::numbers::pi * ds / s.curl_pitch + random.Uniform(-1, 1) * s.curl_phase_noise * ds;
    }
    const Vec3 v = Cross(tangent, u);
    const double ramp = Smoothstep(0.0, 0.03, arc);  // Curls start below the roots.
    Vec3 offset{};
    if (s.curl_radius > 0) offset += (u * std::cos(phase) + v * std::sin(phase)) * (s.curl_radius * ramp);
    if (s.wave_amplitude > 0) offset += u * (s.wave_amplitude * ramp * std::sin(2 * std::numbers::pi * arc / s.wave_length + wave_phase));
    out[i] = path[i] + offset;
  }
  return out;
}

const char* PartingName(Parting p) { return p == Parting::kNone ? "none" : p == Parting::kCentre ? "centre" : "side"; }
const char* TieName(HairTie t) { return t == HairTie::kNone ? "none" : t == HairTie::kPonytail ? "ponytail" : "bun"; }

}  // namespace

float BodyDistance(const ProceduralHead& head, const float p[3]) {
  const double body = AnalyticBodyDistance(Vec3{p[0], p[1], p[2]});
  return static_cast<float>(std::min<double>(head.distance->Distance(p), body));
}

void HairstyleParameters::Check() const {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw ValueError(std::string("hairstyle: ") + what);
  };
  for (double l : {length_front, length_top, length_sides, length_back, length_crown}) require(l >= 0.002 && l <= 1.5, "lengths must be in [2 mm, 1.5 m]");
  require(length_jitter >= 0 && length_jitter <= 0.5, "length jitter must be in [0, 0.5]");
  require(gravity >= 0 && gravity <= 2, "gravity must be in [0, 2]");
  require(stiffness >= 0 && stiffness <= 1, "stiffness must be in [0, 1]");
  require(volume >= 0 && volume <= 0.012, "volume must be in [0, 12 mm]");
  require(lift >= 0 && lift <= 1, "lift must be in [0, 1]");
  require(curl_radius >= 0 && curl_radius <= 0.05, "curl radius must be in [0, 5 cm]");
  require(curl_radius == 0 || (curl_pitch >= 0.002 && curl_pitch <= 0.5), "curl pitch must be in [2 mm, 50 cm]");
  require(curl_phase_noise >= 0 && curl_phase_noise <= 100, "curl phase noise must be in [0, 100] rad/m");
  require(wave_amplitude >= 0 && wave_amplitude <= 0.05, "wave amplitude must be in [0, 5 cm]");
  require(wave_amplitude == 0 || (wave_length >= 0.005 && wave_length <= 1), "wave length must be in [5 mm, 1 m]");
  require(fringe_length >= 0 && fringe_length <= 0.4, "fringe length must be in [0, 40 cm]");
  require(clumping >= 0 && clumping <= 1, "clumping must be in [0, 1]");
  require(clump_count >= 1 && clump_count <= 100'000, "clump count must be in [1, 10^5]");
  require(frizz >= 0 && frizz <= 0.02, "frizz must be in [0, 2 cm]");
}

void HairGrowthOptions::Check() const {
  if (vertices_per_strand < 2 || vertices_per_strand > 10'000) throw ValueError("hair growth: vertices per strand must be in [2, 10^4]");
  if (steps_per_vertex < 1 || steps_per_vertex > 16) throw ValueError("hair growth: steps per vertex must be in [1, 16]");
}

void to_json(nlohmann::json& json, const HairstyleParameters& p) {
  json = nlohmann::json{{"category", p.category},
                        {"length", {{"front", p.length_front}, {"top", p.length_top}, {"sides", p.length_sides}, {"back", p.length_back}, {"crown", p.length_crown}, {"jitter", p.length_jitter}}},
                        {"parting", PartingName(p.parting)},
                        {"parting_offset", p.parting_offset},
                        {"combing", p.combing},
                        {"gravity", p.gravity},
                        {"stiffness", p.stiffness},
                        {"volume", p.volume},
                        {"lift", p.lift},
                        {"curl", {{"radius", p.curl_radius}, {"pitch", p.curl_pitch}, {"phase_noise", p.curl_phase_noise}}},
                        {"wave", {{"amplitude", p.wave_amplitude}, {"length", p.wave_length}}},
                        {"fringe_length", p.fringe_length},
                        {"tie", TieName(p.tie)},
                        {"tie_position", p.tie_position},
                        {"clumping", p.clumping},
                        {"clump_count", p.clump_count},
                        {"frizz", p.frizz},
                        {"seed", p.seed}};
}

HairstyleParameters DefaultDatabaseStyle(std::uint64_t seed, std::uint64_t index) {
  SplitMix64 random(seed * 0x9e3779b97f4a7c15ull + index * 0xd1b54a32d192ed03ull + 1);
  random.Next();
  HairstyleParameters s;
  s.seed = random.Next();
  static const char* kCategories[] = {"buzz", "crop", "bob", "shoulder", "long", "waist", "ponytail", "bun"};
  s.category = kCategories[index % 8];
  auto uniform = [&](double lo, double hi) { return random.Uniform(lo, hi); };
  double base = 0.25;
  if (s.category == "buzz") base = uniform(0.003, 0.016);
  else if (s.category == "crop") base = uniform(0.02, 0.07);
  else if (s.category == "bob") base = uniform(0.12, 0.2);
  else if (s.category == "shoulder") base = uniform(0.22, 0.32);
  else if (s.category == "long") base = uniform(0.34, 0.5);
  else if (s.category == "waist") base = uniform(0.55, 0.75);
  else if (s.category == "ponytail") base = uniform(0.25, 0.55);
  else base = uniform(0.3, 0.5);
  const bool is_short = s.category == "buzz" || s.category == "crop";
  s.length_top = base * (is_short ? uniform(1.0, 1.6) : uniform(0.9, 1.1));
  s.length_crown = base * uniform(0.9, 1.1);
  s.length_front = base * (is_short ? uniform(0.9, 1.4) : uniform(0.7, 1.05));
  s.length_sides = base * (is_short ? uniform(0.5, 0.9) : uniform(0.85, 1.05));
  s.length_back = base * (is_short ? uniform(0.6, 1.0) : uniform(0.95, 1.2));
  // The shortest regions of the shortest cuts stay above HairstyleParameters' 2 mm minimum.
  for (double* length : {&s.length_top, &s.length_crown, &s.length_front, &s.length_sides, &s.length_back}) *length = std::max(*length, 0.003);
  s.length_jitter = uniform(0.03, 0.15);
  const double parting = random.Uniform();
  s.parting = parting < 0.35 ? Parting::kNone : parting < 0.6 ? Parting::kCentre : Parting::kSide;
  s.parting_offset = (random.Uniform() < 0.5 ? -1.0 : 1.0) * uniform(0.02, 0.045);
  s.combing = {uniform(-0.3, 0.3), uniform(-0.2, 0.1), uniform(-0.4, 0.05)};
  s.gravity = is_short ? uniform(0.1, 0.6) : uniform(0.7, 1.3);
  s.stiffness = is_short ? uniform(0.6, 1.0) : uniform(0.1, 0.6);
  s.volume = is_short ? uniform(0.001, 0.004) : uniform(0.003, 0.011);
  s.lift = is_short ? uniform(0.3, 0.8) : uniform(0.05, 0.4);
  const double texture = random.Uniform();
  if (texture < 0.25 && !is_short) {
    s.curl_radius = uniform(0.004, 0.015);
    s.curl_pitch = s.curl_radius * uniform(1.5, 3.5);
    s.curl_phase_noise = uniform(0.0, 10.0);
  } else if (texture < 0.5) {
    s.wave_amplitude = is_short ? uniform(0.0005, 0.002) : uniform(0.004, 0.015);
    s.wave_length = is_short ? uniform(0.01, 0.03) : uniform(0.04, 0.1);
  }
  if (!is_short && s.category != "ponytail" && s.category != "bun" && random.Uniform() < 0.35) s.fringe_length = uniform(0.04, 0.09);
  if (s.category == "ponytail") {
    s.tie = HairTie::kPonytail;
    s.tie_position = {uniform(-0.01, 0.01), uniform(1.75, 1.84), 0.0};
  } else if (s.category == "bun") {
    s.tie = HairTie::kBun;
    s.tie_position = {uniform(-0.01, 0.01), uniform(1.80, 1.87), 0.0};
  }
  if (s.tie != HairTie::kNone) {
    // Put the tie on the back of the skull at the chosen height.
    const double dy = (s.tie_position[1] - 1.757) / 0.13;
    s.tie_position[2] = -0.006 - 0.114 * std::sqrt(std::max(0.0, 1.0 - dy * dy)) - 0.004;
  }
  s.clumping = random.Uniform() < 0.5 ? uniform(0.2, 0.8) : 0.0;
  s.clump_count = static_cast<int>(uniform(100, 600));
  s.frizz = random.Uniform() < 0.3 ? uniform(0.0005, 0.003) : 0.0;
  return s;
}

HairModel GrowHairstyle(const ProceduralHead& head, const HairstyleParameters& s, const HairGrowthOptions& options) {
  s.Check();
  options.Check();
  const Collider collider{head};
  const std::size_t num_roots = head.num_roots();
  const int vertices = options.vertices_per_strand;
  const int steps = std::max(8, vertices * options.steps_per_vertex);
  const Vec3 centre{kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]};
  HairModel model;
  model.points.resize(num_roots * vertices * 3);
  model.strand_offsets.resize(num_roots + 1);
  for (std::size_t r = 0; r <= num_roots; ++r) model.strand_offsets[r] = static_cast<std::uint32_t>(r * vertices);

  for (std::size_t r = 0; r < num_roots; ++r) {
    // Per-strand randomness from (style seed, root): independent of the order strands are grown.
    SplitMix64 random(s.seed ^ (0x9e3779b97f4a7c15ull * (r + 1)));
    const Vec3 root = Load(&head.roots[3 * r]);
    const Vec3 normal = Load(&head.root_normals[3 * r]);
    const Vec3 q = root - centre;
    const double cos_azimuth = std::cos(std::atan2(q[0], q[2]));
    const bool fringe = s.fringe_length > 0 && cos_azimuth > 0.55 && std::abs(q[0]) < 0.055 && q[1] < 0.115;
    double length = fringe ? s.fringe_length : RegionLength(s, q);
    length *= 1.0 + s.length_jitter * random.Uniform(-1, 1);
    std::vector<Vec3> path = GrowPath(collider, s, root, normal, length, fringe, steps, random);
    path = AddCurlAndWaves(path, s, normal, random);
    Resample(path, vertices, &model.points[3 * r * vertices]);
  }

  // Clumping: pull each strand towards its clump's centre strand, more towards the tip.
  if (s.clumping > 0) {
    const std::size_t stride = std::max<std::size_t>(1, num_roots / static_cast<std::size_t>(s.clump_count));
    std::vector<std::size_t> centres;
    for (std::size_t r = 0; r < num_roots; r += stride) centres.push_back(r);
    const std::vector<float> original = model.points;
    for (std::size_t r = 0; r < num_roots; ++r) {
      const Vec3 root = Load(&head.roots[3 * r]);
      std::size_t best = centres[0];
      double best_d = 1e9;
      for (std::size_t c : centres) {
        const double d = Norm(Load(&head.roots[3 * c]) - root);
        if (d < best_d) best_d = d, best = c;
      }
      if (best == r) continue;
      for (int v = 1; v < vertices; ++v) {
        const double t = double(v) / (vertices - 1);
        const double w = s.clumping * Smoothstep(0.0, 1.0, t);
        float* p = &model.points[3 * (r * vertices + v)];
        const float* own = &original[3 * (r * vertices + v)];
        const float* centre_strand = &original[3 * (best * vertices + v)];
        for (int k = 0; k < 3; ++k) p[k] = static_cast<float>(own[k] + w * (centre_strand[k] - own[k]));
      }
    }
  }

  // Frizz, then the last word on collision: no vertex inside the body. Curls, waves, clumping
  // (a blend of two strands can cut across the head) and frizz may each have moved a vertex in.
  constexpr double kSkin = 0.0008;
  const double deep = -0.9 * head.distance->band_width();
  for (std::size_t r = 0; r < num_roots; ++r) {
    SplitMix64 random(s.seed ^ (0xd1b54a32d192ed03ull * (r + 1)));
    Vec3 previous = Load(&model.points[3 * r * vertices]);
    for (int v = 1; v < vertices; ++v) {
      float* p = &model.points[3 * (r * vertices + v)];
      Vec3 point = Load(p);
      if (s.frizz > 0) {
        const double amount = s.frizz * std::pow(double(v) / (vertices - 1), 2);
        point += Vec3{random.Uniform(-1, 1), random.Uniform(-1, 1), random.Uniform(-1, 1)} * amount;
      }
      point = collider.Settle(previous, point, kSkin, deep);
      p[0] = float(point[0]);
      p[1] = float(point[1]);
      p[2] = float(point[2]);
      previous = point;
    }
    // Clumping and collision moved vertices unevenly: resample to uniform arc length again. A
    // chord between two outside vertices can graze a convex surface by a fraction of a
    // millimetre; nudge such vertices back out.
    std::vector<Vec3> path(vertices);
    for (int v = 0; v < vertices; ++v) path[v] = Load(&model.points[3 * (r * vertices + v)]);
    float* strand = &model.points[3 * r * vertices];
    Resample(path, vertices, strand);
    for (int v = 1; v < vertices; ++v) {
      const Vec3 point = Load(strand + 3 * v);
      if (collider.Distance(point) < 0.0) {
        const Vec3 out = collider.Settle(Load(strand + 3 * (v - 1)), point, 0.0002, deep);
        strand[3 * v] = float(out[0]);
        strand[3 * v + 1] = float(out[1]);
        strand[3 * v + 2] = float(out[2]);
      }
    }
  }
  return model;
}

}  // namespace hair
