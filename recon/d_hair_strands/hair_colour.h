// Hair colour (the paper, section D, "Hair Texture"): each strand vertex takes the colour averaged
// over the frames that see it, and the vertices no frame sees take the average of the seen ones.
// A frame sees a vertex when it projects inside the frame onto a pixel the hair mask calls hair
// and lies no farther than `visibility_tolerance` behind the frame's depth there (the depth maps
// stand in for occlusion). Colours are averaged in linear RGB (the frames are sRGB).
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <vector>

#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/vec3.h"

namespace hair {

struct HairColourOptions {
  double visibility_tolerance = 0.01;  // Metres.
  double min_hair_probability = 0.5;

  void Check() const;
};

struct HairColourReport {
  std::size_t vertices = 0, seen = 0;  // Vertices, and those some frame saw.
  Vec3 mean_linear_rgb{0, 0, 0};       // Of the seen vertices (what the unseen get).
};

/// Sets `hair.colors`. Per camera of `rig`: `images` (8-bit BGR, sRGB), `hair_probability`
/// (CV_32F), `used` (0: left out) and `depths` (CV_32F camera z, 0 for none). No vertex seen:
/// the colours stay as they were. Throws ValueError on mismatched inputs.
HairColourReport ColourHair(HairModel& hair, const CameraRig& rig, const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& hair_probability,
                            const std::vector<int>& used, const std::vector<cv::Mat>& depths, const HairColourOptions& options);

}  // namespace hair
