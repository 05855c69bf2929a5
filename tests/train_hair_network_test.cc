// scripts/train-hair-network.py as a user runs it: one short epoch on a few drawn photos laid out
// as ../shared/data/hair_seg_train is, a model OpenCV's dnn loads, a run that resumes from its
// checkpoint, and clear errors for a missing data folder. Skipped where Debian's python3-torch is
// not installed (scripts/install-deps.sh --training installs it; scripts/test.sh does).
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "recon/a_head_shape/segmentation_network.h"
#include "tests/run_shell.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

// A drawn photo: a skin-coloured face under a striped dark cap of hair, at a random place.
void DrawPhoto(int seed, cv::Mat& image, cv::Mat& mask) {
  cv::RNG rng(std::uint64_t(seed) + 1);
  image = cv::Mat(96, 96, CV_8UC3, cv::Scalar(rng.uniform(100, 220), rng.uniform(100, 220), rng.uniform(100, 220)));
  mask = cv::Mat::zeros(96, 96, CV_8U);
  const cv::Point centre(rng.uniform(38, 58), rng.uniform(40, 56));
  cv::circle(mask, centre, 30, cv::Scalar(255), cv::FILLED);
  cv::Mat face = cv::Mat::zeros(96, 96, CV_8U);
  cv::ellipse(face, centre + cv::Point(0, 10), {18, 24}, 0, 0, 360, cv::Scalar(255), cv::FILLED);
  mask.setTo(0, face);
  for (int y = 0; y < 96; ++y) {
    for (int x = 0; x < 96; ++x) {
      if (mask.at<std::uint8_t>(y, x)) image.at<cv::Vec3b>(y, x) = cv::Vec3b::all(std::uint8_t(40 + 30 * ((x / 2) % 2)));
    }
  }
  image.setTo(cv::Scalar(120, 150, 200), face);
}

void WriteSplit(const fs::path& folder, const std::string& kind, int first, int count) {
  fs::create_directories(folder / "images");
  fs::create_directories(folder / "masks");
  for (int i = first; i < first + count; ++i) {
    cv::Mat image, mask;
    DrawPhoto(i, image, mask);
    const std::string n = std::to_string(10000 + i);
    const bool figaro = kind == "figaro";
    cv::imwrite((folder / "images" / (figaro ? "Frame" + n + "-org.jpg" : n + ".jpg")).string(), image);
    cv::imwrite((folder / "masks" / (figaro ? "Frame" + n + "-gt.png" : n + "_hair.png")).string(), mask);
  }
}

bool TorchMissing() { return RunShell("/usr/bin/python3 -c 'import torch, cv2, numpy'").exit_code != 0; }

// The exported model loads in OpenCV's dnn and gives a probability per pixel of a drawn photo.
void ExpectOpenCvRuns(const fs::path& model, int input, const std::string& name) {
  cv::dnn::Net net = ReadSegmentationNetwork(model.string());
  cv::Mat image, mask;
  DrawPhoto(99, image, mask);
  const cv::Mat p = NetworkClassProbability(net, image, input, 0, name);
  EXPECT_EQ(p.size(), image.size()) << name;
  double lo = 0, hi = 0;
  cv::minMaxLoc(p, &lo, &hi);
  EXPECT_GE(lo, 0.0) << name;
  EXPECT_LE(hi, 1.0) << name;
}

TEST(TrainHairNetwork, OneShortEpochGivesAModelOpenCvLoadsAndARunResumes) {
  if (TorchMissing()) GTEST_SKIP() << "python3-torch is not installed (scripts/install-deps.sh --training)";
  const fs::path root = fs::temp_directory_path() / ("hair_train_" + std::to_string(::getpid()));
  fs::remove_all(root);
  WriteSplit(root / "data" / "figaro1k" / "train", "figaro", 0, 10);
  WriteSplit(root / "data" / "celebamask_hq" / "train", "celeba", 10, 4);
  WriteSplit(root / "data" / "celebamask_hq" / "val", "celeba", 20, 2);
  const std::string train = std::string(HAIR_TRAIN_SCRIPT) + " --data " + (root / "data").string() + " --size 32 --batch 4 --width 4 --threads 1 -o " +
                            (root / "out").string();
  const ShellResult first = RunShell(train + " --epochs 1");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  // Figaro's every 10th photo validates: 9 + 4 train, 1 + 2 validate.
  EXPECT_NE(first.output.find("13 training photos, validation figaro-val 1, celeba-val 2"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("epoch 1: loss"), std::string::npos) << first.output;
  for (const char* f : {"hair_unet.onnx", "checkpoint.pt", "training.json"}) EXPECT_TRUE(fs::exists(root / "out" / f)) << f;
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(root / "out" / "training.json"));
  EXPECT_EQ(report["epochs"].size(), 1u);
  EXPECT_EQ(report["input"], 32);

  ExpectOpenCvRuns(root / "out" / "hair_unet.onnx", 32, "trained");

  // Two epochs from the one-epoch checkpoint: the options differ (the schedule's length), so it
  // refuses; with the same options it resumes after the last finished epoch.
  const ShellResult other = RunShell(train + " --epochs 2");
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.output.find("made with other options"), std::string::npos) << other.output;
  const ShellResult again = RunShell(train + " --epochs 1");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("resuming after epoch 1 of 1"), std::string::npos) << again.output;

  const ShellResult missing = RunShell(std::string(HAIR_TRAIN_SCRIPT) + " --data " + (root / "absent").string() + " -o " + (root / "x").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("missing"), std::string::npos) << missing.output;
  fs::remove_all(root);
}

// A fine-tune (--init) starts from the exported model's weights: with a learning rate too small to
// move them, the model it exports gives the same probability as the one it started from, at
// another input size too. A file that is not a model of this program, or of another width, is
// refused with a message that names it.
TEST(TrainHairNetwork, AFineTuneStartsFromTheExportedModelsWeights) {
  if (TorchMissing()) GTEST_SKIP() << "python3-torch is not installed (scripts/install-deps.sh --training)";
  if (RunShell("/usr/bin/python3 -c 'import onnx'").exit_code != 0) GTEST_SKIP() << "python3-onnx is not installed (scripts/install-deps.sh --training)";
  const fs::path root = fs::temp_directory_path() / ("hair_train_init_" + std::to_string(::getpid()));
  fs::remove_all(root);
  WriteSplit(root / "data" / "figaro1k" / "train", "figaro", 0, 10);
  WriteSplit(root / "data" / "celebamask_hq" / "train", "celeba", 10, 2);
  WriteSplit(root / "data" / "celebamask_hq" / "val", "celeba", 20, 1);
  const std::string train = std::string(HAIR_TRAIN_SCRIPT) + " --data " + (root / "data").string() + " --batch 4 --threads 1 --epochs 1";
  const ShellResult first = RunShell(train + " --size 32 --width 4 -o " + (root / "first").string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const std::string init = " --init " + (root / "first" / "hair_unet.onnx").string();
  const ShellResult tuned = RunShell(train + init + " --size 48 --width 4 --learning-rate 1e-12 -o " + (root / "tuned").string());
  ASSERT_EQ(tuned.exit_code, 0) << tuned.output;

  cv::dnn::Net before = ReadSegmentationNetwork((root / "first" / "hair_unet.onnx").string());
  cv::dnn::Net after = ReadSegmentationNetwork((root / "tuned" / "hair_unet.onnx").string());
  cv::Mat image, mask;
  DrawPhoto(77, image, mask);
  const cv::Mat p = NetworkClassProbability(before, image, 48, 0, "first");
  const cv::Mat q = NetworkClassProbability(after, image, 48, 0, "tuned");
  EXPECT_LT(cv::norm(p, q, cv::NORM_INF), 1e-4);
  // The one-epoch model is not constant, so equal outputs say the weights came across.
  double lo = 0, hi = 0;
  cv::minMaxLoc(p, &lo, &hi);
  EXPECT_GT(hi - lo, 1e-3);

  const ShellResult wider = RunShell(train + init + " --size 32 --width 8 -o " + (root / "wider").string());
  EXPECT_NE(wider.exit_code, 0);
  EXPECT_NE(wider.output.find("another --width"), std::string::npos) << wider.output;
  std::ofstream(root / "junk.onnx") << "not a model";
  const ShellResult junk = RunShell(train + " --init " + (root / "junk.onnx").string() + " --size 32 --width 4 -o " + (root / "junk").string());
  EXPECT_NE(junk.exit_code, 0);
  EXPECT_NE(junk.output.find("junk.onnx: not an ONNX model"), std::string::npos) << junk.output;
  EXPECT_FALSE(fs::exists(root / "junk" / "hair_unet.onnx"));
  fs::remove_all(root);
}

// Rendered crops (hairrecon render-set train --crops) train beside the photos; every 5th scene
// by name validates on its own line.
TEST(TrainHairNetwork, RenderedCropsTrainBesideThePhotosAndEveryFifthSceneValidates) {
  if (TorchMissing()) GTEST_SKIP() << "python3-torch is not installed (scripts/install-deps.sh --training)";
  const fs::path root = fs::temp_directory_path() / ("hair_train_rendered_" + std::to_string(::getpid()));
  fs::remove_all(root);
  WriteSplit(root / "data" / "figaro1k" / "train", "figaro", 0, 10);
  WriteSplit(root / "data" / "celebamask_hq" / "train", "celeba", 10, 2);
  WriteSplit(root / "data" / "celebamask_hq" / "val", "celeba", 20, 1);
  fs::create_directories(root / "crops" / "images");
  fs::create_directories(root / "crops" / "masks");
  for (int scene = 0; scene < 6; ++scene) {  // train-0 .. train-5 sorted: train-0 and train-5 validate.
    for (int frame = 0; frame < 2; ++frame) {
      cv::Mat image, mask;
      DrawPhoto(100 + 2 * scene + frame, image, mask);
      char name[64];
      std::snprintf(name, sizeof name, "train-%d-bob-selfie-%05d.png", scene, frame);
      cv::imwrite((root / "crops" / "images" / name).string(), image);
      cv::imwrite((root / "crops" / "masks" / name).string(), mask);
    }
  }
  const std::string train = std::string(HAIR_TRAIN_SCRIPT) + " --data " + (root / "data").string() + " --size 32 --batch 4 --width 4 --threads 1 --epochs 1";
  const ShellResult run = RunShell(train + " --rendered " + (root / "crops").string() + " -o " + (root / "out").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("19 training photos, validation figaro-val 1, celeba-val 1, rendered-val 4"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("rendered-val IoU"), std::string::npos) << run.output;
  EXPECT_TRUE(fs::exists(root / "out" / "hair_unet.onnx"));

  fs::remove(root / "crops" / "masks" / "train-3-bob-selfie-00001.png");
  const ShellResult unmasked = RunShell(train + " --rendered " + (root / "crops").string() + " -o " + (root / "out2").string());
  EXPECT_NE(unmasked.exit_code, 0);
  EXPECT_NE(unmasked.output.find("train-3-bob-selfie-00001.png: missing"), std::string::npos) << unmasked.output;
  const ShellResult absent = RunShell(train + " --rendered " + (root / "absent").string() + " -o " + (root / "out3").string());
  EXPECT_NE(absent.exit_code, 0);
  EXPECT_NE(absent.output.find("render-set train --crops"), std::string::npos) << absent.output;
  fs::remove_all(root);
}

// A deeper U-Net (--levels, --max-channels): the parameters the options give (counted as the
// program prints them), a model OpenCV loads and runs at the training size, and a size the
// poolings do not divide refused before any data is read.
TEST(TrainHairNetwork, MoreLevelsWithCappedChannelsGiveAModelOpenCvRuns) {
  if (TorchMissing()) GTEST_SKIP() << "python3-torch is not installed (scripts/install-deps.sh --training)";
  const fs::path root = fs::temp_directory_path() / ("hair_train_levels_" + std::to_string(::getpid()));
  fs::remove_all(root);
  WriteSplit(root / "data" / "figaro1k" / "train", "figaro", 0, 10);
  WriteSplit(root / "data" / "celebamask_hq" / "train", "celeba", 10, 2);
  WriteSplit(root / "data" / "celebamask_hq" / "val", "celeba", 20, 1);
  const std::string train = std::string(HAIR_TRAIN_SCRIPT) + " --data " + (root / "data").string() + " --batch 4 --width 4 --threads 1 --epochs 1";
  const ShellResult run = RunShell(train + " --size 64 --levels 5 --max-channels 16 -o " + (root / "out").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // Channels 4, 8, 16, 16, 16: per block two 3 x 3 convolutions (no bias) and two batch norms;
  // transposed 2 x 2 convolutions up; the input's batch norm and the 1 x 1 head.
  const auto block = [](int in, int out) { return 9 * in * out + 9 * out * out + 4 * out; };
  const int channels[5] = {4, 8, 16, 16, 16};
  int parameters = 2 * 3 + (4 + 1) + block(3, 4) + block(channels[4], channels[4]);
  for (int k = 1; k < 5; ++k) parameters += block(channels[k - 1], channels[k]);
  for (int k = 4, below = channels[4]; k >= 0; below = channels[k], --k) parameters += 4 * below * channels[k] + channels[k] + block(2 * channels[k], channels[k]);
  EXPECT_NE(run.output.find("U-Net, " + std::to_string(parameters) + " parameters, input 64 x 64"), std::string::npos) << run.output;

  ExpectOpenCvRuns(root / "out" / "hair_unet.onnx", 64, "five levels");

  const ShellResult undivided = RunShell(train + " --size 48 --levels 5 -o " + (root / "out2").string());
  EXPECT_NE(undivided.exit_code, 0);
  EXPECT_NE(undivided.output.find("--size must be a multiple of 32"), std::string::npos) << undivided.output;
  EXPECT_FALSE(fs::exists(root / "out2" / "hair_unet.onnx"));
  fs::remove_all(root);
}

}  // namespace
}  // namespace hair
