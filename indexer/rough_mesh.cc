// OpenVDB, OpenMesh's smoother and Embree are heavy to compile: they are included here only.
#include "indexer/rough_mesh.h"

#include <embree3/rtcore.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/TopologyToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Smoother/JacobiLaplaceSmootherT.hh>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "base/errors.h"
#include "base/timer.h"

namespace hair {
namespace {

using OmMesh = OpenMesh::TriMesh_ArrayKernelT<>;

struct EmbreeDeviceDeleter {
  void operator()(RTCDeviceTy* device) const { rtcReleaseDevice(device); }
};
struct EmbreeSceneDeleter {
  void operator()(RTCSceneTy* scene) const { rtcReleaseScene(scene); }
};

// Marks every voxel a strand passes through (segments sampled at half a voxel).
openvdb::BoolGrid::Ptr VoxeliseStrands(const HairModel& model, double voxel) {
  auto grid = openvdb::BoolGrid::create(false);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  auto accessor = grid->getAccessor();
  auto mark = [&](const float* p) {
    const openvdb::Vec3d index = grid->transform().worldToIndex(openvdb::Vec3d(p[0], p[1], p[2]));
    accessor.setValueOn(openvdb::Coord::round(index), true);
  };
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    const std::uint32_t begin = model.strand_begin(s), end = model.strand_offsets[s + 1];
    mark(model.point(begin));
    for (std::uint32_t v = begin + 1; v < end; ++v) {
      const float* a = model.point(v - 1);
      const float* b = model.point(v);
      const double length = std::sqrt(double(b[0] - a[0]) * (b[0] - a[0]) + double(b[1] - a[1]) * (b[1] - a[1]) + double(b[2] - a[2]) * (b[2] - a[2]));
      const int steps = std::max(1, int(std::ceil(length / (0.5 * voxel))));
      for (int i = 1; i <= steps; ++i) {
        const float t = float(i) / float(steps);
        const float p[3] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
        mark(p);
      }
    }
  }
  return grid;
}

// Vertices whose ray from the centre outward meets the mesh again are on the inner layer.
std::vector<std::uint8_t> FindInnerVertices(const TriangleMesh& mesh, const std::array<double, 3>& centre, double offset) {
  // A device per call: a thread_local one outlives Embree's own state at exit (measured: creating
  // one per style costs no measurable time).
  std::unique_ptr<RTCDeviceTy, EmbreeDeviceDeleter> device(rtcNewDevice("threads=1"));
  if (!device) throw std::runtime_error("Embree: cannot create a device");
  std::unique_ptr<RTCSceneTy, EmbreeSceneDeleter> scene(rtcNewScene(device.get()));
  RTCGeometry geometry = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.num_vertices()));
  std::copy(mesh.vertices.begin(), mesh.vertices.end(), vertices);
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.num_faces()));
  std::copy(mesh.faces.begin(), mesh.faces.end(), indices);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene.get(), geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene.get());

  std::vector<std::uint8_t> inner(mesh.num_vertices(), 0);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const float* p = &mesh.vertices[3 * v];
    double d[3] = {p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]};
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (n <= 0) continue;
    for (double& c : d) c /= n;
    RTCRay ray;
    ray.org_x = p[0];
    ray.org_y = p[1];
    ray.org_z = p[2];
    ray.dir_x = float(d[0]);
    ray.dir_y = float(d[1]);
    ray.dir_z = float(d[2]);
    // Start past the vertex's own neighbourhood so that its own faces do not count.
    ray.tnear = float(offset);
    ray.tfar = std::numeric_limits<float>::infinity();
    ray.time = 0;
    ray.mask = 0xffffffffu;
    ray.id = 0;
    ray.flags = 0;
    rtcOccluded1(scene.get(), &context, &ray);
    inner[v] = ray.tfar < 0 ? 1 : 0;  // Embree sets tfar to -inf on a hit.
  }
  return inner;
}

}  // namespace

void RoughMeshOptions::Check() const {
  if (!(voxel_size >= 0.0005 && voxel_size <= 0.05)) throw ValueError("rough mesh: voxel size must be in [0.5, 50] mm");
  if (dilation < 0 || dilation > 8) throw ValueError("rough mesh: dilation must be in [0, 8] voxels");
  if (closing_steps < 0 || closing_steps > 8) throw ValueError("rough mesh: closing steps must be in [0, 8]");
  if (smoothing_iterations < 0 || smoothing_iterations > 1000) throw ValueError("rough mesh: smoothing iterations must be in [0, 1000]");
  if (max_vertices < 0) throw ValueError("rough mesh: max vertices must be 0 (no limit) or positive");
}

namespace {

// The boundary of the voxelised strands, before smoothing and inner-layer removal.
struct VoxelSurface {
  double voxel_size = 0;
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec4I> quads;
};

VoxelSurface BuildVoxelSurface(const HairModel& strands, double voxel, const RoughMeshOptions& options, RoughMeshReport* report);
TriangleMesh FinishRoughMesh(const VoxelSurface& surface, const RoughMeshOptions& options, RoughMeshReport* report);

}  // namespace

TriangleMesh BuildRoughHairMesh(const HairModel& strands, const RoughMeshOptions& options, RoughMeshReport* report) {
  options.Check();
  RoughMeshReport local;
  TriangleMesh mesh;
  if (strands.num_points() == 0) {
    if (report) *report = local;
    return mesh;
  }
  // Vertex counts go as the inverse square of the voxel size. Aim a little under the limit: the
  // count does not scale exactly with the voxel area.
  const double aim = 0.85 * options.max_vertices;
  double voxel = options.voxel_size;
  // The inner layer holds about a third of the vertices: the count after removal is about
  // kExpectedOuterFraction of the surface's (and is checked again below).
  constexpr double kExpectedOuterFraction = 0.65;
  VoxelSurface surface = BuildVoxelSurface(strands, voxel, options, &local);
  // Oversized surfaces are coarsened before the costly smoothing and inner-layer removal.
  for (int attempt = 0; attempt < 3 && options.max_vertices > 0 && kExpectedOuterFraction * surface.points.size() > aim; ++attempt) {
    voxel = std::min(0.05, voxel * std::sqrt(kExpectedOuterFraction * surface.points.size() / aim));
    surface = BuildVoxelSurface(strands, voxel, options, &local);
  }
  mesh = FinishRoughMesh(surface, options, &local);
  for (int attempt = 0; attempt < 3 && options.max_vertices > 0 && mesh.num_vertices() > std::size_t(options.max_vertices); ++attempt) {
    voxel = std::min(0.05, voxel * std::sqrt(double(mesh.num_vertices()) / aim));
    surface = BuildVoxelSurface(strands, voxel, options, &local);
    mesh = FinishRoughMesh(surface, options, &local);
  }
  if (report) *report = local;
  return mesh;
}

namespace {

VoxelSurface BuildVoxelSurface(const HairModel& strands, double voxel, const RoughMeshOptions& options, RoughMeshReport* report) {
  openvdb::initialize();
  ++report->attempts;
  Stopwatch clock;
  const auto voxels = VoxeliseStrands(strands, voxel);
  report->seconds_voxelise += clock.Lap();
  // A narrow band of one voxel is enough for the zero crossing volumeToMesh needs, and three
  // times cheaper to normalise than the default three.
  const auto level_set = openvdb::tools::topologyToLevelSet(*voxels, 1, options.closing_steps, options.dilation);
  report->seconds_level_set += clock.Lap();
  VoxelSurface surface;
  surface.voxel_size = voxel;
  openvdb::tools::volumeToMesh(*level_set, surface.points, surface.quads, 0.0);
  report->seconds_mesh += clock.Lap();
  return surface;
}

TriangleMesh FinishRoughMesh(const VoxelSurface& surface, const RoughMeshOptions& options, RoughMeshReport* report) {
  Stopwatch clock;
  const auto& points = surface.points;
  const auto& quads = surface.quads;
  TriangleMesh mesh;
  // Smooth in OpenMesh (Jacobi Laplacian, both tangential and normal).
  OmMesh om;
  std::vector<OmMesh::VertexHandle> handles;
  handles.reserve(points.size());
  for (const auto& p : points) handles.push_back(om.add_vertex(OmMesh::Point(p.x(), p.y(), p.z())));
  for (const auto& q : quads) {
    // volumeToMesh's winding for level sets is inward: reverse it.
    om.add_face(handles[q[0]], handles[q[2]], handles[q[1]]);
    om.add_face(handles[q[0]], handles[q[3]], handles[q[2]]);
  }
  om.request_face_normals();
  om.request_vertex_normals();
  om.update_normals();
  if (options.smoothing_iterations > 0) {
    OpenMesh::Smoother::JacobiLaplaceSmootherT<OmMesh> smoother(om);
    smoother.initialize(OpenMesh::Smoother::SmootherT<OmMesh>::Tangential_and_Normal, OpenMesh::Smoother::SmootherT<OmMesh>::C0);
    smoother.smooth(static_cast<unsigned>(options.smoothing_iterations));
  }
  for (const auto& vh : om.vertices()) {
    const auto& p = om.point(vh);
    mesh.vertices.insert(mesh.vertices.end(), {p[0], p[1], p[2]});
  }
  for (const auto& fh : om.faces()) {
    for (const auto& vh : om.fv_range(fh)) mesh.faces.push_back(static_cast<std::uint32_t>(vh.idx()));
  }
  report->seconds_smooth += clock.Lap();
  report->voxel_size = surface.voxel_size;
  report->vertices_before_removal = mesh.num_vertices();
  if (!options.remove_inner_layer || mesh.num_faces() == 0) return mesh;

  // Remove the inner layer and every face touching it, then compact.
  // Rays start a tenth of a voxel out: past the vertex's own faces, short of a layer one voxel away.
  const std::vector<std::uint8_t> inner = FindInnerVertices(mesh, options.centre, 0.1 * surface.voxel_size);
  std::vector<std::uint32_t> remap(mesh.num_vertices(), std::numeric_limits<std::uint32_t>::max());
  TriangleMesh outer;
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    if (inner[v]) continue;
    remap[v] = static_cast<std::uint32_t>(outer.num_vertices());
    outer.vertices.insert(outer.vertices.end(), &mesh.vertices[3 * v], &mesh.vertices[3 * v] + 3);
  }
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const std::uint32_t a = remap[mesh.faces[3 * f]], b = remap[mesh.faces[3 * f + 1]], c = remap[mesh.faces[3 * f + 2]];
    if (a == UINT32_MAX || b == UINT32_MAX || c == UINT32_MAX) continue;
    outer.faces.insert(outer.faces.end(), {a, b, c});
  }
  report->inner_vertices_removed = mesh.num_vertices() - outer.num_vertices();
  report->seconds_inner_layer += clock.Lap();
  return outer;
}

}  // namespace

}  // namespace hair
