// The final strands (the paper, section D, end of "Local Deformation"): grown out of the local
// orientation field V (orientation_field.h) from root points, so that the query strands bend the
// surface layer and no strand enters the head. Each strand starts just above its root, follows V
// (midpoint steps), and stops at the hair volume's border, at its length, or where V turns back;
// a step that would go inside the head is moved out to the clearance. Two uses:
//   * the regrowth: roots on the generic head's scalp (ScalpRootsWithHair picks those where the
//     deformed style has hair, and each takes the length of the style's strand rooted nearest);
//   * the local deformation alone (measured as a step): the deformed strands' own roots.
// Traced through V alone, a strand drifts from the style over its length (V is an average over
// voxels of 3 to 6 mm): on the CI scene the strands traced from the deformed strands' own roots
// lost Table 1 IoU 0.605 -> 0.574 and F1 at 4 mm 0.132 -> 0.051 against them. Each step is therefore
// pulled part of the way back to the deformed strand the new one regrows (its guide), which
// keeps V's local bends and the style's overall shape (benchmarks/RESULTS.md, "Local deformation").
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "formats/hair_model.h"
#include "formats/vec3.h"
#include "recon/a_head_shape/head_alignment.h"
#include "recon/d_hair_strands/orientation_field.h"

namespace hair {

struct RegrowthOptions {
  /// Vertices of each grown strand, evenly spaced along it.
  int vertices = 50;
  /// Tracing step, in voxels of the field.
  double step = 0.5;
  /// A strand starts and stays at least this far above the head's surface, metres.
  double clearance = 0.001;
  /// A strand may run this far outside the hair volume near its root before it must be inside,
  /// metres (the deformed style sits a few millimetres off the scalp where the head frame is off).
  double root_reach = 0.02;
  /// A scalp root grows hair when the style has a root within this factor of the style's median
  /// root spacing.
  double root_radius = 2.0;
  /// Grown strands shorter than this are dropped, metres.
  double min_length = 0.002;
  /// Each step moves the strand this fraction of the way back to its guide strand (the deformed
  /// strand it regrows, at the same arc length), so that it follows V's local bends without
  /// drifting from the deformed style over its length; 0: V alone, as the paper.
  double guide_pull = 0.5;
  /// A scalp root starts this far from its guide's root: the gap closes over this arc length,
  /// metres (exponentially).
  double guide_merge_length = 0.03;

  void Check() const;
  nlohmann::json ToJson() const;
};

/// A root to grow from: where, the outward direction it starts along where V points into the
/// head, and the strand's length, metres.
struct StrandRoot {
  Vec3 position{};
  Vec3 normal{};
  double length = 0;
  /// The strand of GrowStrands' `guides` this one follows; kNoGuide: V alone.
  static constexpr std::size_t kNoGuide = std::size_t(-1);
  std::size_t guide = kNoGuide;
};

/// Signed distance to the head, metres (negative inside), and its outward unit normal; empty: no
/// head to stay out of.
struct HeadSurface {
  std::function<double(const Vec3&)> distance;
  std::function<Vec3(const Vec3&)> normal;
  explicit operator bool() const { return bool(distance); }
};

class HeadDistance;
/// `head` (a level set in the canonical frame) moved by `shift`; beyond the level set's band,
/// where its gradient vanishes, the normal points outward from the head's centre. `head` must
/// outlive the result.
HeadSurface HeadSurfaceOf(const HeadDistance& head, const Vec3& shift = {0, 0, 0});

/// `head` (a level set in its canonical frame) placed by the similarity `pose` (part C's fitted
/// head): distances scale with it, normals turn with it. `head` must outlive the result.
HeadSurface HeadSurfaceOf(const HeadDistance& head, const Similarity& pose);

struct RegrowthReport {
  std::size_t roots = 0, grown = 0;
  std::size_t stopped_by_volume = 0, stopped_by_length = 0, stopped_by_turn = 0;
  std::size_t steps_moved_out_of_head = 0;
  double mean_length = 0;  // Of the grown strands, metres.
  double seconds = 0;
};

/// Grows one strand per root (in order; roots whose strand is too short give none), each pulled
/// towards its guide strand of `guides` where it has one. Deterministic, parallel over roots.
/// Throws ValueError (options, a guide that is not in `guides`).
HairModel GrowStrands(const OrientationField& field, const std::vector<StrandRoot>& roots, const HairModel& guides, const HeadSurface& head,
                      const RegrowthOptions& options, RegrowthReport* report = nullptr);

/// The roots of `scalp_roots` / `scalp_normals` (#R x 3, interleaved) where `style` (undeformed,
/// its strands rooted on the same scalp) has hair: a style root within root_radius times the
/// style's median root spacing. Each takes the length of `deformed`'s strand of the nearest style
/// root, and that strand as its guide (`deformed`: `style` after the deformation, strand for strand).
std::vector<StrandRoot> ScalpRootsWithHair(const std::vector<float>& scalp_roots, const std::vector<float>& scalp_normals, const HairModel& style,
                                           const HairModel& deformed, const RegrowthOptions& options);

/// The roots of `strands` themselves: first vertices, the first segment's direction, the lengths,
/// each strand its own guide.
std::vector<StrandRoot> RootsOfStrands(const HairModel& strands);

}  // namespace hair
