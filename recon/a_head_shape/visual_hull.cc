#include "recon/a_head_shape/visual_hull.h"

#include <opencv2/imgproc.hpp>
#include <openvdb/openvdb.h>
#include <openvdb/tools/TopologyToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "base/errors.h"
#include "base/file_io.h"
#include "recon/a_head_shape/depth_maps.h"
#include "recon/a_head_shape/head_alignment.h"

namespace hair {
namespace fs = std::filesystem;

void VisualHullOptions::Check() const {
  for (int k = 0; k < 3; ++k) {
    if (!(box_max[std::size_t(k)] > box_min[std::size_t(k)])) throw ValueError("hull: the box must have positive extent");
  }
  if (!(voxel_size >= 0.0005 && voxel_size <= 0.05)) throw ValueError("hull: the voxel size must be in [0.0005, 0.05] metres");
  const double voxels = (box_max[0] - box_min[0]) * (box_max[1] - box_min[1]) * (box_max[2] - box_min[2]) / std::pow(voxel_size, 3);
  if (voxels > 4e8) throw ValueError("hull: more than 400 million voxels; use a larger voxel size");
  if (!(tolerance >= 0 && tolerance < 0.5)) throw ValueError("hull: the tolerance must be in [0, 0.5)");
  if (min_views < 1) throw ValueError("hull: min_views must be at least 1");
  if (!(min_view_fraction >= 0 && min_view_fraction <= 1)) throw ValueError("hull: min_view_fraction must be in [0, 1]");
}

std::size_t VisualHull::num_occupied() const { return std::size_t(std::count(occupied.begin(), occupied.end(), std::uint8_t(1))); }

VisualHull CarveVisualHull(const CameraRig& rig, const std::vector<cv::Mat>& masks, const VisualHullOptions& options) {
  options.Check();
  if (masks.size() != rig.frames.size() || masks.empty()) throw ValueError("hull: one mask per camera is needed");
  VisualHull hull;
  hull.voxel_size = options.voxel_size;
  for (int k = 0; k < 3; ++k) {
    hull.dims[std::size_t(k)] = std::max(1, int(std::floor((options.box_max[std::size_t(k)] - options.box_min[std::size_t(k)]) / options.voxel_size)));
    hull.origin[std::size_t(k)] = options.box_min[std::size_t(k)] + 0.5 * options.voxel_size;
  }
  hull.occupied.assign(std::size_t(hull.dims[0]) * hull.dims[1] * hull.dims[2], 0);
  // Per view, the 3 x 4 projection.
  struct View {
    std::array<double, 12> p;
    const cv::Mat* mask;
  };
  std::vector<View> views;
  for (std::size_t f = 0; f < rig.frames.size(); ++f) {
    const CameraIntrinsics& k = rig.IntrinsicsOf(rig.frames[f]);
    const auto& m = rig.frames[f].world_to_camera;
    if (masks[f].type() != CV_8U || masks[f].cols != k.width || masks[f].rows != k.height) {
      throw ValueError("hull: mask " + std::to_string(f) + " is not an 8-bit image of the camera's size");
    }
    View v;
    for (int c = 0; c < 4; ++c) {
      v.p[std::size_t(c)] = k.fx * m[std::size_t(c)] + k.cx * m[std::size_t(8 + c)];
      v.p[std::size_t(4 + c)] = k.fy * m[std::size_t(4 + c)] + k.cy * m[std::size_t(8 + c)];
      v.p[std::size_t(8 + c)] = m[std::size_t(8 + c)];
    }
    v.mask = &masks[f];
    views.push_back(v);
  }
  tbb::parallel_for(0, hull.dims[2], [&](int z) {
    for (int y = 0; y < hull.dims[1]; ++y) {
      for (int x = 0; x < hull.dims[0]; ++x) {
        const double px = hull.origin[0] + x * hull.voxel_size, py = hull.origin[1] + y * hull.voxel_size, pz = hull.origin[2] + z * hull.voxel_size;
        int seen = 0, outside = 0;
        for (const View& v : views) {
          const double w = v.p[8] * px + v.p[9] * py + v.p[10] * pz + v.p[11];
          if (w <= 0) continue;
          const int u = int(std::lround((v.p[0] * px + v.p[1] * py + v.p[2] * pz + v.p[3]) / w));
          const int r = int(std::lround((v.p[4] * px + v.p[5] * py + v.p[6] * pz + v.p[7]) / w));
          if (u < 0 || r < 0 || u >= v.mask->cols || r >= v.mask->rows) continue;  // Not seen: no vote.
          ++seen;
          if (v.mask->at<unsigned char>(r, u) == 0) ++outside;
        }
        const int allowed = options.tolerance == 0 ? 0 : std::max(1, int(std::floor(options.tolerance * seen)));
        if (seen >= options.min_views && seen >= options.min_view_fraction * double(views.size()) && outside <= allowed) hull.occupied[hull.Index(x, y, z)] = 1;
      }
    }
  });
  if (options.largest_piece) {
    // 6-connected pieces by flood fill; all but the largest are removed.
    std::vector<int> piece(hull.occupied.size(), -1);
    std::vector<std::size_t> sizes, stack;
    for (std::size_t start = 0; start < hull.occupied.size(); ++start) {
      if (!hull.occupied[start] || piece[start] >= 0) continue;
      const int label = int(sizes.size());
      std::size_t size = 0;
      stack.assign(1, start);
      piece[start] = label;
      while (!stack.empty()) {
        const std::size_t i = stack.back();
        stack.pop_back();
        ++size;
        const int x = int(i % std::size_t(hull.dims[0])), y = int(i / std::size_t(hull.dims[0]) % std::size_t(hull.dims[1])),
                  z = int(i / (std::size_t(hull.dims[0]) * std::size_t(hull.dims[1])));
        const int next[6][3] = {{x - 1, y, z}, {x + 1, y, z}, {x, y - 1, z}, {x, y + 1, z}, {x, y, z - 1}, {x, y, z + 1}};
        for (const auto& n : next) {
          if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= hull.dims[0] || n[1] >= hull.dims[1] || n[2] >= hull.dims[2]) continue;
          const std::size_t j = hull.Index(n[0], n[1], n[2]);
          if (hull.occupied[j] && piece[j] < 0) piece[j] = label, stack.push_back(j);
        }
      }
      sizes.push_back(size);
    }
    if (!sizes.empty()) {
      const int keep = int(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
      for (std::size_t i = 0; i < hull.occupied.size(); ++i) {
        if (piece[i] != keep) hull.occupied[i] = 0;
      }
    }
  }
  if (hull.num_occupied() == 0) {
    throw ValueError("hull: carving left nothing (the person masks and the cameras disagree, or the person is outside the head box)");
  }
  return hull;
}

void MeshVisualHull(VisualHull& hull, const std::array<double, 4>& confident_ranges) {
  openvdb::initialize();
  auto grid = openvdb::BoolGrid::create(false);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(hull.voxel_size));
  auto accessor = grid->getAccessor();
  // Voxel (x, y, z) of the hull is index (x, y, z) + offset of the VDB grid.
  const openvdb::Coord offset(int(std::lround(hull.origin[0] / hull.voxel_size)), int(std::lround(hull.origin[1] / hull.voxel_size)),
                              int(std::lround(hull.origin[2] / hull.voxel_size)));
  for (int z = 0; z < hull.dims[2]; ++z) {
    for (int y = 0; y < hull.dims[1]; ++y) {
      for (int x = 0; x < hull.dims[0]; ++x) {
        if (hull.occupied[hull.Index(x, y, z)]) accessor.setValueOn(openvdb::Coord(x, y, z) + offset, true);
      }
    }
  }
  const auto level_set = openvdb::tools::topologyToLevelSet(*grid, 1, 1, 0);
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*level_set, points, quads, 0.0);
  // The grid's index-space origin is at voxel centres; shift to the hull's metric frame.
  const double shift[3] = {hull.origin[0] - offset.x() * hull.voxel_size, hull.origin[1] - offset.y() * hull.voxel_size, hull.origin[2] - offset.z() * hull.voxel_size};
  TriangleMesh mesh;
  for (const auto& p : points) mesh.vertices.insert(mesh.vertices.end(), {float(p.x() + shift[0]), float(p.y() + shift[1]), float(p.z() + shift[2])});
  for (const auto& q : quads) {
    // volumeToMesh winds level sets inward: reversed.
    mesh.faces.insert(mesh.faces.end(), {q[0], q[2], q[1], q[0], q[3], q[2]});
  }
  hull.mesh = std::move(mesh);
  hull.confidence.resize(hull.mesh.num_vertices());
  for (std::size_t v = 0; v < hull.mesh.num_vertices(); ++v) {
    const float* p = &hull.mesh.vertices[3 * v];
    hull.confidence[v] = float(ViewConfidence(confident_ranges, HeadAzimuth({p[0], p[1], p[2]})));
  }
}

double HullIoU(const VisualHull& a, const VisualHull& b) {
  if (a.dims != b.dims || a.occupied.size() != b.occupied.size()) throw ValueError("hull: IoU needs two hulls on the same grid");
  std::size_t inter = 0, uni = 0;
  for (std::size_t i = 0; i < a.occupied.size(); ++i) inter += a.occupied[i] & b.occupied[i], uni += a.occupied[i] | b.occupied[i];
  return uni == 0 ? 1.0 : double(inter) / double(uni);
}

void WriteHullVdb(const VisualHull& hull, const fs::path& path) {
  openvdb::initialize();
  auto grid = openvdb::BoolGrid::create(false);
  grid->setName("hull");
  auto transform = openvdb::math::Transform::createLinearTransform(hull.voxel_size);
  transform->postTranslate(openvdb::Vec3d(hull.origin[0], hull.origin[1], hull.origin[2]));
  grid->setTransform(transform);
  auto accessor = grid->getAccessor();
  for (int z = 0; z < hull.dims[2]; ++z) {
    for (int y = 0; y < hull.dims[1]; ++y) {
      for (int x = 0; x < hull.dims[0]; ++x) {
        if (hull.occupied[hull.Index(x, y, z)]) accessor.setValueOn(openvdb::Coord(x, y, z), true);
      }
    }
  }
  AtomicOutputPath output(path);
  openvdb::io::File file(output.temporary_path().string());
  file.write({grid});
  file.close();
  output.Commit();
}

double HullSilhouetteCoverage(const CameraRig& rig, const std::vector<cv::Mat>& masks, const TriangleMesh& hull) {
  if (masks.size() != rig.frames.size()) throw ValueError("hull coverage: one mask per camera is needed");
  const std::vector<cv::Mat> depths = RenderMeshDepths(rig, hull);
  double sum = 0;
  int judged = 0;
  for (std::size_t c = 0; c < masks.size(); ++c) {
    const cv::Mat silhouette = depths[c] > 0.f;
    const cv::Rect rows = cv::boundingRect(silhouette);
    if (rows.empty() || masks[c].size() != silhouette.size()) continue;
    const cv::Range span(rows.y, rows.y + rows.height);
    const cv::Mat mask = masks[c](span, cv::Range::all()) > 0;
    const double pixels = cv::countNonZero(mask);
    if (pixels > 0) sum += cv::countNonZero(mask & silhouette(span, cv::Range::all())) / pixels, ++judged;
  }
  return judged ? sum / judged : 0.0;
}

}  // namespace hair
