// The procedural hairstyle generator: strands grown from the scalp roots of the procedural head
// under style parameters. Every style of a database grows from the same root set (as
// USC-HairSalon's do), so strand i of one style and strand i of another start at the same root:
// the correspondence that morphing between styles needs later.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "formats/hair_model.h"
#include "synth/procedural_head.h"

namespace hair {

/// Bumped whenever the generator's output changes for the same inputs: databases record it, and
/// `hairindex synth` resumes only into a database of the same version.
constexpr int kHairstyleGeneratorVersion = 1;

enum class Parting { kNone, kCentre, kSide };
enum class HairTie { kNone, kPonytail, kBun };

/// Every knob of a style. Lengths in metres; factors in [0, 1] unless stated.
struct HairstyleParameters {
  /// A label for people and benchmarks: buzz, crop, bob, shoulder, long, waist, ponytail, bun.
  std::string category = "shoulder";
  /// Strand length by scalp region, metres.
  double length_front = 0.25, length_top = 0.25, length_sides = 0.25, length_back = 0.25, length_crown = 0.25;
  /// Relative random variation of each strand's length.
  double length_jitter = 0.08;
  Parting parting = Parting::kNone;
  /// Position of a side parting along x, metres (positive: the subject's left).
  double parting_offset = 0.03;
  /// Combing bias added to the flow away from the parting (or the crown), any length.
  std::array<double, 3> combing{0.0, 0.0, 0.0};
  /// Pull downwards; 0 lets strands stand off the head, 1 lets them hang.
  double gravity = 1.0;
  /// Resistance to bending: 0 limp, 1 stiff.
  double stiffness = 0.3;
  /// Thickness of the hair layer over the scalp, metres (how far strands keep from the head).
  double volume = 0.006;
  /// How much strands leave the scalp along its normal rather than along it.
  double lift = 0.25;
  /// Curl: helix radius and pitch (rise per turn), metres; radius 0 is straight.
  double curl_radius = 0.0, curl_pitch = 0.02;
  /// Random phase drift of the curl, radians per metre.
  double curl_phase_noise = 2.0;
  /// Waves: planar sine with this amplitude and wavelength, metres; amplitude 0 is none.
  double wave_amplitude = 0.0, wave_length = 0.06;
  /// Length of a fringe over the forehead, metres; 0 is none.
  double fringe_length = 0.0;
  HairTie tie = HairTie::kNone;
  /// Where a ponytail or bun is tied, metres (canonical frame).
  std::array<double, 3> tie_position{0.0, 1.80, -0.13};
  /// Pull of strands towards their clump's centre strand, towards the tips.
  double clumping = 0.0;
  /// Number of clumps over the scalp.
  int clump_count = 300;
  /// Random per-vertex displacement at the tips, metres.
  double frizz = 0.0;
  /// Seed of the per-strand randomness.
  std::uint64_t seed = 1;

  /// Throws ValueError for values outside their ranges.
  void Check() const;
};

void to_json(nlohmann::json& json, const HairstyleParameters& p);

/// Parameters of style `index` of the default database of `seed`: categories cycle through buzz,
/// crop, bob, shoulder, long, waist, ponytail and bun, with random lengths, parting, texture
/// (straight, wavy, curly), fringe, clumping and frizz. Deterministic for (seed, index).
HairstyleParameters DefaultDatabaseStyle(std::uint64_t seed, std::uint64_t index);

struct HairGrowthOptions {
  /// Vertices per strand after uniform arc-length resampling (at least 2).
  int vertices_per_strand = 100;
  /// Growth steps per output vertex (the path is finer than the output, then resampled).
  int steps_per_vertex = 2;

  void Check() const;
};

/// Grows one style: one strand per root of `head`, root first, resampled to uniform arc length.
/// No vertex lies inside the head (checked against its signed distance) or the shoulders.
/// Deterministic for (head, parameters, options).
HairModel GrowHairstyle(const ProceduralHead& head, const HairstyleParameters& parameters, const HairGrowthOptions& options);

/// Signed distance to the body strands collide with: the head's level set and, below it, an
/// analytic neck and shoulders. Metres, negative inside.
float BodyDistance(const ProceduralHead& head, const float p[3]);

}  // namespace hair
