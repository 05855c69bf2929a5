// Global deformation of a retrieved style's rough mesh M_i towards the rough hair shape X_h (the
// paper, section D, "View Correction and Global Deformation"), by deformable registration in the
// manner of Allen et al. 2003: an affine transform per vertex, found by iterated closest points
// with three terms,
//   data        each vertex of M_i' to its closest point on X_h (when near, facing alike, and not
//               on X_h's open border from the side: X_h ends where the views or the hair mask
//               end, not where the hair does, so a vertex beyond the border has no match), and
//               each vertex of X_h to its nearest vertex of M_i' (so that M_i' covers X_h);
//   smoothness  neighbouring vertices' transforms alike (Frobenius norm of the difference);
//   stay        each transform near the identity (weak: it only decides what no data reaches),
// coarse to fine: the smoothness weight falls from level to level. The transforms live on a
// deformation graph: M_i's vertices grouped by a grid of `node_spacing` cells, one transform per
// group, neighbours where a mesh edge joins two groups (every vertex its own node at spacing 0,
// Allen's form; a 5,500-vertex rough mesh then took 0.4 to 1 s a factorisation, 16 of them a
// style). With the closest points fixed, each iteration is a linear least-squares problem whose
// three coordinate rows share one sparse normal matrix, so it is solved by one sparse Cholesky
// factorisation (Eigen) and three solves.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "formats/mesh.h"
#include "formats/vec3.h"

namespace hair {

/// x -> A x + t, stored row-major as {a00 a01 a02 t0, a10 a11 a12 t1, a20 a21 a22 t2}.
struct AffineMap {
  std::array<double, 12> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  Vec3 Apply(const Vec3& x) const;
  Vec3 ApplyLinear(const Vec3& v) const;
};

struct RegistrationOptions {
  /// Smoothness weight per level, coarse to fine, in the registration's normalised units (the
  /// mesh scaled to unit RMS radius; each data match weighs 1).
  std::vector<double> smoothness{50, 10, 2, 0.5};
  /// Closest-point iterations per level.
  int iterations_per_level = 4;
  /// A vertex farther than this from X_h has no data term (metres).
  double match_distance = 0.04;
  /// A match counts only when the vertex normal and the face normal agree to this cosine.
  double normal_agreement = 0.3;
  /// Weight of the term from X_h's vertices to their nearest vertex of M_i', in all (it is
  /// spread over X_h's vertices so that it weighs this much per vertex of M_i'). Off by default,
  /// as in Allen et al.: X_h holds whatever the hair masks called hair (shoulders, the face's
  /// edge), and pulling M_i' over all of it made the CI scene's output worse (Table 1 IoU 0.455
  /// at 0.5 against 0.530 at 0).
  double reverse_weight = 0;
  /// Weight of each transform's distance to the identity (per vertex of its node).
  double stay_weight = 1e-3;
  /// Deformation graph cell, metres (0: a node per vertex).
  double node_spacing = 0.015;

  void Check() const;
};

struct RegistrationResult {
  std::vector<AffineMap> transforms;  // Per source vertex (its node's), in metres.
  std::size_t nodes = 0;              // Of the deformation graph.
  TriangleMesh deformed;              // M_i': the source with each vertex moved by its transform.
  /// RMS distance of the matched vertices to X_h (metres) before and after, and the fraction of
  /// vertices matched at the end.
  double rms_before = 0, rms_after = 0, matched_fraction = 0;
};

/// Registers `source` (M_i) to `target` (X_h). Deterministic. A source without vertices or a
/// target without faces gives identity transforms. `offsets` (empty, or one per source vertex,
/// metres): vertex i is matched to its closest point on the target moved this far out along the
/// face's normal. A rough mesh lies outside its strands (voxels around every strand vertex, then a
/// closing), while X_h is the hair's own surface: without the offset the registration would pull
/// the strands in by that much (on the CI scene's styles 6 to 12 mm).
RegistrationResult RegisterMesh(const TriangleMesh& source, const TriangleMesh& target, const RegistrationOptions& options,
                                const std::vector<double>& offsets = {});

/// Unit vertex normals, area-weighted from the faces (zero for a vertex in no face).
std::vector<Vec3> VertexNormals(const std::vector<Vec3>& vertices, const std::vector<std::uint32_t>& faces);
/// The vertices of `mesh` as Vec3.
std::vector<Vec3> MeshVertices(const TriangleMesh& mesh);
/// `mesh` with its vertices replaced by `vertices` (same count).
TriangleMesh WithVertices(const TriangleMesh& mesh, const std::vector<Vec3>& vertices);
/// Per face of `mesh`: 1 when one of its vertices lies on an edge that only one face uses.
std::vector<std::uint8_t> BorderFaces(const TriangleMesh& mesh);
/// Each vertex's neighbours along the faces' edges, sorted.
std::vector<std::vector<std::uint32_t>> VertexNeighbours(const TriangleMesh& mesh);

}  // namespace hair
