// Hair segmentation on real labelled photos (issues 8 and 17): ../shared/data/hair_masks (the
// test set: Figaro-1k and CelebAMask-HQ), per image and mean, IoU and pixel accuracy against the
// hand-labelled masks; or one split folder (images/ and masks/, e.g. the validation splits of
// hair_seg_train) with --split; and the time per 640 x 480 frame with --timing.
//   hair_segmentation_measure [DATA_DIR] [--split DIR [--every N]] [--graph-cut] [--network M]
//                             [--head-crop R] [--input PX] [--also-input PX ...] [--no-mirror] [--no-refine]
//                             [--pictures OUT] [--timing]
//                             [--scene SCENE ... [--every N]]
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <utility>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "base/timer.h"
#include "formats/cameras.h"
#include "formats/image_files.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "recon/b_strands_2d/hair_segmentation.h"

namespace fs = std::filesystem;

namespace {

// Seconds per 640 x 480 frame: the first test photo scaled to it, segmented whole and with the
// head cropped as a video frame's is (a head 80 pixels across), median of 15 after a warm-up.
int MeasureTiming(const fs::path& data, const hair::HairSegmentationOptions& options) {
  std::vector<fs::path> photos;
  for (const char* set : {"figaro1k", "celebamask_hq"}) {
    if (!fs::is_directory(data / set / "images")) continue;
    for (const auto& e : fs::directory_iterator(data / set / "images")) photos.push_back(e.path());
  }
  if (photos.empty()) {
    std::fprintf(stderr, "%s: no photos for the timing\n", data.c_str());
    return 3;
  }
  std::sort(photos.begin(), photos.end());
  cv::Mat frame = cv::imread(photos[0].string(), cv::IMREAD_COLOR);
  cv::resize(frame, frame, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  hair::HairCues head;
  head.head_centre = cv::Point2f(320, 200);
  head.head_radius = 40;
  for (const auto& [name, cues] : {std::pair<const char*, hair::HairCues>{"whole frame", hair::HairCues()}, {"head crop", head}}) {
    (void)hair::SegmentHair(frame, cues, options);
    std::vector<double> seconds;
    for (int i = 0; i < 15; ++i) {
      const hair::Stopwatch watch;
      (void)hair::SegmentHair(frame, cues, options);
      seconds.push_back(watch.Seconds());
    }
    std::sort(seconds.begin(), seconds.end());
    std::printf("640 x 480, %s: %.4f s per frame (median of 15; fastest %.4f)\n", name, seconds[7], seconds[0]);
  }
  return 0;
}

// A rendered scene (hairrecon render, render-set): every `every`-th frame segmented with the
// head's position from the true cameras, as stage B has it from COLMAP's, against the
// renderer's hair masks.
int MeasureScene(const fs::path& scene, const hair::HairSegmentationOptions& options, int every) {
  const hair::CameraRig rig = hair::ReadCamerasJson(scene / "cameras.json");
  double iou = 0, accuracy = 0, worst = 1;
  int frames = 0;
  for (std::size_t f = 0; f < rig.frames.size(); f += std::size_t(every)) {
    const cv::Mat image = cv::imread((scene / rig.frames[f].file).string(), cv::IMREAD_COLOR);
    const cv::Mat truth = cv::imread((scene / "truth" / hair::NumberedPngName("hair", long(f))).string(), cv::IMREAD_GRAYSCALE);
    if (image.empty() || truth.empty()) {
      std::fprintf(stderr, "%s: cannot read frame %zu or its hair mask\n", scene.c_str(), f);
      return 3;
    }
    hair::HairCues cues;
    hair::ProjectCranium(rig, f, cues);
    const hair::MaskScore score = hair::ScoreHairMask(hair::SegmentHair(image, cues, options), truth);
    iou += score.iou, accuracy += score.accuracy, worst = std::min(worst, score.iou), ++frames;
  }
  std::printf("%s: %d frames, hair IoU %.4f mean, %.4f worst; accuracy %.4f\n", scene.filename().c_str(), frames, iou / frames, worst,
              accuracy / frames);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path data = "../shared/data/hair_masks", pictures, split;
  std::vector<fs::path> scenes;
  hair::HairSegmentationOptions options;
  int every = 1;
  bool timing = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--pictures" && i + 1 < argc) pictures = argv[++i];
    else if (a == "--split" && i + 1 < argc) split = argv[++i];
    else if (a == "--every" && i + 1 < argc) every = std::max(1, std::atoi(argv[++i]));
    else if (a == "--network" && i + 1 < argc) options.network = argv[++i];
    else if (a == "--graph-cut") options.network.clear();
    else if (a == "--head-crop" && i + 1 < argc) options.head_crop = std::atof(argv[++i]);
    else if (a == "--input" && i + 1 < argc) options.network_input = std::atoi(argv[++i]);
    else if (a == "--also-input" && i + 1 < argc) options.extra_inputs.push_back(std::atoi(argv[++i]));
    else if (a == "--no-mirror") options.mirror_average = false;
    else if (a == "--no-refine") options.refine_by_cut = false;
    else if (a == "--timing") timing = true;
    else if (a == "--scene" && i + 1 < argc) scenes.push_back(argv[++i]);
    else data = a;
  }
  std::printf("method: %s\n", options.network.empty() ? "graph cut" : ("network " + options.network).c_str());
  if (timing) return MeasureTiming(data, options);
  if (!scenes.empty()) {
    for (const fs::path& scene : scenes) {
      if (const int code = MeasureScene(scene, options, every); code != 0) return code;
    }
    return 0;
  }
  struct Item {
    fs::path image, mask;
  };
  std::vector<Item> items;
  if (!split.empty()) {
    // Figaro's NAME-org.jpg has NAME-gt.png (or .pbm); CelebAMask-HQ's N.jpg has N_hair.png.
    std::vector<fs::path> images;
    if (fs::is_directory(split / "images")) {
      for (const auto& e : fs::directory_iterator(split / "images")) images.push_back(e.path());
    }
    std::sort(images.begin(), images.end());
    for (std::size_t k = 0; k < images.size(); k += std::size_t(every)) {
      const std::string stem = images[k].stem().string();
      const std::string base = stem.substr(0, stem.rfind("-org"));
      for (const fs::path& m : {split / "masks" / (base + "-gt.png"), split / "masks" / (base + "-gt.pbm"), split / "masks" / (stem + "_hair.png")}) {
        if (fs::exists(m)) {
          items.push_back({images[k], m});
          break;
        }
      }
    }
  } else if (fs::is_directory(data / "figaro1k" / "images")) {
    for (const auto& e : fs::directory_iterator(data / "figaro1k" / "images")) {
      std::string stem = e.path().stem().string();
      stem = stem.substr(0, stem.rfind("-org"));
      items.push_back({e.path(), data / "figaro1k" / "masks" / (stem + "-gt.pbm")});
    }
  }
  if (split.empty() && fs::is_directory(data / "celebamask_hq" / "images")) {
    for (const auto& e : fs::directory_iterator(data / "celebamask_hq" / "images")) {
      items.push_back({e.path(), data / "celebamask_hq" / "masks" / (e.path().stem().string() + "_hair.png")});
    }
  }
  if (items.empty()) {
    std::fprintf(stderr, "%s: no labelled photos (figaro1k/ or celebamask_hq/)\n", data.c_str());
    return 3;
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.image < b.image; });
  if (!pictures.empty()) fs::create_directories(pictures);
  double iou = 0, accuracy = 0;
  std::printf("%-44s %6s %8s %5s %7s\n", "photo", "IoU", "accuracy", "face", "seconds");
  for (const Item& item : items) {
    cv::Mat image = cv::imread(item.image.string(), cv::IMREAD_COLOR), truth = cv::imread(item.mask.string(), cv::IMREAD_GRAYSCALE);
    if (image.empty() || truth.empty()) {
      std::fprintf(stderr, "%s: cannot read the photo or its mask %s\n", item.image.c_str(), item.mask.c_str());
      return 3;
    }
    // CelebAMask-HQ's masks are at half the photo's size.
    if (truth.size() != image.size()) cv::resize(image, image, truth.size(), 0, 0, cv::INTER_AREA);
    const hair::Stopwatch start;
    bool face = false;
    const cv::Mat probability = hair::SegmentHairInPhoto(image, hair::FaceOptions(), options, &face);
    const double seconds = start.Seconds();
    const hair::MaskScore score = hair::ScoreHairMask(probability, truth);
    iou += score.iou, accuracy += score.accuracy;
    const std::string name = item.image.parent_path().parent_path().filename().string() + "/" + item.image.filename().string();
    std::printf("%-44s %6.3f %8.3f %5s %7.2f\n", name.c_str(), score.iou, score.accuracy, face ? "yes" : "no", seconds);
    if (!pictures.empty()) {
      cv::Mat overlay = image.clone();
      for (int y = 0; y < image.rows; ++y)
        for (int x = 0; x < image.cols; ++x) {
          const bool est = probability.at<float>(y, x) > 0.5f, real = truth.at<std::uint8_t>(y, x) > 0;
          cv::Vec3b& p = overlay.at<cv::Vec3b>(y, x);
          if (est && real) p = p / 2 + cv::Vec3b(0, 110, 0);
          else if (est) p = p / 2 + cv::Vec3b(0, 0, 120);
          else if (real) p = p / 2 + cv::Vec3b(120, 0, 0);
        }
      cv::imwrite((pictures / (item.image.stem().string() + ".png")).string(), overlay);
    }
  }
  std::printf("mean over %zu photos: IoU %.4f, accuracy %.4f (the paper's network on its own test set: 0.8585, 0.9613)\n", items.size(), iou / items.size(),
              accuracy / items.size());
  return 0;
}
