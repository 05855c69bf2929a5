// A user-supplied segmentation network (ONNX or Caffe) run through OpenCV's dnn module, for the
// person and hair masks.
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

}  // namespace hair
