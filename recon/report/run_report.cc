#include "recon/report/run_report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/json_file.h"
#include "base/timer.h"
#include "formats/camera_geometry.h"
#include "formats/cameras.h"
#include "formats/image_files.h"
#include "formats/mesh.h"
#include "formats/strand_formats.h"
#include "recon/c_face/head_texture.h"
#include "recon/report/report_viewer_js.h"
#include "scenes/render.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

fs::path DefaultThreeJs() {
  if (const char* path = std::getenv("HAIR_THREE_JS"); path && *path) return path;
  return fs::path(HAIR_SOURCE_DIR) / ".web" / "node_modules" / "three" / "build" / "three.min.js";
}

void RunReportOptions::Check() const {
  if (frames < 0) throw ValueError("report: frames must be at least 0, got " + std::to_string(frames));
  if (frame_width < 32 || frame_width > 4096) throw ValueError("report: frame_width must be in [32, 4096] pixels, got " + std::to_string(frame_width));
  if (styles < 0) throw ValueError("report: styles must be at least 0, got " + std::to_string(styles));
  if (viewer_strands < 1) throw ValueError("report: viewer_strands must be at least 1, got " + std::to_string(viewer_strands));
}

namespace {

std::string Escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Base64(const void* data, std::size_t size) {
  static const char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const unsigned a = bytes[i], b = i + 1 < size ? bytes[i + 1] : 0, c = i + 2 < size ? bytes[i + 2] : 0;
    out += kAlphabet[a >> 2];
    out += kAlphabet[((a & 3) << 4) | (b >> 4)];
    out += i + 1 < size ? kAlphabet[((b & 15) << 2) | (c >> 6)] : '=';
    out += i + 2 < size ? kAlphabet[c & 63] : '=';
  }
  return out;
}

template <typename T>
std::string Base64Of(const std::vector<T>& values) {
  return Base64(values.data(), values.size() * sizeof(T));
}

std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

void WriteJpeg(const cv::Mat& image, const fs::path& path) {
  if (!cv::imwrite(path.string(), image, {cv::IMWRITE_JPEG_QUALITY, 85})) throw IoError(path.string() + ": cannot write the picture");
}

cv::Mat Resized(const cv::Mat& image, int width) {
  if (image.empty() || image.cols == width) return image;
  cv::Mat out;
  const int height = std::max(1, int(std::lround(double(image.rows) * width / image.cols)));
  cv::resize(image, out, {width, height}, 0, 0, cv::INTER_AREA);
  return out;
}

// A hair model's strands as the viewer's layer: every n-th strand, at most `max_strands`.
json StrandLayer(const HairModel& hair, std::size_t max_strands) {
  const std::size_t step = std::max<std::size_t>(1, (hair.num_strands() + max_strands - 1) / max_strands);
  std::vector<float> positions, colours;
  std::vector<std::uint32_t> offsets{0};
  const bool coloured = hair.colors.size() == hair.points.size() && !hair.colors.empty();
  for (std::size_t s = 0; s < hair.num_strands(); s += step) {
    for (std::uint32_t v = hair.strand_offsets[s]; v < hair.strand_offsets[s + 1]; ++v) {
      positions.insert(positions.end(), hair.points.begin() + 3 * v, hair.points.begin() + 3 * v + 3);
      if (coloured) colours.insert(colours.end(), hair.colors.begin() + 3 * v, hair.colors.begin() + 3 * v + 3);
    }
    offsets.push_back(std::uint32_t(positions.size() / 3));
  }
  json layer = {{"positions", Base64Of(positions)}, {"offsets", Base64Of(offsets)}, {"strands", offsets.size() - 1}, {"of", hair.num_strands()}};
  if (coloured) layer["colours"] = Base64Of(colours);
  return layer;
}

json MeshLayer(const TriangleMesh& mesh) {
  return {{"positions", Base64Of(mesh.vertices)}, {"triangles", Base64Of(mesh.faces)}};
}

// The vertex colours of part C's head.ply as linear RGB; empty for the generic head.
std::vector<float> HeadVertexColours(const fs::path& path, std::size_t vertices) {
  const std::vector<std::uint8_t> srgb = ReadHeadVertexColours(path, vertices);
  std::vector<float> colours(srgb.size());
  for (std::size_t i = 0; i < srgb.size(); ++i) {
    const float c = float(srgb[i]) / 255.0f;
    colours[i] = c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
  }
  return colours;
}

// A style drawn as lines from the front and from its right side, orthographic, shaded by depth:
// enough to tell the styles apart at a glance.
cv::Mat StyleThumbnail(const HairModel& style, int size) {
  cv::Mat picture(size, 2 * size, CV_8UC3, cv::Scalar(242, 242, 242));
  if (style.num_points() == 0) return picture;
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (std::size_t p = 0; p < style.num_points(); ++p)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], style.points[3 * p + k]), hi[k] = std::max(hi[k], style.points[3 * p + k]);
  const float extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-6f}) * 1.08f;
  const float cx = 0.5f * (lo[0] + hi[0]), cy = 0.5f * (lo[1] + hi[1]), cz = 0.5f * (lo[2] + hi[2]);
  const std::size_t step = std::max<std::size_t>(1, style.num_strands() / 1500);
  for (int view = 0; view < 2; ++view) {
    // Front: x right, y up, z towards the viewer; side (from +x): -z right.
    auto project = [&](std::size_t p, float* depth) {
      const float x = style.points[3 * p] - cx, y = style.points[3 * p + 1] - cy, z = style.points[3 * p + 2] - cz;
      const float u = view == 0 ? x : -z;
      *depth = view == 0 ? z : x;
      return cv::Point(int(view * size + size * (0.5f + u / extent)), int(size * (0.5f - y / extent)));
    };
    for (std::size_t s = 0; s < style.num_strands(); s += step) {
      float depth = 0;
      cv::Point previous = project(style.strand_offsets[s], &depth);
      for (std::uint32_t v = style.strand_offsets[s] + 1; v < style.strand_offsets[s + 1]; ++v) {
        const cv::Point next = project(v, &depth);
        const double near = std::clamp(0.5 + depth / extent, 0.0, 1.0);
        cv::line(picture, previous, next, cv::Scalar(40 + 60 * near, 70 + 80 * near, 110 + 100 * near), 1, cv::LINE_AA);
        previous = next;
      }
    }
  }
  cv::line(picture, {size, 0}, {size, size}, cv::Scalar(200, 200, 200));
  return picture;
}

// The outline of a mask drawn over a picture of the same size or another.
void DrawOutline(cv::Mat& picture, const cv::Mat& mask, const cv::Scalar& colour) {
  if (mask.empty()) return;
  cv::Mat binary;
  cv::resize(mask, binary, picture.size(), 0, 0, cv::INTER_NEAREST);
  cv::threshold(binary, binary, 127, 255, cv::THRESH_BINARY);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(binary, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(picture, contours, -1, colour, 1, cv::LINE_AA);
}

std::string StagesTable(const json& stages) {
  std::ostringstream html;
  html << "<table class=\"small\"><tr><th>stage</th><th>seconds</th><th></th></tr>";
  double total = 0;
  for (const json& s : stages) {
    const double seconds = s.value("seconds", 0.0);
    total += seconds;
    html << "<tr><td>" << Escape(s.value("name", "")) << "</td><td class=\"num\">" << Fixed(seconds, 1) << "</td><td>"
         << (s.value("reused", false) ? "reused" : "") << "</td></tr>";
  }
  html << "<tr><th>total</th><th class=\"num\">" << Fixed(total, 1) << "</th><th></th></tr></table>";
  return html.str();
}

void Warnings(const json& section, std::vector<std::string>* out) {
  if (section.contains("warnings") && section["warnings"].is_array())
    for (const json& w : section["warnings"])
      if (w.is_string()) out->push_back(w.get<std::string>());
}

// Reads an optional file of the run; a malformed one is the report's error, naming the file.
template <typename F>
auto Optional(const fs::path& path, F read) -> std::optional<decltype(read(path))> {
  if (!fs::exists(path)) return std::nullopt;
  return read(path);
}

}  // namespace

namespace {
RunReportResult WriteRunReportOrThrow(const fs::path& run, const RunReportOptions& options, const ProgressCallback& progress);
}  // namespace

RunReportResult WriteRunReport(const fs::path& run, const RunReportOptions& options, const ProgressCallback& progress) {
  options.Check();
  try {
    return WriteRunReportOrThrow(run, options, progress);
  } catch (const nlohmann::json::exception& e) {
    // A value of another type than the run writes (a string where a number belongs).
    throw FormatError(run.string() + ": a JSON file of the run holds an unexpected value (" + e.what() + ")");
  }
}

namespace {

RunReportResult WriteRunReportOrThrow(const fs::path& run, const RunReportOptions& options, const ProgressCallback& progress) {
  const Stopwatch clock;
  if (!fs::is_directory(run)) throw IoError(run.string() + ": no such run folder (expected the output folder of `hairrecon run`)");
  if (!fs::exists(run / "run.json")) throw IoError((run / "run.json").string() + ": missing: not a run folder of `hairrecon run` (it writes run.json first)");
  const json run_json = ReadJsonFile(run / "run.json");
  if (!run_json.is_object()) throw FormatError((run / "run.json").string() + ": expected a JSON object");
  const json hair_json = run_json.value("hair", json::object());
  RunReportResult result;
  result.html = run / "report.html";
  const std::size_t steps = std::size_t(options.frames) + std::size_t(options.styles) + 2;
  std::size_t done = 0;
  auto step = [&] {
    if (progress) progress(++done, steps);
  };

  const fs::path assets = run / ("report.tmp-" + std::to_string(::getpid()));
  fs::remove_all(assets);
  fs::create_directories(assets);
  struct RemoveOnThrow {
    fs::path path;
    ~RemoveOnThrow() {
      std::error_code ignored;
      if (!path.empty()) fs::remove_all(path, ignored);
    }
  } cleanup{assets};

  const auto rig = Optional(run / "cameras.json", [](const fs::path& p) { return ReadCamerasJson(p); });
  const auto hair = Optional(run / "hair.hair", [](const fs::path& p) { return ReadHairModel(p); });
  const auto head = Optional(run / "head.ply", [](const fs::path& p) { return ReadTriangleMesh(p); });
  const auto query = Optional(run / "query_strands.ply", [](const fs::path& p) { return ReadHairModel(p); });
  const auto hair_hull = Optional(run / "hair_hull.ply", [](const fs::path& p) { return ReadTriangleMesh(p); });
  const auto retrieval = Optional(run / "retrieval.json", [](const fs::path& p) { return ReadJsonFile(p); });
  const auto deformation = Optional(run / "deformation.json", [](const fs::path& p) { return ReadJsonFile(p); });

  std::vector<std::string> warnings;
  Warnings(run_json, &warnings);
  Warnings(hair_json, &warnings);
  std::vector<std::string> errors;
  for (const json* section : {&run_json, &hair_json})
    if (section->contains("error") && (*section)["error"].is_string()) errors.push_back((*section)["error"].get<std::string>());

  std::ostringstream body;

  // Frames beside the reconstruction drawn from the same estimated cameras.
  std::ostringstream frames_html;
  if (!rig || rig->frames.empty()) {
    result.notes.push_back("no cameras.json: no frames beside the reconstruction");
  } else if (options.frames > 0) {
    RenderOptions render;
    render.room = false;
    render.samples_per_side = 1;
    render.shadows = true;
    if (hair_json.contains("hair_colour")) {
      const auto rgb = hair_json["hair_colour"].value("mean_linear_rgb", std::vector<double>{});
      if (rgb.size() == 3)
        for (int k = 0; k < 3; ++k) render.tip_colour[k] = float(rgb[k]), render.root_colour[k] = float(0.6 * rgb[k]);
    }
    std::optional<HairRenderer> renderer;
    if (hair || head) renderer.emplace(head ? &*head : nullptr, hair ? &*hair : nullptr, render);
    const std::size_t count = std::min<std::size_t>(std::size_t(options.frames), rig->frames.size());
    frames_html << "<table class=\"frames\"><tr><th>frame (green: its hair mask, magenta: the output's hair)</th><th>the output drawn from this frame's camera</th>"
                   "<th>hair probability</th></tr>";
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t c = count == 1 ? 0 : i * (rig->frames.size() - 1) / (count - 1);
      const CameraFrame& frame = rig->frames[c];
      cv::Mat image = ReadImageFile(run / frame.file, cv::IMREAD_COLOR);
      cv::Mat picture = Resized(image, options.frame_width);
      const double scale = double(picture.cols) / image.cols;
      CameraIntrinsics intrinsics = rig->IntrinsicsOf(frame);
      intrinsics.width = picture.cols, intrinsics.height = picture.rows;
      intrinsics.fx *= scale, intrinsics.fy *= scale;
      intrinsics.cx = (intrinsics.cx + 0.5) * scale - 0.5, intrinsics.cy = (intrinsics.cy + 0.5) * scale - 0.5;
      cv::Mat drawn(picture.size(), CV_8UC3, cv::Scalar(242, 242, 242));
      cv::Mat drawn_hair;
      if (renderer) {
        RenderedFrame r = renderer->Render(intrinsics, frame.world_to_camera);
        drawn = r.image;
        drawn_hair = r.hair_mask;
      }
      const fs::path mask_path = run / "hair_masks" / NumberedPngName("hair", long(c));
      cv::Mat probability = fs::exists(mask_path) ? ReadImageFile(mask_path, cv::IMREAD_GRAYSCALE) : cv::Mat();
      if (!probability.empty()) DrawOutline(picture, probability, cv::Scalar(60, 220, 60));
      DrawOutline(picture, drawn_hair, cv::Scalar(220, 40, 220));
      const std::string stem = "frame-" + std::to_string(c);
      WriteJpeg(picture, assets / (stem + ".jpg"));
      WriteJpeg(drawn, assets / (stem + "-output.jpg"));
      frames_html << "<tr><td>" << Escape(frame.file) << " (" << Fixed(frame.time, 1) << " s)<img src=\"report/" << stem << ".jpg\" alt=\"frame " << c
                  << "\"></td><td><br><img src=\"report/" << stem << "-output.jpg\" alt=\"output from frame " << c << "\"></td><td><br>";
      if (!probability.empty()) {
        cv::Mat coloured;
        cv::applyColorMap(Resized(probability, options.frame_width), coloured, cv::COLORMAP_VIRIDIS);
        WriteJpeg(coloured, assets / (stem + "-hair.jpg"));
        frames_html << "<img src=\"report/" << stem << "-hair.jpg\" alt=\"hair probability of frame " << c << "\">";
      } else {
        frames_html << "no hair mask";
      }
      frames_html << "</td></tr>";
      ++result.frames;
      step();
    }
    frames_html << "</table>";
    if (!renderer) result.notes.push_back("no hair.hair or head.ply: the frames are shown without the output drawn beside them");
  }

  // The strand frames: orientation maps and traced 2D strands.
  std::ostringstream strands_html;
  if (hair_json.contains("strand_frames") && hair_json["strand_frames"].is_array() && !hair_json["strand_frames"].empty()) {
    strands_html << "<div class=\"row\">";
    const json& counts = hair_json.value("strands_2d", json::array());
    std::size_t i = 0;
    for (const json& f : hair_json["strand_frames"]) {
      const long c = f.get<long>();
      for (const char* kind : {"orientation", "strands"}) {
        const fs::path path = run / "strands_2d" / NumberedPngName(kind, c);
        if (!fs::exists(path)) continue;
        const std::string name = std::string(kind) + "-" + std::to_string(c) + ".jpg";
        WriteJpeg(Resized(ReadImageFile(path, cv::IMREAD_COLOR), options.frame_width * 3 / 4), assets / name);
        strands_html << "<figure><img src=\"report/" << name << "\" alt=\"" << kind << " " << c << "\"><figcaption>frame " << c << ", "
                     << (std::strcmp(kind, "orientation") == 0 ? "orientation (hue: angle)" : "traced strands")
                     << (std::strcmp(kind, "strands") == 0 && i < counts.size() ? " (" + counts[i].dump() + ")" : "") << "</figcaption></figure>";
      }
      ++i;
    }
    strands_html << "</div>";
  } else {
    result.notes.push_back("no strand frames in run.json (stage B did not run): no orientation maps or 2D strands");
  }

  // The top styles with their distances, as thumbnails.
  std::ostringstream styles_html;
  if (retrieval && retrieval->contains("ranked")) {
    std::map<std::uint64_t, json> deformed;
    if (deformation && deformation->contains("ranked"))
      for (const json& d : (*deformation)["ranked"]) deformed[d.value("style_id", std::uint64_t(0))] = d;
    std::string database;
    const fs::path index_json = fs::path(retrieval->value("index", "")) / "index.json";
    if (fs::exists(index_json)) database = ReadJsonFile(index_json).value("database", "");
    if (database.empty()) result.notes.push_back("the index " + retrieval->value("index", std::string("?")) + " is not here: the styles are listed without thumbnails");
    const std::string pruned_by = retrieval->value("pruned_by", std::string("?"));
    styles_html << "<p>" << Escape(std::to_string(retrieval->value("styles", 0)) + " styles in the index, " +
                                   (pruned_by == "nothing" ? std::string("every one ranked (no pruning)")
                                                           : std::to_string(retrieval->value("candidates", 0)) + " after pruning by " + pruned_by))
                << ". Mean distance: Eq. 1 per query point, millimetres; after deformation where the deformation ran.</p><div class=\"row\">";
    std::size_t rank = 0;
    for (const json& r : (*retrieval)["ranked"]) {
      if (rank >= std::size_t(options.styles)) break;
      ++rank;
      const std::uint64_t id = r.value("style_id", std::uint64_t(0));
      const std::string source = r.value("source", "");
      std::string thumbnail;
      const fs::path style_path = fs::path(database) / source;
      if (!database.empty() && !source.empty() && fs::exists(style_path)) {
        thumbnail = "style-" + std::to_string(rank) + ".jpg";
        WriteJpeg(StyleThumbnail(ReadHairModel(style_path), 100), assets / thumbnail);
      }
      styles_html << "<figure class=\"style\">";
      if (!thumbnail.empty()) styles_html << "<img src=\"report/" << thumbnail << "\" alt=\"style " << id << "\">";
      styles_html << "<figcaption>" << rank << ". style " << id << "<br>" << Fixed(r.value("mean_distance_m", 0.0) * 1000, 1) << " mm";
      if (auto d = deformed.find(id); d != deformed.end() && d->second.contains("mean_distance_m"))
        styles_html << ", deformed " << Fixed(d->second["mean_distance_m"].value("corrected", 0.0) * 1000, 1) << " mm";
      styles_html << "</figcaption></figure>";
      ++result.styles;
      step();
    }
    styles_html << "</div>";
  } else {
    result.notes.push_back("no retrieval.json (run without --index): no styles");
  }

  // The fitted head's texture atlas and fit.
  std::ostringstream head_html;
  if (fs::exists(run / "head_texture.png") && hair_json.contains("head_fit")) {
    WriteJpeg(Resized(ReadImageFile(run / "head_texture.png", cv::IMREAD_COLOR), 512), assets / "head-texture.jpg");
    const json& f = hair_json["head_fit"];
    head_html << "<p>The generic head fitted to " << f.value("landmarks", 0) << " triangulated landmarks: " << Fixed(f["rms_m"].value("fitted", 0.0) * 1000, 1)
              << " mm RMS (the generic head " << Fixed(f["rms_m"].value("generic", 0.0) * 1000, 1) << " mm)";
    if (f.contains("skin") && f["skin"].value("points", 0) > 0)
      head_html << " and " << f["skin"].value("points", 0) << " patches of skin in the depth maps (" << Fixed(f["skin"]["rms_m"].value("displaced", 0.0) * 1000, 1)
                << " mm RMS)";
    head_html << "; shape " << Escape(f.value("shape", json::object()).dump())
              << ". Texture (head.obj, head.mtl, head_texture.png; azimuth across, the seam at the back)";
    if (hair_json.contains("head_texture")) head_html << ", " << Fixed(100 * hair_json["head_texture"].value("seen_fraction", 0.0), 0) << "% of it seen by the frames";
    head_html << ":</p><img src=\"report/head-texture.jpg\" alt=\"head texture\">";
  }

  // The 3D viewer's layers.
  json layers = json::object();
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  auto extend = [&](const std::vector<float>& points) {
    for (std::size_t i = 0; i + 2 < points.size(); i += 3)
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], points[i + k]), hi[k] = std::max(hi[k], points[i + k]);
  };
  if (hair) layers["hair"] = StrandLayer(*hair, std::size_t(options.viewer_strands)), extend(hair->points);
  if (head) {
    layers["head"] = MeshLayer(*head), extend(head->vertices);
    const std::vector<float> colours = HeadVertexColours(run / "head.ply", head->num_vertices());
    if (!colours.empty()) layers["head"]["colours"] = Base64Of(colours);
  }
  if (query) layers["query"] = StrandLayer(*query, 100000);
  if (hair_hull && hair_hull->num_faces() > 0) layers["hair_hull"] = MeshLayer(*hair_hull), extend(hair_hull->vertices);
  if (rig) {
    std::vector<float> centres;
    for (const CameraFrame& f : rig->frames) {
      const Vec3 c = CameraCentre(f);
      centres.insert(centres.end(), {float(c[0]), float(c[1]), float(c[2])});
    }
    layers["cameras"] = {{"positions", Base64Of(centres)}};
    if (lo[0] > hi[0]) extend(centres);
  }
  const bool has_3d = lo[0] <= hi[0];
  if (has_3d) {
    layers["centre"] = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
    layers["radius"] = 0.5 * std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.01f});
    WriteFileAtomically(assets / "viewer-data.js", "window.HAIR_REPORT_DATA = " + layers.dump() + ";\n");
    WriteFileAtomically(assets / "report-viewer.js", kReportViewerJs);
    if (fs::exists(options.three_js)) {
      fs::copy_file(options.three_js, assets / "three.min.js");
      result.viewer = true;
    } else {
      result.notes.push_back("three.js not found at " + options.three_js.string() + " (scripts/install-deps.sh installs it): no 3D view");
    }
  }
  step();

  // The page.
  const std::string video = run_json.value("video", std::string());
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>hair-toolkit run: " << Escape(fs::path(video).filename().string())
       << "</title>\n<style>\nbody{font-family:sans-serif;margin:1.5em;max-width:1100px;color:#222}h1{font-size:1.4em}h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}"
          "table{border-collapse:collapse}td,th{padding:2px 8px;text-align:left;vertical-align:top}.num{text-align:right}.small{font-size:0.9em}"
          ".warn{background:#fff3cd;border:1px solid #e0c060;padding:6px 10px;margin:4px 0}.error{background:#f8d7da;border:1px solid #d08080;padding:6px 10px}"
          ".row{display:flex;flex-wrap:wrap;gap:8px}figure{margin:0;font-size:0.8em}.style img{border:1px solid #ddd}#viewer{width:100%;max-width:800px;border:1px solid #ccc}"
          "img{display:block}.note{color:#666;font-size:0.9em}pre{background:#f6f6f6;padding:8px;overflow:auto;max-height:30em;font-size:0.8em}\n</style></head><body>\n";
  html << "<h1>Hair reconstruction of " << Escape(video) << "</h1>\n<p>";
  if (run_json.contains("registered"))
    html << run_json.value("registered", 0) << " frames registered, views spanning " << Fixed(run_json.value("coverage_degrees", 0.0), 0) << " degrees";
  if (retrieval && retrieval->contains("ranked") && !(*retrieval)["ranked"].empty())
    html << "; best style " << (*retrieval)["ranked"][0].value("style_id", 0) << " of " << retrieval->value("styles", 0);
  if (hair) html << "; output: " << hair->num_strands() << " strands of " << hair->num_points() << " vertices (hair.hair, hair.data, hair.usda, hair.ply)";
  html << ".</p>\n";
  for (const std::string& e : errors) html << "<div class=\"error\">error: " << Escape(e) << "</div>\n";
  for (const std::string& w : warnings) html << "<div class=\"warn\">warning: " << Escape(w) << "</div>\n";
  if (has_3d) {
    html << "<h2>3D view</h2>\n<p class=\"small\">";
    const std::pair<const char*, const char*> toggles[] = {{"hair", "output hair"}, {"head", hair_json.contains("head_fit") ? "head (fitted to the face)" : "head (the generic head, placed)"}, {"query", "query strands"},
                                                           {"hair_hull", "X_h"}, {"cameras", "camera centres"}};
    for (const auto& [name, label] : toggles)
      if (layers.contains(name))
        html << "<label><input type=\"checkbox\" id=\"layer-" << name << "\"" << (std::strcmp(name, "hair") == 0 || std::strcmp(name, "head") == 0 ? " checked" : "") << "> "
             << label << "</label> ";
    html << "</p><div id=\"viewer\"></div><p id=\"viewer-status\" class=\"note\">Loading the 3D view...</p>\n";
  }
  if (!frames_html.str().empty()) html << "<h2>Frames and the output from the same cameras</h2>\n" << frames_html.str() << "\n";
  if (!strands_html.str().empty()) html << "<h2>Orientation maps and 2D strands</h2>\n" << strands_html.str() << "\n";
  if (!head_html.str().empty()) html << "<h2>The head</h2>\n" << head_html.str() << "\n";
  if (!styles_html.str().empty()) html << "<h2>Retrieved styles (front and side)</h2>\n" << styles_html.str() << "\n";
  html << "<h2>Times</h2>\n<div class=\"row\"><div><b>stage A</b>" << StagesTable(run_json.value("stages", json::array())) << "</div>";
  if (hair_json.contains("stages")) html << "<div><b>stage B</b>" << StagesTable(hair_json["stages"]) << "</div>";
  html << "</div>\n";
  if (!result.notes.empty()) {
    html << "<h2>Not in this report</h2>\n<ul class=\"note\">";
    for (const std::string& n : result.notes) html << "<li>" << Escape(n) << "</li>";
    html << "</ul>\n";
  }
  html << "<h2>run.json (parameters and measures)</h2>\n<details><summary>show</summary><pre>" << Escape(run_json.dump(1)) << "</pre></details>\n";
  if (has_3d) {
    if (result.viewer) html << "<script src=\"report/three.min.js\"></script>\n";
    html << "<script src=\"report/viewer-data.js\"></script>\n<script src=\"report/report-viewer.js\"></script>\n";
  }
  html << "</body></html>\n";

  // report/ replaced as a whole, then the page that points into it.
  const fs::path final_assets = run / "report";
  fs::remove_all(final_assets);
  fs::rename(assets, final_assets);
  cleanup.path.clear();
  WriteFileAtomically(result.html, html.str());
  result.bytes = fs::file_size(result.html);
  for (const auto& entry : fs::recursive_directory_iterator(final_assets))
    if (entry.is_regular_file()) result.bytes += entry.file_size();
  step();
  result.seconds = clock.Seconds();
  return result;
}

}  // namespace
}  // namespace hair
