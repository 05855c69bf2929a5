// Hair segmentation on real labelled photos (issue 8): ../shared/data/hair_masks (Figaro-1k and
// CelebAMask-HQ), per image and mean, IoU and pixel accuracy against the hand-labelled masks.
//   hair_segmentation_measure [DATA_DIR] [--pictures OUT]
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "base/timer.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "recon/b_strands_2d/hair_segmentation.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  fs::path data = "../shared/data/hair_masks", pictures;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--pictures" && i + 1 < argc) pictures = argv[++i];
    else data = a;
  }
  struct Item {
    fs::path image, mask;
  };
  std::vector<Item> items;
  if (fs::is_directory(data / "figaro1k" / "images")) {
    for (const auto& e : fs::directory_iterator(data / "figaro1k" / "images")) {
      std::string stem = e.path().stem().string();
      stem = stem.substr(0, stem.rfind("-org"));
      items.push_back({e.path(), data / "figaro1k" / "masks" / (stem + "-gt.pbm")});
    }
  }
  if (fs::is_directory(data / "celebamask_hq" / "images")) {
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
  hair::HairSegmentationOptions options;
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
