// Part C of the paper ("Face Model"), second step: the fitted head's texture from the frames
// (issue 19). A cylindrical atlas about the head's vertical axis (u: azimuth, the seam at the
// back; v: height); each texel takes the colour of the frames that see its point (facing the
// camera, in front of the depth map, on the person, not hair), averaged in linear RGB with weights that fall
// with the angle to the surface normal, so that the frames blend without seams; texels no frame
// sees take the mean skin colour, as in the paper.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include "formats/cameras.h"
#include "formats/mesh.h"

namespace hair {

struct HeadTextureOptions {
  /// The atlas, pixels (2:1: 360 degrees of azimuth by the head's height).
  int width = 1024, height = 512;
  /// Every n-th registered frame is looked at (neighbours see nearly the same).
  int frame_step = 2;
  /// A pixel whose hair probability is above this is not skin.
  float max_hair_probability = 0.4f;
  /// A point farther behind the frame's depth map than this is hidden, metres.
  double depth_tolerance = 0.012;
  /// A frame sees a point when the cosine of the angle between its normal and the view ray is at
  /// least this; the frames' weights are that cosine to this power.
  double min_facing = 0.25;
  double blend_power = 4;

  void Check() const;
  nlohmann::json ToJson() const;
};

struct HeadTexture {
  cv::Mat atlas;                               // CV_8UC3 BGR, sRGB.
  /// Per face corner (3 per face), (u, v) in the atlas, v = 0 at the top row. A face across the
  /// seam has u beyond 1 on its corners past it (the atlas repeats).
  std::vector<float> corner_uv;
  std::vector<std::uint8_t> vertex_rgb;        // Per vertex, sRGB, the same colours as the atlas.
  std::array<double, 3> skin_linear_rgb{};     // Mean of the seen texels: the unseen take it.
  double seen_fraction = 0;                    // Of the atlas's texels that the mesh covers.
  std::size_t frames_used = 0;
  double seconds = 0;
};

/// Textures `mesh` (head frame) from the frames of `rig`: `images` (BGR), `hair` (CV_32F hair
/// probability, or empty: none), `depths` (CV_32F camera depth, metres, 0: none) and `person`
/// (CV_8U, 0 off the person: the background where the generic head is wider than the person's;
/// or empty: none) per camera.
/// `centre` is the head's centre (the cylinder's axis is vertical through it). Throws ValueError
/// on sizes that do not match.
HeadTexture TextureHead(const TriangleMesh& mesh, const std::array<double, 3>& centre, const CameraRig& rig, const std::vector<cv::Mat>& images,
                        const std::vector<cv::Mat>& hair, const std::vector<cv::Mat>& depths, const std::vector<cv::Mat>& person,
                        const HeadTextureOptions& options);

/// Writes FOLDER/head.obj (with its texture coordinates and `mtllib head.mtl`), head.mtl,
/// head_texture.png and head.ply (binary, with the vertex colours), each atomically.
void WriteTexturedHead(const TriangleMesh& mesh, const HeadTexture& texture, const std::filesystem::path& folder);

/// The per-vertex sRGB colours (3 per vertex) of a head.ply as WriteTexturedHead writes it for a
/// mesh of `vertices` vertices; empty for any other file (the generic head has none). Throws
/// IoError when the file cannot be read.
std::vector<std::uint8_t> ReadHeadVertexColours(const std::filesystem::path& path, std::size_t vertices);

}  // namespace hair
