#include "recon/d_hair_strands/hair_hull.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>

namespace hair {

TriangleMesh HairHull(const TriangleMesh& hull, const CameraRig& rig, const std::vector<cv::Mat>& hair, const std::vector<int>& used,
                      const std::vector<cv::Mat>& depths, double tolerance) {
  const std::size_t n = hull.num_vertices();
  std::vector<int> is_hair(n, 0);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t v) {
    double sum = 0;
    int seen = 0;
    for (std::size_t c = 0; c < rig.frames.size(); ++c) {
      if (!used[c]) continue;
      const auto p = rig.Project(c, {hull.vertices[3 * v], hull.vertices[3 * v + 1], hull.vertices[3 * v + 2]});
      const int x = int(std::lround(p[0])), y = int(std::lround(p[1]));
      const cv::Mat& depth = depths[c];
      if (p[2] <= 0 || x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) continue;
      const float d = depth.at<float>(y, x);
      if (d <= 0 || p[2] > d + tolerance) continue;
      sum += hair[c].at<float>(y, x);
      ++seen;
    }
    is_hair[v] = seen > 0 && sum / seen > 0.5;
  });
  TriangleMesh out;
  std::vector<std::int64_t> remap(n, -1);
  for (std::size_t f = 0; f < hull.num_faces(); ++f) {
    const std::uint32_t* t = &hull.faces[3 * f];
    if (!is_hair[t[0]] || !is_hair[t[1]] || !is_hair[t[2]]) continue;
    for (int k = 0; k < 3; ++k) {
      if (remap[t[k]] < 0) {
        remap[t[k]] = std::int64_t(out.num_vertices());
        out.vertices.insert(out.vertices.end(), {hull.vertices[3 * t[k]], hull.vertices[3 * t[k] + 1], hull.vertices[3 * t[k] + 2]});
      }
      out.faces.push_back(std::uint32_t(remap[t[k]]));
    }
  }
  return out;
}

bool HairHullCutBelow(const TriangleMesh& hair_hull, const CameraRig& rig, const std::vector<int>& used) {
  std::size_t at_bottom = 0, frames_used = 0;
  for (std::size_t c = 0; c < rig.frames.size(); ++c) {
    if (!used[c]) continue;
    ++frames_used;
    const CameraIntrinsics& in = rig.IntrinsicsOf(rig.frames[c]);
    for (std::size_t v = 0; v < hair_hull.num_vertices(); v += 7) {
      const auto p = rig.Project(c, {hair_hull.vertices[3 * v], hair_hull.vertices[3 * v + 1], hair_hull.vertices[3 * v + 2]});
      if (p[2] > 0 && p[1] > 0.97 * in.height) {
        ++at_bottom;
        break;
      }
    }
  }
  return 2 * at_bottom > frames_used;
}

}  // namespace hair
