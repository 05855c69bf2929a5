// A small rendered scene for the stage tests: the test head (synth/test_head.h) with a style of
// the seed-1 database, rendered along a selfie arc without a video. One place for the set-up the
// tests of several layers share.
#pragma once

#include <cstdint>
#include <filesystem>

#include "scenes/render_scene.h"
#include "synth/hairstyle_generator.h"
#include "synth/test_head.h"

namespace hair::testing {

struct TestSceneOptions {
  std::uint64_t style_index = 2;  // Categories cycle buzz, crop, bob, shoulder, long, waist, ponytail, bun.
  int vertices_per_strand = 24;
  int frames = 5, width = 320, height = 240;
  double azimuth_min = -120, azimuth_max = 120;  // Degrees, 0 in front of the face.
  bool paint_face = false;  // The head's landmarks painted as a face, which dlib finds.
};

/// Renders the scene into `folder` (which must not exist or be an earlier scene).
inline void RenderTestScene(const TestSceneOptions& o, const std::filesystem::path& folder) {
  const ProceduralHead& head = TestHead(3000);
  HairGrowthOptions growth;
  growth.vertices_per_strand = o.vertices_per_strand;
  const HairModel hair = GrowHairstyle(head, DefaultDatabaseStyle(1, o.style_index), growth);
  SceneOptions scene;
  scene.path.frames = o.frames;
  scene.path.width = o.width, scene.path.height = o.height;
  scene.path.azimuth_min = o.azimuth_min, scene.path.azimuth_max = o.azimuth_max;
  scene.write_video = false;
  if (o.paint_face) scene.render.face_landmarks = head.landmarks;
  RenderScene(hair, head.mesh, scene, folder);
}

}  // namespace hair::testing
