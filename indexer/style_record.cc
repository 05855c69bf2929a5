#include "indexer/style_record.h"

#include "formats/errors.h"

namespace hair {

void StyleRecordOptions::Check() const {
  rough_mesh.Check();
  if (!(sample_spacing >= 0.0002 && sample_spacing <= 0.1)) throw ValueError("index: sample spacing must be in [0.2, 100] mm");
}

StyleRecord ComputeStyleRecord(const HairModel& model, const StyleRecordOptions& options) {
  options.Check();
  StyleRecord record;
  const BoundingBox box = ComputeBoundingBox(model);
  for (int k = 0; k < 3; ++k) {
    record.strand_bounds[k] = box.min[k];
    record.strand_bounds[3 + k] = box.max[k];
  }
  for (std::size_t s = 0; s < model.num_strands(); ++s) {
    if (model.strand_size(s) < 2) continue;
    ++record.strand_count;
    record.total_length += static_cast<float>(StrandLength(model, s));
  }
  RoughMeshReport report;
  record.rough_mesh = BuildRoughHairMesh(model, options.rough_mesh, &report);
  record.mesh_voxel_size = static_cast<float>(report.voxel_size);
  record.mesh_area = static_cast<float>(SurfaceArea(record.rough_mesh));
  record.mesh_bounds = record.rough_mesh.num_vertices() > 0 ? MeshBounds(record.rough_mesh) : record.strand_bounds;
  record.samples = SampleStrandsByArcLength(model, options.sample_spacing);
  return record;
}

}  // namespace hair
