// A user-supplied segmentation network (ONNX or Caffe) run through OpenCV's dnn module, for the
// person and hair masks; and the graph cut that stands in for it.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include <string>
#include <vector>

namespace hair {

/// Throws IoError naming `path` when OpenCV cannot read it.
cv::dnn::Net ReadSegmentationNetwork(const std::string& path);

/// The probability of class `channel` per pixel (softmax over the output's channels; a
/// one-channel output is taken as it is, clamped to [0, 1]), CV_32F at the image's size. The image
/// is scaled to input x input, RGB in [0, 1]. Throws FormatError when the output is not
/// 1 x classes x height x width.
cv::Mat NetworkClassProbability(cv::dnn::Net& net, const cv::Mat& image, int input, int channel, const std::string& name);

/// The project's trained hair network (b_strands_2d/hair_network/hair_unet.onnx in the source
/// tree, or $HAIR_NETWORK when set): stage B's hair masks, and the person cut's sure hair.
std::string DefaultHairNetwork();

/// A network file's content hash ("" when there is no such file), for the stage keys: a rerun
/// after the model changed (the same path, new weights) runs it again.
std::string NetworkChecksum(const std::string& path);

/// NetworkClassProbability, with `mirror_average` averaged with the mirror image's (the project's
/// network was trained on mirrored photos as well).
cv::Mat NetworkClassProbabilityMirrored(cv::dnn::Net& net, const cv::Mat& image, int input, int channel, const std::string& name,
                                        bool mirror_average);

/// The image padded so that the square `crop` (pixels, may extend past the image) lies inside it;
/// `inside` is the square in the padded image. Reflection where the pad is smaller than the
/// image, the border repeated past that.
cv::Mat PaddedForCrop(const cv::Mat& image, const cv::Rect2d& crop, cv::Rect* inside);

/// NetworkClassProbabilityMirrored on the square `crop` of `image` (padded by PaddedForCrop,
/// resized to input x input), the probability put back in place at the image's size.
cv::Mat NetworkClassProbabilityOnCrop(cv::dnn::Net& net, const cv::Mat& image, const cv::Rect2d& crop, int input, int channel,
                                      const std::string& name, bool mirror_average);

/// The cranium's centre and radius in an image from a face's 68 landmarks (dlib numbering): the
/// brows' mean, and the generic head's cranium radius over its jaw width (0.095 m / 0.14 m)
/// times the jaw's (landmarks 0 and 16). false without 68 landmarks.
bool CraniumFromFace(const std::vector<cv::Point2f>& landmarks, cv::Point2d* centre, double* radius);

/// The square a hair network sees around a head of `radius` at `centre` (pixels): `half_side`
/// radii each side, its centre `below` radii below the head's (the hair falls down).
cv::Rect2d HeadSquare(cv::Point2d centre, double radius, double half_side, double below);

/// cv::grabCut with a mask of seeds (GC_BGD, GC_FGD, GC_PR_BGD, GC_PR_FGD; updated in place),
/// reproducibly: GrabCut's k-means initialisation draws from cv::theRNG(), one generator per
/// thread whose state carries over from call to call, so the same seeds gave different cuts on
/// different threads. The generator is reset first: the cut depends on its inputs only.
void ReproducibleGrabCut(const cv::Mat& image, cv::Mat& seeds, int iterations);

}  // namespace hair
