#include "scenes/render.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <set>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <filesystem>

#include "base/errors.h"
#include "base/file_io.h"
#include "formats/camera_summary.h"
#include "formats/cameras.h"
#include "scenes/camera_path.h"
#include "scenes/render_scene.h"
#include "scenes/scene_set.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

TriangleMesh Sphere(double radius, int rings, int sectors) {
  TriangleMesh mesh;
  for (int r = 0; r <= rings; ++r) {
    const double theta = M_PI * r / rings;
    for (int s = 0; s < sectors; ++s) {
      const double phi = 2 * M_PI * s / sectors;
      mesh.vertices.insert(mesh.vertices.end(), {float(radius * std::sin(theta) * std::cos(phi)), float(radius * std::cos(theta)), float(radius * std::sin(theta) * std::sin(phi))});
    }
  }
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < sectors; ++s) {
      const auto a = std::uint32_t(r * sectors + s), b = std::uint32_t(r * sectors + (s + 1) % sectors);
      const auto c = std::uint32_t(a + sectors), d = std::uint32_t(b + sectors);
      mesh.faces.insert(mesh.faces.end(), {a, c, b, b, c, d});
    }
  }
  return mesh;
}

// A sphere of a head's size where the procedural head's cranium is (its centre 1.72 m up).
TriangleMesh SphereHead(int rings, int sectors) {
  TriangleMesh head = Sphere(0.09, rings, sectors);
  for (std::size_t i = 1; i < head.vertices.size(); i += 3) head.vertices[i] += 1.72f;
  return head;
}

CameraIntrinsics Intrinsics(int width, int height, double fov_degrees) {
  CameraIntrinsics k;
  k.width = width, k.height = height;
  k.fx = k.fy = 0.5 * height / std::tan(fov_degrees * M_PI / 360);
  k.cx = 0.5 * (width - 1), k.cy = 0.5 * (height - 1);
  return k;
}

double IoU(const cv::Mat& a, const cv::Mat& b) {
  int both = 0, either = 0;
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      const bool p = a.at<std::uint8_t>(y, x) != 0, q = b.at<std::uint8_t>(y, x) != 0;
      both += p && q;
      either += p || q;
    }
  }
  return either ? double(both) / either : 1.0;
}

// The analytic mask of a shape, from each pixel centre's ray.
template <typename Hits>
cv::Mat AnalyticMask(const CameraIntrinsics& k, const std::array<double, 16>& pose, Hits hits) {
  cv::Mat mask = cv::Mat::zeros(k.height, k.width, CV_8U);
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const auto ray = PixelRay(k, pose, x, y);
      if (hits(ray)) mask.at<std::uint8_t>(y, x) = 255;
    }
  }
  return mask;
}

TEST(Render, ASphereMatchesItsAnalyticProjectionAndDepth) {
  const double radius = 0.2;
  const TriangleMesh sphere = Sphere(radius, 120, 240);
  RenderOptions options;
  options.samples_per_side = 1;
  const HairRenderer renderer(&sphere, nullptr, options);
  const CameraIntrinsics k = Intrinsics(160, 120, 40);
  const auto pose = LookAt({0.3, 0.2, 1.0}, {0, 0, 0});
  const RenderedFrame frame = renderer.Render(k, pose);
  const cv::Mat expected = AnalyticMask(k, pose, [&](const std::array<double, 6>& r) {
    // |o + t d|^2 = R^2 has a real root.
    const double b = r[0] * r[3] + r[1] * r[4] + r[2] * r[5], c = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] - radius * radius;
    return b * b - c >= 0;
  });
  EXPECT_GT(IoU(frame.person_mask, expected), 0.99);
  EXPECT_EQ(cv::countNonZero(frame.hair_mask), 0);
  // Depth where the ray through the sphere's centre meets it: the camera's distance less the radius.
  CameraRig rig;
  rig.intrinsics = k;
  rig.frames.push_back({});
  rig.frames[0].world_to_camera = pose;
  const auto centre = rig.Project(0, {0, 0, 0});
  const int u = int(std::lround(centre[0])), v = int(std::lround(centre[1]));
  const auto ray = PixelRay(k, pose, u, v);
  const double b = ray[0] * ray[3] + ray[1] * ray[4] + ray[2] * ray[5], c = ray[0] * ray[0] + ray[1] * ray[1] + ray[2] * ray[2] - radius * radius;
  const double t = -b - std::sqrt(b * b - c);
  const double z = t * (ray[3] * pose[8] + ray[4] * pose[9] + ray[5] * pose[10]);
  EXPECT_NEAR(frame.depth.at<float>(v, u), z, 0.001);
  EXPECT_EQ(frame.depth.at<float>(0, 0), 0.0f);  // The corner sees the room.
}

TEST(Render, ACylinderOfHairMatchesItsAnalyticProjectionAndOrientation) {
  // One strand along x: Embree's round linear curve, a cylinder with round ends (a capsule).
  HairModel strand;
  strand.points = {-0.2f, 0.0f, 0.0f, 0.2f, 0.0f, 0.0f};
  strand.strand_offsets = {0, 2};
  RenderOptions options;
  options.samples_per_side = 1;
  options.hair_radius = 0.03;
  const HairRenderer renderer(nullptr, &strand, options);
  const CameraIntrinsics k = Intrinsics(160, 120, 40);
  const auto pose = LookAt({0.0, 0.1, 1.0}, {0, 0, 0});
  const RenderedFrame frame = renderer.Render(k, pose);
  const cv::Mat expected = AnalyticMask(k, pose, [&](const std::array<double, 6>& r) {
    // The ray's closest approach to the segment, sampled finely along the segment.
    double best = 1e9;
    for (int i = 0; i <= 2000; ++i) {
      const double px = -0.2 + 0.4 * i / 2000.0;
      const double w[3] = {px - r[0], -r[1], -r[2]};
      const double along = std::max(0.0, w[0] * r[3] + w[1] * r[4] + w[2] * r[5]);
      const double dx = w[0] - along * r[3], dy = w[1] - along * r[4], dz = w[2] - along * r[5];
      best = std::min(best, dx * dx + dy * dy + dz * dz);
    }
    return best <= 0.03 * 0.03;
  });
  EXPECT_GT(IoU(frame.hair_mask, expected), 0.99);
  EXPECT_EQ(cv::countNonZero(frame.hair_mask != frame.person_mask), 0);
  // Seen from the front, the strand runs across the image: orientation 0 (or just under pi).
  const float theta = frame.orientation.at<float>(int(std::lround(k.cy)) + 4, int(std::lround(k.cx)));
  EXPECT_LT(std::min(double(theta), M_PI - theta), 0.05);
  EXPECT_TRUE(std::isnan(frame.orientation.at<float>(0, 0)));
}

TEST(Render, PixelRaysAndProjectionAreInverse) {
  const CameraIntrinsics k = Intrinsics(640, 480, 45);
  CameraRig rig;
  rig.intrinsics = k;
  rig.frames.push_back({});
  rig.frames[0].world_to_camera = LookAt({0.5, 1.9, 0.4}, {0, 1.72, 0}, 7);
  for (double u : {0.0, 100.5, 639.0}) {
    for (double v : {0.0, 240.0, 479.0}) {
      const auto ray = PixelRay(k, rig.frames[0].world_to_camera, u, v);
      for (double t : {0.1, 2.0}) {
        const auto p = rig.Project(0, {ray[0] + t * ray[3], ray[1] + t * ray[4], ray[2] + t * ray[5]});
        EXPECT_NEAR(p[0], u, 1e-6);
        EXPECT_NEAR(p[1], v, 1e-6);
      }
    }
  }
  const auto centre = CameraCentre(rig.frames[0]);
  EXPECT_NEAR(centre[0], 0.5, 1e-9);
  EXPECT_NEAR(centre[1], 1.9, 1e-9);
  EXPECT_NEAR(centre[2], 0.4, 1e-9);
}

TEST(Render, TheSameInputsGiveTheSameImages) {
  const TriangleMesh sphere = Sphere(0.1, 30, 60);
  HairModel strand;
  strand.points = {-0.1f, 0.12f, 0.0f, 0.0f, 0.15f, 0.05f, 0.1f, 0.12f, 0.0f};
  strand.strand_offsets = {0, 3};
  RenderOptions options;
  options.noise = 3;
  options.hair_radius = 0.004;
  const HairRenderer renderer(&sphere, &strand, options);
  const CameraIntrinsics k = Intrinsics(96, 72, 40);
  FrameSettings settings;
  settings.blur_to = LookAt({0.05, 0.0, 0.6}, {0, 0.05, 0});
  settings.noise_seed = 5;
  const auto pose = LookAt({0.0, 0.0, 0.6}, {0, 0.05, 0});
  const RenderedFrame a = renderer.Render(k, pose, settings), b = renderer.Render(k, pose, settings);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0);
  EXPECT_GT(cv::countNonZero(a.hair_mask), 10);
  settings.noise_seed = 6;
  EXPECT_GT(cv::norm(a.image, renderer.Render(k, pose, settings).image, cv::NORM_INF), 0);  // Other noise.
}

TEST(CameraPath, EveryKindLooksAtTheHeadAndSweepsItsRange) {
  for (const char* name : {"interview", "selfie", "turntable"}) {
    CameraPathOptions options;
    options.kind = CameraPathKindFromName(name);
    options.frames = 21;
    const CameraRig rig = MakeCameraPath(options);
    ASSERT_EQ(rig.frames.size(), 21u);
    double min_azimuth = 1e9, max_azimuth = -1e9;
    for (std::size_t f = 0; f < rig.frames.size(); ++f) {
      const auto p = rig.Project(f, options.target);
      EXPECT_GT(p[2], 0.4) << name;
      // The head centre stays near the image centre (a selfie's aim wobbles a little).
      EXPECT_LT(std::abs(p[0] - rig.intrinsics.cx), 0.15 * rig.intrinsics.width) << name << " frame " << f;
      EXPECT_LT(std::abs(p[1] - rig.intrinsics.cy), 0.15 * rig.intrinsics.height) << name << " frame " << f;
      const auto c = CameraCentre(rig.frames[f]);
      const double azimuth = std::atan2(c[0] - options.target[0], c[2] - options.target[2]) * 180 / M_PI;
      min_azimuth = std::min(min_azimuth, azimuth), max_azimuth = std::max(max_azimuth, azimuth);
    }
    if (std::string(name) != "turntable") {
      EXPECT_NEAR(min_azimuth, -75, 4) << name;
      EXPECT_NEAR(max_azimuth, 75, 4) << name;
    } else {
      EXPECT_GT(max_azimuth - min_azimuth, 300);
    }
  }
  EXPECT_THROW(CameraPathKindFromName("orbit"), ValueError);
}

TEST(SceneSet, TheProfileSetShowsTheFaceLittleOrNotAtAll) {
  const std::vector<SceneSpec> set = SceneSet("profile");
  ASSERT_EQ(set.size(), 4u);
  for (const SceneSpec& s : set) {
    const SceneOptions options = s.Options();
    const CameraRig rig = MakeCameraPath(options.path);
    // Where each path's cameras are, in degrees from the face (wrapped to [0, 180]).
    double nearest = 180, farthest = 0;
    for (const CameraFrame& f : rig.frames) {
      const auto c = CameraCentre(f);
      const double azimuth = std::abs(std::remainder(std::atan2(c[0], c[2]) * 180 / M_PI, 360.0));
      nearest = std::min(nearest, azimuth), farthest = std::max(farthest, azimuth);
    }
    if (s.name.find("three-quarter") != std::string::npos || s.name.find("turn-nod") != std::string::npos) {
      EXPECT_LT(nearest, 15) << s.name;  // A face in the first frames...
      EXPECT_GT(farthest, 95) << s.name;  // ...then past profile.
    } else if (s.name.find("back") != std::string::npos) {
      EXPECT_GT(nearest, 115) << s.name;
    } else {
      EXPECT_GT(nearest, 25) << s.name;
      EXPECT_LT(std::atan2(CameraCentre(rig.frames[0])[0], CameraCentre(rig.frames[0])[2]), 0) << s.name;  // The head's right side.
    }
  }
  EXPECT_THROW(SceneSet("profiles"), ValueError);
}

// The hair network's rendered training frames must not be the benchmark's: no style of another
// set, and every side of the head, since the photos show few backs.
TEST(SceneSet, TheTrainSetUsesStylesNoOtherSetUsesAndSeesEverySideOfTheHead) {
  const std::vector<SceneSpec> train = SceneSet("train");
  ASSERT_EQ(train.size(), 30u);
  std::set<std::uint64_t> others;
  for (const char* name : {"ci", "benchmark", "heads", "profile"})
    for (const SceneSpec& s : SceneSet(name)) others.insert(s.style_index);
  std::set<std::uint64_t> styles;
  bool back = false, front = false;
  for (const SceneSpec& s : train) {
    EXPECT_EQ(others.count(s.style_index), 0u) << s.name;
    styles.insert(s.style_index);
    EXPECT_NO_THROW(s.head_shape.Check()) << s.name;
    for (int c = 0; c < 3; ++c) EXPECT_TRUE(s.root_colour[c] >= 0 && s.root_colour[c] <= 1 && s.tip_colour[c] >= 0 && s.tip_colour[c] <= 1) << s.name;
    const double light = std::sqrt(s.light[0] * s.light[0] + s.light[1] * s.light[1] + s.light[2] * s.light[2]);
    EXPECT_NEAR(light, 1.0, 1e-9) << s.name;
    EXPECT_GT(s.light[1], 0.3) << s.name;  // From above.
    for (const CameraFrame& f : MakeCameraPath(s.Options().path).frames) {
      const auto c = CameraCentre(f);
      const double azimuth = std::abs(std::remainder(std::atan2(c[0], c[2]) * 180 / M_PI, 360.0));
      back = back || azimuth > 150, front = front || azimuth < 30;
    }
  }
  EXPECT_EQ(styles.size(), 30u);
  EXPECT_TRUE(back && front);
}

TEST(RenderScene, WritesFramesTruthCamerasAndAnH264VideoAndRefusesOtherFolders) {
  const fs::path root = fs::temp_directory_path() / ("hair_render_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const TriangleMesh moved = SphereHead(20, 40);
  HairModel hair;
  for (int s = 0; s < 50; ++s) {
    const double a = 2 * M_PI * s / 50;
    for (int v = 0; v < 5; ++v) hair.points.insert(hair.points.end(), {float(0.095 * std::cos(a)), float(1.76 - 0.02 * v), float(0.095 * std::sin(a))});
    hair.strand_offsets.push_back(std::uint32_t(hair.points.size() / 3));
  }
  SceneOptions options;
  options.path.frames = 3;
  options.path.width = 64, options.path.height = 48;
  options.render.samples_per_side = 1;
  const SceneReport report = RenderScene(hair, moved, options, root / "scene");
  EXPECT_EQ(report.frames, 3);
  EXPECT_EQ(report.video_codec, "h264");
  const CameraRig rig = ReadCamerasJson(root / "scene" / "cameras.json");
  ASSERT_EQ(rig.frames.size(), 3u);
  for (const char* f : {"frames/frame-00002.png", "truth/hair-00000.png", "truth/person-00001.png", "truth/depth-00002.png", "truth/orientation-00000.png",
                        "truth/strands.hair", "truth/head.ply", "scene.json"}) {
    EXPECT_TRUE(fs::exists(root / "scene" / f)) << f;
  }
  const cv::Mat frame = cv::imread((root / "scene" / rig.frames[1].file).string());
  EXPECT_EQ(frame.cols, 64);
  const cv::Mat depth = cv::imread((root / "scene" / "truth" / "depth-00001.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16U);
  cv::VideoCapture video((root / "scene" / "video.mp4").string());
  ASSERT_TRUE(video.isOpened());
  int frames = 0;
  for (cv::Mat image; video.read(image);) ++frames;
  EXPECT_EQ(frames, 3);
  EXPECT_FALSE(fs::exists(root / "scene.partial"));
  // Stopped after two frames: nothing under the final name; a rerun keeps the two frames.
  fs::remove_all(root / "scene");
  EXPECT_THROW(RenderScene(hair, moved, options, root / "scene", [](std::size_t done, std::size_t) { return done < 2; }), IoError);
  EXPECT_FALSE(fs::exists(root / "scene"));
  EXPECT_TRUE(fs::exists(root / "scene.partial" / "frames" / "frame-00001.png"));
  const SceneReport resumed = RenderScene(hair, moved, options, root / "scene");
  EXPECT_EQ(resumed.frames_kept, 2);
  EXPECT_EQ(resumed.frames, 1);
  EXPECT_FALSE(fs::exists(root / "scene.partial"));
  // Other options start again.
  options.noise = 5;
  EXPECT_THROW(RenderScene(hair, moved, options, root / "scene", [](std::size_t done, std::size_t) { return done < 1; }), IoError);
  options.noise = 2;
  EXPECT_EQ(RenderScene(hair, moved, options, root / "scene").frames_kept, 0);
  // A folder that is not a scene is not replaced.
  fs::create_directories(root / "other");
  EXPECT_THROW(RenderScene(hair, moved, options, root / "other"), IoError);
  fs::remove_all(root);
}


TEST(SceneSet, ThePhoneSetIsFourKAtSixtyFramesASecondAndALongClipThatStaysStill) {
  const std::vector<SceneSpec> set = SceneSet("phone");
  ASSERT_EQ(set.size(), 2u);
  const SceneOptions fourk = set[0].Options(), long_clip = set[1].Options();
  EXPECT_EQ(fourk.video_width, 3840);
  EXPECT_EQ(fourk.video_height, 2160);
  EXPECT_EQ(fourk.path.fps, 60);
  EXPECT_NEAR(fourk.path.frames / fourk.path.fps, 20, 1e-9);  // The 20 s clip.
  EXPECT_EQ(fourk.blur_samples, 1);
  EXPECT_EQ(long_clip.video_width, 0);
  EXPECT_NEAR(long_clip.path.frames / long_clip.path.fps, 20, 1e-9);
  EXPECT_GE(long_clip.still_seconds, 4 * long_clip.path.frames / long_clip.path.fps);  // Mostly still.
  for (const SceneOptions& o : {fourk, long_clip}) EXPECT_NO_THROW(o.Check());
}

// A 4K phone clip of a scene rendered small: the video is scaled up and may go on still after the
// last frame; frames/ and the truth keep the rendered size and count.
TEST(RenderScene, AVideoLargerThanTheFramesAndAStillEnd) {
  const fs::path root = fs::temp_directory_path() / ("hair_render_video_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const TriangleMesh head = SphereHead(12, 24);
  HairModel hair;
  for (int v = 0; v < 5; ++v) hair.points.insert(hair.points.end(), {0.0f, float(1.82 - 0.02 * v), 0.09f});
  hair.strand_offsets.push_back(std::uint32_t(hair.points.size() / 3));
  SceneOptions options;
  options.path.frames = 4, options.path.fps = 20;
  options.path.width = 64, options.path.height = 48;
  options.render.samples_per_side = 1;
  options.blur_samples = 1;
  options.video_width = 256, options.video_height = 192;
  options.still_seconds = 0.5;  // 10 more frames at 20 fps.
  RenderScene(hair, head, options, root / "scene");
  cv::VideoCapture video((root / "scene" / "video.mp4").string());
  ASSERT_TRUE(video.isOpened());
  int frames = 0;
  cv::Mat image, rendered_last, video_last;
  for (; video.read(image); ++frames) {
    EXPECT_EQ(image.cols, 256);
    EXPECT_EQ(image.rows, 192);
    if (frames == 3) rendered_last = image.clone();
    video_last = image.clone();
  }
  EXPECT_EQ(frames, 14);
  ASSERT_FALSE(rendered_last.empty() || video_last.empty());
  // The end holds the last rendered frame (up to the codec's noise).
  EXPECT_LT(cv::norm(video_last, rendered_last, cv::NORM_L1) / double(video_last.total() * 3), 2.0);
  EXPECT_EQ(cv::imread((root / "scene" / "frames" / "frame-00003.png").string()).cols, 64);
  EXPECT_FALSE(fs::exists(root / "scene" / "frames" / "frame-00004.png"));
  const auto bytes = ReadFileBytes(root / "scene" / "scene.json");
  const nlohmann::json scene = nlohmann::json::parse(bytes.begin(), bytes.end());
  EXPECT_EQ(scene["frames"], 4);
  EXPECT_EQ(scene["video_frames"], 14);
  options.video_width = 256, options.video_height = 0;
  EXPECT_THROW(options.Check(), ValueError);
  options.video_height = 192, options.still_seconds = -1;
  EXPECT_THROW(options.Check(), ValueError);
  fs::remove_all(root);
}

}  // namespace
}  // namespace hair
