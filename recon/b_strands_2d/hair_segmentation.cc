#include "recon/b_strands_2d/hair_segmentation.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "base/errors.h"
#include "formats/cameras.h"
#include "recon/a_head_shape/segmentation_network.h"

namespace hair {

void HairSegmentationOptions::Check() const {
  if (work_width < 64 || work_width > 4096) throw ValueError("hair masks: the work width must be in [64, 4096] pixels");
  if (iterations < 1 || iterations > 20) throw ValueError("hair masks: GrabCut iterations must be in [1, 20]");
  if (!(hairline_above_brows >= 0 && hairline_above_brows < 3)) throw ValueError("hair masks: the hairline height must be in [0, 3) face heights");
  if (!(face_shrink >= 0 && face_shrink < 0.9)) throw ValueError("hair masks: the face shrink must be in [0, 0.9)");
  if (!(edge_softness >= 0 && edge_softness < 50)) throw ValueError("hair masks: the edge softness must be in [0, 50) pixels");
  if (network_input < 16 || network_input > 4096) throw ValueError("hair masks: the network input must be in [16, 4096] pixels");
  for (int input : extra_inputs) {
    if (input < 16 || input > 4096) throw ValueError("hair masks: every extra network input must be in [16, 4096] pixels");
  }
  if (!(head_crop >= 0 && head_crop <= 20)) throw ValueError("hair masks: the head crop must be in [0, 20] head radii (0: the whole image)");
  if (!(std::abs(head_crop_below) <= 10)) throw ValueError("hair masks: the head crop's shift must be in [-10, 10] head radii");
  if (!(crop_at_most > 0 && crop_at_most <= 10)) throw ValueError("hair masks: crop_at_most must be in (0, 10]");
  if (!(person_margin < 100)) throw ValueError("hair masks: the person margin must be below 100 pixels (negative: not cut to the person)");
  if (hair_colour_levels < 2 || hair_colour_levels > 64) throw ValueError("hair masks: the hair colour histogram must have 2 to 64 levels per channel");
  orientation.Check();
}

std::optional<SkinColour> FaceSkinColour(const std::vector<cv::Point2f>& face, double scale, const cv::Mat& image) {
  if (face.size() != 68) return std::nullopt;
  // The cheeks and nose: the diamond between landmarks 2, 14, 28 and 33.
  std::vector<cv::Point> corners;
  for (int k : {2, 14, 28, 33}) corners.push_back(face[std::size_t(k)] * float(scale));
  std::vector<cv::Point> hull;
  cv::convexHull(corners, hull);
  cv::Mat inside = cv::Mat::zeros(image.size(), CV_8U), lab;
  cv::fillConvexPoly(inside, hull, cv::Scalar(255));
  cv::cvtColor(image, lab, cv::COLOR_BGR2Lab);
  std::array<std::vector<float>, 3> channels;
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x)
      if (inside.at<std::uint8_t>(y, x))
        for (int c = 0; c < 3; ++c) channels[std::size_t(c)].push_back(float(lab.at<cv::Vec3b>(y, x)[c]));
  if (channels[0].size() < 20) return std::nullopt;
  // Robust per channel (median, MAD): cheeks hold shadows, stubble and nostrils too. The spread
  // is capped: shading spreads lightness, and hair differs from skin mostly in lightness.
  SkinColour skin;
  const float floors[3] = {6.0f, 2.5f, 2.5f};  // Lab units (OpenCV's 8-bit scaling).
  for (std::size_t c = 0; c < 3; ++c) {
    std::vector<float>& v = channels[c];
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    skin.median[c] = v[v.size() / 2];
    for (float& x : v) x = std::abs(x - skin.median[c]);
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    skin.spread[c] = std::clamp(1.4826f * v[v.size() / 2], floors[c], 2 * floors[c]);
  }
  return skin;
}

MaskScore ScoreHairMask(const cv::Mat& probability, const cv::Mat& truth) {
  CV_Assert(probability.size() == truth.size());
  const cv::Mat estimate = probability > 0.5f, real = truth > 0;
  const double inter = cv::countNonZero(estimate & real), uni = cv::countNonZero(estimate | real);
  MaskScore score;
  score.iou = uni == 0 ? 1.0 : inter / uni;
  score.accuracy = 1.0 - double(cv::countNonZero(estimate != real)) / double(truth.total());
  return score;
}

namespace {

// Seeds from texture alone: coherent orientation (hair) against flat or chaotic regions.
void TextureSeeds(const cv::Mat& work, const HairSegmentationOptions& options, cv::Mat& seeds) {
  OrientationMap map = ComputeOrientationMap(work, options.orientation);
  cv::Mat coherence;
  cv::GaussianBlur(map.confidence, coherence, cv::Size(), 0.03 * work.cols);
  std::vector<float> values(coherence.begin<float>(), coherence.end<float>());
  auto quantile = [&](double q) {
    std::vector<float> v = values;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(q * double(v.size() - 1)), v.end());
    return v[std::size_t(q * double(v.size() - 1))];
  };
  const float low = quantile(0.25), mid = quantile(0.5), high = quantile(0.8);
  // The photographed hair is the subject: sure hair only in the central region.
  const cv::Rect centre(work.cols / 5, work.rows / 6, work.cols * 3 / 5, work.rows * 2 / 3);
  for (int y = 0; y < work.rows; ++y) {
    for (int x = 0; x < work.cols; ++x) {
      const float c = coherence.at<float>(y, x);
      std::uint8_t label = c > mid ? cv::GC_PR_FGD : cv::GC_PR_BGD;
      if (c >= high && centre.contains({x, y})) label = cv::GC_FGD;
      if (c <= low) label = cv::GC_BGD;
      seeds.at<std::uint8_t>(y, x) = label;
    }
  }
}

cv::Mat SkinDistance(const cv::Mat& work, const SkinColour& skin) {
  cv::Mat lab, distance(work.size(), CV_32F);
  cv::cvtColor(work, lab, cv::COLOR_BGR2Lab);
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x) {
      const cv::Vec3b v = lab.at<cv::Vec3b>(y, x);
      float d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(float(v[c]) - skin.median[std::size_t(c)]) / skin.spread[std::size_t(c)]);
      distance.at<float>(y, x) = d;
    }
  return distance;
}

// Seeds from the person mask, the face and the head's projected position.
bool HeadSeeds(const cv::Mat& work, const HairCues& cues, double scale, const HairSegmentationOptions& options, cv::Mat& seeds) {
  const bool has_face = cues.face.size() == 68;
  if (!has_face && !cues.head_centre) return false;
  cv::Point2f centre;
  double radius = 0;
  if (has_face) {
    // From the landmarks (they fit the image better than the head frame's projection): the
    // cranium's centre sits above the jaw's widest points.
    const cv::Point2f left = cues.face[0] * float(scale), right = cues.face[16] * float(scale);
    const double width = cv::norm(right - left);
    centre = 0.5f * (left + right) - cv::Point2f(0, float(0.25 * width));
    radius = 0.62 * width;
    if (cues.head_centre && cues.head_radius * scale > radius) radius = cues.head_radius * scale;  // A turned face looks narrow.
  } else {
    centre = *cues.head_centre * float(scale), radius = cues.head_radius * scale;
  }
  cv::Mat person;
  if (!cues.person.empty()) cv::resize(cues.person, person, seeds.size(), 0, 0, cv::INTER_NEAREST);
  else person = cv::Mat(seeds.size(), CV_8U, cv::Scalar(255));
  double chin = centre.y + 0.9 * radius, hairline = centre.y - 0.5 * radius;
  std::vector<cv::Point> face_polygon;
  if (has_face) {
    std::vector<cv::Point2f> outline;
    for (int k = 0; k <= 16; ++k) outline.push_back(cues.face[std::size_t(k)] * float(scale));
    for (int k = 26; k >= 17; --k) outline.push_back(cues.face[std::size_t(k)] * float(scale));
    cv::Point2f mid(0, 0);
    for (const cv::Point2f& p : outline) mid += p;
    mid *= 1.0f / float(outline.size());
    for (const cv::Point2f& p : outline) face_polygon.push_back(mid + (p - mid) * float(1 - options.face_shrink));
    const double brows = 0.5 * (cues.face[19].y + cues.face[24].y) * scale;
    chin = cues.face[8].y * scale;
    hairline = brows - options.hairline_above_brows * (chin - brows);
  }
  // Skin: this face's cheeks, or the video's skin colour when the face is not seen.
  cv::Mat skin_distance;
  std::optional<SkinColour> skin = has_face ? FaceSkinColour(cues.face, scale, work) : cues.skin;
  if (skin) skin_distance = SkinDistance(work, *skin);
  for (int y = 0; y < seeds.rows; ++y) {
    for (int x = 0; x < seeds.cols; ++x) {
      std::uint8_t& label = seeds.at<std::uint8_t>(y, x);
      const double d = std::hypot(x - centre.x, y - centre.y);
      // An unsure person mask (a single photo's cut) may have missed hair around the head.
      if (person.at<std::uint8_t>(y, x) == 0 && (cues.person_is_sure || d > 1.5 * radius)) {
        label = cv::GC_BGD;
        continue;
      }
      const float skin = skin_distance.empty() ? 1e9f : skin_distance.at<float>(y, x);
      const bool in_person = person.at<std::uint8_t>(y, x) > 0;
      label = cv::GC_PR_BGD;
      if (in_person && d < 1.3 * radius && y < chin) label = cv::GC_PR_FGD;
      // Sure hair: between the hairline and the top of the cranium (the head's circle).
      if (in_person && d < 0.95 * radius && y < hairline) label = cv::GC_FGD;
      if (cues.back_view && d < 0.8 * radius && y < centre.y + 0.3 * radius) label = cv::GC_FGD;
      // Skin-coloured: probably not hair (the cut decides; a shadowed cheek can match brown hair).
      if (skin < options.skin_distance) label = cv::GC_PR_BGD;
      else if (skin < 2 * options.skin_distance && label == cv::GC_FGD) label = cv::GC_PR_FGD;
    }
  }
  if (!face_polygon.empty()) {
    // The face is skin, where it looks like skin: landmarks of a turned face (or of the generic
    // head projected) can reach over hair.
    cv::Mat polygon = cv::Mat::zeros(seeds.size(), CV_8U);
    cv::fillPoly(polygon, std::vector<std::vector<cv::Point>>{face_polygon}, cv::Scalar(255));
    for (int y = 0; y < seeds.rows; ++y)
      for (int x = 0; x < seeds.cols; ++x) {
        if (!polygon.at<std::uint8_t>(y, x)) continue;
        const bool skin_like = skin_distance.empty() || skin_distance.at<float>(y, x) < options.skin_distance;
        seeds.at<std::uint8_t>(y, x) = skin_like ? cv::GC_BGD : cv::GC_PR_BGD;
      }
  }
  return true;
}

}  // namespace

namespace {

// GrabCut's colour models seeded by the network: above `sure` hair, below 1 - `sure` not, the
// rest probable by the 0.5 threshold.
cv::Mat RefineByCut(const cv::Mat& image, const cv::Mat& probability, const HairSegmentationOptions& options) {
  constexpr float kSure = 0.95f;
  const double scale = std::min(1.0, double(options.work_width) / image.cols);
  cv::Mat work, p;
  cv::resize(image, work, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::resize(probability, p, work.size(), 0, 0, cv::INTER_AREA);
  cv::Mat seeds(work.size(), CV_8U, cv::Scalar(cv::GC_PR_BGD));
  seeds.setTo(cv::GC_PR_FGD, p > 0.5f);
  seeds.setTo(cv::GC_FGD, p > kSure);
  seeds.setTo(cv::GC_BGD, p < 1 - kSure);
  if (cv::countNonZero((seeds == cv::GC_FGD) | (seeds == cv::GC_PR_FGD)) == 0 ||
      cv::countNonZero((seeds == cv::GC_BGD) | (seeds == cv::GC_PR_BGD)) == 0) {
    return probability;
  }
  ReproducibleGrabCut(work, seeds, options.iterations);
  cv::Mat hair = (seeds == cv::GC_FGD) | (seeds == cv::GC_PR_FGD), refined;
  hair.convertTo(refined, CV_32F, 1.0 / 255);
  cv::resize(refined, refined, image.size(), 0, 0, cv::INTER_LINEAR);
  if (options.edge_softness > 0) cv::GaussianBlur(refined, refined, cv::Size(), options.edge_softness);
  return refined;
}

}  // namespace

void CrownCoverOptions::Check() const {
  if (!(crown_radius > 0 && crown_radius <= 2)) throw ValueError("crown cover: the crown's radius must be in (0, 2] head radii");
  if (!(crown_bottom >= 0 && crown_bottom < crown_radius)) throw ValueError("crown cover: the crown's bottom must be in [0, its radius) head radii");
  if (!(cover_radius >= crown_radius && cover_radius <= 4)) throw ValueError("crown cover: the cover's radius must be in [the crown's, 4] head radii");
  if (!(skin_distance > 0)) throw ValueError("crown cover: the skin distance must be positive");
  if (!(covered_fraction > 0 && covered_fraction <= 1) || !(frames_fraction > 0 && frames_fraction <= 1)) throw ValueError("crown cover: the fractions must be in (0, 1]");
}

CrownCover CoveredCrown(const cv::Mat& image, const cv::Mat& hair_probability, const HairCues& cues, const CrownCoverOptions& options) {
  options.Check();
  if (image.type() != CV_8UC3 || hair_probability.type() != CV_32F || hair_probability.size() != image.size())
    throw ValueError("crown cover: expected a BGR image and a CV_32F hair probability of its size");
  if (!cues.person.empty() && cues.person.size() != image.size()) throw ValueError("crown cover: the person mask is not of the image's size");
  CrownCover result;
  if (!cues.head_centre || !(cues.head_radius > 0) || !cues.skin) return result;
  const cv::Point2f centre = *cues.head_centre;
  const double radius = options.crown_radius * cues.head_radius;
  const double bottom = options.crown_bottom * cues.head_radius, reach = options.cover_radius * cues.head_radius;
  const cv::Rect box = cv::Rect(int(std::floor(centre.x - reach)), int(std::floor(centre.y - reach)), int(std::ceil(2 * reach)) + 1, int(std::ceil(reach - bottom)) + 1) &
                       cv::Rect(0, 0, image.cols, image.rows);
  if (box.empty()) return result;
  const cv::Mat distance = SkinDistance(image(box), *cues.skin);
  cv::Mat covered = cv::Mat::zeros(image.size(), CV_8U);
  std::size_t disc = 0, person = 0, count = 0;
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      const double dx = x + 0.5 - centre.x, dy = y + 0.5 - centre.y;
      if (dy > -bottom || dx * dx + dy * dy > reach * reach) continue;
      const bool crown = dx * dx + dy * dy <= radius * radius;
      disc += crown;
      if (!cues.person.empty() && cues.person.at<std::uint8_t>(y, x) == 0) continue;
      person += crown;
      if (hair_probability.at<float>(y, x) > 0.5f || distance.at<float>(y - box.y, x - box.x) < options.skin_distance) continue;
      covered.at<std::uint8_t>(y, x) = 255;
      count += crown;
    }
  }
  if (person == 0 || double(person) < 0.1 * double(disc)) return result;
  result.fraction = double(count) / double(person);
  result.covered = covered;
  return result;
}

void ProjectCranium(const CameraRig& rig, std::size_t camera, HairCues& cues) {
  constexpr std::array<double, 3> kCraniumCentre{0.0, 1.745, -0.01};
  constexpr double kCraniumRadius = 0.095;  // Metres: the procedural head's half width above the ears.
  const std::array<double, 3> centre = rig.Project(camera, kCraniumCentre);
  if (centre[2] <= 0) return;
  cues.head_centre = cv::Point2f(float(centre[0]), float(centre[1]));
  cues.head_radius = rig.IntrinsicsOf(rig.frames[camera]).fx * kCraniumRadius / centre[2];
}

cv::Rect2d HeadCrop(const cv::Size& image, const HairCues& cues, const HairSegmentationOptions& options) {
  if (options.head_crop <= 0) return {};
  cv::Point2d centre;
  double radius = 0;
  if (cues.head_centre && cues.head_radius > 0) {
    centre = *cues.head_centre, radius = cues.head_radius;
  } else {
    CraniumFromFace(cues.face, &centre, &radius);
  }
  if (!(radius > 0)) return {};
  const double half = options.head_crop * radius;
  if (2 * half >= options.crop_at_most * std::min(image.width, image.height)) return {};
  return HeadSquare(centre, radius, options.head_crop, options.head_crop_below);
}

namespace {

// The hair (`hair`, CV_8U) outside `person` (CV_8U, the grown mask) that joins the hair inside
// and whose colour in `image` (`levels` per BGR channel) is more frequent in the hair inside than
// outside the person: the person mask missing hair, not the network taking the background for it.
// (With the network's own hair left out of the background's histogram, a board beside the head
// that the network called hair passed as hair.)
cv::Mat HairColouredOutsidePerson(const cv::Mat& image, const cv::Mat& hair, const cv::Mat& person, int levels) {
  std::vector<double> inside_hair(std::size_t(levels * levels * levels), 0.0), outside(inside_hair.size(), 0.0);
  cv::Mat colour(image.size(), CV_32S);
  double inside_count = 0, outside_count = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b& bgr = image.at<cv::Vec3b>(y, x);
      const int code = ((bgr[0] * levels / 256) * levels + bgr[1] * levels / 256) * levels + bgr[2] * levels / 256;
      colour.at<int>(y, x) = code;
      if (!person.at<std::uint8_t>(y, x)) {
        outside[std::size_t(code)] += 1, outside_count += 1;
      } else if (hair.at<std::uint8_t>(y, x)) {
        inside_hair[std::size_t(code)] += 1, inside_count += 1;
      }
    }
  }
  cv::Mat kept = hair & person;
  if (inside_count == 0) return kept;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      if (!hair.at<std::uint8_t>(y, x) || person.at<std::uint8_t>(y, x)) continue;
      const std::size_t code = std::size_t(colour.at<int>(y, x));
      // Frequencies, so that the two regions' sizes do not weigh.
      if (inside_hair[code] * std::max(outside_count, 1.0) > outside[code] * inside_count) kept.at<std::uint8_t>(y, x) = 255;
    }
  }
  cv::Mat labels;
  const int n = cv::connectedComponents(kept, labels, 8, CV_32S);
  std::vector<std::uint8_t> joins_inside(std::size_t(n), 0);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      if (hair.at<std::uint8_t>(y, x) && person.at<std::uint8_t>(y, x)) joins_inside[std::size_t(labels.at<int>(y, x))] = 1;
    }
  }
  cv::Mat joined = cv::Mat::zeros(image.size(), CV_8U);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const int label = labels.at<int>(y, x);
      if (label > 0 && joins_inside[std::size_t(label)]) joined.at<std::uint8_t>(y, x) = 255;
    }
  }
  return joined;
}

// Zeroes `probability` outside `person` grown by options.person_margin pixels per 640 of its
// width, except, with options.keep_hair_coloured_outside_person, the hair of
// HairColouredOutsidePerson.
void CutToPerson(const cv::Mat& image, const cv::Mat& person, const HairSegmentationOptions& options, cv::Mat& probability) {
  if (person.type() != CV_8U) throw ValueError("hair masks: the person mask must be 8-bit, one channel");
  cv::Mat allowed;
  cv::resize(person, allowed, probability.size(), 0, 0, cv::INTER_NEAREST);
  const int radius = int(std::lround(options.person_margin * probability.cols / 640.0));
  if (radius > 0) cv::dilate(allowed, allowed, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1)));
  if (options.keep_hair_coloured_outside_person) allowed |= HairColouredOutsidePerson(image, probability > 0.5f, allowed, options.hair_colour_levels);
  probability.setTo(0, allowed == 0);
}

}  // namespace

cv::Mat HeadCropPixels(const cv::Mat& image, const cv::Rect2d& crop) {
  if (image.empty()) throw ValueError("head crop: empty image");
  if (crop.empty()) return image.clone();
  cv::Rect inside;
  return PaddedForCrop(image, crop, &inside)(inside).clone();
}

cv::Mat SegmentHair(const cv::Mat& image, const HairCues& cues, const HairSegmentationOptions& options) {
  options.Check();
  if (image.empty() || image.type() != CV_8UC3) throw ValueError("hair masks: expected an 8-bit BGR image");
  if (!options.network.empty()) {
    static thread_local std::string loaded;
    static thread_local cv::dnn::Net net;
    if (loaded != options.network) net = ReadSegmentationNetwork(options.network), loaded = options.network;
    const cv::Rect2d crop = HeadCrop(image.size(), cues, options);
    const auto at_input = [&](int input) {
      return crop.empty() ? NetworkClassProbabilityMirrored(net, image, input, options.hair_class, options.network, options.mirror_average)
                          : NetworkClassProbabilityOnCrop(net, image, crop, input, options.hair_class, options.network, options.mirror_average);
    };
    cv::Mat p = at_input(options.network_input);
    if (!options.extra_inputs.empty()) {
      for (int input : options.extra_inputs) p += at_input(input);
      p /= double(1 + options.extra_inputs.size());
    }
    cv::Mat hair = options.refine_by_cut ? RefineByCut(image, p, options) : p;
    if (!cues.person.empty() && cues.person_is_sure && options.person_margin >= 0) CutToPerson(image, cues.person, options, hair);
    return hair;
  }
  const double scale = std::min(1.0, double(options.work_width) / image.cols);
  cv::Mat work;
  cv::resize(image, work, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::Mat seeds(work.size(), CV_8U, cv::Scalar(cv::GC_PR_BGD));
  if (!HeadSeeds(work, cues, scale, options, seeds)) TextureSeeds(work, options, seeds);
  cv::Mat hair;
  if (cv::countNonZero(seeds == cv::GC_FGD) == 0 && cv::countNonZero(seeds == cv::GC_PR_FGD) == 0) {
    hair = cv::Mat::zeros(work.size(), CV_8U);
  } else if (cv::countNonZero((seeds == cv::GC_BGD) | (seeds == cv::GC_PR_BGD)) == 0) {
    hair = cv::Mat(work.size(), CV_8U, cv::Scalar(255));
  } else {
    ReproducibleGrabCut(work, seeds, options.iterations);
    hair = (seeds == cv::GC_FGD) | (seeds == cv::GC_PR_FGD);
    cv::morphologyEx(hair, hair, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));
  }
  cv::Mat probability;
  hair.convertTo(probability, CV_32F, 1.0 / 255);
  cv::resize(probability, probability, image.size(), 0, 0, cv::INTER_LINEAR);
  if (options.edge_softness > 0) cv::GaussianBlur(probability, probability, cv::Size(), options.edge_softness);
  if (!cues.person.empty() && cues.person_is_sure) probability.setTo(0, cues.person == 0);
  return probability;
}

}  // namespace hair

#include "recon/a_head_shape/face_landmarks.h"

namespace hair {

namespace {
constexpr double kPhotoMinFaceWidth = 0.15;
}  // namespace

cv::Mat SegmentHairInPhoto(const cv::Mat& image, const FaceOptions& faces, const HairSegmentationOptions& options,
                           bool* used_face) {
  const std::vector<std::optional<FaceDetection>> found = DetectFaces({image}, faces);
  HairCues cues;
  // A face much smaller than the photo is someone in the background, not the subject.
  // A single photo's person cut, seeded by the face alone, often leaves the hair out; instead the
  // photo's border away from the head is background.
  if (found[0] && found[0]->box.width >= kPhotoMinFaceWidth * image.cols) {
    cues.face.assign(found[0]->landmarks.begin(), found[0]->landmarks.end());
    cues.person = cv::Mat(image.size(), CV_8U, cv::Scalar(255));
    const int border = std::max(2, image.cols / 25);
    cues.person.rowRange(0, border).setTo(0);
    cues.person.colRange(0, border).setTo(0);
    cues.person.colRange(image.cols - border, image.cols).setTo(0);
    cues.person_is_sure = false;
  }
  if (used_face) *used_face = !cues.face.empty();
  return SegmentHair(image, cues, options);
}

}  // namespace hair
