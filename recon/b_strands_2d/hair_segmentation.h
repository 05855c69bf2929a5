// Hair segmentation (the paper, section B and appendix A: a network trained on labelled photos).
// By default the project's own network (hair_network/: a U-Net trained on 1,415 photos of
// Figaro-1k and CelebAMask-HQ by scripts/train-hair-network.py; MODEL_CARD.md there) through
// OpenCV's dnn module. In a video frame it sees a square crop around the head (the head's
// projected position from the cameras, or the face's landmarks), framed as its training photos
// are; a photo whose head fills it is seen whole. A user's own network (ONNX or Caffe) can
// replace it.
//
// The alternative without a network: a graph cut (GrabCut's colour models) per image, seeded
// from what the reconstruction already knows. The face (landmarks) is skin; outside the person
// mask is background; the top of the head, above the hairline a face implies, is hair; the rest
// of the head is left to the cut. A frame without a face (back views) takes the head's projected
// position from the cameras instead. A photo with neither face nor person mask is seeded by
// texture: hair is where oriented filters respond coherently (the orientation confidence).
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "recon/a_head_shape/segmentation_network.h"  // DefaultHairNetwork
#include "recon/b_strands_2d/orientation_map.h"

namespace hair {

struct CameraRig;

struct HairSegmentationOptions {
  /// The cut runs at this width, pixels (the probability is scaled back up).
  int work_width = 320;
  int iterations = 3;
  /// Hair seeds lie this far above the brows, in face heights (brows to chin): above the usual
  /// hairline.
  double hairline_above_brows = 0.5;
  /// The face polygon (jaw and brows), shrunk towards its centre by this fraction, is skin.
  double face_shrink = 0.12;
  /// Pixels within this many robust deviations (per Lab channel) of the cheeks' colour are skin.
  double skin_distance = 2.5;
  /// Softening of the cut's edge for the probability, pixels at full size.
  double edge_softness = 1.5;
  /// ONNX or Caffe hair (or face-parsing) network; empty: the graph cut. The channel `hair_class`
  /// of its output (softmax over channels), or its only channel, is the hair probability.
  std::string network = DefaultHairNetwork();
  int hair_class = 13;   // CelebAMask-HQ's face-parsing classes put hair at 13 (BiSeNet's order).
  /// The network's input, pixels (square; the image or crop is stretched to it). The project's
  /// network was trained at 128.
  int network_input = 128;
  /// The crop around the head: its half side, in head radii (the cranium's projected radius),
  /// and how far its centre lies below the head's centre (the hair falls down), head radii.
  /// 0: the whole image.
  double head_crop = 3.0;
  double head_crop_below = 1.0;
  /// A crop is used only when it is smaller than this fraction of the image's shorter side; a
  /// head that fills the image is seen whole, as the training photos were.
  double crop_at_most = 0.8;
  /// The network also sees the image mirrored and the two probabilities are averaged (its
  /// training mirrored photos as well).
  bool mirror_average = true;
  /// The network also sees the image (or crop) at these input sizes, and the probabilities of
  /// every size are averaged (test-time scales); empty: `network_input` alone.
  std::vector<int> extra_inputs;
  /// GrabCut, seeded by the network's probability (sure where it is sure, probable elsewhere),
  /// redraws the edge at work_width: on the validation photos 0.872 -> 0.892 (Figaro-1k) and
  /// 0.824 -> 0.821 (CelebAMask-HQ), on the renderer's benchmark frames 0.707 -> 0.761, for
  /// about 0.1 s a 640 x 480 frame.
  bool refine_by_cut = true;
  /// Hair is part of the person: where the person mask is sure (a video's frames), the network's
  /// probability is cut to the mask grown by this many pixels per 640 of the frame's width (the
  /// cut's edge may lie a little inside the hair's). The network alone takes hair-coloured things
  /// in its crop for hair; on the 12 benchmark scenes' frames the run's masks went 0.779 -> 0.794
  /// (benchmarks/RESULTS.md, "The network's masks cut to the person"). Negative: not cut.
  double person_margin = 3;
  /// Where the person mask misses hair (a hat's brim stops the person cut short of the hair
  /// below it), the network's hair outside the grown mask is kept when it connects to the hair
  /// inside and its colour is more frequent in that hair than outside the person (histograms of
  /// `hair_colour_levels` levels per BGR channel). On the hat scenes' earlier person masks, the
  /// hair masks halved by the cut came back (wear-1 0.462 -> 0.753, wear-3 0.439 -> 0.906), and
  /// the benchmark scenes' stayed as cut or better (benchmarks/RESULTS.md, "Hair the person mask
  /// misses"). false: a plain cut.
  bool keep_hair_coloured_outside_person = true;
  int hair_colour_levels = 16;
  OrientationOptions orientation;  // For the texture seeds.

  void Check() const;
};

/// A skin colour: per Lab channel (OpenCV's 8-bit scaling) a median and a robust spread.
struct SkinColour {
  std::array<float, 3> median{}, spread{};
};

/// The skin colour of a face's cheeks and nose (68 landmarks times `scale` in `image`'s pixels).
std::optional<SkinColour> FaceSkinColour(const std::vector<cv::Point2f>& face, double scale, const cv::Mat& image);

/// What is known about one image.
struct HairCues {
  cv::Mat person;                          // CV_8U, 255 person; empty: unknown.
  std::vector<cv::Point2f> face;           // 68 landmarks, dlib numbering (empty: no face seen).
  std::optional<cv::Point2f> head_centre;  // The head's centre projected, pixels.
  double head_radius = 0;                  // The head's radius projected, pixels.
  bool back_view = false;                  // The camera sees the back of the head.
  bool person_is_sure = true;              // Outside `person` is surely not hair.
  std::optional<SkinColour> skin;          // The person's skin, for frames without a face.
};

/// The generic head's cranium (its centre and its radius above the ears, in the head frame)
/// projected by camera `camera` of `rig` into `cues` (head_centre, head_radius); left unset when
/// it lies behind the camera. Stage B, the benchmarks and the tests place the head this way.
void ProjectCranium(const CameraRig& rig, std::size_t camera, HairCues& cues);

/// The square the network sees around the head (pixels, may extend past the image), or an empty
/// rectangle when the image is seen whole: no head known, head_crop 0, or a head that fills it.
cv::Rect2d HeadCrop(const cv::Size& image, const HairCues& cues, const HairSegmentationOptions& options);

/// The pixels of `crop` (HeadCrop's square) as the network sees them before resizing: the image
/// reflected past its border where the square leaves it. An empty crop gives the whole image.
/// Any type of image (a frame, its mask); the training crops of rendered frames are cut this way.
cv::Mat HeadCropPixels(const cv::Mat& image, const cv::Rect2d& crop);

/// A hair probability per pixel, CV_32F in [0, 1], of the image's size. Throws IoError when the
/// network cannot be read.
cv::Mat SegmentHair(const cv::Mat& image, const HairCues& cues, const HairSegmentationOptions& options);

/// The crown of the head covered by what is neither hair nor skin: a hat, a hood, a scarf (issue
/// 21). The hair network leaves hats out of the hair, as its training photos' masks do, so the
/// masks alone would tell part D that the person has no hair on top. In one frame the crown is the
/// part of a disc of `crown_radius` head radii around the cranium's projected centre
/// (HairCues::head_centre, head_radius) that lies more than `crown_bottom` head radii above the
/// centre: above the brows and the ears, up to the hair's or the hat's top. Of its person pixels,
/// the covered ones are those the hair probability leaves out (at most 0.5) and whose colour lies
/// beyond `skin_distance` robust deviations of the skin's. The covered pixels returned reach
/// further, to `cover_radius` head radii (the top of a hat stands well above the skull's).
struct CrownCoverOptions {
  /// false (`--no-hat-check`): not looked for; the masks are used as they are.
  bool enabled = true;
  double crown_radius = 1.3, crown_bottom = 0.4, cover_radius = 2.0;
  double skin_distance = 4.0;
  /// A frame's crown is covered where at least this fraction of its person pixels is; the video
  /// wears something on the head where at least `frames_fraction` of the frames that show the
  /// crown are covered.
  double covered_fraction = 0.5;
  double frames_fraction = 0.5;

  void Check() const;
};

struct CrownCover {
  /// Of the crown's person pixels, the covered fraction; NaN where the head's place or the skin's
  /// colour is unknown, or the crown shows too little of the person (a tenth of its disc).
  double fraction = std::numeric_limits<double>::quiet_NaN();
  cv::Mat covered;  // CV_8U, 255 on the covered pixels, of the image's size (empty with NaN).
};

CrownCover CoveredCrown(const cv::Mat& image, const cv::Mat& hair_probability, const HairCues& cues, const CrownCoverOptions& options = {});

/// Intersection over union and pixel accuracy of a probability thresholded at 0.5 against a
/// truth mask (non-zero is hair).
struct MaskScore {
  double iou = 0, accuracy = 0;
};
MaskScore ScoreHairMask(const cv::Mat& probability, const cv::Mat& truth);

}  // namespace hair

namespace hair {

struct FaceOptions;

/// One photo on its own: dlib's face and landmarks, then the hair cut with the photo's border away
/// from the head as background; texture seeds when no face is found. `used_face` says which.
cv::Mat SegmentHairInPhoto(const cv::Mat& image, const FaceOptions& faces, const HairSegmentationOptions& options,
                           bool* used_face = nullptr);

}  // namespace hair
