// Unit tests of stage A's parts: similarity and camera transfer, view confidence, visual hull,
// COLMAP's text model, frame extraction, person masks, depth files.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <thread>

#include "base/errors.h"
#include "formats/cameras.h"
#include "formats/example_model.h"
#include "formats/image_files.h"
#include "formats/vec3.h"
#include "recon/a_head_shape/colmap_sfm.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "recon/a_head_shape/head_alignment.h"
#include "recon/a_head_shape/head_shape.h"
#include "recon/a_head_shape/person_mask.h"
#include "recon/a_head_shape/segmentation_network.h"
#include "recon/a_head_shape/video_frames.h"
#include "recon/a_head_shape/visual_hull.h"
#include "recon/stage_runner.h"
#include "scenes/camera_path.h"
#include "scenes/render.h"
#include "scenes/test_scene.h"
#include "synth/procedural_head.h"

namespace hair {
namespace {

namespace fs = std::filesystem;
fs::path TestFolder(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("hair_frontend_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

CameraIntrinsics Intrinsics(int width, int height, double f) {
  CameraIntrinsics k;
  k.width = width, k.height = height, k.fx = k.fy = f, k.cx = 0.5 * (width - 1), k.cy = 0.5 * (height - 1);
  return k;
}

TEST(Similarity, FitRecoversAKnownTransformAndMovesCamerasWithThePoints) {
  Similarity truth;
  truth.scale = 2.5;
  const double a = 0.7;  // About z, then the translation.
  truth.rotation = {std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1};
  truth.translation = {0.3, -1.2, 4.0};
  SplitMix64 random(7);
  std::vector<Vec3> from, to;
  for (int i = 0; i < 20; ++i) {
    from.push_back({random.Uniform() - 0.5, random.Uniform() - 0.5, random.Uniform() - 0.5});
    to.push_back(truth.Apply(from.back()));
  }
  const Similarity fit = FitSimilarity(from, to);
  EXPECT_NEAR(fit.scale, 2.5, 1e-9);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(fit.rotation[std::size_t(k)], truth.rotation[std::size_t(k)], 1e-9);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(fit.translation[std::size_t(k)], truth.translation[std::size_t(k)], 1e-9);
  EXPECT_THROW(FitSimilarity({from[0], from[1]}, {to[0], to[1]}), ValueError);

  // A point and the cameras moved together: the same pixel, the depth times the scale.
  CameraRig rig;
  rig.intrinsics = Intrinsics(640, 480, 600);
  CameraFrame frame;
  frame.world_to_camera = LookAt({0.4, 0.2, 1.0}, {0, 0, 0});
  rig.frames.push_back(frame);
  const CameraRig moved = truth.Apply(rig);
  for (const Vec3& p : from) {
    const auto before = rig.Project(0, p), after = moved.Project(0, truth.Apply(p));
    EXPECT_NEAR(before[0], after[0], 1e-6);
    EXPECT_NEAR(before[1], after[1], 1e-6);
    EXPECT_NEAR(after[2], 2.5 * before[2], 1e-9);
  }
}

TEST(ViewConfidence, OneInsideTheRangesAndAGaussianOfTheAngleOutside) {
  const double d = std::numbers::pi / 180;
  // Cameras from -30 to +30 degrees: confident from -120 to -60 and from 60 to 120.
  const std::array<double, 4> ranges{-120 * d, -60 * d, 60 * d, 120 * d};
  EXPECT_EQ(ViewConfidence(ranges, -90 * d), 1.0);
  EXPECT_EQ(ViewConfidence(ranges, 100 * d), 1.0);
  const double sigma = std::numbers::pi / 18;
  EXPECT_NEAR(ViewConfidence(ranges, 0), std::exp(-std::pow(60 * d, 2) / (2 * sigma * sigma)), 1e-12);
  EXPECT_NEAR(ViewConfidence(ranges, 130 * d), std::exp(-std::pow(10 * d, 2) / (2 * sigma * sigma)), 1e-12);
  EXPECT_NEAR(ViewConfidence(ranges, 180 * d), std::exp(-std::pow(60 * d, 2) / (2 * sigma * sigma)), 1e-12);  // Wraps at pi.
  EXPECT_NEAR(HeadAzimuth({1, 1.72, 0}), std::numbers::pi / 2, 1e-12);
}

// Cameras on three rings around a sphere and the sphere's analytic silhouettes.
struct SphereViews {
  CameraRig rig;
  std::vector<cv::Mat> masks;
  Vec3 centre{0, 1.72, 0};
  double radius = 0.1;
};

SphereViews MakeSphereViews() {
  SphereViews s;
  s.rig.intrinsics = Intrinsics(160, 120, 150);
  for (double elevation : {-0.4, 0.0, 0.5}) {
    for (int i = 0; i < 8; ++i) {
      const double azimuth = 2 * std::numbers::pi * i / 8 + elevation;
      const Vec3 eye{s.centre[0] + 0.8 * std::cos(elevation) * std::sin(azimuth), s.centre[1] + 0.8 * std::sin(elevation),
                     s.centre[2] + 0.8 * std::cos(elevation) * std::cos(azimuth)};
      CameraFrame f;
      f.world_to_camera = LookAt(eye, s.centre);
      s.rig.frames.push_back(f);
      cv::Mat mask = cv::Mat::zeros(120, 160, CV_8U);
      for (int y = 0; y < 120; ++y) {
        for (int x = 0; x < 160; ++x) {
          const auto ray = PixelRay(s.rig.intrinsics, f.world_to_camera, x, y);
          const Vec3 oc{ray[0] - s.centre[0], ray[1] - s.centre[1], ray[2] - s.centre[2]};
          const double b = oc[0] * ray[3] + oc[1] * ray[4] + oc[2] * ray[5];
          const double c = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - s.radius * s.radius;
          if (b * b - c >= 0) mask.at<unsigned char>(y, x) = 255;
        }
      }
      s.masks.push_back(mask);
    }
  }
  return s;
}

double SphereIoU(const VisualHull& hull, const SphereViews& s) {
  std::size_t inter = 0, uni = 0;
  for (int z = 0; z < hull.dims[2]; ++z) {
    for (int y = 0; y < hull.dims[1]; ++y) {
      for (int x = 0; x < hull.dims[0]; ++x) {
        const double p[3] = {hull.origin[0] + x * hull.voxel_size - s.centre[0], hull.origin[1] + y * hull.voxel_size - s.centre[1],
                             hull.origin[2] + z * hull.voxel_size - s.centre[2]};
        const bool inside = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= s.radius * s.radius;
        const bool carved = hull.occupied[hull.Index(x, y, z)] != 0;
        inter += inside && carved, uni += inside || carved;
      }
    }
  }
  return double(inter) / double(uni);
}

TEST(VisualHull, CarvesASphereFromItsSilhouettesAndToleratesAWrongMask) {
  SphereViews s = MakeSphereViews();
  VisualHullOptions options;
  options.voxel_size = 0.005;
  const VisualHull hull = CarveVisualHull(s.rig, s.masks, options);
  // 24 views of a sphere: the hull is the sphere with small polyhedral caps between the views.
  EXPECT_GT(SphereIoU(hull, s), 0.85);
  // One empty mask (a failed segmentation) is outvoted...
  s.masks[5].setTo(0);
  const VisualHull tolerant = CarveVisualHull(s.rig, s.masks, options);
  EXPECT_GT(SphereIoU(tolerant, s), 0.85);
  // ...but without tolerance it removes everything that view sees.
  options.tolerance = 0;
  EXPECT_THROW(CarveVisualHull(s.rig, s.masks, options), ValueError);
  // The mesh is closed around the sphere, and confidence follows the azimuth.
  VisualHull meshed = hull;
  const double d = std::numbers::pi / 180;
  MeshVisualHull(meshed, {-100 * d, -80 * d, 80 * d, 100 * d});
  ASSERT_GT(meshed.mesh.num_vertices(), 100u);
  meshed.mesh.Validate("hull");
  double side = 0, front = 0;
  int sides = 0, fronts = 0;
  for (std::size_t v = 0; v < meshed.mesh.num_vertices(); ++v) {
    const float* p = &meshed.mesh.vertices[3 * v];
    const double r = std::hypot(p[0] - s.centre[0], p[1] - s.centre[1], p[2] - s.centre[2]);
    EXPECT_NEAR(r, s.radius, 0.02);
    const double g = std::abs(HeadAzimuth({p[0], p[1], p[2]})) / d;
    if (g > 82 && g < 98) side += meshed.confidence[v], ++sides;
    if (g < 30) front += meshed.confidence[v], ++fronts;
  }
  EXPECT_NEAR(side / sides, 1.0, 1e-9);
  EXPECT_LT(front / fronts, 0.01);
}

// The run's check on its cameras: a hull carved from right cameras covers its masks; masks of a
// person wider than what the cameras agree on (or cameras that do not see the same thing) are
// covered less.
TEST(VisualHull, ItsSilhouettesCoverTheMasksThatCarvedIt) {
  SphereViews s = MakeSphereViews();
  VisualHullOptions options;
  options.voxel_size = 0.005;
  VisualHull hull = CarveVisualHull(s.rig, s.masks, options);
  MeshVisualHull(hull, {-1, 1, -1, 1});
  const double right = HullSilhouetteCoverage(s.rig, s.masks, hull.mesh);
  EXPECT_GT(right, 0.95);
  EXPECT_LE(right, 1.0);
  // Each mask grown by 4 pixels (the sphere's outline is about 40 across): the hull's outline
  // covers about (20 / 24)^2 of it.
  std::vector<cv::Mat> wider;
  for (const cv::Mat& m : s.masks) {
    cv::Mat grown;
    cv::dilate(m, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    wider.push_back(grown);
  }
  const double wide = HullSilhouetteCoverage(s.rig, wider, hull.mesh);
  EXPECT_LT(wide, right - 0.1);
  EXPECT_GT(wide, 0.5);
  // No mask to judge: 0; a mask missing: an error.
  std::vector<cv::Mat> empty(s.masks.size(), cv::Mat::zeros(120, 160, CV_8U));
  EXPECT_EQ(HullSilhouetteCoverage(s.rig, empty, hull.mesh), 0.0);
  EXPECT_THROW(HullSilhouetteCoverage(s.rig, {s.masks[0]}, hull.mesh), ValueError);
}

TEST(Colmap, ReadsATextModelAndNamesTheLineOfAnError) {
  const fs::path dir = TestFolder("colmap");
  std::ofstream(dir / "cameras.txt") << "# Camera list\n1 SIMPLE_PINHOLE 640 480 600 320 240\n";
  // Identity rotation, translation (0.1, 0, 1); the second image has no 2D points (an empty line).
  std::ofstream(dir / "images.txt") << "# Image list\n1 1 0 0 0 0.1 0 1 1 frame-00002.png\n10 20 -1\n"
                                       "2 0.7071067811865476 0 0.7071067811865476 0 0 0 2 1 frame-00000.png\n\n";
  std::ofstream(dir / "points3D.txt") << "# 3D points\n1 0 0 1 255 255 255 0.5 1 0\n2 0 1 1 255 255 255 1.5 1 0\n";
  const ColmapResult model = ReadColmapTextModel(dir, {"frame-00000.png", "frame-00001.png", "frame-00002.png"});
  ASSERT_EQ(model.rig.frames.size(), 2u);
  EXPECT_EQ(model.registered, (std::vector<int>{1, 0, 1}));
  EXPECT_EQ(model.rig.frames[0].index, 0);  // Sorted by position in the list.
  EXPECT_NEAR(model.rig.intrinsics.cx, 319.5, 1e-12);  // COLMAP's pixel centres are at +0.5.
  EXPECT_NEAR(model.rig.intrinsics.fx, 600, 1e-12);
  // 90 degrees about y: x_cam = z_world.
  EXPECT_NEAR(model.rig.frames[0].world_to_camera[2], 1.0, 1e-9);
  EXPECT_NEAR(model.rig.frames[1].world_to_camera[3], 0.1, 1e-12);
  EXPECT_EQ(model.num_points, 2);
  EXPECT_NEAR(model.mean_reprojection_error, 1.0, 1e-12);

  std::ofstream(dir / "images.txt") << "# Image list\n1 1 0 0 0 0.1 0 1 1 other.png\n\n";
  try {
    ReadColmapTextModel(dir, {"frame-00000.png"});
    FAIL() << "an unknown image was accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("images.txt:2"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "images.txt") << "1 1 0 0 zero 0.1 0 1 1 frame-00000.png\n\n";
  EXPECT_THROW(ReadColmapTextModel(dir, {"frame-00000.png"}), FormatError);
  EXPECT_THROW(RunColmap({dir / "x.png"}, {}, [] { ColmapOptions o; o.binary = "/nonexistent/colmap"; return o; }(), dir / "work"), IoError);
  fs::remove_all(dir);
}

TEST(Colmap, TheWideBaselineRetryChangesOnlyWhatFramesFarApartNeed) {
  ColmapOptions base;
  base.max_features = 3000;
  const ColmapOptions wide = WideBaselineColmapOptions(base);
  EXPECT_NO_THROW(wide.Check());
  EXPECT_TRUE(wide.wide_baseline_features);
  EXPECT_LE(wide.peak_threshold, 0.002);
  EXPECT_GT(wide.abs_pose_min_inliers, 0);
  EXPECT_LT(wide.abs_pose_min_inliers, 30);  // Below COLMAP's own 30.
  EXPECT_EQ(wide.loop_overlap, base.sequential_overlap);
  EXPECT_EQ(wide.max_features, 3000);
  EXPECT_EQ(wide.reproducible, base.reproducible);
  // The defaults leave COLMAP's own settings and pair no loop.
  EXPECT_FALSE(base.wide_baseline_features);
  EXPECT_EQ(base.abs_pose_min_inliers, 0);
  EXPECT_EQ(base.loop_overlap, 0);
  for (auto spoil : std::vector<std::function<void(ColmapOptions&)>>{[](ColmapOptions& o) { o.abs_pose_min_inliers = 3; },
                                                                      [](ColmapOptions& o) { o.abs_pose_min_inlier_ratio = 1.2; },
                                                                      [](ColmapOptions& o) { o.loop_overlap = -1; }}) {
    ColmapOptions bad;
    spoil(bad);
    EXPECT_THROW(bad.Check(), ValueError);
  }
  HeadShapeOptions run;
  run.wide_retry_below = 1.5;
  EXPECT_THROW(run.Check(), ValueError);
}

// A stop asked for by the progress callback while COLMAP runs is a stop: the failure it throws is
// not taken for a mapping that failed and retried with wide-baseline features.
TEST(Colmap, AStopDuringTheCamerasIsNotRetried) {
  const fs::path dir = TestFolder("colmap_stop"), root = dir / "scene";
  testing::TestSceneOptions scene;
  scene.frames = 10, scene.azimuth_min = -30, scene.azimuth_max = 30, scene.paint_face = true;
  testing::RenderTestScene(scene, root);
  const CameraRig rig = ReadCamerasJson(root / "cameras.json");
  const fs::path video = dir / "clip.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(320, 240));
    ASSERT_TRUE(writer.isOpened());
    for (const CameraFrame& f : rig.frames) writer.write(ReadImageFile(root / f.file, cv::IMREAD_COLOR));
  }
  std::vector<std::string> begun;
  bool stop = false;
  StageCallbacks callbacks;
  callbacks.stage = [&](const std::string& name) {
    begun.push_back(name);
    stop = stop || name == "cameras";
  };
  callbacks.progress = [&](std::size_t, std::size_t) { return !stop; };
  StageRunner runner(dir / "run", callbacks);
  HeadShapeOptions options;
  EXPECT_THROW(RunRoughHeadShape(video, options, runner), StoppedError);
  EXPECT_NE(std::find(begun.begin(), begun.end(), "cameras"), begun.end());
  EXPECT_EQ(std::find(begun.begin(), begun.end(), "cameras, wide-baseline features"), begun.end());
  EXPECT_FALSE(fs::exists(dir / "run" / "colmap_wide"));
  EXPECT_FALSE(fs::exists(dir / "run" / "cameras.json"));
  fs::remove_all(dir);
}

TEST(Colmap, MutatedModelsGiveFormatErrorsNotCrashes) {
  const fs::path dir = TestFolder("colmap_fuzz");
  const std::string cameras = "# Camera list\n1 SIMPLE_PINHOLE 640 480 600 320 240\n";
  const std::string images = "# Image list\n1 1 0 0 0 0.1 0 1 1 frame-00000.png\n10 20 -1\n2 1 0 0 0 0 0 2 1 frame-00001.png\n\n";
  const std::string points = "# 3D points\n1 0 0 1 255 255 255 0.5 1 0\n";
  SplitMix64 random(11);
  int parsed = 0, refused = 0;
  for (int round = 0; round < 300; ++round) {
    std::string texts[3] = {cameras, images, points};
    std::string& victim = texts[round % 3];
    // Flip, delete or insert a few characters, sometimes a whole line.
    for (int edit = 0; edit < 1 + round % 4; ++edit) {
      const std::size_t at = std::size_t(random.Uniform() * double(victim.size()));
      const int kind = int(random.Uniform() * 3);
      const char c = " 0123456789.-e\nxNAN#"[std::size_t(random.Uniform() * 21)];
      if (kind == 0 && at < victim.size()) victim[at] = c;
      if (kind == 1 && at < victim.size()) victim.erase(at, 1 + std::size_t(random.Uniform() * 8));
      if (kind == 2) victim.insert(at, 1, c);
    }
    std::ofstream(dir / "cameras.txt") << texts[0];
    std::ofstream(dir / "images.txt") << texts[1];
    std::ofstream(dir / "points3D.txt") << texts[2];
    try {
      const ColmapResult model = ReadColmapTextModel(dir, {"frame-00000.png", "frame-00001.png"});
      for (const CameraFrame& f : model.rig.frames) {
        for (double v : f.world_to_camera) ASSERT_TRUE(std::isfinite(v));
      }
      ++parsed;
    } catch (const FormatError&) {
      ++refused;
    } catch (const IoError&) {
      ++refused;
    }
  }
  EXPECT_GT(parsed, 0);
  EXPECT_GT(refused, 0);
  fs::remove_all(dir);
}

// A textured test video: a pattern that moves, with one frame smeared.
fs::path WriteVideo(const fs::path& dir, int frames, int blurred_frame) {
  const fs::path path = dir / "clip.avi";
  cv::VideoWriter writer(path.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, cv::Size(320, 240));
  EXPECT_TRUE(writer.isOpened());
  cv::Mat pattern(240, 320, CV_8UC3);
  cv::randu(pattern, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(pattern, pattern, cv::Size(3, 3), 0);
  for (int i = 0; i < frames; ++i) {
    cv::Mat frame;
    const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, i, 0, 1, 0);
    cv::warpAffine(pattern, frame, shift, pattern.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    if (i == blurred_frame) cv::blur(frame, frame, cv::Size(15, 1));  // Motion blur.
    writer.write(frame);
  }
  writer.release();
  return path;
}

TEST(VideoFrames, SamplesTheRateDropsBlurredFramesAndRefusesBadFiles) {
  const fs::path dir = TestFolder("video");
  const fs::path video = WriteVideo(dir, 60, 30);
  FrameSamplingOptions options;
  options.fps = 10;
  const FrameTable table = ExtractFrames(video, options, dir / "frames");
  EXPECT_EQ(table.video_frames, 60);
  ASSERT_EQ(table.frames.size(), 20u);  // Every third frame of 30 fps.
  EXPECT_EQ(table.frames[10].index, 30);
  EXPECT_TRUE(table.frames[10].blurred);
  EXPECT_EQ(table.Kept().size(), 19u);
  EXPECT_TRUE(fs::exists(dir / "frames" / table.Kept().back()->file));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "frames"), fs::directory_iterator()), 19);
  // A frame budget spreads the frames over the whole video.
  options.max_frames = 5;
  const FrameTable few = ExtractFrames(video, options, dir / "few");
  ASSERT_EQ(few.frames.size(), 5u);
  EXPECT_EQ(few.frames.front().index, 0);
  EXPECT_EQ(few.samples, 20);
  EXPECT_EQ(few.frames.back().index, 57);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "few"), fs::directory_iterator()), std::ptrdiff_t(few.Kept().size()));  // No candidates left.

  std::ofstream(dir / "notes.mp4") << "not a video at all";
  EXPECT_THROW(ExtractFrames(dir / "notes.mp4", options, dir / "bad"), IoError);
  EXPECT_THROW(ExtractFrames(dir / "missing.mp4", options, dir / "bad"), IoError);
  // Truncated: the container says 60 frames, a third of them decode.
  const std::uintmax_t size = fs::file_size(video);
  fs::copy_file(video, dir / "cut.avi");
  fs::resize_file(dir / "cut.avi", size / 3);
  try {
    ExtractFrames(dir / "cut.avi", options, dir / "cut");
    FAIL() << "a truncated video was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cut.avi"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(VideoFrames, AppliesRotationMetadata) {
  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg is not installed (scripts/install-deps.sh installs it)";
  const fs::path dir = TestFolder("rotation");
  const fs::path video = WriteVideo(dir, 12, -1);
  // A phone's portrait video: landscape pixels with a rotation of 90 degrees in the metadata.
  // (ffmpeg writes the rotation when it copies a stream, not when it encodes one.)
  const std::string command = "ffmpeg -loglevel error -y -i '" + video.string() + "' -c:v libx264 '" + (dir / "landscape.mp4").string() +
                              "' && ffmpeg -loglevel error -y -i '" + (dir / "landscape.mp4").string() + "' -c copy -metadata:s:v rotate=90 '" +
                              (dir / "portrait.mp4").string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const FrameTable table = ExtractFrames(dir / "portrait.mp4", FrameSamplingOptions(), dir / "frames");
  EXPECT_EQ(table.width, 240);
  EXPECT_EQ(table.height, 320);
  fs::remove_all(dir);
}


// The grey pattern of WriteVideo moved by `shift` pixels.
cv::Mat ShiftedPattern(const cv::Mat& pattern, double shift) {
  cv::Mat frame;
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, shift, 0, 1, 0);
  cv::warpAffine(pattern, frame, m, pattern.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return frame;
}

cv::Mat RandomPattern() {
  cv::Mat pattern(240, 320, CV_8UC3);
  cv::randu(pattern, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(pattern, pattern, cv::Size(9, 9), 0);
  return pattern;
}

TEST(VideoFrames, SpreadsALongClipOverItsMotionNotOverItsStillStretches) {
  // 4 s at 30 fps: a pan for 1 s, 2 s where nothing moves, a pan for 1 s.
  const fs::path dir = TestFolder("still");
  const fs::path video = dir / "still.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, cv::Size(320, 240));
    ASSERT_TRUE(writer.isOpened());
    const cv::Mat pattern = RandomPattern();
    double shift = 0;
    for (int i = 0; i < 120; ++i) {
      if (i < 30 || i >= 90) shift += 2;
      writer.write(ShiftedPattern(pattern, shift));
    }
  }
  FrameSamplingOptions options;
  options.fps = 30, options.max_frames = 20;
  const auto in_still_stretch = [](const FrameTable& t) {
    int n = 0;
    for (const FrameRecord& f : t.frames) n += f.index > 32 && f.index < 90;
    return n;
  };
  const FrameTable by_motion = ExtractFrames(video, options, dir / "motion");
  ASSERT_EQ(by_motion.frames.size(), 20u);
  EXPECT_EQ(by_motion.samples, 120);
  EXPECT_LE(in_still_stretch(by_motion), 2);
  EXPECT_EQ(by_motion.frames.front().index, 0);
  EXPECT_GE(by_motion.frames.back().index, 114);
  // A budget larger than the motion is worth: no copies of the still view.
  options.max_frames = 100;
  const FrameTable most = ExtractFrames(video, options, dir / "most");
  EXPECT_NEAR(double(most.frames.size()), 60, 3);  // 59 steps of motion, and the first frame.
  EXPECT_LE(in_still_stretch(most), 2);
  options.max_frames = 20;
  options.spread_by_motion = false;
  const FrameTable by_time = ExtractFrames(video, options, dir / "time");
  ASSERT_EQ(by_time.frames.size(), 20u);
  EXPECT_GE(in_still_stretch(by_time), 8);  // Half the clip, half the frames.
  fs::remove_all(dir);
}

TEST(VideoFrames, VariableRatePhoneFootageIsSampledByItsTimestamps) {
  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg is not installed (scripts/install-deps.sh installs it)";
  const fs::path dir = TestFolder("vfr");
  const fs::path video = WriteVideo(dir, 60, -1);
  // 30 frames over the first 2 s, 30 over the last 1 s, as a phone writes when the light changes.
  const std::string command = "ffmpeg -loglevel error -y -i '" + video.string() +
                              "' -vf \"setpts='if(lt(N,30),N/15,2+(N-30)/30)/TB'\" -vsync vfr -c:v libx264 -pix_fmt yuv420p '" +
                              (dir / "vfr.mp4").string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0);
  FrameSamplingOptions options;
  options.fps = 10, options.max_frames = 0;
  const FrameTable table = ExtractFrames(dir / "vfr.mp4", options, dir / "frames");
  EXPECT_TRUE(table.timestamps_from_video);
  EXPECT_NEAR(table.duration, 2 + 29.0 / 30, 0.02);
  int first_part = 0;
  for (const FrameRecord& f : table.frames) first_part += f.time < 1.999;
  // On a grid of 0.1 s: 20 samples in the first 2 s, 10 in the last; frame numbers over the
  // average rate would give 15 and 15.
  EXPECT_EQ(first_part, 20);
  EXPECT_EQ(table.frames.size(), 30u);
  for (std::size_t i = 1; i < table.frames.size(); ++i) EXPECT_GT(table.frames[i].time, table.frames[i - 1].time);
  fs::remove_all(dir);
}

TEST(VideoFrames, A4KClipIsReadAtBoundedMemory) {
  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg is not installed (scripts/install-deps.sh installs it)";
  const fs::path dir = TestFolder("4k");
  const fs::path video = dir / "4k.mp4";
  // 2 s of 3840 x 2160 at 60 fps: 120 frames, 3 GB as decoded 8-bit BGR.
  const std::string command = "ffmpeg -loglevel error -y -f lavfi -i testsrc2=size=3840x2160:rate=60 -t 2 -c:v libx264 -preset ultrafast -pix_fmt yuv420p '" +
                              video.string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0);
  FrameSamplingOptions options;
  options.fps = 60, options.max_frames = 8;
  const FrameTable table = ExtractFrames(video, options, dir / "frames");
  EXPECT_EQ(table.video_frames, 120);
  EXPECT_EQ(table.width, 960);
  EXPECT_EQ(table.height, 540);
  EXPECT_EQ(table.frames.size(), 8u);
  EXPECT_EQ(table.samples, 120);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "frames"), fs::directory_iterator()), std::ptrdiff_t(table.Kept().size()));
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  // This test runs in a process of its own (gtest_discover_tests): its peak memory is the
  // decoder's few frames, not the clip (one 4K frame is 25 MB).
  rusage usage{};
  ASSERT_EQ(getrusage(RUSAGE_SELF, &usage), 0);
  EXPECT_LT(usage.ru_maxrss / 1024, 600) << "MB at peak";
#endif
  fs::remove_all(dir);
}


TEST(Faces, OnePersonIsFollowedAndBystandersAndStrayDetectionsAreLeftOut) {
  const cv::Size size(640, 480);
  const auto box = [](int x, int y, int w) { return cv::Rect(x, y, w, w); };
  // Frame 0: a bystander alone, surer than the person ever is. Frames 1 to 4: the person near the
  // centre, moving right, with the bystander in the corner; frame 3 has only a stray detection in
  // the hair, frame 4 the person again after the gap.
  std::vector<std::vector<FaceCandidate>> candidates = {
      {{box(520, 20, 60), 1.5}},
      {{box(520, 20, 60), 1.5}, {box(270, 180, 100), 0.4}},
      {{box(300, 185, 104), 0.2}, {box(522, 22, 60), 1.4}},
      {{box(310, 60, 90), -0.3}},
      {{box(520, 20, 60), 1.6}, {box(340, 190, 100), -0.2}},
  };
  const std::vector<int> chosen = ChooseOnePerson(candidates, size);
  EXPECT_EQ(chosen, (std::vector<int>{-1, 1, 0, -1, 1}));
  // No candidates: none chosen; only unsure ones: the most prominent of them anchors.
  EXPECT_EQ(ChooseOnePerson({{}, {}}, size), (std::vector<int>{-1, -1}));
  EXPECT_EQ(ChooseOnePerson({{{box(10, 10, 40), -0.4}, {box(290, 200, 80), -0.3}}}, size), (std::vector<int>{1}));
}

TEST(Faces, AVideoWithABystanderGivesThePersonsFaceInEveryFrame) {
  // The procedural head with a bob turning from -30 to 30 degrees, and in the corner of every
  // frame a smaller copy of its frontal view: a second person facing the camera, whom dlib finds
  // more surely than the turned face.
  const fs::path dir = TestFolder("bystander"), root = dir / "scene";
  testing::TestSceneOptions scene;
  scene.frames = 7, scene.azimuth_min = -30, scene.azimuth_max = 30, scene.paint_face = true;
  testing::RenderTestScene(scene, root);
  const CameraRig rig = ReadCamerasJson(root / "cameras.json");
  ASSERT_EQ(rig.frames.size(), 7u);
  cv::Mat bystander;
  cv::resize(ReadImageFile(root / rig.frames[3].file, cv::IMREAD_COLOR), bystander, cv::Size(), 0.6, 0.6, cv::INTER_AREA);
  const cv::Rect person_area(60, 40, 320, 240), bystander_area(440, 10, bystander.cols, bystander.rows);
  std::vector<cv::Mat> frames;
  for (const CameraFrame& f : rig.frames) {
    cv::Mat canvas(300, 640, CV_8UC3, cv::Scalar(120, 125, 130));
    ReadImageFile(root / f.file, cv::IMREAD_COLOR).copyTo(canvas(person_area));
    bystander.copyTo(canvas(bystander_area));
    frames.push_back(canvas);
  }
  // The bystander alone is a face dlib finds.
  cv::Mat alone(300, 640, CV_8UC3, cv::Scalar(120, 125, 130));
  bystander.copyTo(alone(bystander_area));
  const auto lone = DetectFaces({alone}, FaceOptions());
  ASSERT_TRUE(lone[0].has_value());
  EXPECT_TRUE(bystander_area.contains((lone[0]->box.tl() + lone[0]->box.br()) / 2));

  const auto faces = DetectFaces(frames, FaceOptions());
  int found = 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (!faces[f]) continue;
    ++found;
    const cv::Point centre = (faces[f]->box.tl() + faces[f]->box.br()) / 2;
    EXPECT_TRUE(person_area.contains(centre)) << "frame " << f << ": the face at " << centre << " is not the person's";
  }
  EXPECT_GE(found, 3);  // dlib finds this painted face from -10 to 10 degrees; the highest score took the copy in the other 4.
  fs::remove_all(dir);
}


// A head seen by a camera arc, in a structure-from-motion frame of its own: the truth is
// `model_to_head`. Each camera's landmarks are the generic head's projected exactly, plus a
// deterministic wobble of up to a pixel.
struct FewFacesScene {
  CameraRig rig;  // Model frame.
  std::vector<std::optional<FaceDetection>> faces;
  std::vector<Landmark> generic;
  std::vector<std::array<double, 3>> sparse_points;  // Model frame: the landmarks, as COLMAP's points on the face.
  Similarity model_to_head;
};

FewFacesScene MakeFewFacesScene(const std::vector<double>& azimuths, const std::vector<bool>& with_face) {
  FewFacesScene s;
  s.generic = ProceduralHeadLandmarks(HeadShape());
  s.model_to_head.scale = 2.5;  // Model units are 0.4 m.
  // A turn of 0.5 radians about an oblique axis (Rodrigues' formula).
  const double a = 0.5, n = std::hypot(0.3, 1.0, -0.2), u[3] = {0.3 / n, 1.0 / n, -0.2 / n};
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      const double cross = i == k ? 0 : ((k - i + 3) % 3 == 1 ? -1.0 : 1.0) * u[3 - i - k];
      s.model_to_head.rotation[std::size_t(3 * i + k)] = (i == k ? std::cos(a) : 0.0) + (1 - std::cos(a)) * u[i] * u[k] + std::sin(a) * cross;
    }
  }
  s.model_to_head.translation = {0.2, -0.4, 0.7};
  const Similarity head_to_model = s.model_to_head.Inverse();
  CameraRig head_rig;
  head_rig.intrinsics = Intrinsics(480, 360, 494.5);
  for (double azimuth : azimuths) {
    const double g = azimuth * std::numbers::pi / 180;
    CameraFrame f;
    f.world_to_camera = LookAt({0.6 * std::sin(g), 1.72 + 0.05, 0.6 * std::cos(g)}, {0, 1.72, 0});
    head_rig.frames.push_back(f);
  }
  s.rig = head_to_model.Apply(head_rig);
  for (std::size_t c = 0; c < azimuths.size(); ++c) {
    if (!with_face[c]) {
      s.faces.push_back(std::nullopt);
      continue;
    }
    FaceDetection face;
    const auto& m = head_rig.frames[c].world_to_camera;
    cv::Rect2f box(1e9f, 1e9f, 0, 0);
    float right = -1e9f, bottom = -1e9f;
    for (const Landmark& l : s.generic) {
      const double x = l.position[0], y = l.position[1], z = l.position[2];
      const double cx = m[0] * x + m[1] * y + m[2] * z + m[3], cy = m[4] * x + m[5] * y + m[6] * z + m[7], cz = m[8] * x + m[9] * y + m[10] * z + m[11];
      const double wobble = std::sin(17.0 * l.dlib_index + 3.0 * double(c));
      face.landmarks[std::size_t(l.dlib_index)] = cv::Point2f(float(494.5 * cx / cz + 239.5 + wobble), float(494.5 * cy / cz + 179.5 - wobble));
      const cv::Point2f& p = face.landmarks[std::size_t(l.dlib_index)];
      box.x = std::min(box.x, p.x), box.y = std::min(box.y, p.y), right = std::max(right, p.x), bottom = std::max(bottom, p.y);
    }
    face.box = cv::Rect(int(box.x), int(box.y), int(right - box.x), int(bottom - box.y));
    s.faces.push_back(face);
  }
  for (const Landmark& l : s.generic) s.sparse_points.push_back(head_to_model.Apply(std::array<double, 3>{l.position[0], l.position[1], l.position[2]}));
  return s;
}

// The estimated head frame against the truth: rotation (degrees), scale ratio, head centre (mm).
struct FrameError {
  double degrees, scale, centre_mm;
};
FrameError CompareHeadFrames(const Similarity& estimate, const Similarity& truth) {
  const Similarity error = Compose(estimate, truth.Inverse());  // Head to head.
  const std::array<double, 3> c = error.Apply(kHeadCentre);
  return {error.RotationDegrees(), error.scale, 1000 * std::hypot(c[0] - kHeadCentre[0], c[1] - kHeadCentre[1], c[2] - kHeadCentre[2])};
}

FewFacesScene SideScene(int step, int last_face);

// Person masks of a ball of `radius` metres about the head centre, per camera of `s`.
std::vector<cv::Mat> BallMasks(const FewFacesScene& s, double radius) {
  const std::array<double, 3> centre = s.model_to_head.Inverse().Apply(kHeadCentre);
  std::vector<cv::Mat> masks;
  for (const CameraFrame& f : s.rig.frames) {
    cv::Mat mask = cv::Mat::zeros(360, 480, CV_8U);
    for (int y = 0; y < 360; ++y) {
      for (int x = 0; x < 480; ++x) {
        const auto ray = PixelRay(s.rig.intrinsics, f.world_to_camera, x, y);
        const double oc[3] = {ray[0] - centre[0], ray[1] - centre[1], ray[2] - centre[2]};
        const double b = oc[0] * ray[3] + oc[1] * ray[4] + oc[2] * ray[5];
        const double r = radius / s.model_to_head.scale;
        if (b * b - (oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - r * r) >= 0) mask.at<unsigned char>(y, x) = 255;
      }
    }
    masks.push_back(mask);
  }
  return masks;
}

TEST(HeadFrame, TriangulatesLandmarksSeenInManyFrames) {
  std::vector<double> azimuths;
  for (int a = -40; a <= 40; a += 10) azimuths.push_back(a);
  const FewFacesScene s = MakeFewFacesScene(azimuths, std::vector<bool>(azimuths.size(), true));
  const HeadAlignment h = AlignToHead(s.rig, s.faces, s.generic, HeadAlignmentOptions());
  EXPECT_EQ(h.source, HeadFrameSource::kTriangulated);
  EXPECT_TRUE(h.warning.empty());
  const FrameError e = CompareHeadFrames(h.model_to_head, s.model_to_head);
  EXPECT_LT(e.degrees, 1.0);
  EXPECT_NEAR(e.scale, 1.0, 0.02);
  EXPECT_LT(e.centre_mm, 3.0);
  // A fit looser than the warning's bound says so (here the bound is below the pixel wobble's)...
  HeadAlignmentOptions strict;
  strict.warn_landmark_rms = 0.1 * h.landmark_rms;
  strict.replace_loose_fit = false;
  const HeadAlignment loose = AlignToHead(s.rig, s.faces, s.generic, strict);
  EXPECT_EQ(loose.source, HeadFrameSource::kTriangulated);
  EXPECT_NE(loose.warning.find("fit the generic head loosely"), std::string::npos) << loose.warning;
  EXPECT_EQ(loose.model_to_head.scale, h.model_to_head.scale);  // A warning only.
  // ...and by default the head frame is found another way: the few-frames fit, which the
  // cameras' aim agrees with here.
  strict.replace_loose_fit = true;
  HeadFrameEvidence evidence;
  evidence.sparse_points = &s.sparse_points;
  const HeadAlignment replaced = AlignToHead(s.rig, s.faces, s.generic, strict, evidence);
  EXPECT_EQ(replaced.source, HeadFrameSource::kReprojected);
  EXPECT_EQ(replaced.replaced_landmark_rms, h.landmark_rms);
  EXPECT_NE(replaced.warning.find("fit the generic head loosely"), std::string::npos) << replaced.warning;
  EXPECT_NE(replaced.warning.find("fitted to the landmarks of 9 registered frames"), std::string::npos) << replaced.warning;
  FrameError r = CompareHeadFrames(replaced.model_to_head, s.model_to_head);
  EXPECT_LT(r.degrees, 1.0);
  EXPECT_NEAR(r.scale, 1.0, 0.02);
  EXPECT_LT(r.centre_mm, 3.0);
  // Where the few-frames fit puts the head away from the cameras' aim too (here: any offset is
  // too far), the silhouette places the head, turned to the landmarks' direction of the face.
  strict.max_aim_offset = 1e-6;
  const std::vector<cv::Mat> masks = BallMasks(s, 0.17);
  strict.silhouette_head_top = 0.17;
  evidence.masks = &masks;
  const HeadAlignment outlined = AlignToHead(s.rig, s.faces, s.generic, strict, evidence);
  EXPECT_EQ(outlined.source, HeadFrameSource::kSilhouette);
  EXPECT_TRUE(outlined.face_direction_from_landmarks);
  EXPECT_NE(outlined.warning.find("placed the head"), std::string::npos) << outlined.warning;
  EXPECT_NE(outlined.warning.find("the landmarks' direction of the face"), std::string::npos) << outlined.warning;
  r = CompareHeadFrames(outlined.model_to_head, s.model_to_head);
  EXPECT_LT(r.degrees, 2.0);
  EXPECT_NEAR(r.scale, 1.0, 0.06);  // The ball's outline, as in WithoutAFaceFromTheCamerasAimAndTheSilhouette.
  EXPECT_LT(r.centre_mm, 3.0);
  // With neither (no masks), the loose triangulation stays, with its warning.
  evidence.masks = nullptr;
  const HeadAlignment kept = AlignToHead(s.rig, s.faces, s.generic, strict, evidence);
  EXPECT_EQ(kept.source, HeadFrameSource::kTriangulated);
  EXPECT_EQ(kept.model_to_head.scale, h.model_to_head.scale);
  EXPECT_NE(kept.warning.find("fit the generic head loosely"), std::string::npos) << kept.warning;
}

// The cranium a head frame places must fall on the person masks: all of it for the true frame
// inside a ball's outline wider than the head, part of it inside one narrower, none on empty
// masks; and landmarks misled alike in every frame (here spread 1.6 times about their centre,
// as glasses did on the wear set's bob) fit the generic head closely but put the frame's scale
// far off: the check replaces that triangulation by the silhouette's frame.
TEST(HeadFrame, TheHeadMustLieInsideThePersonsOutline) {
  std::vector<double> azimuths;
  for (int a = -40; a <= 40; a += 10) azimuths.push_back(a);
  FewFacesScene s = MakeFewFacesScene(azimuths, std::vector<bool>(azimuths.size(), true));
  const CameraRig true_cameras = s.model_to_head.Apply(s.rig);
  const std::vector<cv::Mat> wide = BallMasks(s, 0.17), narrow = BallMasks(s, 0.08);
  ASSERT_TRUE(CraniumOnPersonMasks(true_cameras, wide).has_value());
  EXPECT_GT(*CraniumOnPersonMasks(true_cameras, wide), 0.99);
  EXPECT_LT(*CraniumOnPersonMasks(true_cameras, narrow), 0.8);
  std::vector<cv::Mat> empty(wide.size());
  EXPECT_FALSE(CraniumOnPersonMasks(true_cameras, empty).has_value());  // No mask: nothing to tell.
  for (cv::Mat& m : empty) m = cv::Mat::zeros(360, 480, CV_8U);
  EXPECT_EQ(*CraniumOnPersonMasks(true_cameras, empty), 0.0);
  EXPECT_THROW(CraniumOnPersonMasks(true_cameras, std::vector<cv::Mat>(1)), ValueError);

  for (std::optional<FaceDetection>& face : s.faces) {
    cv::Point2f mean(0, 0);
    for (const cv::Point2f& p : face->landmarks) mean += p * (1.0f / 68);
    for (cv::Point2f& p : face->landmarks) p = mean + 1.6f * (p - mean);
  }
  HeadFrameEvidence evidence;
  evidence.sparse_points = &s.sparse_points;
  evidence.masks = &wide;
  HeadAlignmentOptions unchecked;
  unchecked.silhouette_head_top = 0.17;
  unchecked.min_cranium_on_person = 0;
  const HeadAlignment misled = AlignToHead(s.rig, s.faces, s.generic, unchecked, evidence);
  EXPECT_EQ(misled.source, HeadFrameSource::kTriangulated);
  EXPECT_LT(misled.landmark_rms, unchecked.warn_landmark_rms);  // Close to the generic head's shape...
  EXPECT_LT(CompareHeadFrames(misled.model_to_head, s.model_to_head).scale, 0.75);  // ...at the wrong size (1 / 1.6).
  EXPECT_EQ(misled.cranium_on_person, -1.0);
  HeadAlignmentOptions checked = unchecked;
  checked.min_cranium_on_person = HeadAlignmentOptions().min_cranium_on_person;
  const HeadAlignment replaced = AlignToHead(s.rig, s.faces, s.generic, checked, evidence);
  EXPECT_NE(replaced.source, HeadFrameSource::kTriangulated);
  EXPECT_NE(replaced.warning.find("inside the person's outline"), std::string::npos) << replaced.warning;
  EXPECT_GE(replaced.replaced_cranium_on_person, 0.0);
  EXPECT_LT(replaced.replaced_cranium_on_person, checked.min_cranium_on_person);
  const FrameError r = CompareHeadFrames(replaced.model_to_head, s.model_to_head);
  EXPECT_NEAR(r.scale, 1.0, 0.1);
  EXPECT_LT(r.centre_mm, 10.0);
  // The true landmarks' triangulation passes the check.
  const FewFacesScene clean = MakeFewFacesScene(azimuths, std::vector<bool>(azimuths.size(), true));
  const HeadAlignment kept = AlignToHead(clean.rig, clean.faces, clean.generic, checked, evidence);
  EXPECT_EQ(kept.source, HeadFrameSource::kTriangulated);
  EXPECT_GT(kept.cranium_on_person, 0.99);
  HeadAlignmentOptions bad;
  bad.min_cranium_on_person = 1.5;
  EXPECT_THROW(bad.Check(), ValueError);
}

TEST(HeadFrame, TheUserMayChooseTheSource) {
  EXPECT_EQ(ParseHeadFrameSource("landmarks"), HeadFrameSource::kTriangulated);
  EXPECT_EQ(ParseHeadFrameSource("few"), HeadFrameSource::kReprojected);
  EXPECT_EQ(ParseHeadFrameSource("silhouette"), HeadFrameSource::kSilhouette);
  EXPECT_THROW(ParseHeadFrameSource("hull"), ValueError);
  std::vector<double> azimuths;
  for (int a = -40; a <= 40; a += 10) azimuths.push_back(a);
  const FewFacesScene s = MakeFewFacesScene(azimuths, std::vector<bool>(azimuths.size(), true));
  const std::vector<cv::Mat> masks = BallMasks(s, 0.17);
  HeadFrameEvidence evidence;
  evidence.sparse_points = &s.sparse_points;
  evidence.masks = &masks;
  HeadAlignmentOptions options;
  options.silhouette_head_top = 0.17;
  options.source = HeadFrameSource::kReprojected;
  const HeadAlignment few = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(few.source, HeadFrameSource::kReprojected);
  EXPECT_NE(few.warning.find("as asked"), std::string::npos) << few.warning;
  EXPECT_LT(CompareHeadFrames(few.model_to_head, s.model_to_head).degrees, 1.0);
  options.source = HeadFrameSource::kSilhouette;
  const HeadAlignment outline = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(outline.source, HeadFrameSource::kSilhouette);
  EXPECT_FALSE(outline.face_direction_from_landmarks);
  EXPECT_NE(outline.warning.find("as asked (the silhouette)"), std::string::npos) << outline.warning;
  EXPECT_LT(CompareHeadFrames(outline.model_to_head, s.model_to_head).centre_mm, 3.0);
  // A chosen source that cannot be had is an error, not another source.
  HeadFrameEvidence no_masks = evidence;
  no_masks.masks = nullptr;
  try {
    AlignToHead(s.rig, s.faces, s.generic, options, no_masks);
    ADD_FAILURE() << "expected a ValueError";
  } catch (const ValueError& error) {
    EXPECT_NE(std::string(error.what()).find("silhouette's head frame was asked for"), std::string::npos) << error.what();
  }
  options.source = HeadFrameSource::kReprojected;
  options.max_aim_offset = 1e-6;
  try {
    AlignToHead(s.rig, s.faces, s.generic, options, evidence);
    ADD_FAILURE() << "expected a ValueError";
  } catch (const ValueError& error) {
    EXPECT_NE(std::string(error.what()).find("landmarks of few frames were asked for"), std::string::npos) << error.what();
  }
  const FewFacesScene side = SideScene(10, 30);  // A face in two frames: too few to triangulate.
  options = HeadAlignmentOptions();
  options.source = HeadFrameSource::kTriangulated;
  try {
    AlignToHead(side.rig, side.faces, side.generic, options, evidence);
    ADD_FAILURE() << "expected a ValueError";
  } catch (const ValueError& error) {
    EXPECT_NE(std::string(error.what()).find("triangulated landmarks were asked for"), std::string::npos) << error.what();
  }
}

// Cameras from 20 to 130 degrees of azimuth every `step`, a face detected up to `last_face`.
FewFacesScene SideScene(int step, int last_face) {
  std::vector<double> azimuths;
  std::vector<bool> with_face;
  for (int a = 20; a <= 130; a += step) azimuths.push_back(a), with_face.push_back(a <= last_face);
  return MakeFewFacesScene(azimuths, with_face);
}

TEST(HeadFrame, FromFewFramesByReprojectionEvenWhereTheirLandmarksWouldTriangulate) {
  // A face in four frames 5 degrees apart, the rest the side: enough landmarks triangulate, but
  // from rays this close a pixel of the detector's wobble is centimetres of depth.
  FewFacesScene s = SideScene(5, 35);
  HeadAlignmentOptions options;
  options.level_with_camera_arc = false;
  HeadFrameEvidence evidence;
  evidence.sparse_points = &s.sparse_points;
  const HeadAlignment reprojected = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(reprojected.source, HeadFrameSource::kReprojected);
  EXPECT_NE(reprojected.warning.find("4 registered frames, too few to triangulate (6 or more)"), std::string::npos) << reprojected.warning;
  options.min_triangulation_frames = 4;
  options.refine_by_reprojection = false;  // The triangulation's own similarity (the refit: the next test).
  const HeadAlignment triangulated = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(triangulated.source, HeadFrameSource::kTriangulated);
  const FrameError by_reprojection = CompareHeadFrames(reprojected.model_to_head, s.model_to_head);
  const FrameError by_triangulation = CompareHeadFrames(triangulated.model_to_head, s.model_to_head);
  std::printf("four frames: reprojected %.2f deg %.1f mm, triangulated %.2f deg %.1f mm\n", by_reprojection.degrees, by_reprojection.centre_mm,
              by_triangulation.degrees, by_triangulation.centre_mm);
  EXPECT_LT(by_reprojection.degrees, 0.5);  // 0.07 measured, against 0.69 triangulated.
  EXPECT_LT(by_reprojection.centre_mm, 2.0);
  EXPECT_LT(by_reprojection.degrees, by_triangulation.degrees);
}

TEST(HeadFrame, TheTriangulationIsRefittedByReprojection) {
  // A face in six frames 2 degrees apart (20 to 30 degrees of yaw) of a level arc from 20 to 130:
  // enough to triangulate, from rays so close that the detector's wobble of a pixel moves a
  // triangulated landmark centimetres in depth, and the similarity between 3D points weighs that
  // depth as much as the well-seen directions. The refit (the default) weighs it by reprojection;
  // the arc's levelling then sets the tilt, so the refit's turn about the vertical is what stays.
  std::vector<double> azimuths;
  std::vector<bool> with_face;
  for (int a = 20; a <= 130; a += 2) azimuths.push_back(a), with_face.push_back(a <= 30);
  const FewFacesScene s = MakeFewFacesScene(azimuths, with_face);
  HeadAlignmentOptions options;
  HeadFrameEvidence evidence;
  evidence.sparse_points = &s.sparse_points;
  ASSERT_TRUE(options.refine_by_reprojection);
  const HeadAlignment refitted = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  options.refine_by_reprojection = false;
  const HeadAlignment similarity = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(refitted.source, HeadFrameSource::kTriangulated);
  EXPECT_EQ(similarity.source, HeadFrameSource::kTriangulated);
  EXPECT_GT(refitted.levelling_degrees, 0);
  const FrameError by_refit = CompareHeadFrames(refitted.model_to_head, s.model_to_head);
  const FrameError by_similarity = CompareHeadFrames(similarity.model_to_head, s.model_to_head);
  std::printf("six frames 2 degrees apart: refitted %.2f deg %.1f mm scale %.3f, similarity %.2f deg %.1f mm scale %.3f\n", by_refit.degrees,
              by_refit.centre_mm, by_refit.scale, by_similarity.degrees, by_similarity.centre_mm, by_similarity.scale);
  EXPECT_LT(by_refit.degrees, 0.2);  // 0.00 measured, against 0.45 by the similarity.
  EXPECT_LT(by_refit.centre_mm, 1.0);  // 0.3, against 0.7.
  EXPECT_NEAR(by_refit.scale, 1.0, 0.03);
  EXPECT_LT(by_refit.degrees, 0.5 * by_similarity.degrees);
  // The same triangulated landmarks either way, and the loose-fit check judges them by the
  // triangulation's own fit: the refit, looser in metres by design, does not replace them.
  EXPECT_EQ(refitted.landmarks.size(), similarity.landmarks.size());
  EXPECT_EQ(refitted.landmark_rms, similarity.landmark_rms);
  HeadAlignmentOptions strict;
  strict.warn_landmark_rms = 1.01 * similarity.landmark_rms;
  const HeadAlignment tight = AlignToHead(s.rig, s.faces, s.generic, strict, evidence);
  EXPECT_EQ(tight.source, HeadFrameSource::kTriangulated) << tight.warning;
  EXPECT_TRUE(tight.warning.empty()) << tight.warning;
  // Without an arc to level it (here: no levelling at all), the refit's tilt would rest on the
  // generic face's proportions alone: the triangulation's frame stays.
  HeadAlignmentOptions unlevelled;
  unlevelled.level_with_camera_arc = false;
  const HeadAlignment short_arc = AlignToHead(s.rig, s.faces, s.generic, unlevelled, evidence);
  unlevelled.refine_by_reprojection = false;
  const HeadAlignment short_arc_similarity = AlignToHead(s.rig, s.faces, s.generic, unlevelled, evidence);
  EXPECT_EQ(short_arc.model_to_head.rotation, short_arc_similarity.model_to_head.rotation);
  EXPECT_EQ(short_arc.model_to_head.scale, short_arc_similarity.model_to_head.scale);
}

TEST(HeadFrame, FromAFewFramesLandmarksWhenTooFewTriangulate) {
  // A face in two frames of twelve (20 and 30 degrees of yaw), the rest the side and back.
  FewFacesScene s = SideScene(10, 30);
  HeadAlignmentOptions options;
  options.level_with_camera_arc = false;  // The arc's own levelling is tested by the runs.
  HeadFrameEvidence evidence;
  evidence.sparse_points = &s.sparse_points;
  const HeadAlignment two = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(two.source, HeadFrameSource::kReprojected);
  EXPECT_EQ(two.frames_with_landmarks, 2);
  EXPECT_NE(two.warning.find("2 registered frames"), std::string::npos) << two.warning;
  EXPECT_LT(two.reprojection_rms, 1.5);  // The wobble.
  EXPECT_TRUE(two.landmarks.empty());
  FrameError e = CompareHeadFrames(two.model_to_head, s.model_to_head);
  EXPECT_LT(e.degrees, 1.5);
  EXPECT_NEAR(e.scale, 1.0, 0.03);
  EXPECT_LT(e.centre_mm, 5.0);
  // One frame: the scale from the sparse points on the face. (The points are the landmarks,
  // slightly nearer than the face's surface is on average, hence the wider bound.)
  s.faces[1].reset();
  const HeadAlignment one = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(one.source, HeadFrameSource::kReprojected);
  EXPECT_EQ(one.frames_with_landmarks, 1);
  e = CompareHeadFrames(one.model_to_head, s.model_to_head);
  EXPECT_LT(e.degrees, 2.0);
  EXPECT_NEAR(e.scale, 1.0, 0.05);
  EXPECT_LT(e.centre_mm, 10.0);
  // One frame and no sparse points fix no scale; without person masks there is nothing else.
  try {
    AlignToHead(s.rig, s.faces, s.generic, options);
    ADD_FAILURE() << "expected a ValueError";
  } catch (const ValueError& error) {
    EXPECT_NE(std::string(error.what()).find("person masks"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("the face was found in 1 of 12"), std::string::npos) << error.what();
  }
  // As before issue 21 when asked.
  options.few_faces = false;
  EXPECT_THROW(AlignToHead(s.rig, s.faces, s.generic, options, evidence), ValueError);
}

// dlib's frontal model placed on a near profile far round from every other detection (the wear
// set's bob: three frames at 55 degrees, 35 beyond the rest) fits a face on its own; here the two
// far views carry the frontal view's landmarks. They are left out before the fit.
TEST(HeadFrame, FacesFoundFarRoundFromTheOthersAreLeftOut) {
  const std::vector<double> azimuths = {-20, -10, 0, 10, 20, 30, 40, 50, 55, 60};
  const std::vector<bool> with_face = {true, true, true, true, true, false, false, false, true, true};
  FewFacesScene s = MakeFewFacesScene(azimuths, with_face);
  s.faces[8] = s.faces[2], s.faces[9] = s.faces[2];
  int dropped = -1;
  const std::vector<std::optional<FaceDetection>> kept = DropIsolatedFaces(s.rig, s.faces, 20, &dropped);
  EXPECT_EQ(dropped, 2);
  for (std::size_t f = 0; f < kept.size(); ++f) {
    EXPECT_EQ(kept[f].has_value(), f < 5) << f;
  }
  // A gap wider than the views' spacing leaves them all; so does a split into equal groups.
  EXPECT_EQ(DropIsolatedFaces(s.rig, s.faces, 40, &dropped).size(), s.faces.size());
  EXPECT_EQ(dropped, 0);
  FewFacesScene pair = s;
  pair.faces[0].reset(), pair.faces[1].reset(), pair.faces[3].reset();  // Two at 0 and 20, two at 55 and 60.
  DropIsolatedFaces(pair.rig, pair.faces, 20, &dropped);
  EXPECT_EQ(dropped, 0);
  // A whole turn: the faces at its start and its end are one group across +-180.
  std::vector<double> turn;
  std::vector<bool> turn_faces;
  for (int a = 0; a < 360; a += 15) turn.push_back(a), turn_faces.push_back(a <= 30 || a >= 330 || a == 180);
  FewFacesScene round = MakeFewFacesScene(turn, turn_faces);
  DropIsolatedFaces(round.rig, round.faces, 20, &dropped);
  EXPECT_EQ(dropped, 1);  // The one at 180 only.
  // The head frame from the landmarks of few frames, with and without the rule.
  HeadAlignmentOptions options;
  options.level_with_camera_arc = false;
  options.source = HeadFrameSource::kReprojected;
  HeadFrameEvidence evidence;
  evidence.sparse_points = &s.sparse_points;
  const HeadAlignment h = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(h.isolated_faces_dropped, 2);
  EXPECT_EQ(h.frames_with_landmarks, 5);
  const FrameError e = CompareHeadFrames(h.model_to_head, s.model_to_head);
  EXPECT_LT(e.degrees, 1.0);
  EXPECT_LT(e.centre_mm, 3.0);
  options.isolated_face_gap = 0;
  options.max_aim_offset = 1;  // Measured, not refused.
  const HeadAlignment all = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(all.isolated_faces_dropped, 0);
  const FrameError misled = CompareHeadFrames(all.model_to_head, s.model_to_head);
  std::printf("with the far views: %.2f deg %.1f mm; without: %.2f deg %.1f mm\n", misled.degrees, misled.centre_mm, e.degrees, e.centre_mm);
  EXPECT_GT(misled.degrees, 3 * e.degrees + 1.0);
}

TEST(HeadFrame, WithoutAFaceFromTheCamerasAimAndTheSilhouette) {
  // The back of a "head": a ball of 0.17 m radius seen from 120 to 240 degrees at 0.6 m, in a
  // model frame of its own. No skin in the images (none given): the face is taken to be where no
  // camera was, which here is right.
  std::vector<double> azimuths;
  for (int a = 120; a <= 240; a += 10) azimuths.push_back(a);
  FewFacesScene s = MakeFewFacesScene(azimuths, std::vector<bool>(azimuths.size(), false));
  const double radius = 0.17;
  const std::vector<cv::Mat> masks = BallMasks(s, radius);
  HeadAlignmentOptions options;
  options.level_with_camera_arc = false;
  options.silhouette_head_top = radius;
  HeadFrameEvidence evidence;
  evidence.masks = &masks;
  const HeadAlignment h = AlignToHead(s.rig, s.faces, s.generic, options, evidence);
  EXPECT_EQ(h.source, HeadFrameSource::kSilhouette);
  EXPECT_NE(h.warning.find("no face was found"), std::string::npos) << h.warning;
  EXPECT_NE(h.warning.find("opposite the cameras"), std::string::npos) << h.warning;
  const FrameError e = CompareHeadFrames(h.model_to_head, s.model_to_head);
  EXPECT_LT(e.degrees, 2.0);
  EXPECT_NEAR(e.scale, 1.0, 0.06);  // A ball's outline lies 4% beyond its radius seen from 0.6 m.
  EXPECT_LT(e.centre_mm, 3.0);
  // Hair in the skin's colours (light tips): where the hair network calls the whole ball hair, no
  // skin is left and the face looks away from every camera, the head frame's +z here; where it
  // calls nothing hair, skin is seen.
  {
    std::vector<cv::Mat> images, hair, none;
    for (const cv::Mat& mask : masks) {
      cv::Mat image(mask.size(), CV_8UC3, cv::Scalar(0, 0, 0));
      image.setTo(cv::Scalar(140, 170, 220), mask);  // BGR in the YCrCb skin box.
      images.push_back(image);
      cv::Mat probability;
      mask.convertTo(probability, CV_32F, 1.0 / 255);
      hair.push_back(probability);
      none.push_back(cv::Mat::zeros(mask.size(), CV_32F));
    }
    const FaceDirection away = FaceDirectionFromSkin(h.cameras, masks, images, hair);
    EXPECT_FALSE(away.from_skin);
    EXPECT_LT(std::abs(away.azimuth) * 180 / std::numbers::pi, 3.0);
    EXPECT_TRUE(FaceDirectionFromSkin(h.cameras, masks, images, none).from_skin);
    EXPECT_THROW(FaceDirectionFromSkin(h.cameras, masks, images, {}), ValueError);
  }
  // Cameras that all look the same way (a camera sliding sideways) cannot place the head.
  CameraRig sliding = s.rig;
  for (std::size_t i = 0; i < sliding.frames.size(); ++i) sliding.frames[i] = s.rig.frames[0], sliding.frames[i].world_to_camera[3] += 0.01 * double(i);
  try {
    AlignToHead(sliding, s.faces, s.generic, options, evidence);
    ADD_FAILURE() << "expected a ValueError";
  } catch (const ValueError& error) {
    EXPECT_NE(std::string(error.what()).find("do not turn around the head"), std::string::npos) << error.what();
  }
}

TEST(PersonMask, GrabCutSeededByTheFaceFindsThePersonAndNoFaceIsAnError) {
  // A textured grey background and a "person": a skin-coloured head with dark hair above it, a
  // neck and a shirt below.
  cv::Mat image(240, 320, CV_8UC3);
  cv::randu(image, cv::Scalar::all(150), cv::Scalar::all(210));
  cv::Mat truth = cv::Mat::zeros(240, 320, CV_8U);
  cv::ellipse(image, cv::Point(160, 95), cv::Size(48, 50), 0, 0, 360, cv::Scalar(40, 50, 70), cv::FILLED);   // Hair.
  cv::ellipse(image, cv::Point(160, 115), cv::Size(38, 48), 0, 0, 360, cv::Scalar(120, 150, 205), cv::FILLED);  // Face.
  cv::rectangle(image, cv::Rect(140, 150, 40, 30), cv::Scalar(110, 140, 195), cv::FILLED);                    // Neck.
  cv::rectangle(image, cv::Rect(95, 175, 130, 65), cv::Scalar(160, 60, 30), cv::FILLED);                      // Shirt.
  cv::rectangle(truth, cv::Rect(140, 150, 40, 30), cv::Scalar(255), cv::FILLED);
  cv::ellipse(truth, cv::Point(160, 95), cv::Size(48, 50), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  cv::ellipse(truth, cv::Point(160, 115), cv::Size(38, 48), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  cv::rectangle(truth, cv::Rect(95, 175, 130, 65), cv::Scalar(255), cv::FILLED);
  FaceDetection face;
  face.box = cv::Rect(128, 85, 64, 64);
  const auto masks = ComputePersonMasks({image, image}, {face, std::nullopt}, PersonMaskOptions());
  ASSERT_EQ(masks.size(), 2u);
  EXPECT_GT(MaskIoU(masks[0], truth), 0.9);
  EXPECT_GT(MaskIoU(masks[1], truth), 0.9);  // From its neighbour.
  // No face in any frame: the middle frame's centre seeds the cut (issue 21), or an error.
  const auto faceless = ComputePersonMasks({image, image, image}, {std::nullopt, std::nullopt, std::nullopt}, PersonMaskOptions());
  ASSERT_EQ(faceless.size(), 3u);
  for (const cv::Mat& m : faceless) EXPECT_GT(MaskIoU(m, truth), 0.85);
  PersonMaskOptions required;
  required.seed_without_face = false;
  EXPECT_THROW(ComputePersonMasks({image}, {std::nullopt}, required), ValueError);
}

// The first cut's seeds take the hair network's sure hair as person (a hat's brim, or strands
// that show the background through them, otherwise lose the hair to the background): what the
// network is sure of must be on the person, and the cut must take the hair in.
TEST(PersonMask, TheHairNetworksSureHairIsHairAndSeedsTheFirstCut) {
  const fs::path dir = TestFolder("sure_hair"), root = dir / "scene";
  testing::TestSceneOptions scene;
  scene.frames = 3, scene.azimuth_min = -10, scene.azimuth_max = 10, scene.paint_face = true, scene.style_index = 3;  // Shoulder length.
  testing::RenderTestScene(scene, root);
  const CameraRig rig = ReadCamerasJson(root / "cameras.json");
  std::vector<cv::Mat> images;
  for (const CameraFrame& f : rig.frames) images.push_back(ReadImageFile(root / f.file, cv::IMREAD_COLOR));
  const auto faces = DetectFaces(images, FaceOptions());
  std::size_t frame = 0;
  while (frame < faces.size() && !faces[frame]) ++frame;
  ASSERT_LT(frame, faces.size()) << "dlib found the painted face in no frame";
  const cv::Mat hair = ReadImageFile(root / "truth" / NumberedPngName("hair", long(frame)), cv::IMREAD_GRAYSCALE) > 127;
  const cv::Mat person = ReadImageFile(root / "truth" / NumberedPngName("person", long(frame)), cv::IMREAD_GRAYSCALE) > 127;
  const PersonMaskOptions with_hair;
  const cv::Mat sure = SureHairSeeds(images[frame], *faces[frame], images[frame].size(), with_hair);
  ASSERT_FALSE(sure.empty());
  const double seeds = cv::countNonZero(sure), on_hair = cv::countNonZero(sure & hair), on_person = cv::countNonZero(sure & person);
  std::printf("sure hair: %.0f pixels, %.3f of them on the person, %.3f hair; %.3f of the hair\n", seeds, on_person / seeds, on_hair / seeds,
              on_hair / cv::countNonZero(hair));
  EXPECT_GT(on_person / seeds, 0.97);
  EXPECT_GT(on_hair / cv::countNonZero(hair), 0.3);
  PersonMaskOptions face_only;
  face_only.hair_network.clear();
  EXPECT_TRUE(SureHairSeeds(images[frame], *faces[frame], images[frame].size(), face_only).empty());
  const std::vector<std::optional<FaceDetection>> one_face{faces[frame]};
  const double iou_with = MaskIoU(ComputePersonMasks({images[frame]}, one_face, with_hair)[0], person);
  const double iou_without = MaskIoU(ComputePersonMasks({images[frame]}, one_face, face_only)[0], person);
  std::printf("person IoU: the face's seeds %.3f, and the sure hair %.3f\n", iou_without, iou_with);
  // Measured: 0.439 -> 0.847; the face's seeds alone leave the hair below the ears out here.
  EXPECT_GT(iou_with, 0.75);
  EXPECT_GT(iou_with, iou_without + 0.2);
  PersonMaskOptions missing;
  missing.hair_network = (dir / "no-such-network.onnx").string();
  EXPECT_THROW(SureHairSeeds(images[frame], *faces[frame], images[frame].size(), missing), IoError);
  PersonMaskOptions bad;
  bad.sure_hair = 1;
  EXPECT_THROW(bad.Check(), ValueError);
  fs::remove_all(dir);
}

TEST(PersonMask, AGraphCutIsTheSameWhateverTheThreadAndWhateverRanBeforeIt) {
  // Pure noise: GrabCut's k-means start decides the cut.
  cv::Mat image(120, 160, CV_8UC3);
  cv::theRNG().state = 12345;
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::Mat seeds(image.size(), CV_8U, cv::Scalar(cv::GC_PR_BGD));
  cv::circle(seeds, cv::Point(80, 60), 40, cv::Scalar(cv::GC_PR_FGD), cv::FILLED);
  cv::circle(seeds, cv::Point(80, 60), 5, cv::Scalar(cv::GC_FGD), cv::FILLED);
  seeds.row(0).setTo(cv::GC_BGD);
  auto cut = [&] {
    cv::Mat s = seeds.clone();
    ReproducibleGrabCut(image, s, 3);
    return cv::Mat((s == cv::GC_FGD) | (s == cv::GC_PR_FGD));
  };
  const cv::Mat first = cut();
  for (int i = 0; i < 1000; ++i) cv::theRNG().next();
  const cv::Mat again = cut();
  cv::Mat other;
  std::thread([&] {
    for (int i = 0; i < 77; ++i) cv::theRNG().next();
    other = cut();
  }).join();
  EXPECT_EQ(cv::countNonZero(first != again), 0);
  EXPECT_EQ(cv::countNonZero(first != other), 0);
  // OpenCV's own grabCut with the generator where other work left it cuts otherwise.
  auto plain = [&](std::uint64_t state) {
    cv::Mat s = seeds.clone(), background, foreground;
    cv::theRNG().state = state;
    cv::grabCut(image, s, cv::Rect(), background, foreground, 3, cv::GC_INIT_WITH_MASK);
    return cv::Mat((s == cv::GC_FGD) | (s == cv::GC_PR_FGD));
  };
  int differing = 0;
  const cv::Mat reference = plain(1);
  for (std::uint64_t state = 2; state < 12; ++state) differing += cv::countNonZero(plain(state * 7919) != reference) > 0 ? 1 : 0;
  EXPECT_GT(differing, 0);
}

TEST(DepthFiles, RoundTripInTenthsOfAMillimetre) {
  cv::Mat depth(4, 5, CV_32F, cv::Scalar(0));
  depth.at<float>(1, 2) = 0.61234f;
  depth.at<float>(3, 4) = 1.5f;
  const cv::Mat back = DepthFromPng16(DepthToPng16(depth));
  EXPECT_NEAR(back.at<float>(1, 2), 0.6123f, 1e-6);
  EXPECT_EQ(back.at<float>(0, 0), 0.0f);
  EXPECT_THROW(DepthFromPng16(cv::Mat(2, 2, CV_8U)), FormatError);
}

}  // namespace
}  // namespace hair
