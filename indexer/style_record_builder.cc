#include "indexer/style_record_builder.h"

#include <cmath>
#include <unordered_set>

#include "base/errors.h"

namespace hair {
namespace {

HairModel EveryKthStrand(const HairModel& model, std::size_t k) {
  HairModel subset;
  for (std::size_t s = 0; s < model.num_strands(); s += k) {
    subset.points.insert(subset.points.end(), model.points.begin() + 3 * std::size_t(model.strand_begin(s)), model.points.begin() + 3 * std::size_t(model.strand_offsets[s + 1]));
    subset.strand_offsets.push_back(static_cast<std::uint32_t>(subset.points.size() / 3));
  }
  return subset;
}

}  // namespace

void StyleRecordOptions::Check() const {
  rough_mesh.Check();
  if (!(sample_spacing >= 0.0002 && sample_spacing <= 0.1)) throw ValueError("index: sample spacing must be in [0.2, 100] mm");
  if (max_samples < 0) throw ValueError("index: max samples must be 0 (no limit) or positive");
  if (coarse_samples < 0 || coarse_samples > 65536) throw ValueError("index: coarse samples must be in [0, 65536]");
  if (sparse_strand_count < 0) throw ValueError("index: the sparse strand count must not be negative");
}

StyleRecord ComputeStyleRecord(const HairModel& model, const StyleRecordOptions& options, RoughMeshReport* rough_mesh_report) {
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
  if (record.strand_count < std::uint32_t(options.sparse_strand_count)) record.flags |= kStyleSparse;
  RoughMeshReport report;
  record.rough_mesh = BuildRoughHairMesh(model, options.rough_mesh, &report);
  record.mesh_voxel_size = static_cast<float>(report.voxel_size);
  if (rough_mesh_report) *rough_mesh_report = report;
  record.mesh_area = static_cast<float>(SurfaceArea(record.rough_mesh));
  record.mesh_bounds = record.rough_mesh.num_vertices() > 0 ? MeshBounds(record.rough_mesh) : record.strand_bounds;
  record.samples = SampleStrandsByArcLength(model, options.sample_spacing);
  if (options.max_samples > 0 && record.samples.size() > std::size_t(options.max_samples)) {
    // Every k-th strand; the count per strand varies, so k grows until the samples fit.
    for (std::size_t stride = (record.samples.size() + options.max_samples - 1) / options.max_samples;; ++stride) {
      record.samples = SampleStrandsByArcLength(EveryKthStrand(model, stride), options.sample_spacing);
      if (record.samples.size() <= std::size_t(options.max_samples)) break;
    }
  }
  record.coarse_samples = CoarseSamples(record.samples, options.coarse_samples);
  return record;
}

}  // namespace hair
