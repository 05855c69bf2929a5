#include "scenes/wear.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "base/errors.h"
#include "formats/vec3.h"

namespace hair {

namespace {

Vec3 LandmarkMean(const ProceduralHead& head, int first, int last) {
  Vec3 sum{0, 0, 0};
  int count = 0;
  for (const Landmark& l : head.landmarks) {
    if (l.dlib_index < first || l.dlib_index > last) continue;
    sum = Add(sum, {l.position[0], l.position[1], l.position[2]});
    ++count;
  }
  if (count == 0) throw ValueError("wear: the head has no landmarks " + std::to_string(first) + " to " + std::to_string(last));
  return Scale(sum, 1.0 / count);
}

// Faces of `mesh` turned so that their normals point away from `inside` (a point within the
// shape): the renderer shades by the normal's side, and a mesh's faces should agree.
void OrientOutwards(TriangleMesh& mesh, std::size_t first_face, const Vec3& inside) {
  for (std::size_t f = first_face; f < mesh.num_faces(); ++f) {
    std::uint32_t* v = &mesh.faces[3 * f];
    auto at = [&](std::uint32_t i) { return Vec3{mesh.vertices[3 * i], mesh.vertices[3 * i + 1], mesh.vertices[3 * i + 2]}; };
    const Vec3 a = at(v[0]), b = at(v[1]), c = at(v[2]);
    const Vec3 n = Cross(Sub(b, a), Sub(c, a));
    if (Dot(n, Sub(Scale(Add(Add(a, b), c), 1.0 / 3), inside)) < 0) std::swap(v[1], v[2]);
  }
}

}  // namespace

void HatOptions::Check() const {
  if (!(rim_above_brows > -0.05 && rim_above_brows < 0.1)) throw ValueError("hat: the rim must lie within (-0.05, 0.1) metres of the brows");
  if (!(rim_tilt >= 0 && rim_tilt < 60)) throw ValueError("hat: the rim's tilt must be in [0, 60) degrees");
  if (!(clearance >= 0 && clearance < 0.05)) throw ValueError("hat: the clearance must be in [0, 0.05) metres");
  if (rings < 8 || rings > 1024 || segments < 8 || segments > 2048) throw ValueError("hat: rings must be in [8, 1024] and segments in [8, 2048]");
}

TriangleMesh HatMesh(const ProceduralHead& head, const HairModel& hair, const HatOptions& options) {
  options.Check();
  // The shell's centre: the cranium's, a little above the head centre and behind it.
  const Vec3 centre{kHeadCentre[0], kHeadCentre[1] + 0.025 * head.shape.height, kHeadCentre[2] - 0.01 * head.shape.depth};
  const Vec3 brows = LandmarkMean(head, 17, 26);
  const double rim_front = brows[1] + options.rim_above_brows, slope = std::tan(options.rim_tilt * M_PI / 180);
  // Above the rim: at the brows' depth the rim's height, lower towards the back.
  const auto under_hat = [&](const Vec3& p) { return p[1] > rim_front + (p[2] - brows[2]) * slope; };

  const int rings = options.rings, segments = options.segments;
  // Per cell of the angular grid (polar angle from up, azimuth from the face), the furthest strand
  // vertex or head vertex in its direction.
  std::vector<double> reach(std::size_t(rings) * segments, 0.0);
  auto cell_of = [&](const Vec3& p) {
    const Vec3 d = Sub(p, centre);
    const double r = std::sqrt(Dot(d, d));
    const double polar = std::acos(std::clamp(d[1] / std::max(r, 1e-12), -1.0, 1.0));
    double azimuth = std::atan2(d[0], d[2]);
    if (azimuth < 0) azimuth += 2 * M_PI;
    const int i = std::clamp(int(polar / M_PI * rings), 0, rings - 1), j = std::clamp(int(azimuth / (2 * M_PI) * segments), 0, segments - 1);
    return std::make_pair(std::size_t(i) * segments + j, r);
  };
  auto reach_to = [&](const Vec3& p) {
    const auto [cell, r] = cell_of(p);
    reach[cell] = std::max(reach[cell], r);
  };
  for (std::size_t v = 0; v < head.mesh.num_vertices(); ++v) reach_to({head.mesh.vertices[3 * v], head.mesh.vertices[3 * v + 1], head.mesh.vertices[3 * v + 2]});
  for (std::size_t v = 0; v < hair.num_points(); ++v) {
    const float* p = hair.point(v);
    reach_to({p[0], p[1], p[2]});
  }
  // Cells no vertex fell in take their neighbours' reach; then the largest reach within two
  // cells, so that nothing pokes through between the grid's vertices, and a light smoothing.
  const auto at = [&](std::vector<double>& r, int i, int j) -> double& {
    i = std::clamp(i, 0, rings - 1);
    j = ((j % segments) + segments) % segments;
    return r[std::size_t(i) * segments + j];
  };
  for (int pass = 0; pass < 8; ++pass) {
    std::vector<double> filled = reach;
    for (int i = 0; i < rings; ++i) {
      for (int j = 0; j < segments; ++j) {
        if (at(reach, i, j) > 0) continue;
        double best = 0;
        for (int di = -1; di <= 1; ++di) {
          for (int dj = -1; dj <= 1; ++dj) best = std::max(best, at(reach, i + di, j + dj));
        }
        at(filled, i, j) = best;
      }
    }
    reach.swap(filled);
  }
  std::vector<double> widest(reach.size());
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      double best = 0;
      for (int di = -2; di <= 2; ++di) {
        for (int dj = -2; dj <= 2; ++dj) best = std::max(best, at(reach, i + di, j + dj));
      }
      at(widest, i, j) = best;
    }
  }
  std::vector<double> smooth(reach.size());
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      double sum = 0;
      for (int di = -1; di <= 1; ++di) {
        for (int dj = -1; dj <= 1; ++dj) sum += at(widest, i + di, j + dj);
      }
      at(smooth, i, j) = std::max(sum / 9, at(reach, i, j)) + options.clearance;
    }
  }

  // The shell through the grid's corners (each corner takes the cells around it at their most),
  // faces wherever all of a quad's corners lie above the rim.
  TriangleMesh mesh;
  std::vector<std::uint8_t> above;
  for (int i = 0; i <= rings; ++i) {
    const double polar = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double azimuth = 2 * M_PI * j / segments;
      const double r = std::max({at(smooth, i - 1, j - 1), at(smooth, i - 1, j), at(smooth, i, j - 1), at(smooth, i, j)});
      const Vec3 p = Add(centre, Scale({std::sin(polar) * std::sin(azimuth), std::cos(polar), std::sin(polar) * std::cos(azimuth)}, r));
      mesh.vertices.insert(mesh.vertices.end(), {float(p[0]), float(p[1]), float(p[2])});
      above.push_back(under_hat(p) ? 1 : 0);
    }
  }
  const auto vertex = [&](int i, int j) { return std::uint32_t(i * segments + ((j % segments) + segments) % segments); };
  // The rim on its plane: down each meridian, the first vertex below the rim moves up to where
  // the meridian crosses it, so that the rim is a line and not the grid's staircase.
  const auto rim_height = [&](const float* p) { return double(p[1]) - (rim_front + (double(p[2]) - brows[2]) * slope); };
  for (int j = 0; j < segments; ++j) {
    for (int i = 1; i <= rings; ++i) {
      const std::uint32_t upper = vertex(i - 1, j), lower = vertex(i, j);
      if (!above[upper]) break;
      if (above[lower]) continue;
      float* a = &mesh.vertices[3 * upper];
      float* b = &mesh.vertices[3 * lower];
      const double ha = rim_height(a), hb = rim_height(b), t = ha / (ha - hb);
      for (int k = 0; k < 3; ++k) b[k] = float(a[k] + t * (b[k] - a[k]));
      above[lower] = 1;
      break;
    }
  }
  // A quad whose corners are all on or above the rim gives two triangles; one with three, the
  // triangle of those three, which closes the rim between meridians.
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      const std::uint32_t corners[4] = {vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1)};
      int count = 0;
      for (std::uint32_t c : corners) count += above[c];
      if (count == 4) {
        if (i > 0) mesh.faces.insert(mesh.faces.end(), {corners[0], corners[1], corners[3]});  // The pole's row collapses to a point.
        mesh.faces.insert(mesh.faces.end(), {corners[1], corners[2], corners[3]});
      } else if (count == 3) {
        for (std::uint32_t c : corners) {
          if (above[c]) mesh.faces.push_back(c);
        }
      }
    }
  }
  if (mesh.faces.empty()) throw ValueError("hat: no part of the shell lies above the rim");
  // Only the vertices the faces use.
  std::vector<std::int64_t> renumbered(mesh.num_vertices(), -1);
  std::vector<float> used;
  for (std::uint32_t& f : mesh.faces) {
    if (renumbered[f] < 0) {
      renumbered[f] = std::int64_t(used.size() / 3);
      used.insert(used.end(), mesh.vertices.begin() + 3 * std::ptrdiff_t(f), mesh.vertices.begin() + 3 * std::ptrdiff_t(f) + 3);
    }
    f = std::uint32_t(renumbered[f]);
  }
  mesh.vertices.swap(used);
  OrientOutwards(mesh, 0, centre);
  return mesh;
}

TriangleMesh TubeMesh(const std::vector<std::array<double, 3>>& points, double radius, bool closed, int sides) {
  if (points.size() < 2 || !(radius > 0) || sides < 3) throw ValueError("tube: at least 2 points, a positive radius and 3 sides are needed");
  const std::size_t n = points.size();
  TriangleMesh mesh;
  // A frame carried along the curve (parallel transport), so that the rings do not twist.
  Vec3 normal{};
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3& previous = points[k == 0 ? (closed ? n - 1 : 0) : k - 1];
    const Vec3& next = points[k + 1 == n ? (closed ? 0 : n - 1) : k + 1];
    const Vec3 tangent = NormalizedOr(Sub(next, previous), {0, 1, 0});
    if (k == 0) {
      const Vec3 any = std::abs(tangent[1]) < 0.9 ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
      normal = NormalizedOr(Cross(tangent, any), {1, 0, 0});
    } else {
      normal = NormalizedOr(Sub(normal, Scale(tangent, Dot(normal, tangent))), normal);
    }
    const Vec3 binormal = Cross(tangent, normal);
    for (int s = 0; s < sides; ++s) {
      const double a = 2 * M_PI * s / sides;
      const Vec3 p = Add(points[k], Add(Scale(normal, radius * std::cos(a)), Scale(binormal, radius * std::sin(a))));
      mesh.vertices.insert(mesh.vertices.end(), {float(p[0]), float(p[1]), float(p[2])});
    }
  }
  const std::size_t rings = closed ? n : n - 1;
  for (std::size_t k = 0; k < rings; ++k) {
    const std::size_t l = (k + 1) % n;
    for (int s = 0; s < sides; ++s) {
      const int t = (s + 1) % sides;
      const auto a = std::uint32_t(k * sides + s), b = std::uint32_t(k * sides + t), c = std::uint32_t(l * sides + t), d = std::uint32_t(l * sides + s);
      mesh.faces.insert(mesh.faces.end(), {a, b, c, a, c, d});
    }
  }
  // Each face turned away from the curve point of its ring.
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    std::uint32_t* v = &mesh.faces[3 * f];
    auto at = [&](std::uint32_t i) { return Vec3{mesh.vertices[3 * i], mesh.vertices[3 * i + 1], mesh.vertices[3 * i + 2]}; };
    const Vec3 a = at(v[0]), b = at(v[1]), c = at(v[2]);
    const Vec3 middle = Scale(Add(points[v[0] / sides], points[v[2] / sides]), 0.5);
    if (Dot(Cross(Sub(b, a), Sub(c, a)), Sub(Scale(Add(Add(a, b), c), 1.0 / 3), middle)) < 0) std::swap(v[1], v[2]);
  }
  return mesh;
}

TriangleMesh GlassesMesh(const ProceduralHead& head, double radius) {
  if (head.landmarks.empty()) throw ValueError("glasses: the head has no landmarks to sit on");
  if (!(radius > 0 && radius < 0.01)) throw ValueError("glasses: the frame's radius must be in (0, 0.01) metres");
  // dlib numbering: 36-41 the eye on the image's left (the person's right, -x), 42-47 the other;
  // 27 the top of the nose's bridge; 0 and 16 the face's outline at the ears.
  const Vec3 eyes[2] = {LandmarkMean(head, 36, 41), LandmarkMean(head, 42, 47)};
  const Vec3 bridge = LandmarkMean(head, 27, 27);
  const Vec3 ears[2] = {LandmarkMean(head, 0, 0), LandmarkMean(head, 16, 16)};
  constexpr double kForward = 0.017, kRimWidth = 0.024, kRimHeight = 0.019;
  // A point pushed out of the head to lie `radius` and a millimetre above its surface.
  const auto off_the_head = [&](Vec3 p) {
    if (!head.distance) return p;
    for (int step = 0; step < 8; ++step) {
      const float q[3] = {float(p[0]), float(p[1]), float(p[2])};
      const double d = head.distance->Distance(q);
      if (d >= radius + 0.001) break;
      float n[3];
      head.distance->Normal(q, n);
      p = Add(p, Scale({n[0], n[1], n[2]}, radius + 0.001 - d));
    }
    return p;
  };
  TriangleMesh mesh;
  Vec3 inner[2], outer[2];
  for (int e = 0; e < 2; ++e) {
    const Vec3 centre{eyes[e][0], eyes[e][1], eyes[e][2] + kForward};
    const double outwards = eyes[e][0] < 0 ? -1 : 1;
    std::vector<Vec3> rim;
    for (int k = 0; k < 32; ++k) {
      const double a = 2 * M_PI * k / 32;
      rim.push_back(off_the_head({centre[0] + kRimWidth * std::cos(a), centre[1] + kRimHeight * std::sin(a), centre[2]}));
    }
    AppendMesh(mesh, TubeMesh(rim, radius, true));
    inner[e] = {centre[0] - outwards * kRimWidth, centre[1] + 0.004, centre[2]};
    outer[e] = {centre[0] + outwards * kRimWidth, centre[1] + 0.004, centre[2]};
    // The temple: from the rim's outer edge round the side of the head to above the ear.
    const Vec3 ear = ears[e];
    std::vector<Vec3> temple;
    for (int k = 0; k <= 12; ++k) {
      const double t = k / 12.0;
      Vec3 p{outer[e][0] + t * (ear[0] - outer[e][0]), outer[e][1] + t * (ear[1] + 0.012 - outer[e][1]), outer[e][2] + t * (ear[2] - 0.01 - outer[e][2])};
      temple.push_back(off_the_head(p));
    }
    AppendMesh(mesh, TubeMesh(temple, radius, false));
  }
  std::vector<Vec3> nose{inner[0], off_the_head({bridge[0], bridge[1] + 0.004, bridge[2] + 0.006}), inner[1]};
  std::vector<Vec3> smooth_nose;
  for (int k = 0; k <= 8; ++k) {
    const double t = k / 8.0;  // A quadratic Bezier through the bridge.
    smooth_nose.push_back(Add(Add(Scale(nose[0], (1 - t) * (1 - t)), Scale(nose[1], 2 * t * (1 - t))), Scale(nose[2], t * t)));
  }
  AppendMesh(mesh, TubeMesh(smooth_nose, radius, false));
  return mesh;
}

WornMesh WornHat(const ProceduralHead& head, const HairModel& hair, const std::array<float, 3>& colour) { return {"hat", HatMesh(head, hair), colour}; }

WornMesh WornGlasses(const ProceduralHead& head) { return {"glasses", GlassesMesh(head), {0.02f, 0.02f, 0.02f}}; }

}  // namespace hair
