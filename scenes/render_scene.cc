#include "scenes/render_scene.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "base/json_file.h"
#include "base/timer.h"
#include "formats/cameras.h"
#include "formats/example_model.h"
#include "formats/image_files.h"
#include "formats/strand_formats.h"

namespace hair {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;


json WearJson(const std::vector<WornMesh>& wear) {
  json list = json::array();
  for (const WornMesh& w : wear) list.push_back({{"name", w.name}, {"colour", w.colour}, {"vertices", w.mesh.num_vertices()}, {"faces", w.mesh.num_faces()}});
  return list;
}

json OptionsJson(const SceneOptions& o) {
  const CameraPathOptions& p = o.path;
  const RenderOptions& r = o.render;
  return json{{"path", {{"kind", CameraPathKindName(p.kind)}, {"frames", p.frames}, {"width", p.width}, {"height", p.height}, {"vertical_fov", p.vertical_fov},
                        {"azimuth_min", p.azimuth_min}, {"azimuth_max", p.azimuth_max}, {"pitch", p.pitch}, {"distance", p.distance},
                        {"distance_jitter", p.distance_jitter}, {"shake", p.shake}, {"target", p.target}, {"fps", p.fps}, {"seed", p.seed}}},
              {"render", {{"hair_radius", r.hair_radius}, {"root_colour", r.root_colour}, {"tip_colour", r.tip_colour}, {"skin_colour", r.skin_colour},
                          {"light_direction", r.light_direction}, {"light_intensity", r.light_intensity}, {"fill_direction", r.fill_direction},
                          {"fill_intensity", r.fill_intensity}, {"ambient", r.ambient}, {"shadows", r.shadows},
                          {"room_follows_camera", r.room_follows_camera}, {"samples_per_side", r.samples_per_side}, {"exposure", r.exposure},
                          {"face_landmarks", r.face_landmarks.size()}, {"wear", WearJson(r.wear)}}},
              {"blur_samples", o.blur_samples}, {"shutter", o.shutter}, {"exposure_jitter", o.exposure_jitter}, {"noise", o.noise}, {"write_video", o.write_video},
              {"video_width", o.video_width}, {"video_height", o.video_height}, {"still_seconds", o.still_seconds}};
}

}  // namespace

void SceneOptions::Check() const {
  path.Check();
  render.Check();
  if (blur_samples < 1 || blur_samples > 32) throw ValueError("render: blur samples must be in [1, 32]");
  if (!(exposure_jitter >= 0 && exposure_jitter < 0.9) || !(noise >= 0 && noise < 128)) throw ValueError("render: bad exposure jitter or noise");
  if (!(shutter >= 0 && shutter <= 1)) throw ValueError("render: the shutter must be a fraction of the frame interval, in [0, 1]");
  if ((video_width == 0) != (video_height == 0) || video_width < 0 || video_height < 0 || video_width > 8192 || video_height > 8192) {
    throw ValueError("render: the video size must be both 0 (the rendered size) or both in [1, 8192] pixels");
  }
  if (!(still_seconds >= 0 && still_seconds <= 3600)) throw ValueError("render: the still end must be in [0, 3600] seconds");
}

SceneReport RenderScene(const HairModel& hair, const TriangleMesh& head, const SceneOptions& options, const fs::path& output, const ProgressCallback& progress) {
  options.Check();
  if (fs::exists(output) && !fs::exists(output / "scene.json")) {
    throw IoError(output.string() + ": exists and is not a rendered scene (no scene.json); choose another output folder");
  }
  const fs::path partial = output.string() + ".partial";
  const json parameters = OptionsJson(options);
  // Resume only what the same options and the same inputs rendered.
  auto hash = [](const auto& values) {
    return ChecksumHex(Checksum64({reinterpret_cast<const std::uint8_t*>(values.data()), values.size() * sizeof(values[0])}));
  };
  std::string inputs = hash(hair.points) + hash(hair.strand_offsets) + hash(head.vertices) + hash(head.faces);
  for (const WornMesh& w : options.render.wear) inputs += hash(w.mesh.vertices) + hash(w.mesh.faces);
  const json identity{{"options", parameters}, {"inputs", inputs}, {"cameras", options.cameras ? CamerasToJson(*options.cameras) : ""}};
  bool resume = false;
  try {
    if (fs::exists(partial / "partial.json")) {
      const auto bytes = ReadFileBytes(partial / "partial.json");
      resume = json::parse(bytes.begin(), bytes.end()) == identity;
    }
  } catch (const std::exception&) {
    resume = false;
  }
  if (!resume) fs::remove_all(partial);
  fs::create_directories(partial / "frames");
  fs::create_directories(partial / "truth");
  WriteJsonFile(partial / "partial.json", identity, 1);

  CameraRig rig = options.cameras ? *options.cameras : MakeCameraPath(options.path);
  if (rig.frames.empty()) throw ValueError("render: the cameras have no frame");
  for (std::size_t f = 0; f < rig.frames.size(); ++f) {
    if (rig.frames[f].intrinsics && (rig.frames[f].intrinsics->width != rig.intrinsics.width || rig.frames[f].intrinsics->height != rig.intrinsics.height)) {
      throw ValueError("render: frame " + std::to_string(f) + " of the cameras has its own image size; a video has one");
    }
    char name[32];
    std::snprintf(name, sizeof name, "frame-%05zu.png", f);
    rig.frames[f].file = name;
  }
  CameraRig written = rig;
  for (CameraFrame& f : written.frames) f.file = "frames/" + f.file;
  WriteCamerasJson(written, partial / "cameras.json");
  WriteHairModel(hair, partial / "truth" / "strands.hair", StrandFormat::kCemYukselHair);
  WriteTriangleMesh(head, partial / "truth" / "head.ply");
  for (const WornMesh& w : options.render.wear) WriteTriangleMesh(w.mesh, partial / "truth" / ("wear-" + (w.name.empty() ? std::string("mesh") : w.name) + ".ply"));
  if (!options.render.face_landmarks.empty()) {
    // The true 3D landmarks, for measuring the head-frame alignment of issue 7.
    json landmarks = json::array();
    for (const Landmark& l : options.render.face_landmarks) landmarks.push_back({{"dlib_index", l.dlib_index}, {"position", l.position}});
    WriteJsonFile(partial / "truth" / "landmarks.json", json{{"units", "metres"}, {"landmarks", landmarks}}, 1);
  }

  SplitMix64 random(options.path.seed * 0x2545f4914f6cdd1dull + 11);
  std::vector<double> exposures(rig.frames.size());
  for (double& e : exposures) e = 1.0 + options.exposure_jitter * (2 * random.Uniform() - 1);

  RenderOptions render = options.render;
  render.noise = options.noise;
  const HairRenderer renderer(&head, &hair, render);
  SceneReport report;
  double seconds = 0;
  const int n = int(rig.frames.size());
  for (int i = 0; i < n; ++i) {
    const char* stems[5] = {"frame", "hair", "person", "depth", "orientation"};
    const fs::path files[5] = {partial / "frames" / NumberedPngName(stems[0], i), partial / "truth" / NumberedPngName(stems[1], i), partial / "truth" / NumberedPngName(stems[2], i),
                               partial / "truth" / NumberedPngName(stems[3], i), partial / "truth" / NumberedPngName(stems[4], i)};
    bool done = resume;
    for (const fs::path& f : files) done = done && fs::exists(f);
    if (done) {
      ++report.frames_kept;
    } else {
      const Stopwatch start;
      FrameSettings settings;
      settings.exposure = exposures[std::size_t(i)];
      settings.noise_seed = options.path.seed * 1000003 + std::uint64_t(i);
      settings.blur_samples = options.blur_samples;
      // Blur over the shutter time towards the next frame's pose.
      const auto& pose = rig.frames[std::size_t(i)].world_to_camera;
      if (options.blur_samples > 1 && i + 1 < n) {
        settings.blur_to = pose;
        for (std::size_t k = 0; k < 16; ++k) (*settings.blur_to)[k] = (1 - options.shutter) * pose[k] + options.shutter * rig.frames[std::size_t(i) + 1].world_to_camera[k];
      }
      const RenderedFrame frame = renderer.Render(rig.IntrinsicsOf(rig.frames[std::size_t(i)]), pose, settings);
      seconds += start.Seconds();
      ++report.frames;
      const cv::Mat depth = DepthToPng16(frame.depth);
      cv::Mat orientation(frame.orientation.size(), CV_16U);
      for (int y = 0; y < orientation.rows; ++y) {
        for (int x = 0; x < orientation.cols; ++x) {
          const float theta = frame.orientation.at<float>(y, x);
          orientation.at<std::uint16_t>(y, x) = std::isnan(theta) ? 0 : std::uint16_t(1 + std::lround(theta / M_PI * 65534.0) % 65535);
        }
      }
      // The frame last: its presence with the truth marks the frame done.
      WritePngAtomically(frame.hair_mask, files[1]);
      WritePngAtomically(frame.person_mask, files[2]);
      WritePngAtomically(depth, files[3]);
      WritePngAtomically(orientation, files[4]);
      WritePngAtomically(frame.image, files[0]);
    }
    if (progress && !progress(std::size_t(i + 1), std::size_t(n))) throw IoError(partial.string() + ": stopped after frame " + std::to_string(i) + "; rerun to resume");
  }
  report.seconds_per_frame = report.frames > 0 ? seconds / report.frames : 0;

  long video_frames = 0;
  if (options.write_video) {
    // H.264 in MP4 through OpenCV's FFmpeg backend; OpenCV picks the container from the name.
    const fs::path video = partial / "video.partial.mp4";
    const cv::Size rendered(rig.intrinsics.width, rig.intrinsics.height);
    const cv::Size size = options.video_width > 0 ? cv::Size(options.video_width, options.video_height) : rendered;
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('a', 'v', 'c', '1'), options.path.fps, size);
    if (!writer.isOpened()) throw IoError(video.string() + ": OpenCV could not open an H.264 writer (is FFmpeg with libx264 installed? scripts/install-deps.sh)");
    cv::Mat image;
    for (int i = 0; i < n; ++i) {
      image = cv::imread((partial / "frames" / NumberedPngName("frame", i)).string(), cv::IMREAD_COLOR);
      if (image.empty()) throw IoError((partial / "frames" / NumberedPngName("frame", i)).string() + ": cannot read the frame back for the video");
      if (size != rendered) cv::resize(image, image, size, 0, 0, cv::INTER_CUBIC);
      writer.write(image);
    }
    const long held = std::lround(options.still_seconds * options.path.fps);
    for (long k = 0; k < held; ++k) writer.write(image);
    video_frames = n + held;
    writer.release();
    fs::rename(video, partial / "video.mp4");
    report.video_codec = "h264";
  }
  json scene{{"format", "hair-toolkit rendered scene"},
             {"version", 1},
             {"frames", n},
             {"options", parameters},
             {"exposures", exposures},
             {"video", options.write_video ? "video.mp4" : ""},
             {"video_codec", report.video_codec},
             {"video_frames", video_frames},
             {"truth",
              {{"hair_mask", "truth/hair-NNNNN.png: 255 where the first surface is hair"},
               {"person_mask", "truth/person-NNNNN.png: 255 where it is hair, head or something worn"},
               {"depth", "truth/depth-NNNNN.png: uint16, camera z in units of 0.1 mm, 0 where nothing"},
               {"orientation", "truth/orientation-NNNNN.png: uint16, 0 off the hair, else 1 + round(theta / pi * 65534), theta in [0, pi), x right, y down"},
               {"strands", "truth/strands.hair"},
               {"head", "truth/head.ply"},
               {"wear", "truth/wear-NAME.ply: what the person wears (not hair), as listed in options.render.wear"}}},
             {"seconds_per_frame", report.seconds_per_frame}};
  WriteJsonFile(partial / "scene.json", scene, 1);
  fs::remove(partial / "partial.json");
  if (fs::exists(output)) fs::remove_all(output);
  fs::rename(partial, output);
  return report;
}

void WriteTurntableSheet(const fs::path& scene) {
  const CameraRig rig = ReadCamerasJson(scene / "cameras.json");
  if (rig.frames.size() < 24) throw FormatError((scene / "cameras.json").string() + ": a turntable sheet needs 24 frames");
  std::vector<cv::Mat> views;
  for (std::size_t f = 0; f < 24; f += 3) views.push_back(ReadImageFile(scene / rig.frames[f].file, cv::IMREAD_COLOR));
  cv::Mat top, bottom, sheet;
  cv::hconcat(std::vector<cv::Mat>(views.begin(), views.begin() + 4), top);
  cv::hconcat(std::vector<cv::Mat>(views.begin() + 4, views.end()), bottom);
  cv::vconcat(top, bottom, sheet);
  WritePngAtomically(sheet, scene / "preview.png");
}

}  // namespace hair
