// What a person wears on the head, for scenes with known truth (issue 21: "hats and glasses"): a
// knitted hat pulled over the hair and a pair of glasses, as triangle meshes in the canonical head
// frame (procedural_head.h). The renderer draws them as part of the person and not as hair, so
// the truth's hair masks leave them out, as a person labelling the frames would.
#pragma once

#include <vector>

#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "scenes/render.h"
#include "synth/procedural_head.h"

namespace hair {

struct HatOptions {
  /// The hat's rim at the forehead, metres above the brows' mean height; it falls towards the
  /// nape by `rim_tilt` degrees, as a beanie is worn.
  double rim_above_brows = 0.022;
  double rim_tilt = 22;
  /// How far the hat stands off the hair (or the head, where there is no hair under it), metres.
  double clearance = 0.004;
  /// The angular grid of the shell: polar and azimuthal steps.
  int rings = 64, segments = 128;

  void Check() const;
};

/// A beanie over `head` and the part of `hair` under it: a closed-top shell around the cranium
/// that stands `clearance` outside every strand vertex and the head in its direction, smoothed,
/// cut at the rim. Strands leave it below the rim. Throws ValueError on bad options.
TriangleMesh HatMesh(const ProceduralHead& head, const HairModel& hair, const HatOptions& options = {});

/// A pair of round glasses on `head`'s face from its landmarks: two rims before the eyes, a
/// bridge over the nose, and the temples back to the ears, as tubes of `radius` metres.
/// Throws ValueError when the head has no landmarks.
TriangleMesh GlassesMesh(const ProceduralHead& head, double radius = 0.0016);

/// What the renderer draws: the hat of HatMesh in `colour` (linear RGB), and the glasses of
/// GlassesMesh in near-black, named as the scenes' truth/wear-NAME.ply files are.
WornMesh WornHat(const ProceduralHead& head, const HairModel& hair, const std::array<float, 3>& colour);
WornMesh WornGlasses(const ProceduralHead& head);

/// A tube of `radius` along `points` (metres; `closed`: the last joins the first), `sides`
/// vertices around; its ends are left open.
TriangleMesh TubeMesh(const std::vector<std::array<double, 3>>& points, double radius, bool closed, int sides = 8);

}  // namespace hair
