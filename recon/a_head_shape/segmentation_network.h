// A user-supplied segmentation network (ONNX or Caffe) run through OpenCV's dnn module, for the
// person and hair masks; and the graph cut that stands in for it.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include <string>

namespace hair {

/// Throws IoError naming `path` when OpenCV cannot read it.
cv::dnn::Net ReadSegmentationNetwork(const std::string& path);

/// The probability of class `channel` per pixel (softmax over the output's channels; a
/// one-channel output is taken as it is, clamped to [0, 1]), CV_32F at the image's size. The image
/// is scaled to input x input, RGB in [0, 1]. Throws FormatError when the output is not
/// 1 x classes x height x width.
cv::Mat NetworkClassProbability(cv::dnn::Net& net, const cv::Mat& image, int input, int channel, const std::string& name);

/// cv::grabCut with a mask of seeds (GC_BGD, GC_FGD, GC_PR_BGD, GC_PR_FGD; updated in place),
/// reproducibly: GrabCut's k-means initialisation draws from cv::theRNG(), one generator per
/// thread whose state carries over from call to call, so the same seeds gave different cuts on
/// different threads. The generator is reset first: the cut depends on its inputs only.
void ReproducibleGrabCut(const cv::Mat& image, cv::Mat& seeds, int iterations);

}  // namespace hair
