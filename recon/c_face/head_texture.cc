#include "recon/c_face/head_texture.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/timer.h"
#include "formats/camera_geometry.h"
#include "formats/vec3.h"

namespace hair {

namespace fs = std::filesystem;

void HeadTextureOptions::Check() const {
  if (width < 16 || width > 8192 || height < 8 || height > 8192)
    throw ValueError("head texture: the atlas must be 16 to 8192 by 8 to 8192 pixels, got " + std::to_string(width) + " x " + std::to_string(height));
  if (frame_step < 1) throw ValueError("head texture: frame_step must be >= 1, got " + std::to_string(frame_step));
  if (!(min_facing >= 0 && min_facing < 1)) throw ValueError("head texture: min_facing must be in [0, 1), got " + std::to_string(min_facing));
  if (!(depth_tolerance > 0)) throw ValueError("head texture: depth_tolerance must be > 0 metres");
  if (!(blend_power >= 0)) throw ValueError("head texture: blend_power must be >= 0");
}

nlohmann::json HeadTextureOptions::ToJson() const {
  return {{"width", width}, {"height", height}, {"frame_step", frame_step}, {"max_hair_probability", max_hair_probability},
          {"depth_tolerance_m", depth_tolerance}, {"min_facing", min_facing}, {"blend_power", blend_power}};
}

namespace {

float SrgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }
float LinearToSrgb(float c) { return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f; }

std::vector<Vec3> VertexNormals(const TriangleMesh& mesh) {
  std::vector<Vec3> normals(mesh.num_vertices(), Vec3{0, 0, 0});
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const std::uint32_t* t = &mesh.faces[3 * f];
    const Vec3 a{mesh.vertices[3 * t[0]], mesh.vertices[3 * t[0] + 1], mesh.vertices[3 * t[0] + 2]};
    const Vec3 b{mesh.vertices[3 * t[1]], mesh.vertices[3 * t[1] + 1], mesh.vertices[3 * t[1] + 2]};
    const Vec3 c{mesh.vertices[3 * t[2]], mesh.vertices[3 * t[2] + 1], mesh.vertices[3 * t[2] + 2]};
    const Vec3 n = Cross(Sub(b, a), Sub(c, a));  // Area-weighted.
    for (int k = 0; k < 3; ++k) normals[t[k]] = Add(normals[t[k]], n);
  }
  for (Vec3& n : normals) n = NormalizedOr(n, {0, 1, 0});
  return normals;
}

// What the frames see of one surface point: its colour averaged in linear RGB, weight 0 if none.
struct FrameSampler {
  const CameraRig& rig;
  const std::vector<cv::Mat>& images;
  const std::vector<cv::Mat>& hair;
  const std::vector<cv::Mat>& depths;
  const std::vector<cv::Mat>& person;
  const HeadTextureOptions& options;
  std::vector<std::size_t> cameras;
  std::vector<Vec3> centres;
  std::vector<float> linear;  // sRGB byte to linear.

  bool Sample(const Vec3& p, const Vec3& normal, float rgb[3]) const {
    double sum[3] = {0, 0, 0}, weight = 0;
    for (std::size_t i = 0; i < cameras.size(); ++i) {
      const std::size_t c = cameras[i];
      const Vec3 to_camera = Sub(centres[i], p);
      const double facing = Dot(normal, to_camera) / std::max(Norm(to_camera), 1e-9);
      if (facing < options.min_facing) continue;
      const auto uvz = rig.Project(c, p);
      if (uvz[2] <= 0) continue;
      const cv::Mat& image = images[c];
      const double u = uvz[0], v = uvz[1];
      if (u < 0 || v < 0 || u > image.cols - 1.001 || v > image.rows - 1.001) continue;
      const int x = int(u), y = int(v);
      if (!depths.empty() && !depths[c].empty()) {
        const float d = depths[c].at<float>(std::min(y, depths[c].rows - 1), std::min(x, depths[c].cols - 1));
        if (d > 0 && uvz[2] > d + options.depth_tolerance) continue;  // Behind what the frame saw there.
      }
      if (!person.empty() && !person[c].empty() && person[c].at<std::uint8_t>(std::min(y, person[c].rows - 1), std::min(x, person[c].cols - 1)) == 0) continue;
      if (!hair.empty() && !hair[c].empty() && hair[c].at<float>(std::min(y, hair[c].rows - 1), std::min(x, hair[c].cols - 1)) > options.max_hair_probability)
        continue;
      const double fx = u - x, fy = v - y;
      const cv::Vec3b& p00 = image.at<cv::Vec3b>(y, x);
      const cv::Vec3b& p10 = image.at<cv::Vec3b>(y, x + 1);
      const cv::Vec3b& p01 = image.at<cv::Vec3b>(y + 1, x);
      const cv::Vec3b& p11 = image.at<cv::Vec3b>(y + 1, x + 1);
      const double w = std::pow(facing, options.blend_power);
      for (int k = 0; k < 3; ++k) {
        const double value = (1 - fx) * (1 - fy) * linear[p00[2 - k]] + fx * (1 - fy) * linear[p10[2 - k]] + (1 - fx) * fy * linear[p01[2 - k]] +
                             fx * fy * linear[p11[2 - k]];
        sum[k] += w * value;
      }
      weight += w;
    }
    if (weight <= 0) return false;
    for (int k = 0; k < 3; ++k) rgb[k] = float(sum[k] / weight);
    return true;
  }
};

}  // namespace

HeadTexture TextureHead(const TriangleMesh& mesh, const std::array<double, 3>& centre, const CameraRig& rig, const std::vector<cv::Mat>& images,
                        const std::vector<cv::Mat>& hair, const std::vector<cv::Mat>& depths, const std::vector<cv::Mat>& person,
                        const HeadTextureOptions& options) {
  options.Check();
  const Stopwatch clock;
  if (images.size() != rig.frames.size()) throw ValueError("head texture: " + std::to_string(images.size()) + " images for " + std::to_string(rig.frames.size()) + " cameras");
  if (!hair.empty() && hair.size() != rig.frames.size()) throw ValueError("head texture: hair maps do not match the cameras");
  if (!depths.empty() && depths.size() != rig.frames.size()) throw ValueError("head texture: depth maps do not match the cameras");
  if (!person.empty() && person.size() != rig.frames.size()) throw ValueError("head texture: person masks do not match the cameras");
  for (std::size_t c = 0; c < person.size(); ++c)
    if (!person[c].empty() && (person[c].type() != CV_8U || person[c].size() != images[c].size()))
      throw ValueError("head texture: person mask " + std::to_string(c) + " is not an 8-bit mask of its frame's size");
  if (mesh.num_faces() == 0) throw ValueError("head texture: the mesh has no faces");
  HeadTexture out;
  FrameSampler sampler{rig, images, hair, depths, person, options, {}, {}, std::vector<float>(256)};
  for (int i = 0; i < 256; ++i) sampler.linear[std::size_t(i)] = SrgbToLinear(float(i) / 255.0f);
  for (std::size_t c = 0; c < rig.frames.size(); c += std::size_t(options.frame_step)) {
    if (images[c].empty() || images[c].type() != CV_8UC3) continue;
    sampler.cameras.push_back(c);
    sampler.centres.push_back(CameraCentre(rig.frames[c]));
  }
  out.frames_used = sampler.cameras.size();

  // The cylinder: u from the azimuth about the vertical axis through `centre` (0.5 in front, +z),
  // v from the height, top row the top of the head.
  float y_min = 1e9f, y_max = -1e9f;
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) y_min = std::min(y_min, mesh.vertices[3 * v + 1]), y_max = std::max(y_max, mesh.vertices[3 * v + 1]);
  const float height = std::max(y_max - y_min, 1e-6f);
  std::vector<float> vertex_u(mesh.num_vertices()), vertex_v(mesh.num_vertices());
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const double x = mesh.vertices[3 * v] - centre[0], z = mesh.vertices[3 * v + 2] - centre[2];
    vertex_u[v] = float(0.5 + std::atan2(x, z) / (2 * std::numbers::pi));
    vertex_v[v] = (y_max - mesh.vertices[3 * v + 1]) / height;
  }
  out.corner_uv.resize(6 * mesh.num_faces());
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    float u[3], v[3];
    for (int k = 0; k < 3; ++k) u[k] = vertex_u[mesh.faces[3 * f + std::size_t(k)]], v[k] = vertex_v[mesh.faces[3 * f + std::size_t(k)]];
    // Across the seam at the back: the corners near u = 0 go past 1 instead.
    if (std::max({u[0], u[1], u[2]}) - std::min({u[0], u[1], u[2]}) > 0.5f)
      for (float& x : u)
        if (x < 0.5f) x += 1.0f;
    for (int k = 0; k < 3; ++k) out.corner_uv[6 * f + 2 * std::size_t(k)] = u[k], out.corner_uv[6 * f + 2 * std::size_t(k) + 1] = v[k];
  }

  // Each texel the mesh covers: its point and normal by the barycentric weights of its face.
  const std::vector<Vec3> normals = VertexNormals(mesh);
  const int w = options.width, h = options.height;
  cv::Mat colour(h, w, CV_32FC3, cv::Scalar(0, 0, 0));
  cv::Mat state(h, w, CV_8U, cv::Scalar(0));  // 0: not on the mesh, 1: on it, unseen, 2: seen.
  std::vector<std::uint32_t> texel_face(std::size_t(w) * std::size_t(h), std::uint32_t(-1));
  std::vector<std::array<float, 2>> texel_bary(std::size_t(w) * std::size_t(h));
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    double px[3], py[3];
    for (int k = 0; k < 3; ++k) px[k] = out.corner_uv[6 * f + 2 * std::size_t(k)] * w - 0.5, py[k] = out.corner_uv[6 * f + 2 * std::size_t(k) + 1] * h - 0.5;
    const double area = (px[1] - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (py[1] - py[0]);
    if (std::abs(area) < 1e-12) continue;
    const int x0 = int(std::floor(std::min({px[0], px[1], px[2]}))), x1 = int(std::ceil(std::max({px[0], px[1], px[2]})));
    const int y0 = std::max(0, int(std::floor(std::min({py[0], py[1], py[2]})))), y1 = std::min(h - 1, int(std::ceil(std::max({py[0], py[1], py[2]}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        // Barycentric weights, with a little slack so that the faces' shared edges leave no gaps.
        const double b1 = ((x - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (y - py[0])) / area;
        const double b2 = ((px[1] - px[0]) * (y - py[0]) - (x - px[0]) * (py[1] - py[0])) / area;
        if (b1 < -0.02 || b2 < -0.02 || b1 + b2 > 1.02) continue;
        const int wx = ((x % w) + w) % w;
        const std::size_t t = std::size_t(y) * std::size_t(w) + std::size_t(wx);
        if (texel_face[t] != std::uint32_t(-1) && b1 >= 0 && b2 >= 0 && b1 + b2 <= 1) {
          // An interior hit wins over an earlier hit in a neighbour's slack.
        } else if (texel_face[t] != std::uint32_t(-1)) {
          continue;
        }
        texel_face[t] = std::uint32_t(f);
        texel_bary[t] = {float(std::clamp(b1, 0.0, 1.0)), float(std::clamp(b2, 0.0, 1.0))};
      }
  }
  auto point_of = [&](std::uint32_t f, float b1, float b2, Vec3* p, Vec3* n) {
    const std::uint32_t* t = &mesh.faces[3 * std::size_t(f)];
    const double b0 = 1.0 - b1 - b2;
    for (int k = 0; k < 3; ++k) {
      (*p)[std::size_t(k)] = b0 * mesh.vertices[3 * t[0] + std::size_t(k)] + b1 * mesh.vertices[3 * t[1] + std::size_t(k)] + b2 * mesh.vertices[3 * t[2] + std::size_t(k)];
      (*n)[std::size_t(k)] = b0 * normals[t[0]][std::size_t(k)] + b1 * normals[t[1]][std::size_t(k)] + b2 * normals[t[2]][std::size_t(k)];
    }
    *n = NormalizedOr(*n, {0, 1, 0});
  };
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t t = std::size_t(y) * std::size_t(w) + std::size_t(x);
      if (texel_face[t] == std::uint32_t(-1)) continue;
      Vec3 p, n;
      point_of(texel_face[t], texel_bary[t][0], texel_bary[t][1], &p, &n);
      float rgb[3];
      if (sampler.Sample(p, n, rgb)) {
        colour.at<cv::Vec3f>(y, x) = cv::Vec3f(rgb[0], rgb[1], rgb[2]);
        state.at<std::uint8_t>(y, x) = 2;
      } else {
        state.at<std::uint8_t>(y, x) = 1;
      }
    }
  });

  // The mean skin colour of the seen texels fills the unseen (the paper), and the edge between
  // the two is blended over a few texels.
  double sum[3] = {0, 0, 0};
  std::size_t seen = 0, covered = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t s = state.at<std::uint8_t>(y, x);
      covered += s > 0;
      if (s != 2) continue;
      const cv::Vec3f& c = colour.at<cv::Vec3f>(y, x);
      for (int k = 0; k < 3; ++k) sum[k] += c[k];
      ++seen;
    }
  out.seen_fraction = covered ? double(seen) / double(covered) : 0.0;
  for (int k = 0; k < 3; ++k) out.skin_linear_rgb[std::size_t(k)] = seen ? sum[k] / double(seen) : std::array<double, 3>{0.55, 0.35, 0.26}[std::size_t(k)];
  const cv::Vec3f skin(float(out.skin_linear_rgb[0]), float(out.skin_linear_rgb[1]), float(out.skin_linear_rgb[2]));
  cv::Mat seen_mask = state == 2;
  cv::Mat filled = colour.clone();
  filled.setTo(cv::Scalar(skin[0], skin[1], skin[2]), ~seen_mask);
  cv::Mat seen_float;
  seen_mask.convertTo(seen_float, CV_32F, 1.0 / 255);
  cv::Mat blurred_weight, blurred_colour;
  cv::GaussianBlur(seen_float, blurred_weight, {0, 0}, 3.0);
  cv::GaussianBlur(filled, blurred_colour, {0, 0}, 3.0);
  // Unseen texels next to seen ones take the blurred mixture, so the mean colour fades in.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (state.at<std::uint8_t>(y, x) == 1 && blurred_weight.at<float>(y, x) > 0.01f) filled.at<cv::Vec3f>(y, x) = blurred_colour.at<cv::Vec3f>(y, x);
  out.atlas = cv::Mat(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const cv::Vec3f c = state.at<std::uint8_t>(y, x) ? filled.at<cv::Vec3f>(y, x) : skin;
      out.atlas.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(255 * LinearToSrgb(c[2])), cv::saturate_cast<std::uint8_t>(255 * LinearToSrgb(c[1])),
                                                cv::saturate_cast<std::uint8_t>(255 * LinearToSrgb(c[0])));
    }

  // Vertex colours: the atlas at each vertex (the same colour a viewer shows there).
  out.vertex_rgb.resize(3 * mesh.num_vertices());
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const int x = std::clamp(int(vertex_u[v] * w), 0, w - 1), y = std::clamp(int(vertex_v[v] * h), 0, h - 1);
    const cv::Vec3b& c = out.atlas.at<cv::Vec3b>(y, x);
    for (int k = 0; k < 3; ++k) out.vertex_rgb[3 * v + std::size_t(k)] = c[2 - k];
  }
  out.seconds = clock.Seconds();
  return out;
}

void WriteTexturedHead(const TriangleMesh& mesh, const HeadTexture& texture, const fs::path& folder) {
  if (texture.corner_uv.size() != 6 * mesh.num_faces() || texture.vertex_rgb.size() != 3 * mesh.num_vertices())
    throw ValueError("head texture: the texture does not belong to this mesh");
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", texture.atlas, png)) throw IoError((folder / "head_texture.png").string() + ": cannot encode the texture");
  WriteFileAtomically(folder / "head_texture.png", std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  WriteFileAtomically(folder / "head.mtl",
                      "# hair-toolkit: the fitted head's material\nnewmtl skin\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd head_texture.png\n");
  // OBJ with one texture coordinate per distinct corner (u, v): shared by neighbouring faces
  // except across the seam. OBJ's v grows upwards.
  std::string obj = "# hair-toolkit: the fitted head, head frame (metres, y up, face towards +z)\nmtllib head.mtl\n";
  obj.reserve(mesh.num_vertices() * 80 + mesh.num_faces() * 40);
  char line[128];
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    std::snprintf(line, sizeof line, "v %.6f %.6f %.6f\n", mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]);
    obj += line;
  }
  std::vector<std::int64_t> vt_of(mesh.num_vertices(), -1);
  std::vector<std::array<float, 2>> vts;
  std::vector<std::size_t> corner_vt(3 * mesh.num_faces());
  std::vector<float> vertex_first_u(mesh.num_vertices());
  for (std::size_t c = 0; c < 3 * mesh.num_faces(); ++c) {
    const std::uint32_t v = mesh.faces[c];
    const float u = texture.corner_uv[2 * c], t = texture.corner_uv[2 * c + 1];
    if (vt_of[v] >= 0 && vertex_first_u[v] == u) {
      corner_vt[c] = std::size_t(vt_of[v]);
      continue;
    }
    if (vt_of[v] < 0) vt_of[v] = std::int64_t(vts.size()), vertex_first_u[v] = u;
    corner_vt[c] = vts.size();
    vts.push_back({u, t});
  }
  for (const auto& [u, t] : vts) {
    std::snprintf(line, sizeof line, "vt %.6f %.6f\n", u, 1.0f - t);
    obj += line;
  }
  obj += "usemtl skin\n";
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    std::snprintf(line, sizeof line, "f %u/%zu %u/%zu %u/%zu\n", mesh.faces[3 * f] + 1, corner_vt[3 * f] + 1, mesh.faces[3 * f + 1] + 1, corner_vt[3 * f + 1] + 1,
                  mesh.faces[3 * f + 2] + 1, corner_vt[3 * f + 2] + 1);
    obj += line;
  }
  WriteFileAtomically(folder / "head.obj", obj);
  // PLY, binary little-endian, with the vertex colours.
  std::string ply = "ply\nformat binary_little_endian 1.0\ncomment hair-toolkit fitted head\nelement vertex " + std::to_string(mesh.num_vertices()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face " +
                    std::to_string(mesh.num_faces()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    ply.append(reinterpret_cast<const char*>(&mesh.vertices[3 * v]), 12);
    ply.append(reinterpret_cast<const char*>(&texture.vertex_rgb[3 * v]), 3);
  }
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    ply += char(3);
    for (int k = 0; k < 3; ++k) {
      const std::int32_t index = std::int32_t(mesh.faces[3 * f + std::size_t(k)]);
      ply.append(reinterpret_cast<const char*>(&index), 4);
    }
  }
  WriteFileAtomically(folder / "head.ply", ply);
}

std::vector<std::uint8_t> ReadHeadVertexColours(const std::filesystem::path& path, std::size_t vertices) {
  const std::vector<std::uint8_t> bytes = ReadFileBytes(path);
  const std::string text(bytes.begin(), bytes.begin() + std::min<std::size_t>(bytes.size(), 1024));
  const std::string layout = "format binary_little_endian 1.0\ncomment hair-toolkit fitted head\nelement vertex " + std::to_string(vertices) +
                             "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n";
  const std::size_t header_end = text.find("end_header\n");
  if (text.rfind("ply\n", 0) != 0 || text.find(layout) != 4 || header_end == std::string::npos) return {};
  const std::size_t body = header_end + 11;
  if (bytes.size() < body + 15 * vertices) return {};
  std::vector<std::uint8_t> colours(3 * vertices);
  for (std::size_t v = 0; v < vertices; ++v) std::copy_n(bytes.begin() + std::ptrdiff_t(body + 15 * v + 12), 3, colours.begin() + std::ptrdiff_t(3 * v));
  return colours;
}

}  // namespace hair
