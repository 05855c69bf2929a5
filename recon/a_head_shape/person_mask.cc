#include "recon/a_head_shape/person_mask.h"

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "base/errors.h"
#include "recon/a_head_shape/segmentation_network.h"

namespace hair {

void PersonMaskOptions::Check() const {
  if (work_width < 64 || work_width > 4096) throw ValueError("masks: the work width must be in [64, 4096] pixels");
  if (iterations < 1 || iterations > 20) throw ValueError("masks: GrabCut iterations must be in [1, 20]");
  if (!(propagation_band > 0 && propagation_band < 0.5)) throw ValueError("masks: the propagation band must be in (0, 0.5)");
  if (hair_input < 16 || hair_input > 4096) throw ValueError("masks: the hair network's input must be in [16, 4096] pixels");
  if (!(sure_hair > 0.5 && sure_hair < 1)) throw ValueError("masks: the sure hair probability must be in (0.5, 1)");
}

double MaskIoU(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size());
  const int inter = cv::countNonZero((a > 0) & (b > 0)), uni = cv::countNonZero((a > 0) | (b > 0));
  return uni == 0 ? 1.0 : double(inter) / uni;
}

namespace {

// The largest connected region, holes filled: a person is one piece.
cv::Mat LargestRegionFilled(const cv::Mat& mask) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int l = 1; l < n; ++l) {
    if (stats.at<int>(l, cv::CC_STAT_AREA) > best_area) best = l, best_area = stats.at<int>(l, cv::CC_STAT_AREA);
  }
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8U);
  if (best == 0) return out;
  out.setTo(255, labels == best);
  // Holes: background regions that do not touch the border.
  cv::Mat inverse = out == 0, hole_labels, hole_stats, hole_centroids;
  const int holes = cv::connectedComponentsWithStats(inverse, hole_labels, hole_stats, hole_centroids, 4, CV_32S);
  for (int l = 1; l < holes; ++l) {
    const int x = hole_stats.at<int>(l, cv::CC_STAT_LEFT), y = hole_stats.at<int>(l, cv::CC_STAT_TOP);
    const int w = hole_stats.at<int>(l, cv::CC_STAT_WIDTH), h = hole_stats.at<int>(l, cv::CC_STAT_HEIGHT);
    if (x > 0 && y > 0 && x + w < mask.cols && y + h < mask.rows) out.setTo(255, hole_labels == l);
  }
  return out;
}

void FillRect(cv::Mat& m, cv::Rect r, unsigned char value) {
  r &= cv::Rect(0, 0, m.cols, m.rows);
  if (r.area() > 0) m(r).setTo(value);
}

// GrabCut seeds from a face box (work scale).
cv::Mat SeedsFromFace(cv::Size size, const cv::Rect& face) {
  cv::Mat seeds(size, CV_8U, cv::Scalar(cv::GC_BGD));
  const int cx = face.x + face.width / 2, w = face.width, h = face.height;
  // Unknown, leaning background: a wide region around the head, to the bottom (neck, shoulders, long hair).
  FillRect(seeds, cv::Rect(cx - int(2.4 * w), face.y - int(1.6 * h), int(4.8 * w), size.height), cv::GC_PR_BGD);
  // Unknown, leaning person: the head with its hair and what hangs below it.
  FillRect(seeds, cv::Rect(cx - int(1.15 * w), face.y - int(0.85 * h), int(2.3 * w), size.height), cv::GC_PR_FGD);
  // Background: the frame's top edge, and its side edges down to the chin (below it, shoulders
  // may reach the sides). A head filling the frame leaves no other sure background.
  const int strip = std::max(2, size.width / 40), chin = face.y + h;
  FillRect(seeds, cv::Rect(0, 0, size.width, strip), cv::GC_BGD);
  FillRect(seeds, cv::Rect(0, 0, strip, chin), cv::GC_BGD);
  FillRect(seeds, cv::Rect(size.width - strip, 0, strip, chin), cv::GC_BGD);
  // Person: the inner face (eyes to mouth).
  FillRect(seeds, cv::Rect(face.x + int(0.2 * w), face.y + int(0.25 * h), int(0.6 * w), int(0.6 * h)), cv::GC_FGD);
  return seeds;
}

// GrabCut seeds from a neighbouring frame's mask (work scale).
cv::Mat SeedsFromMask(const cv::Mat& previous, int band) {
  cv::Mat seeds(previous.size(), CV_8U, cv::Scalar(cv::GC_BGD));
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * band + 1, 2 * band + 1));
  cv::Mat grown, shrunk;
  cv::dilate(previous, grown, kernel);
  cv::erode(previous, shrunk, kernel);
  cv::Mat wide;
  cv::dilate(grown, wide, kernel);
  // Unknown, leaning person, out to the band around the previous mask (so that a mask can grow
  // back where the last cut lost some hair); leaning background beyond.
  seeds.setTo(cv::GC_PR_BGD, wide);
  seeds.setTo(cv::GC_PR_FGD, grown);
  seeds.setTo(cv::GC_FGD, shrunk);
  return seeds;
}

cv::Mat Cut(const cv::Mat& image, cv::Mat seeds, int iterations) {
  // GrabCut needs both kinds present in the seeds.
  if (cv::countNonZero((seeds == cv::GC_BGD) | (seeds == cv::GC_PR_BGD)) == 0 || cv::countNonZero((seeds == cv::GC_FGD) | (seeds == cv::GC_PR_FGD)) == 0) {
    return cv::Mat::zeros(image.size(), CV_8U);
  }
  ReproducibleGrabCut(image, seeds, iterations);
  cv::Mat mask = (seeds == cv::GC_FGD) | (seeds == cv::GC_PR_FGD);
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3)));
  return LargestRegionFilled(mask);
}

std::vector<cv::Mat> NetworkMasks(const std::vector<cv::Mat>& images, const PersonMaskOptions& options) {
  cv::dnn::Net net = ReadSegmentationNetwork(options.network);
  std::vector<cv::Mat> masks;
  for (const cv::Mat& image : images) {
    masks.push_back(LargestRegionFilled(NetworkClassProbability(net, image, options.network_input, options.person_class, options.network) > 0.5f));
  }
  return masks;
}

}  // namespace

cv::Mat SureHairSeeds(const cv::Mat& image, const FaceDetection& face, const cv::Size& work_size, const PersonMaskOptions& options) {
  options.Check();
  if (options.hair_network.empty()) return {};
  cv::Point2d centre;
  double radius = 0;
  if (!CraniumFromFace(std::vector<cv::Point2f>(face.landmarks.begin(), face.landmarks.end()), &centre, &radius) || !(radius > 0)) return {};
  constexpr double kHalfSide = 3.0, kBelow = 1.0;  // Head radii, as HairSegmentationOptions' head_crop and head_crop_below.
  const cv::Rect2d crop = HeadSquare(centre, radius, kHalfSide, kBelow);
  cv::dnn::Net net = ReadSegmentationNetwork(options.hair_network);
  const cv::Mat p = NetworkClassProbabilityOnCrop(net, image, crop, options.hair_input, options.hair_class, options.hair_network, true);
  cv::Mat small, sure;
  cv::resize(p, small, work_size, 0, 0, cv::INTER_AREA);
  sure = small > options.sure_hair;
  const int shrink = std::max(1, int(std::lround(crop.width * work_size.width / image.cols / options.hair_input)));
  cv::erode(sure, sure, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * shrink + 1, 2 * shrink + 1)));
  return sure;
}

std::vector<cv::Mat> ComputePersonMasks(const std::vector<cv::Mat>& images, const std::vector<std::optional<FaceDetection>>& faces,
                                        const PersonMaskOptions& options, const ProgressCallback& progress) {
  options.Check();
  if (faces.size() != images.size()) throw ValueError("masks: one face entry per image is needed");
  if (!options.network.empty()) return NetworkMasks(images, options);
  const bool no_face = std::none_of(faces.begin(), faces.end(), [](const auto& f) { return f.has_value(); });
  if (no_face && !options.seed_without_face) {
    throw ValueError("masks: no face was found in any frame, so nothing seeds the person masks (film the face, with the head filling a good part of the frame)");
  }
  const std::size_t n = images.size();
  if (n == 0) return {};
  std::vector<cv::Mat> small(n), work(n);
  double scale = 1;
  for (std::size_t i = 0; i < n; ++i) {
    scale = std::min(1.0, double(options.work_width) / images[i].cols);
    cv::resize(images[i], small[i], cv::Size(), scale, scale, cv::INTER_AREA);
  }
  // The surest face seeds its frame's cut; every other frame is cut from its neighbour's mask,
  // outwards in time from there, with its own face (when found) as sure person. Measured on the
  // benchmark scenes, a neighbour's mask is a better prior than a box around a face: hair that
  // reaches the shoulders leaves the box.
  std::size_t seed = no_face ? n / 2 : 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (faces[i] && (!faces[seed] || faces[i]->score > faces[seed]->score)) seed = i;
  }
  auto face_at_work_scale = [&](std::size_t i) {
    const cv::Rect& b = faces[i]->box;
    return cv::Rect(int(b.x * scale), int(b.y * scale), std::max(4, int(b.width * scale)), std::max(4, int(b.height * scale)));
  };
  // Without a face, the middle frame's centre stands in for one: a video of a head keeps it there.
  const cv::Size seed_size = small[seed].size();
  const int side = std::max(4, seed_size.height / 4);
  const cv::Rect seed_box = no_face ? cv::Rect(seed_size.width / 2 - side / 2, seed_size.height / 2 - side / 2, side, side) : face_at_work_scale(seed);
  cv::Mat seed_seeds = SeedsFromFace(seed_size, seed_box);
  if (!no_face && !options.hair_network.empty()) {
    const cv::Mat sure = SureHairSeeds(images[seed], *faces[seed], seed_size, options);
    if (!sure.empty()) seed_seeds.setTo(cv::GC_FGD, sure);
  }
  work[seed] = Cut(small[seed], seed_seeds, options.iterations);
  std::size_t done = 1;
  if (progress) progress(done, n);
  const int band = std::max(2, int(std::lround(options.propagation_band * small[0].cols)));
  // A cut that loses or gains more than a third of its neighbour's area has failed (a head
  // does not change size between frames): the neighbour's mask stands in for it, so that one bad
  // cut does not drift down the rest of the video.
  auto propagate = [&](std::size_t i, std::size_t from) {
    cv::Mat seeds = SeedsFromMask(work[from], band);
    if (faces[i]) {
      const cv::Rect face = face_at_work_scale(i);
      FillRect(seeds, cv::Rect(face.x + int(0.2 * face.width), face.y + int(0.25 * face.height), int(0.6 * face.width), int(0.6 * face.height)), cv::GC_FGD);
    }
    cv::Mat cut = Cut(small[i], seeds, options.iterations);
    const double area = cv::countNonZero(cut), previous = cv::countNonZero(work[from]);
    work[i] = area < 0.75 * previous || area > 1.33 * previous ? work[from].clone() : cut;
    if (progress) progress(++done, n);
  };
  for (std::size_t i = seed + 1; i < n; ++i) propagate(i, i - 1);
  for (std::size_t i = seed; i-- > 0;) propagate(i, i + 1);
  std::vector<cv::Mat> masks(n);
  for (std::size_t i = 0; i < n; ++i) {
    cv::Mat up;
    cv::resize(work[i], up, images[i].size(), 0, 0, cv::INTER_LINEAR);
    masks[i] = up > 127;
  }
  return masks;
}

}  // namespace hair
