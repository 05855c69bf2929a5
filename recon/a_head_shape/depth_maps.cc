#include "recon/a_head_shape/depth_maps.h"

#include <embree3/rtcore.h>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "base/errors.h"
#include "formats/camera_geometry.h"

namespace hair {
namespace {

// The hull mesh in Embree, for first hits along pixel rays.
class MeshCaster {
 public:
  explicit MeshCaster(const TriangleMesh& mesh) : vertices_(mesh.vertices), faces_(mesh.faces.begin(), mesh.faces.end()) {
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw IoError("depth: Embree could not create a device");
    scene_ = rtcNewScene(device_);
    if (!faces_.empty()) {
      RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
      rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices_.data(), 0, 3 * sizeof(float), vertices_.size() / 3);
      rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, faces_.data(), 0, 3 * sizeof(unsigned), faces_.size() / 3);
      rtcCommitGeometry(geometry);
      rtcAttachGeometry(scene_, geometry);
      rtcReleaseGeometry(geometry);
    }
    rtcCommitScene(scene_);
  }
  ~MeshCaster() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  MeshCaster(const MeshCaster&) = delete;
  MeshCaster& operator=(const MeshCaster&) = delete;

  // Distance along the unit ray to the first hit, or infinity.
  float Cast(const std::array<double, 6>& ray) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit hit{};
    hit.ray.org_x = float(ray[0]), hit.ray.org_y = float(ray[1]), hit.ray.org_z = float(ray[2]);
    hit.ray.dir_x = float(ray[3]), hit.ray.dir_y = float(ray[4]), hit.ray.dir_z = float(ray[5]);
    hit.ray.tnear = 0, hit.ray.tfar = std::numeric_limits<float>::infinity(), hit.ray.mask = 0xffffffffu;
    hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &context, &hit);
    return hit.hit.geomID == RTC_INVALID_GEOMETRY_ID ? std::numeric_limits<float>::infinity() : hit.ray.tfar;
  }

 private:
  std::vector<float> vertices_;
  std::vector<unsigned> faces_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

cv::Mat CastDepth(const MeshCaster& caster, const CameraRig& rig, std::size_t f) {
  const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[f]);
  const auto& m = rig.frames[f].world_to_camera;
  cv::Mat depth(k.height, k.width, CV_32F, cv::Scalar(0));
  tbb::parallel_for(0, k.height, [&](int v) {
    for (int u = 0; u < k.width; ++u) {
      const auto ray = PixelRay(k, m, u, v);
      const float t = caster.Cast(ray);
      if (std::isfinite(t)) {
        // Camera z of the hit: the ray's direction along the optical axis (row 2 of the rotation).
        const double along = m[8] * ray[3] + m[9] * ray[4] + m[10] * ray[5];
        depth.at<float>(v, u) = float(t * along);
      }
    }
  });
  return depth;
}

float Bilinear(const cv::Mat& grey, double x, double y) {
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const float* r0 = grey.ptr<float>(y0);
  const float* r1 = grey.ptr<float>(y0 + 1);
  return float((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]));
}

}  // namespace

void DepthOptions::Check() const {
  if (!(band >= 0 && band < 0.5)) throw ValueError("depth: the band must be in [0, 0.5) metres");
  if (steps < 1 || steps > 256) throw ValueError("depth: steps must be in [1, 256]");
  if (patch_radius < 1 || patch_radius > 10) throw ValueError("depth: the patch radius must be in [1, 10]");
  if (neighbours < 1 || neighbours > 10) throw ValueError("depth: neighbours must be in [1, 10]");
  if (!(min_correlation >= -1 && min_correlation <= 1)) throw ValueError("depth: min_correlation must be in [-1, 1]");
  if (stride < 1 || stride > 8) throw ValueError("depth: the stride must be in [1, 8]");
}

cv::Mat RenderMeshDepth(const CameraRig& rig, std::size_t frame, const TriangleMesh& mesh) {
  const MeshCaster caster(mesh);
  return CastDepth(caster, rig, frame);
}

std::vector<cv::Mat> RenderMeshDepths(const CameraRig& rig, const TriangleMesh& mesh) {
  const MeshCaster caster(mesh);
  std::vector<cv::Mat> depths;
  for (std::size_t f = 0; f < rig.frames.size(); ++f) depths.push_back(CastDepth(caster, rig, f));
  return depths;
}

std::vector<cv::Mat> ComputeDepthMaps(const CameraRig& rig, const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks, const TriangleMesh& hull,
                                      const DepthOptions& options, const ProgressCallback& progress) {
  options.Check();
  const std::size_t n = rig.frames.size();
  if (images.size() != n || masks.size() != n) throw ValueError("depth: one image and one mask per camera are needed");
  const MeshCaster caster(hull);
  std::vector<cv::Mat> grey(n);
  for (std::size_t f = 0; f < n; ++f) {
    cv::Mat g;
    cv::cvtColor(images[f], g, cv::COLOR_BGR2GRAY);
    g.convertTo(grey[f], CV_32F);
  }
  std::vector<cv::Mat> depths(n);
  const int r = options.patch_radius, side = 2 * r + 1, patch = side * side;
  for (std::size_t f = 0; f < n; ++f) {
    cv::Mat hull_depth = CastDepth(caster, rig, f);
    hull_depth.setTo(0, masks[f] == 0);
    cv::Mat depth = hull_depth.clone();
    const CameraIntrinsics& ki = rig.IntrinsicsOf(rig.frames[f]);
    const int stride = options.stride;
    // Offset behind the hull found at the searched pixels (NaN: none trusted).
    cv::Mat offset((ki.height + stride - 1) / stride, (ki.width + stride - 1) / stride, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    const auto& mi = rig.frames[f].world_to_camera;
    // Relative poses to the neighbours: x_j = R x_i + t.
    struct Neighbour {
      std::size_t frame;
      double rotation[9], translation[3];
      CameraIntrinsics k;
    };
    std::vector<Neighbour> near;
    for (int d = -options.neighbours; d <= options.neighbours; ++d) {
      const long j = long(f) + d;
      if (d == 0 || j < 0 || j >= long(n)) continue;
      Neighbour nb;
      nb.frame = std::size_t(j);
      nb.k = rig.IntrinsicsOf(rig.frames[nb.frame]);
      const auto& mj = rig.frames[nb.frame].world_to_camera;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
          double s = 0;
          for (int c = 0; c < 3; ++c) s += mj[std::size_t(4 * a + c)] * mi[std::size_t(4 * b + c)];  // R_j R_i^T.
          nb.rotation[3 * a + b] = s;
        }
      }
      for (int a = 0; a < 3; ++a) {
        nb.translation[a] = mj[std::size_t(4 * a + 3)];
        for (int b = 0; b < 3; ++b) nb.translation[a] -= nb.rotation[3 * a + b] * mi[std::size_t(4 * b + 3)];
      }
      near.push_back(nb);
    }
    if (!near.empty() && options.band > 0) {
      tbb::parallel_for(0, offset.rows, [&](int row) {
        const int v = row * stride;
        if (v < r || v >= ki.height - r) return;
        std::vector<float> reference(static_cast<std::size_t>(patch)), other(static_cast<std::size_t>(patch));
        for (int u = (r + stride - 1) / stride * stride; u < ki.width - r; u += stride) {
          const float z_hull = hull_depth.at<float>(v, u);
          if (z_hull <= 0) continue;
          double mean_ref = 0;
          for (int dv = -r, p = 0; dv <= r; ++dv) {
            for (int du = -r; du <= r; ++du, ++p) mean_ref += reference[std::size_t(p)] = grey[f].at<float>(v + dv, u + du);
          }
          mean_ref /= patch;
          double var_ref = 0;
          for (float x : reference) var_ref += (x - mean_ref) * (x - mean_ref);
          if (var_ref < patch * 4.0) continue;  // Too flat to correlate.
          double best = options.min_correlation;
          float best_z = 0;
          for (int s = 0; s < options.steps; ++s) {
            const double z = z_hull + (options.steps == 1 ? 0 : options.band * s / (options.steps - 1));
            double score = 0;
            int counted = 0;
            for (const Neighbour& nb : near) {
              bool inside = true;
              double mean = 0;
              for (int dv = -r, p = 0; dv <= r && inside; ++dv) {
                for (int du = -r; du <= r; ++du, ++p) {
                  // The patch on a fronto-parallel plane at depth z.
                  const double x = z * (u + du - ki.cx) / ki.fx, y = z * (v + dv - ki.cy) / ki.fy;
                  const double* R = nb.rotation;
                  const double xj = R[0] * x + R[1] * y + R[2] * z + nb.translation[0];
                  const double yj = R[3] * x + R[4] * y + R[5] * z + nb.translation[1];
                  const double zj = R[6] * x + R[7] * y + R[8] * z + nb.translation[2];
                  if (zj <= 0) { inside = false; break; }
                  const double pu = nb.k.fx * xj / zj + nb.k.cx, pv = nb.k.fy * yj / zj + nb.k.cy;
                  if (pu < 0 || pv < 0 || pu >= nb.k.width - 1 || pv >= nb.k.height - 1) { inside = false; break; }
                  mean += other[std::size_t(p)] = Bilinear(grey[nb.frame], pu, pv);
                }
              }
              if (!inside) continue;
              mean /= patch;
              double cross = 0, var = 0;
              for (int p = 0; p < patch; ++p) {
                cross += (reference[std::size_t(p)] - mean_ref) * (other[std::size_t(p)] - mean);
                var += (other[std::size_t(p)] - mean) * (other[std::size_t(p)] - mean);
              }
              score += var > 0 ? cross / std::sqrt(var_ref * var) : 0;
              ++counted;
            }
            if (counted == 0) continue;
            score /= counted;
            if (score > best) best = score, best_z = float(z);
          }
          if (best_z > 0) offset.at<float>(row, u / stride) = best_z - z_hull;
        }
      });
      for (int v = 0; v < ki.height; ++v) {
        for (int u = 0; u < ki.width; ++u) {
          const float z_hull = hull_depth.at<float>(v, u);
          const float dz = offset.at<float>(v / stride, u / stride);
          if (z_hull > 0 && !std::isnan(dz)) depth.at<float>(v, u) = z_hull + dz;
        }
      }
      // Isolated wrong picks: a median over the refined map (off-person stays 0).
      cv::Mat filtered;
      cv::medianBlur(depth, filtered, 5);
      filtered.setTo(0, masks[f] == 0);
      depth = filtered;
    }
    depths[f] = depth;
    if (progress && !progress(f + 1, n)) break;
  }
  return depths;
}

}  // namespace hair
