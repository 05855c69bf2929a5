#include "recon/d_hair_strands/regrowth.h"

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <optional>

#include "base/errors.h"
#include "base/timer.h"
#include "recon/d_hair_strands/surface_queries.h"
#include "synth/procedural_head.h"

namespace hair {

using json = nlohmann::json;

void RegrowthOptions::Check() const {
  if (vertices < 2 || vertices > 1000) throw ValueError("regrowth: the vertices per strand must be in [2, 1000]");
  if (!(step > 0.05 && step <= 2)) throw ValueError("regrowth: the step must be in (0.05, 2] voxels");
  if (!(clearance >= 0 && clearance < 0.05)) throw ValueError("regrowth: the head clearance must be in [0, 0.05) metres");
  if (!(root_reach >= 0 && root_reach < 0.2)) throw ValueError("regrowth: the root reach must be in [0, 0.2) metres");
  if (!(root_radius > 0 && root_radius < 100)) throw ValueError("regrowth: the root radius must be in (0, 100) root spacings");
  if (!(min_length >= 0 && min_length < 0.1)) throw ValueError("regrowth: the shortest strand must be in [0, 0.1) metres");
  if (!(guide_pull >= 0 && guide_pull <= 1)) throw ValueError("regrowth: the guide pull must be in [0, 1]");
  if (!(guide_merge_length > 0 && guide_merge_length < 1)) throw ValueError("regrowth: the guide merge length must be in (0, 1) metres");
}

json RegrowthOptions::ToJson() const {
  return {{"vertices", vertices},         {"step_voxels", step},           {"clearance_m", clearance},
          {"root_reach_m", root_reach},    {"root_radius_spacings", root_radius}, {"min_length_m", min_length},
          {"guide_pull", guide_pull}, {"guide_merge_length_m", guide_merge_length}};
}

namespace {

enum class Stop { kLength, kVolume, kTurn };

struct Grown {
  std::vector<Vec3> points;
  Stop stop = Stop::kLength;
  std::size_t moved_out = 0;
};

// `p` moved out of the head to the clearance along the head's normal (a few times: the normal of
// a level set is only first-order right away from its surface). Returns whether it moved.
bool KeepOutOfHead(const HeadSurface& head, double clearance, Vec3& p) {
  if (!head) return false;
  bool moved = false;
  for (int i = 0; i < 8; ++i) {
    const double d = head.distance(p);
    if (d >= clearance) break;
    p += head.normal(p) * (clearance - d + 1e-5);
    moved = true;
  }
  return moved;
}

// A guide strand walked by arc length: At(s) is its point s metres from its root (its tip beyond).
class GuideWalker {
 public:
  GuideWalker(const HairModel& model, std::size_t strand) : model_(model), first_(model.strand_offsets[strand]), end_(model.strand_offsets[strand + 1]) {}
  Vec3 Root() const { return VertexPosition(model_, first_); }
  /// `s` only grows from call to call. `tangent`: the unit direction of the segment there.
  Vec3 At(double s, Vec3* tangent = nullptr) {
    while (first_ + segment_ + 1 < end_) {
      const Vec3 a = VertexPosition(model_, first_ + segment_), b = VertexPosition(model_, first_ + segment_ + 1);
      const double span = Norm(b - a);
      if (start_ + span >= s || first_ + segment_ + 2 == end_) {
        if (tangent) *tangent = Normalized(b - a);
        return span > 0 ? a + (b - a) * (std::clamp(s - start_, 0.0, span) / span) : a;
      }
      start_ += span;
      ++segment_;
    }
    if (tangent) *tangent = {0, 0, 0};
    return VertexPosition(model_, end_ - 1);
  }

 private:
  const HairModel& model_;
  std::size_t first_, end_;
  std::size_t segment_ = 0;
  double start_ = 0;
};

Grown Trace(const OrientationField& field, const StrandRoot& root, const HairModel& guides, const HeadSurface& head, const RegrowthOptions& options) {
  Grown g;
  std::optional<GuideWalker> guide;
  Vec3 gap{0, 0, 0};
  if (root.guide != StrandRoot::kNoGuide && options.guide_pull > 0) {
    guide.emplace(guides, root.guide);
    gap = root.position - guide->Root();
  }
  const double h = options.step * field.voxel_size();
  Vec3 p = root.position;
  KeepOutOfHead(head, options.clearance, p);
  g.points.push_back(p);
  Vec3 previous = Normalized(root.normal);
  // `along`: how far along its guide the strand's target is, advanced by the nominal step, so
  // that a strand held back by the head (its guide runs inside it) still moves along.
  double length = 0, outside = 0, along = 0;
  // Steps shorten where the guide pulls back: at most four times as many as the length needs.
  const std::size_t max_steps = 4 * std::size_t(std::ceil(root.length / h)) + 4;
  for (std::size_t s = 0; s < max_steps && length < root.length; ++s) {
    // Midpoint step along V; near the root, outside the volume, along the previous direction.
    // With a guide, where V points against it (strands of other directions dominate the voxel)
    // the guide's own direction.
    const double remaining = root.length - length;
    const double advance = std::min(h, remaining);
    Vec3 guide_tangent{0, 0, 0}, target{0, 0, 0};
    along += advance;
    if (guide) target = guide->At(along, &guide_tangent) + gap * std::exp(-along / options.guide_merge_length);
    auto direction_at = [&](const Vec3& at, const Vec3& fallback) {
      Vec3 d = field.Direction(at);
      if (Norm(d) == 0) d = fallback;
      if (guide && Norm(guide_tangent) > 0 && Dot(d, guide_tangent) < 0) d = guide_tangent;
      return d;
    };
    Vec3 d = direction_at(p, guide && Norm(guide_tangent) > 0 ? guide_tangent : previous);
    if (s == 0 && Norm(previous) > 0 && Dot(d, previous) < 0) d = Normalized(d - previous * (2 * Dot(d, previous)));
    Vec3 mid_d = direction_at(p + d * (0.5 * h), d);
    if (Dot(mid_d, d) < 0) mid_d = d;
    if (!guide && s > 0 && Dot(mid_d, previous) < 0) {
      g.stop = Stop::kTurn;
      break;
    }
    Vec3 next = p + mid_d * advance;
    if (guide) next = next + (target - next) * options.guide_pull;
    if (KeepOutOfHead(head, options.clearance, next)) ++g.moved_out;
    if (!field.Inside(next)) {
      outside += Norm(next - p);
      if (outside > options.root_reach || length > options.root_reach) {
        g.stop = Stop::kVolume;
        break;
      }
    } else {
      outside = options.root_reach + 1;  // Once inside, leaving the volume ends the strand.
    }
    const double step = Norm(next - p);
    if (!(step > 0)) break;
    previous = Scale(next - p, 1.0 / step);
    length += step;
    p = next;
    g.points.push_back(p);
  }
  return g;
}

// `points` resampled to `count` vertices evenly along its arc length.
std::vector<Vec3> Resample(const std::vector<Vec3>& points, int count) {
  std::vector<double> at(points.size(), 0.0);
  for (std::size_t i = 1; i < points.size(); ++i) at[i] = at[i - 1] + Norm(points[i] - points[i - 1]);
  std::vector<Vec3> out;
  out.reserve(std::size_t(count));
  std::size_t segment = 0;
  for (int k = 0; k < count; ++k) {
    const double s = at.back() * k / (count - 1);
    while (segment + 2 < points.size() && at[segment + 1] < s) ++segment;
    const double span = at[segment + 1] - at[segment];
    const double t = span > 0 ? std::clamp((s - at[segment]) / span, 0.0, 1.0) : 0.0;
    out.push_back(points[segment] + (points[segment + 1] - points[segment]) * t);
  }
  return out;
}

}  // namespace

HairModel GrowStrands(const OrientationField& field, const std::vector<StrandRoot>& roots, const HairModel& guides, const HeadSurface& head,
                      const RegrowthOptions& options, RegrowthReport* report) {
  options.Check();
  const Stopwatch clock;
  for (const StrandRoot& root : roots)
    if (root.guide != StrandRoot::kNoGuide && root.guide >= guides.num_strands()) throw ValueError("regrowth: a root's guide strand is not among the guides");
  std::vector<Grown> grown(roots.size());
  tbb::parallel_for(std::size_t(0), roots.size(), [&](std::size_t r) { grown[r] = Trace(field, roots[r], guides, head, options); });

  HairModel out;
  RegrowthReport local;
  local.roots = roots.size();
  double total = 0;
  for (Grown& g : grown) {
    local.steps_moved_out_of_head += g.moved_out;
    double length = 0;
    for (std::size_t i = 1; i < g.points.size(); ++i) length += Norm(g.points[i] - g.points[i - 1]);
    if (g.points.size() < 2 || length < std::max(options.min_length, 1e-9)) continue;
    std::vector<Vec3> strand = Resample(g.points, options.vertices);
    // The resampled chords cut corners of the traced path: keep them out of the head too.
    for (Vec3& p : strand) KeepOutOfHead(head, options.clearance, p);
    for (const Vec3& p : strand) out.points.insert(out.points.end(), {float(p[0]), float(p[1]), float(p[2])});
    out.strand_offsets.push_back(std::uint32_t(out.num_points()));
    ++local.grown;
    total += length;
    local.stopped_by_volume += g.stop == Stop::kVolume;
    local.stopped_by_length += g.stop == Stop::kLength;
    local.stopped_by_turn += g.stop == Stop::kTurn;
  }
  local.mean_length = local.grown ? total / double(local.grown) : 0;
  local.seconds = clock.Seconds();
  if (report) *report = local;
  return out;
}

HeadSurface HeadSurfaceOf(const HeadDistance& head, const Vec3& shift) {
  HeadSurface surface;
  surface.distance = [&head, shift](const Vec3& p) {
    const float q[3] = {float(p[0] - shift[0]), float(p[1] - shift[1]), float(p[2] - shift[2])};
    return double(head.Distance(q));
  };
  surface.normal = [&head, shift](const Vec3& p) {
    const float q[3] = {float(p[0] - shift[0]), float(p[1] - shift[1]), float(p[2] - shift[2])};
    float n[3];
    head.Normal(q, n);
    const Vec3 normal{n[0], n[1], n[2]};
    return Norm(normal) > 0.5 ? Normalized(normal) : Normalized(p - shift - Vec3{kHeadCentre[0], kHeadCentre[1], kHeadCentre[2]});
  };
  return surface;
}

HeadSurface HeadSurfaceOf(const HeadDistance& head, const Similarity& pose) {
  // p = s R q + t, so q = R^T (p - t) / s, and a canonical distance d is s d in the head frame.
  auto canonical = [pose](const Vec3& p) {
    const Vec3 d = Sub(p, Vec3{pose.translation[0], pose.translation[1], pose.translation[2]});
    std::array<float, 3> q{};
    for (int c = 0; c < 3; ++c)
      q[std::size_t(c)] = float((pose.rotation[std::size_t(c)] * d[0] + pose.rotation[std::size_t(3 + c)] * d[1] + pose.rotation[std::size_t(6 + c)] * d[2]) / pose.scale);
    return q;
  };
  const Vec3 centre = pose.Apply(kHeadCentre);
  HeadSurface surface;
  surface.distance = [&head, pose, canonical](const Vec3& p) { return pose.scale * double(head.Distance(canonical(p).data())); };
  surface.normal = [&head, pose, canonical, centre](const Vec3& p) {
    float n[3];
    head.Normal(canonical(p).data(), n);
    Vec3 normal{};
    for (int r = 0; r < 3; ++r) normal[std::size_t(r)] = pose.rotation[std::size_t(3 * r)] * n[0] + pose.rotation[std::size_t(3 * r + 1)] * n[1] + pose.rotation[std::size_t(3 * r + 2)] * n[2];
    return Norm(normal) > 0.5 ? Normalized(normal) : Normalized(Sub(p, centre));
  };
  return surface;
}

std::vector<StrandRoot> RootsOfStrands(const HairModel& strands) {
  std::vector<StrandRoot> roots;
  for (std::size_t s = 0; s < strands.num_strands(); ++s) {
    const std::size_t first = strands.strand_offsets[s], end = strands.strand_offsets[s + 1];
    if (end <= first) continue;
    StrandRoot root;
    root.position = VertexPosition(strands, first);
    if (end > first + 1) root.normal = Normalized(VertexPosition(strands, first + 1) - root.position);
    root.length = StrandLength(strands, s);
    root.guide = s;
    roots.push_back(root);
  }
  return roots;
}

std::vector<StrandRoot> ScalpRootsWithHair(const std::vector<float>& scalp_roots, const std::vector<float>& scalp_normals, const HairModel& style,
                                           const HairModel& deformed, const RegrowthOptions& options) {
  options.Check();
  if (scalp_normals.size() != scalp_roots.size()) throw ValueError("regrowth: the scalp roots and their normals differ in count");
  if (deformed.num_strands() != style.num_strands()) throw ValueError("regrowth: the deformed style has a different number of strands from the style");
  std::vector<Vec3> style_roots;
  std::vector<std::size_t> strand_of;
  for (std::size_t s = 0; s < style.num_strands(); ++s) {
    if (style.strand_offsets[s + 1] <= style.strand_offsets[s]) continue;
    style_roots.push_back(VertexPosition(style, style.strand_offsets[s]));
    strand_of.push_back(s);
  }
  std::vector<StrandRoot> roots;
  if (style_roots.empty()) return roots;
  const NearestPoints nearest(style_roots);
  // The style's root spacing: the median distance from a root to its nearest other root.
  std::vector<double> spacing;
  std::vector<std::pair<std::size_t, double>> found;
  for (std::size_t i = 0; i < style_roots.size(); ++i) {
    nearest.Nearest(style_roots[i], 2, found);
    if (found.size() == 2) spacing.push_back(std::sqrt(found[1].second));
  }
  double radius = 0.01;
  if (!spacing.empty()) {
    std::nth_element(spacing.begin(), spacing.begin() + std::ptrdiff_t(spacing.size() / 2), spacing.end());
    radius = options.root_radius * spacing[spacing.size() / 2];
  }
  for (std::size_t r = 0; r < scalp_roots.size() / 3; ++r) {
    const Vec3 p{scalp_roots[3 * r], scalp_roots[3 * r + 1], scalp_roots[3 * r + 2]};
    nearest.Nearest(p, 1, found);
    if (found.empty() || std::sqrt(found[0].second) > radius) continue;
    StrandRoot root;
    root.position = p;
    root.normal = Normalized(Vec3{scalp_normals[3 * r], scalp_normals[3 * r + 1], scalp_normals[3 * r + 2]});
    root.guide = strand_of[found[0].first];
    root.length = StrandLength(deformed, root.guide);
    roots.push_back(root);
  }
  return roots;
}

}  // namespace hair
