// The fixed scene sets (issue 6) that the accuracy benchmarks and end-to-end tests render: each
// scene names a style of the default procedural database (seed 1, so the style is also in any
// `hairindex synth` database of that seed), a camera path, a view range, a hair colour and a light.
//   ci:        3 scenes of 40 frames at 320 x 240 (renders within CI's time);
//   benchmark: 12 scenes of 80 frames at 640 x 480: short to long hair, straight to curly, both
//              path kinds, view ranges from 90 to 150 degrees;
//   heads:     4 heads of other shapes with short hair (part C's fit);
//   profile:   4 scenes that show the face little or not at all (issue 21): three-quarter view to
//              past profile, a turning and nodding head, the back, the other side;
//   wear:      4 scenes of a person in a hat, glasses or both (issue 21), and one without for
//              comparison, 48 frames at 480 x 360;
//   phone:     2 scenes of phone footage (issue 21), 640 x 360 rendered: 20 s at 60 fps written
//              as a 3840 x 2160 video, and a 30 fps selfie of 20 s that goes on still for 100 s;
//   train:     30 scenes of 12 frames at 640 x 480 of styles no other set uses: the hair network's
//              rendered training frames (issue 17), with `hairrecon render-set train --crops`.
#pragma once

#include "synth/procedural_head.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "base/progress.h"
#include "scenes/render_scene.h"

namespace hair {

struct SceneSpec {
  std::string name;
  std::uint64_t style_index = 0;  // In the default database of seed 1 (DefaultDatabaseStyle(1, i)).
  CameraPathKind path = CameraPathKind::kSelfie;
  int frames = 40, width = 320, height = 240;
  double view_range = 120;  // Degrees, centred on `view_centre`.
  std::array<float, 3> root_colour{0.09f, 0.055f, 0.03f}, tip_colour{0.30f, 0.20f, 0.10f};
  std::array<double, 3> light{0.35, 0.75, 0.55};
  int strands = 10'000, vertices = 24;
  /// The head's shape (the procedural head's factors; the style is grown on that head).
  HeadShape head_shape;
  double view_centre = 0;  // Degrees of azimuth (0: the face; 90: the head's left side, +x).
  double pitch = 5;        // Degrees: the path's elevation (selfie) or nodding amplitude (interview).
  /// What the person wears (scenes/wear.h): a knitted hat over the hair, in `hat_colour`
  /// (linear RGB), and black glasses.
  bool hat = false, glasses = false;
  std::array<float, 3> hat_colour{0.10f, 0.13f, 0.32f};
  /// Phone footage (issue 21): the frame rate, motion blur, the video's size (0: the rendered
  /// size; frames scaled up to it) and seconds the video holds its last frame.
  double fps = 10;
  bool blur = true;
  int video_width = 0, video_height = 0;
  double still_seconds = 0;

  SceneOptions Options() const;
};

/// The sets' names, as SceneSet takes them: "ci, benchmark, heads, profile, wear, phone, train".
std::string SceneSetNames();

/// One of SceneSetNames(); throws ValueError otherwise.
std::vector<SceneSpec> SceneSet(const std::string& name);

/// Renders every scene of the set into output/<scene name>/, with set.json listing them. A scene
/// whose folder already holds a scene.json is kept (delete it to render it again). Progress:
/// frames done / total over the set.
void RenderSceneSet(const std::string& name, const std::filesystem::path& output, const ProgressCallback& progress = {});

}  // namespace hair
