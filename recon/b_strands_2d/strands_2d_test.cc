// Unit tests of part B (images to 2D strands): orientation maps, 2D tracing, hair segmentation;
// and the segmentation on the real labelled photos of ../shared/data/hair_masks when they are there.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <unistd.h>
#include <vector>

#include "base/errors.h"
#include "benchmarks/measures/hair_accuracy.h"
#include "formats/cameras.h"
#include "recon/a_head_shape/face_landmarks.h"
#include "recon/b_strands_2d/hair_segmentation.h"
#include "recon/b_strands_2d/hair_training_crops.h"
#include "recon/b_strands_2d/orientation_map.h"
#include "recon/b_strands_2d/strands_2d.h"
#include "formats/image_files.h"
#include "scenes/test_scene.h"

namespace hair {
namespace {

// Stripes along angle `theta` (image axes, y down), period `period` pixels.
cv::Mat Stripes(double theta, double period, int size = 96) {
  cv::Mat image(size, size, CV_8UC3);
  const double nx = -std::sin(theta), ny = std::cos(theta);  // Across the stripes.
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const auto v = cv::saturate_cast<std::uint8_t>(128 + 100 * std::cos(2 * std::numbers::pi * (x * nx + y * ny) / period));
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
  return image;
}

TEST(OrientationMap, FindsTheStripesAngleAndIsUnsureOnAFlatImage) {
  for (double degrees : {0.0, 30.0, 90.0, 135.0}) {
    const double theta = degrees * std::numbers::pi / 180;
    const OrientationMap map = ComputeOrientationMap(Stripes(theta, 3.0), OrientationOptions());
    const double found = map.theta.at<float>(48, 48);
    EXPECT_LT(OrientationDifference(found, theta) * 180 / std::numbers::pi, 6.0) << degrees;
    EXPECT_GT(map.confidence.at<float>(48, 48), 0.3f) << degrees;
  }
  const OrientationMap flat = ComputeOrientationMap(cv::Mat(64, 64, CV_8UC3, cv::Scalar(90, 90, 90)), OrientationOptions());
  EXPECT_LT(flat.confidence.at<float>(32, 32), 0.05f);
  EXPECT_NEAR(OrientationDifference(0.1, std::numbers::pi - 0.1), 0.2, 1e-12);
}

// A stage keys its cache on ToJson: every option that changes the maps must change it (stage B's
// key once held only the filter count, sigma and wavelength, so a changed kernel reused old maps).
TEST(OrientationMap, EveryOptionChangesTheOptionsJson) {
  const OrientationOptions base;
  std::vector<OrientationOptions> changed(6, base);
  changed[0].orientations = 16, changed[1].sigma = 1.8, changed[2].aspect = 0.5, changed[3].wavelength = 4;
  changed[4].kernel_size = 15, changed[5].response_smoothing = 1;
  for (std::size_t i = 0; i < changed.size(); ++i) {
    changed[i].Check();
    EXPECT_NE(changed[i].ToJson(), base.ToJson()) << i;
  }
  EXPECT_EQ(OrientationOptions().ToJson(), base.ToJson());
}

TEST(Strands2d, TraceAlongTheOrientationAndStayInTheHair) {
  const double theta = 60 * std::numbers::pi / 180;
  const OrientationMap map = ComputeOrientationMap(Stripes(theta, 3.0, 128), OrientationOptions());
  cv::Mat hair = cv::Mat::zeros(128, 128, CV_32F);
  cv::circle(hair, {64, 64}, 50, cv::Scalar(1.0), cv::FILLED);
  const std::vector<Strand2d> strands = TraceStrands2d(map, hair, Strand2dOptions());
  ASSERT_GT(strands.size(), 5u);
  for (const Strand2d& s : strands) {
    const cv::Point2f d = s.back() - s.front();
    EXPECT_LT(OrientationDifference(std::atan2(d.y, d.x), theta) * 180 / std::numbers::pi, 8.0);
    for (const cv::Point2f& p : s) EXPECT_LE(std::hypot(p.x - 64, p.y - 64), 51.5);
  }
}

TEST(HairSegmentation, SeparatesStripedHairFromSkinAroundAFaceByTheGraphCut) {
  // A "head": striped dark hair over a skin-coloured disc, on a grey background.
  cv::Mat image(240, 240, CV_8UC3, cv::Scalar(160, 160, 160));
  cv::Mat truth = cv::Mat::zeros(240, 240, CV_8U);
  cv::circle(truth, {120, 110}, 80, cv::Scalar(255), cv::FILLED);
  cv::Mat face = cv::Mat::zeros(240, 240, CV_8U);
  cv::ellipse(face, {120, 140}, {50, 65}, 0, 0, 360, cv::Scalar(255), cv::FILLED);
  truth.setTo(0, face);
  const cv::Mat stripes = Stripes(std::numbers::pi / 2, 4.0, 240) * 0.35;
  stripes.copyTo(image, truth);
  image.setTo(cv::Scalar(120, 150, 200), face);
  HairCues cues;
  cues.person = (truth | face);
  cues.head_centre = cv::Point2f(120, 110);
  cues.head_radius = 80;
  // The video's skin colour (from another frame's face, in the pipeline).
  cv::Mat skin_pixel(1, 1, CV_8UC3, cv::Scalar(120, 150, 200)), skin_lab;
  cv::cvtColor(skin_pixel, skin_lab, cv::COLOR_BGR2Lab);
  SkinColour skin;
  for (int c = 0; c < 3; ++c) skin.median[std::size_t(c)] = skin_lab.at<cv::Vec3b>(0, 0)[c], skin.spread[std::size_t(c)] = 6;
  cues.skin = skin;
  HairSegmentationOptions cut;
  cut.network.clear();
  const cv::Mat probability = SegmentHair(image, cues, cut);
  const MaskScore score = ScoreHairMask(probability, truth);
  EXPECT_GT(score.iou, 0.8);
  EXPECT_GT(score.accuracy, 0.9);
  // Without any cue, the texture seeds still find the striped region.
  const MaskScore texture = ScoreHairMask(SegmentHair(image, HairCues(), cut), truth);
  EXPECT_GT(texture.iou, 0.45);  // Measured 0.53: the ring of hair around a face is harder than a photo of hair.
  HairSegmentationOptions bad = cut;
  bad.work_width = 10;
  EXPECT_THROW(SegmentHair(image, cues, bad), std::exception);
}

TEST(HairSegmentation, ACapOverTheCrownIsCoveredAndHairOrSkinThereIsNot) {
  // A skin-coloured head (radius 60 px, centre (120, 130)) on grey; its top half is either a blue
  // cap, hair (the probability says so) or bare skin.
  const cv::Scalar skin_bgr(120, 150, 200), cap_bgr(160, 60, 30);
  cv::Mat person = cv::Mat::zeros(240, 240, CV_8U);
  cv::circle(person, {120, 130}, 75, cv::Scalar(255), cv::FILLED);  // The cap stands off the skull.
  cv::Mat crown = cv::Mat::zeros(240, 240, CV_8U);
  cv::ellipse(crown, {120, 130}, {75, 75}, 0, 180, 360, cv::Scalar(255), cv::FILLED);
  crown.rowRange(104, 240).setTo(0);  // Down to 0.4 radii above the centre, as CoveredCrown looks.
  HairCues cues;
  cues.person = person;
  cues.head_centre = cv::Point2f(120, 130);
  cues.head_radius = 60;
  cv::Mat skin_pixel(1, 1, CV_8UC3, skin_bgr), skin_lab;
  cv::cvtColor(skin_pixel, skin_lab, cv::COLOR_BGR2Lab);
  SkinColour skin;
  for (int c = 0; c < 3; ++c) skin.median[std::size_t(c)] = skin_lab.at<cv::Vec3b>(0, 0)[c], skin.spread[std::size_t(c)] = 6;
  cues.skin = skin;
  const auto image_with = [&](const cv::Scalar& top) {
    cv::Mat image(240, 240, CV_8UC3, cv::Scalar(160, 160, 160));
    image.setTo(skin_bgr, person);
    image.setTo(top, crown);
    return image;
  };
  const cv::Mat no_hair = cv::Mat::zeros(240, 240, CV_32F);
  cv::Mat hair_on_top = no_hair.clone();
  hair_on_top.setTo(1.0f, crown);

  const CrownCover cap = CoveredCrown(image_with(cap_bgr), no_hair, cues);
  EXPECT_GT(cap.fraction, 0.8);
  ASSERT_FALSE(cap.covered.empty());
  EXPECT_GT(cv::countNonZero(cap.covered & crown), 0.9 * cv::countNonZero(crown));
  EXPECT_EQ(cv::countNonZero(cap.covered & ~person), 0);  // Nothing off the person.
  // The same cap, taken for hair by the network: not covered (the hair is the hair).
  EXPECT_LT(CoveredCrown(image_with(cap_bgr), hair_on_top, cues).fraction, 0.05);
  // A bald crown: skin, not covered.
  EXPECT_LT(CoveredCrown(image_with(skin_bgr), no_hair, cues).fraction, 0.05);
  // Unknown where the head's place or the skin's colour is.
  HairCues unplaced = cues;
  unplaced.head_centre.reset();
  EXPECT_TRUE(std::isnan(CoveredCrown(image_with(cap_bgr), no_hair, unplaced).fraction));
  HairCues no_skin = cues;
  no_skin.skin.reset();
  EXPECT_TRUE(std::isnan(CoveredCrown(image_with(cap_bgr), no_hair, no_skin).fraction));
  // A crown off the person (the head frame wrong, or the frame cut above the head): unknown.
  HairCues high = cues;
  high.head_centre = cv::Point2f(120, -60);
  EXPECT_TRUE(std::isnan(CoveredCrown(image_with(cap_bgr), no_hair, high).fraction));
  EXPECT_THROW(CoveredCrown(image_with(cap_bgr), cv::Mat::zeros(10, 10, CV_32F), cues), ValueError);
  CrownCoverOptions bad;
  bad.crown_bottom = 2;
  EXPECT_THROW(CoveredCrown(image_with(cap_bgr), no_hair, cues, bad), ValueError);
}

// The mean IoU over the 12 real labelled test photos (Figaro-1k, CelebAMask-HQ; never trained
// on) with `options`; -1 when ../shared/data is absent.
double MeanIouOnTestPhotos(const HairSegmentationOptions& options) {
  const std::filesystem::path data = std::filesystem::path(HAIR_SHARED_DATA_DIR) / "hair_masks";
  if (!std::filesystem::is_directory(data / "figaro1k" / "images")) return -1;
  double iou = 0;
  int photos = 0;
  for (const char* set : {"figaro1k", "celebamask_hq"}) {
    for (const auto& e : std::filesystem::directory_iterator(data / set / "images")) {
      std::string stem = e.path().stem().string();
      const bool figaro = std::string(set) == "figaro1k";
      const std::string mask = figaro ? stem.substr(0, stem.rfind("-org")) + "-gt.pbm" : stem + "_hair.png";
      cv::Mat image = cv::imread(e.path().string(), cv::IMREAD_COLOR);
      const cv::Mat truth = cv::imread((data / set / "masks" / mask).string(), cv::IMREAD_GRAYSCALE);
      EXPECT_FALSE(image.empty() || truth.empty()) << e.path();
      if (image.empty() || truth.empty()) continue;
      if (truth.size() != image.size()) cv::resize(image, image, truth.size(), 0, 0, cv::INTER_AREA);  // CelebAMask-HQ's masks are at half size.
      iou += ScoreHairMask(SegmentHairInPhoto(image, FaceOptions(), options), truth).iou;
      ++photos;
    }
  }
  EXPECT_EQ(photos, 12);
  return iou / std::max(photos, 1);
}

// Floors under the measured means (benchmarks/RESULTS.md, "Hair segmentation"), so a change that
// breaks the segmentation on real hair fails here.
TEST(HairSegmentation, RealLabelledPhotosByTheGraphCut) {
  HairSegmentationOptions cut;
  cut.network.clear();
  const double iou = MeanIouOnTestPhotos(cut);
  if (iou < 0) GTEST_SKIP() << "../shared/data/hair_masks is absent";
  std::printf("graph cut: mean hair IoU %.3f over the 12 test photos\n", iou);
  EXPECT_GT(iou, 0.45);  // Measured 0.494 here; hair_segmentation_measure gives 0.520 on the same photos (not explained yet).
}

TEST(HairNetwork, TheCommittedModelOnTheRealTestPhotos) {
  const double iou = MeanIouOnTestPhotos(HairSegmentationOptions());
  if (iou < 0) GTEST_SKIP() << "../shared/data/hair_masks is absent";
  std::printf("network: mean hair IoU %.3f over the 12 test photos\n", iou);
  // Measured 0.861 (0.859 without the mirror and the cut's refinement; the 30-epoch model before
  // it 0.825; MODEL_CARD.md); the graph cut gives 0.49. The floor leaves room for another
  // machine's floating point, and fails on a model that is broken or was replaced by a worse one.
  EXPECT_GT(iou, 0.80);
}

TEST(HairNetwork, HeadCropFramesTheHeadAndLeavesALargeHeadWhole) {
  HairCues cues;
  cues.head_centre = cv::Point2f(320, 200);
  cues.head_radius = 40;
  const HairSegmentationOptions options;
  const cv::Rect2d crop = HeadCrop({640, 480}, cues, options);
  ASSERT_FALSE(crop.empty());
  EXPECT_NEAR(crop.width, 2 * options.head_crop * 40, 1e-9);
  EXPECT_NEAR(crop.x + crop.width / 2, 320, 1e-9);
  EXPECT_NEAR(crop.y + crop.height / 2, 200 + options.head_crop_below * 40, 1e-9);  // Lower: the hair falls down.
  cues.head_radius = 120;  // The head fills the frame: seen whole, as the training photos.
  EXPECT_TRUE(HeadCrop({640, 480}, cues, options).empty());
  // From a face alone: the crop scales with the jaw's width.
  HairCues face;
  for (int i = 0; i < 68; ++i) face.face.push_back(cv::Point2f(300 + float(i % 17) * 2.5f, 180 + float(i / 17) * 10));
  const cv::Rect2d from_face = HeadCrop({1280, 960}, face, options);
  ASSERT_FALSE(from_face.empty());
  EXPECT_NEAR(from_face.width, 2 * options.head_crop * 0.68 * 40, 1e-3);
  HairSegmentationOptions whole = options;
  whole.head_crop = 0;
  EXPECT_TRUE(HeadCrop({640, 480}, cues, whole).empty());
  whole.head_crop = -1;
  EXPECT_THROW(whole.Check(), ValueError);
}

TEST(HairNetwork, HeadCropPixelsAreTheImageInsideAndItsMirrorPastTheBorder) {
  cv::Mat image(60, 80, CV_8UC3);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) image.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(x), uchar(y), uchar(x + y));
  const cv::Mat inside = HeadCropPixels(image, {10, 5, 30, 30});
  ASSERT_EQ(inside.size(), cv::Size(30, 30));
  EXPECT_EQ(cv::norm(inside, image(cv::Rect(10, 5, 30, 30)), cv::NORM_INF), 0);
  // A square over the top-left corner: 4 pixels past the left border mirror columns 4..1.
  const cv::Mat corner = HeadCropPixels(image, {-4, -3, 20, 20});
  ASSERT_EQ(corner.size(), cv::Size(20, 20));
  EXPECT_EQ(corner.at<cv::Vec3b>(10, 0), image.at<cv::Vec3b>(7, 4));
  EXPECT_EQ(corner.at<cv::Vec3b>(0, 10), image.at<cv::Vec3b>(3, 6));
  EXPECT_EQ(corner.at<cv::Vec3b>(3, 4), image.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(cv::norm(HeadCropPixels(image, {}), image, cv::NORM_INF), 0);  // No crop: the whole image.
  EXPECT_THROW(HeadCropPixels(cv::Mat(), {0, 0, 4, 4}), ValueError);
}

// The training crops of a rendered scene are what SegmentHair's network sees: the square around
// the projected cranium (here always: the test scene's head fills its frame, which the defaults
// would see whole), and the renderer's hair mask cut the same way.
TEST(HairNetwork, TrainingCropsOfARenderedSceneAreTheHeadSquareAndItsMask) {
  const std::filesystem::path root = std::filesystem::temp_directory_path() / ("hair_crops_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  testing::RenderTestScene(testing::TestSceneOptions(), root / "scene");
  const CameraRig rig = ReadCamerasJson(root / "scene" / "cameras.json");
  HairSegmentationOptions options;
  options.crop_at_most = 10;
  EXPECT_EQ(WriteHairTrainingCrops(root / "scene", root / "crops", options, 2), int((rig.frames.size() + 1) / 2));
  for (std::size_t f = 0; f < rig.frames.size(); ++f) {
    const std::string name = NumberedPngName("scene", long(f));
    ASSERT_EQ(std::filesystem::exists(root / "crops" / "images" / name), f % 2 == 0) << name;
    if (f % 2) continue;
    const cv::Mat image = cv::imread((root / "scene" / rig.frames[f].file).string(), cv::IMREAD_COLOR);
    const cv::Mat truth = cv::imread((root / "scene" / "truth" / NumberedPngName("hair", long(f))).string(), cv::IMREAD_GRAYSCALE);
    HairCues cues;
    ProjectCranium(rig, f, cues);
    const cv::Rect2d crop = HeadCrop(image.size(), cues, options);
    ASSERT_FALSE(crop.empty());
    const cv::Mat crop_image = cv::imread((root / "crops" / "images" / name).string(), cv::IMREAD_COLOR);
    const cv::Mat crop_mask = cv::imread((root / "crops" / "masks" / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(crop_image.empty() || crop_mask.empty());
    EXPECT_EQ(crop_image.size(), crop_mask.size());
    EXPECT_EQ(cv::norm(crop_image, HeadCropPixels(image, crop), cv::NORM_INF), 0);
    EXPECT_EQ(cv::countNonZero((crop_mask != 0) & (crop_mask != 255)), 0);  // Binary.
    // Where the square lies inside the frame, its hair is the frame's hair there.
    const cv::Rect within = cv::Rect(int(std::floor(crop.x)), int(std::floor(crop.y)), crop_mask.cols, crop_mask.rows) & cv::Rect({}, image.size());
    EXPECT_EQ(cv::countNonZero(truth(within) > 127), cv::countNonZero(crop_mask(within - cv::Point(int(std::floor(crop.x)), int(std::floor(crop.y))))));
    EXPECT_GT(cv::countNonZero(crop_mask), 0);
  }
  EXPECT_THROW(WriteHairTrainingCrops(root / "missing", root / "crops", options), IoError);
  EXPECT_THROW(WriteHairTrainingCrops(root / "scene", root / "crops", options, 0), ValueError);
  std::filesystem::remove_all(root);
}

// A drawn head: the procedural head with a database style, rendered from five views, segmented
// with the head's position from the true cameras (as stage B has it from COLMAP's), against the
// renderer's hair masks. The renderer's hair is not real hair: this checks that the network
// finds drawn hair in frames framed like a video's, not how well it does on real footage.
TEST(HairNetwork, FindsTheHairOfADrawnHead) {
  const std::filesystem::path root = std::filesystem::temp_directory_path() / ("hair_network_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  testing::RenderTestScene(testing::TestSceneOptions(), root);  // A bob, 5 views from -120 to 120 degrees.
  const CameraRig rig = ReadCamerasJson(root / "cameras.json");
  double iou = 0, iou_two_scales = 0;
  HairSegmentationOptions two_scales;
  two_scales.extra_inputs = {160};
  for (std::size_t f = 0; f < rig.frames.size(); ++f) {
    const cv::Mat image = cv::imread((root / rig.frames[f].file).string(), cv::IMREAD_COLOR);
    const cv::Mat truth = cv::imread((root / "truth" / NumberedPngName("hair", long(f))).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(image.empty() || truth.empty());
    HairCues cues;
    ProjectCranium(rig, f, cues);
    ASSERT_TRUE(cues.head_centre.has_value());
    const double frame_iou = ScoreHairMask(SegmentHair(image, cues, HairSegmentationOptions()), truth).iou;
    std::printf("view %zu: hair IoU %.3f\n", f, frame_iou);
    iou += frame_iou / double(rig.frames.size());
    // Test-time scales: the 160-pixel input's probability averaged in.
    iou_two_scales += ScoreHairMask(SegmentHair(image, cues, two_scales), truth).iou / double(rig.frames.size());
  }
  std::filesystem::remove_all(root);
  EXPECT_GT(iou, 0.65);  // Measured 0.808 (views 0.56 to 0.94; the frontal view is the worst).
  std::printf("with a 160-pixel input averaged in: %.3f\n", iou_two_scales);
  EXPECT_GT(iou_two_scales, 0.65);
  EXPECT_NE(iou_two_scales, iou);
  two_scales.extra_inputs = {8};
  EXPECT_THROW(two_scales.Check(), ValueError);
}

// One view of a rendered test scene: the frame, its true hair and person masks, and the cranium
// placed by the true cameras.
struct TestView {
  cv::Mat image, truth, person;
  HairCues cues;
};

void ReadTestView(const std::filesystem::path& root, const CameraRig& rig, std::size_t f, TestView* view) {
  view->image = cv::imread((root / rig.frames[f].file).string(), cv::IMREAD_COLOR);
  view->truth = cv::imread((root / "truth" / NumberedPngName("hair", long(f))).string(), cv::IMREAD_GRAYSCALE);
  view->person = cv::imread((root / "truth" / NumberedPngName("person", long(f))).string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(view->image.empty() || view->truth.empty() || view->person.empty());
  ProjectCranium(rig, f, view->cues);
  ASSERT_TRUE(view->cues.head_centre.has_value());
}

// A video's person mask is sure, so the network's hair is cut to it: a copy of the head's hair
// pasted onto the background beside the head (inside the crop the network sees) is hair to the
// network alone and not once cut to the person.
TEST(HairNetwork, HairIsCutToThePersonWhereTheMaskIsSure) {
  const std::filesystem::path root = std::filesystem::temp_directory_path() / ("hair_person_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  testing::RenderTestScene(testing::TestSceneOptions(), root);
  const CameraRig rig = ReadCamerasJson(root / "cameras.json");
  double pasted_alone = 0, pasted_cut = 0, iou_alone = 0, iou_cut = 0;
  int views = 0;
  for (std::size_t f = 0; f < rig.frames.size(); ++f) {
    TestView view;
    ASSERT_NO_FATAL_FAILURE(ReadTestView(root, rig, f, &view));
    cv::Mat& image = view.image;
    const cv::Mat &truth = view.truth, &person = view.person;
    HairCues& cues = view.cues;
    // The hair's box, copied beside the person where the background is free.
    const cv::Rect hair_box = cv::boundingRect(truth > 127);
    const cv::Rect person_box = cv::boundingRect(person > 127);
    const int margin = 8;
    cv::Rect target(person_box.x + person_box.width + margin, hair_box.y, std::min(hair_box.width, int(cues.head_radius)), hair_box.height / 2);
    if (target.x + target.width > image.cols) target.x = person_box.x - margin - target.width;
    if (target.x < 0 || target.width < 8 || target.height < 8) continue;
    image(cv::Rect(hair_box.x, hair_box.y, target.width, target.height)).copyTo(image(target));
    cv::Mat pasted = cv::Mat::zeros(image.size(), CV_8U);
    pasted(target).setTo(255);
    pasted.setTo(0, person > 0);
    HairSegmentationOptions alone;
    alone.person_margin = -1;
    cues.person = person;
    const cv::Mat p_alone = SegmentHair(image, cues, alone), p_cut = SegmentHair(image, cues, HairSegmentationOptions());
    cv::Mat grown;  // The person grown by the default margin, and a pixel.
    const int radius = int(std::lround(HairSegmentationOptions().person_margin * image.cols / 640.0)) + 1;
    cv::dilate(person, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1)));
    HairSegmentationOptions plain;
    plain.keep_hair_coloured_outside_person = false;
    EXPECT_EQ(cv::countNonZero((SegmentHair(image, cues, plain) > 0.f) & (grown == 0)), 0) << "view " << f;
    const double area = cv::countNonZero(pasted);
    pasted_alone += cv::countNonZero((p_alone > 0.5f) & pasted) / area;
    pasted_cut += cv::countNonZero((p_cut > 0.5f) & pasted) / area;
    iou_alone += ScoreHairMask(p_alone, truth).iou, iou_cut += ScoreHairMask(p_cut, truth).iou;
    ++views;
  }
  std::filesystem::remove_all(root);
  ASSERT_GE(views, 3);
  std::printf("pasted hair taken for hair: %.3f alone, %.3f cut to the person; hair IoU %.3f -> %.3f over %d views\n",
              pasted_alone / views, pasted_cut / views, iou_alone / views, iou_cut / views, views);
  EXPECT_GT(pasted_alone / views, 0.2);
  EXPECT_EQ(pasted_cut, 0);
  EXPECT_GE(iou_cut, iou_alone - 1e-9);
}

// A hat's brim can stop the person cut short of the hair below it (the wear scenes). Here the
// person mask misses the hair below the head's centre: a plain cut loses that hair; hair outside
// the mask that joins the hair inside and has its colour is kept, and the masks come back.
TEST(HairNetwork, HairThePersonMaskMissesIsKeptWhereItHasTheHairsColour) {
  const std::filesystem::path root = std::filesystem::temp_directory_path() / ("hair_missed_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  testing::RenderTestScene(testing::TestSceneOptions(), root);
  const CameraRig rig = ReadCamerasJson(root / "cameras.json");
  double iou_whole = 0, iou_plain = 0, iou_kept = 0;
  int views = 0;
  for (std::size_t f = 0; f < rig.frames.size(); ++f) {
    TestView view;
    ASSERT_NO_FATAL_FAILURE(ReadTestView(root, rig, f, &view));
    const cv::Mat &image = view.image, &truth = view.truth, &person = view.person;
    HairCues& cues = view.cues;
    const int centre_row = std::clamp(int(cues.head_centre->y), 0, image.rows);
    cv::Mat missed = (truth > 127) & (person > 0);
    missed.rowRange(0, centre_row).setTo(0);
    if (cv::countNonZero(missed) < 0.1 * cv::countNonZero(truth > 127)) continue;  // Little hair below the centre in this view.
    cues.person = person.clone();
    const HairSegmentationOptions kept;
    HairSegmentationOptions plain;
    plain.keep_hair_coloured_outside_person = false;
    iou_whole += ScoreHairMask(SegmentHair(image, cues, kept), truth).iou;
    cues.person.setTo(0, missed);
    iou_plain += ScoreHairMask(SegmentHair(image, cues, plain), truth).iou;
    iou_kept += ScoreHairMask(SegmentHair(image, cues, kept), truth).iou;
    ++views;
  }
  std::filesystem::remove_all(root);
  ASSERT_GE(views, 3);
  iou_whole /= views, iou_plain /= views, iou_kept /= views;
  std::printf("hair IoU with the whole person %.3f; the person missing the hair below the head's centre: plain cut %.3f, hair kept by colour %.3f (%d views)\n",
              iou_whole, iou_plain, iou_kept, views);
  EXPECT_LT(iou_plain, iou_whole - 0.1);
  EXPECT_GT(iou_kept, iou_whole - 0.05);
}

}  // namespace
}  // namespace hair
