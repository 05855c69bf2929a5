// An Embree renderer for scenes with known truth (issue 6): the head mesh with a textured skin,
// the hair as round curves with a radius and Kajiya-Kay shading (colour from root to tip), a
// key light with shadows and a fill light, and a textured room around them, so that structure from motion
// finds features as it would in a video. Per pixel it also gives the truth: hair mask, person mask
// (head and hair), depth, and the hair's 2D orientation.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formats/camera_geometry.h"
#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "synth/procedural_head.h"

namespace hair {

/// Something the person wears (a hat, glasses: scenes/wear.h): drawn in a colour of its own with
/// a fine texture, part of the person mask and not of the hair mask.
struct WornMesh {
  std::string name;  // "hat", "glasses": for scene.json.
  TriangleMesh mesh;
  std::array<float, 3> colour{0.12f, 0.16f, 0.35f};  // Linear RGB albedo.
};

struct RenderOptions {
  /// Strand radius, metres. A model's strand stands for many hairs (10,000 strands against a real
  /// head's 100,000), so it is drawn thicker than one hair (40 to 80 micrometres).
  double hair_radius = 0.0004;
  /// Linear RGB albedos: hair at the root and at the tip, skin.
  std::array<float, 3> root_colour{0.09f, 0.055f, 0.03f}, tip_colour{0.30f, 0.20f, 0.10f};
  std::array<float, 3> skin_colour{0.78f, 0.56f, 0.45f};
  /// Towards the key light, in the world (normalised); its intensity, and the ambient light. The
  /// key light casts shadows.
  std::array<double, 3> light_direction{0.35, 0.75, 0.55};
  double light_intensity = 2.6, ambient = 0.30;
  /// A fill light from the other side, without shadows (0: none).
  std::array<double, 3> fill_direction{-0.6, 0.3, 0.5};
  double fill_intensity = 0.6;
  bool shadows = true;
  /// The room around the scene: fixed in the world, or fixed to the camera (a fixed camera
  /// filming a turning head: the background does not move in the image).
  bool room_follows_camera = false;
  /// Without the room the background is a plain light grey (pictures of meshes).
  bool room = true;
  /// Antialiasing: n x n samples per pixel.
  int samples_per_side = 2;
  /// Exposure multiplier, and Gaussian sensor noise (standard deviation, 8-bit levels).
  double exposure = 1.0, noise = 0.0;
  /// Worker threads; 0 uses every core.
  int jobs = 0;
  /// Facial landmarks of the head (dlib numbering, metres): when given, eyes, brows, lips and
  /// nostrils are painted on the skin around them, so that a face detector finds the face as it
  /// would on a person (issue 7 detects dlib's 68 landmarks on the frames).
  std::vector<Landmark> face_landmarks;
  /// What the person wears over the head and face.
  std::vector<WornMesh> wear;

  void Check() const;
};

/// What changes from frame to frame of one scene.
struct FrameSettings {
  /// A second pose: the image averages `blur_samples` views between the two (motion blur); the
  /// truth is the first pose's.
  std::optional<std::array<double, 16>> blur_to;
  int blur_samples = 4;
  double exposure = 1.0;  // Times RenderOptions::exposure.
  std::uint64_t noise_seed = 1;
};

struct RenderedFrame {
  cv::Mat image;        // CV_8UC3, BGR, sRGB.
  cv::Mat hair_mask;    // CV_8U: 255 where the first surface at the pixel centre is hair.
  cv::Mat person_mask;  // CV_8U: 255 where it is hair or head.
  cv::Mat depth;        // CV_32F: camera z of that surface, metres; 0 where there is none.
  cv::Mat orientation;  // CV_32F: the hair's direction in the image, radians in [0, pi) (x right, y down); NaN off the hair.
};

class HairRenderer {
 public:
  /// Either may be null (a scene of only the head, or only the hair). Throws ValueError on bad
  /// geometry and IoError when Embree cannot start.
  HairRenderer(const TriangleMesh* head, const HairModel* hair, const RenderOptions& options);
  ~HairRenderer();
  HairRenderer(const HairRenderer&) = delete;
  HairRenderer& operator=(const HairRenderer&) = delete;

  /// Renders one view. Deterministic: the same inputs give the same images.
  RenderedFrame Render(const CameraIntrinsics& intrinsics, const std::array<double, 16>& world_to_camera, const FrameSettings& frame = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};


}  // namespace hair
