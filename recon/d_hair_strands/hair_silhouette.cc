#include "recon/d_hair_strands/hair_silhouette.h"

#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <string>

#include "base/errors.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/a_head_shape/person_mask.h"

namespace hair {

cv::Mat DrawStrandLines(const HairModel& model, const CameraRig& rig, std::size_t c, const cv::Mat& head_depth) {
  const CameraIntrinsics& in = rig.IntrinsicsOf(rig.frames.at(c));
  if (!head_depth.empty() && (head_depth.type() != CV_32F || head_depth.rows != in.height || head_depth.cols != in.width))
    throw ValueError("strand lines: the head's depth must be CV_32F of the frame's size (" + std::to_string(in.width) + " x " + std::to_string(in.height) + ")");
  cv::Mat mask = cv::Mat::zeros(in.height, in.width, CV_8U);
  const cv::Rect frame(0, 0, in.width, in.height);
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    std::array<double, 3> previous{};
    bool have_previous = false;
    for (std::uint32_t v = model.strand_offsets[s]; v < model.strand_offsets[s + 1]; ++v) {
      const auto p = rig.Project(c, {model.points[3 * v], model.points[3 * v + 1], model.points[3 * v + 2]});
      if (p[2] <= 0) continue;  // Behind the camera: the line joins the vertices either side.
      if (have_previous) {
        cv::Point a(int(std::lround(previous[0])), int(std::lround(previous[1]))), b(int(std::lround(p[0])), int(std::lround(p[1])));
        if (cv::clipLine(frame, a, b)) {
          cv::LineIterator it(mask, a, b, 8);
          const int count = it.count;
          for (int i = 0; i < count; ++i, ++it) {
            const cv::Point q = it.pos();
            if (!head_depth.empty()) {
              const double z = previous[2] + (count > 1 ? double(i) / double(count - 1) : 0.0) * (p[2] - previous[2]);
              const float head = head_depth.at<float>(q);
              if (head > 0 && z >= head) continue;
            }
            mask.at<std::uint8_t>(q) = 255;
          }
        }
      }
      previous = p, have_previous = true;
    }
  }
  return mask;
}

std::vector<cv::Mat> HeadDepths(const CameraRig& rig, const TriangleMesh& head) {
  std::vector<cv::Mat> depths;
  for (std::size_t c = 0; c < rig.frames.size(); ++c) depths.push_back(RenderMeshDepth(rig, c, head));
  return depths;
}

double HairMaskAgreement(const HairModel& model, const CameraRig& rig, const std::vector<cv::Mat>& masks, const std::vector<cv::Mat>& head_depths,
                         const std::vector<std::size_t>& cameras) {
  if (masks.size() != rig.frames.size() || (!head_depths.empty() && head_depths.size() != rig.frames.size()))
    throw ValueError("hair mask agreement: one mask (and one head depth, if any) per camera is needed");
  double sum = 0;
  for (std::size_t c : cameras) {
    const cv::Mat& m = masks.at(c);
    const cv::Mat hair = m.depth() == CV_32F ? cv::Mat(m > 0.5f) : cv::Mat(m > 127);
    sum += MaskIoU(DrawStrandLines(model, rig, c, head_depths.empty() ? cv::Mat() : head_depths[c]), hair);
  }
  return cameras.empty() ? 0 : sum / double(cameras.size());
}

}  // namespace hair
