#include "indexer/contact_sheet.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/errors.h"
#include "base/file_io.h"
#include "formats/strand_formats.h"

namespace hair {
namespace {

struct View {
  double cos_yaw, sin_yaw;
  double centre_x, centre_y, scale;  // Orthographic: pixels per metre.
  int size;
  // Camera coordinates: x right, y down, depth increasing away from the viewer.
  void Project(const float* p, double& u, double& v, double& depth) const {
    const double x = p[0], z = p[2];
    const double xr = cos_yaw * x + sin_yaw * z;   // Rotated about y: the camera sits at +z turned by yaw.
    const double zr = -sin_yaw * x + cos_yaw * z;
    u = (xr - centre_x) * scale + size * 0.5;
    v = (centre_y - p[1]) * scale + size * 0.5;
    depth = -zr;
  }
};

void RasteriseTriangle(cv::Mat& image, std::vector<float>& zbuffer, const View& view, const float* a, const float* b, const float* c,
                       const cv::Vec3b& colour) {
  double u[3], v[3], d[3];
  view.Project(a, u[0], v[0], d[0]);
  view.Project(b, u[1], v[1], d[1]);
  view.Project(c, u[2], v[2], d[2]);
  const double area = (u[1] - u[0]) * (v[2] - v[0]) - (u[2] - u[0]) * (v[1] - v[0]);
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(0, int(std::floor(std::min({u[0], u[1], u[2]})))), x1 = std::min(image.cols - 1, int(std::ceil(std::max({u[0], u[1], u[2]}))));
  const int y0 = std::max(0, int(std::floor(std::min({v[0], v[1], v[2]})))), y1 = std::min(image.rows - 1, int(std::ceil(std::max({v[0], v[1], v[2]}))));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double w0 = ((u[1] - px) * (v[2] - py) - (u[2] - px) * (v[1] - py)) / area;
      const double w1 = ((u[2] - px) * (v[0] - py) - (u[0] - px) * (v[2] - py)) / area;
      const double w2 = 1.0 - w0 - w1;
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      const float depth = static_cast<float>(w0 * d[0] + w1 * d[1] + w2 * d[2]);
      float& z = zbuffer[static_cast<std::size_t>(y) * image.cols + x];
      if (depth < z) {
        z = depth;
        image.at<cv::Vec3b>(y, x) = colour;
      }
    }
  }
}

void RasteriseLine(cv::Mat& image, std::vector<float>& zbuffer, const View& view, const float* a, const float* b, const cv::Vec3b& colour) {
  double ua, va, da, ub, vb, db;
  view.Project(a, ua, va, da);
  view.Project(b, ub, vb, db);
  const int steps = std::max(1, int(std::ceil(std::max(std::abs(ub - ua), std::abs(vb - va)))));
  for (int i = 0; i <= steps; ++i) {
    const double t = double(i) / steps;
    const int x = int(ua + t * (ub - ua)), y = int(va + t * (vb - va));
    if (x < 0 || y < 0 || x >= image.cols || y >= image.rows) continue;
    // Strands sit a hair's breadth in front of the surface they lie on.
    const float depth = static_cast<float>(da + t * (db - da) - 0.002);
    float& z = zbuffer[static_cast<std::size_t>(y) * image.cols + x];
    if (depth < z) {
      z = depth;
      image.at<cv::Vec3b>(y, x) = colour;
    }
  }
}

cv::Mat RenderThumbnail(const TriangleMesh& head, const HairModel& style, const ContactSheetOptions& options) {
  const int size = options.thumbnail * 2;  // Supersampled, then averaged down.
  cv::Mat image(size, size, CV_8UC3, cv::Scalar(250, 248, 245));
  std::vector<float> zbuffer(static_cast<std::size_t>(size) * size, std::numeric_limits<float>::max());
  const double yaw = options.yaw_degrees * std::numbers::pi / 180.0;
  // Frame the head and the hair together.
  BoundingBox box = ComputeBoundingBox(style);
  float lo[3] = {-0.13f, 1.55f, -0.13f}, hi[3] = {0.13f, 1.90f, 0.14f};
  if (!box.empty) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], box.min[k]);
      hi[k] = std::max(hi[k], box.max[k]);
    }
  }
  const double half_extent = 0.5 * std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}) * 1.08;
  View view{std::cos(yaw), std::sin(yaw), 0.0, 0.5 * (lo[1] + hi[1]), size / (2.0 * half_extent), size};
  // Head: Lambert-shaded skin.
  const double light[3] = {0.4, 0.6, 0.7};
  for (std::size_t f = 0; f < head.num_faces(); ++f) {
    const float* a = &head.vertices[3 * head.faces[3 * f]];
    const float* b = &head.vertices[3 * head.faces[3 * f + 1]];
    const float* c = &head.vertices[3 * head.faces[3 * f + 2]];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len <= 0) continue;
    const double lambert = std::max(0.0, (n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / len / 1.02);
    const double shade = 0.35 + 0.65 * lambert;
    RasteriseTriangle(image, zbuffer, view, a, b, c, cv::Vec3b(cv::saturate_cast<uchar>(150 * shade), cv::saturate_cast<uchar>(170 * shade), cv::saturate_cast<uchar>(215 * shade)));
  }
  // Strands: Kajiya-Kay-like brightness from the angle between the strand and the light.
  const std::size_t step = std::max<std::size_t>(1, style.num_strands() / static_cast<std::size_t>(options.max_strands));
  for (std::size_t s = 0; s < style.num_strands(); s += step) {
    for (std::uint32_t v = style.strand_begin(s) + 1; v < style.strand_offsets[s + 1]; ++v) {
      const float* a = style.point(v - 1);
      const float* b = style.point(v);
      double t[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const double len = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
      if (len <= 0) continue;
      const double cosine = (t[0] * light[0] + t[1] * light[1] + t[2] * light[2]) / len / 1.02;
      const double shade = 0.35 + 0.65 * std::sqrt(std::max(0.0, 1.0 - cosine * cosine));
      RasteriseLine(image, zbuffer, view, a, b, cv::Vec3b(cv::saturate_cast<uchar>(30 * shade), cv::saturate_cast<uchar>(60 * shade), cv::saturate_cast<uchar>(110 * shade)));
    }
  }
  cv::Mat small;
  cv::resize(image, small, cv::Size(options.thumbnail, options.thumbnail), 0, 0, cv::INTER_AREA);
  return small;
}

}  // namespace

void ContactSheetOptions::Check() const {
  if (grid < 1 || grid > 64) throw ValueError("contact sheet: --grid must be in [1, 64]");
  if (thumbnail < 32 || thumbnail > 1024) throw ValueError("contact sheet: --size must be in [32, 1024] pixels");
  if (max_strands < 1) throw ValueError("contact sheet: max strands must be positive");
}

std::string RenderContactSheetPng(const TriangleMesh& head, const std::vector<HairModel>& styles, const std::vector<std::string>& captions,
                                  const ContactSheetOptions& options) {
  options.Check();
  const int caption_height = 16;
  const int cell_h = options.thumbnail + caption_height;
  const int rows = std::max(1, int((styles.size() + options.grid - 1) / options.grid));
  cv::Mat sheet(rows * cell_h, options.grid * options.thumbnail, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < styles.size(); ++i) {
    const int x = int(i % options.grid) * options.thumbnail, y = int(i / options.grid) * cell_h;
    RenderThumbnail(head, styles[i], options).copyTo(sheet(cv::Rect(x, y, options.thumbnail, options.thumbnail)));
    if (i < captions.size()) {
      cv::putText(sheet, captions[i], cv::Point(x + 4, y + options.thumbnail + 12), cv::FONT_HERSHEY_SIMPLEX, 0.36, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    }
  }
  // 32 levels per channel: invisible on these flat-shaded thumbnails, and the PNG is a third
  // smaller (small enough to sit in a README).
  sheet.forEach<cv::Vec3b>([](cv::Vec3b& pixel, const int*) {
    for (int c = 0; c < 3; ++c) pixel[c] = static_cast<uchar>(pixel[c] & 0xf8);
  });
  std::vector<uchar> png;
  cv::imencode(".png", sheet, png, {cv::IMWRITE_PNG_COMPRESSION, 9});
  return std::string(png.begin(), png.end());
}

void WriteDatabaseContactSheet(const std::filesystem::path& database, const std::filesystem::path& png, const ContactSheetOptions& options) {
  options.Check();
  const auto manifest_path = database / "manifest.json";
  const auto bytes = ReadFileBytes(manifest_path);
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(manifest_path.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!manifest.contains("styles") || !manifest["styles"].is_array() || manifest["styles"].empty()) {
    throw FormatError(manifest_path.string() + ": expected a non-empty \"styles\" array");
  }
  const auto& list = manifest["styles"];
  const TriangleMesh head = ReadTriangleMesh(database / "head" / "head.obj");
  const std::size_t wanted = std::min<std::size_t>(list.size(), std::size_t(options.grid) * options.grid);
  std::vector<HairModel> styles;
  std::vector<std::string> captions;
  for (std::size_t i = 0; i < wanted; ++i) {
    const auto& row = list[i * list.size() / wanted];
    if (!row.contains("file") || !row["file"].is_string()) throw FormatError(manifest_path.string() + ": styles[" + std::to_string(i) + "]: missing \"file\"");
    styles.push_back(ReadHairModel(database / row["file"].get<std::string>()));
    std::string caption = "#" + std::to_string(row.value("id", 0));
    if (row.contains("parameters") && row["parameters"].is_object()) {
      const auto& p = row["parameters"];
      caption += " " + p.value("category", std::string());
      if (p.contains("curl") && p["curl"].value("radius", 0.0) > 0) caption += " curly";
      else if (p.contains("wave") && p["wave"].value("amplitude", 0.0) > 0) caption += " wavy";
    }
    captions.push_back(caption);
  }
  WriteFileAtomically(png, RenderContactSheetPng(head, styles, captions, options));
}

}  // namespace hair
