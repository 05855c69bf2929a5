// The procedural generic head: built by code in the canonical head frame (USC-HairSalon's:
// metres, y up, face towards +z, centre near (0, 1.72, 0)), so that no third-party mesh ships with
// the product. An implicit surface (smooth union of ellipsoids for cranium, face and jaw, nose and
// ears, and a neck) is sampled into an OpenVDB level set, which gives both the watertight mesh
// (OpenVDB's volumeToMesh) and the signed distance used for collision.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formats/mesh.h"

namespace hair {

/// Shape parameters, as factors of the default head (1 = default). Reconstruction fits these to
/// a person (the paper, section C).
struct HeadShape {
  double width = 1.0;     // Left-right size of the whole head.
  double height = 1.0;    // Vertical size of the whole head.
  double depth = 1.0;     // Front-back size of the whole head.
  double forehead = 1.0;  // Forward bulge of the forehead.
  double jaw = 1.0;       // Width of the jaw and cheeks.
  double chin = 1.0;      // Length of the chin (how far the face extends down).
  double neck = 1.0;      // Thickness of the neck.

  /// Throws ValueError unless every factor is in [0.5, 2].
  void Check() const;
};

struct ProceduralHeadOptions {
  HeadShape shape;
  /// Voxel size of the level set and the mesh, metres.
  double voxel_size = 0.0025;
  /// Number of scalp root points (uniform by area).
  int num_roots = 10'000;
  /// Seed of the root placement; every style of a database shares the roots of one seed.
  std::uint64_t root_seed = 20180801;

  void Check() const;
};

/// Names of the 66 landmarks: dlib's 68-point scheme without the two inner mouth corners (60 and
/// 64), as the paper uses (49 inner face points, 17 on the contour and the ears).
struct Landmark {
  int dlib_index = 0;        // 0..67 in dlib's shape_predictor_68 numbering.
  std::array<float, 3> position{};  // Metres, on the surface.
};

class HeadDistance;

struct ProceduralHead {
  HeadShape shape;
  TriangleMesh mesh;                        // Watertight, counter-clockwise outward.
  std::vector<std::uint8_t> scalp_vertex;   // Per mesh vertex: 1 on the scalp.
  std::vector<float> roots;                 // #R by 3 root positions on the scalp, metres.
  std::vector<float> root_normals;          // #R by 3 outward unit normals.
  std::vector<Landmark> landmarks;          // 66, in dlib order.
  std::shared_ptr<const HeadDistance> distance;  // Signed distance to the head surface.

  std::size_t num_roots() const { return roots.size() / 3; }
};

/// Signed distance to the head (negative inside), from the OpenVDB level set; thread-safe.
/// Beyond the level set's narrow band it returns +/- the band width.
class HeadDistance {
 public:
  virtual ~HeadDistance() = default;
  /// Metres; trilinear interpolation of the level set.
  virtual float Distance(const float p[3]) const = 0;
  /// Unit outward normal (normalised central-difference gradient).
  virtual void Normal(const float p[3], float normal[3]) const = 0;
  /// Width of the narrow band, metres: distances are exact within it.
  virtual float band_width() const = 0;
};

/// The analytic implicit function the level set samples: metres, negative inside. Slower than
/// the level set but defined everywhere (used to build it and to place landmarks).
double HeadImplicitDistance(const HeadShape& shape, const double p[3]);

/// The canonical head centre (0, 1.72, 0): shape factors scale about it.
constexpr std::array<double, 3> kHeadCentre{0.0, 1.72, 0.0};
/// The default head's cranium: the ellipsoid its skull is built from (centre and semi-axes,
/// metres, canonical frame; the USC head's skull spans x +-0.099, y up to 1.887, z -0.12 .. 0.11).
constexpr std::array<double, 3> kCraniumCentre{0.0, 1.757, -0.006};
constexpr std::array<double, 3> kCraniumRadii{0.097, 0.130, 0.114};

/// The 66 landmarks of the head of `shape` (as BuildProceduralHead places them, without building
/// the level set: a few milliseconds). Throws ValueError when a landmark's ray misses the surface.
std::vector<Landmark> ProceduralHeadLandmarks(const HeadShape& shape);

/// Builds the head; deterministic for the options.
ProceduralHead BuildProceduralHead(const ProceduralHeadOptions& options);

/// True on the scalp: above a hairline that runs from the forehead over the temples and above the
/// ears to the nape, away from the ears. `p` in metres, canonical frame.
bool IsScalp(const HeadShape& shape, const float p[3]);

/// Writes head.obj (mesh), roots.obj (root points and normals as v / vn) and head.json (shape,
/// landmarks) into `folder`, atomically each.
void WriteProceduralHead(const ProceduralHead& head, const std::string& folder);

}  // namespace hair
