#include "recon/d_hair_strands/strand_transfer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "base/errors.h"
#include "recon/d_hair_strands/surface_queries.h"

namespace hair {

void StrandTransferOptions::Check() const {
  if (neighbours < 1 || neighbours > 100) throw ValueError("strand transfer: the neighbour count must be in [1, 100]");
  if (!(alpha > 0 && std::isfinite(alpha))) throw ValueError("strand transfer: alpha must be positive");
  if (!(sigma > 0 && sigma < 1)) throw ValueError("strand transfer: sigma must be in (0, 1) metres");
  if (!(reference_head_width > 0 && reference_head_width < 2)) throw ValueError("strand transfer: the reference head width must be in (0, 2) metres");
}

StrandTransfer::StrandTransfer(std::vector<Vec3> anchors, std::vector<AffineMap> transforms, int neighbours, double alpha, double sigma)
    : transforms_(std::move(transforms)), anchor_positions_(std::move(anchors)), neighbours_(neighbours), alpha_(alpha), sigma_(sigma) {
  if (anchor_positions_.size() != transforms_.size()) throw ValueError("strand transfer: one transform per anchor is needed");
  anchors_ = std::make_unique<NearestPoints>(anchor_positions_);
}

StrandTransfer::~StrandTransfer() = default;

AffineMap StrandTransfer::At(const Vec3& p) const {
  thread_local std::vector<std::pair<std::size_t, double>> found;
  anchors_->Nearest(p, std::size_t(neighbours_), found);
  const AffineMap identity;
  std::array<double, 12> sum;
  for (std::size_t e = 0; e < 12; ++e) sum[e] = alpha_ * identity.m[e];
  double total = alpha_;
  for (const auto& [index, squared] : found) {
    const double w = std::exp(-squared / (2 * sigma_ * sigma_));
    for (std::size_t e = 0; e < 12; ++e) sum[e] += w * transforms_[index].m[e];
    total += w;
  }
  AffineMap t;
  for (std::size_t e = 0; e < 12; ++e) t.m[e] = sum[e] / total;
  return t;
}

HairModel StrandTransfer::Apply(const HairModel& model) const {
  HairModel out = model;
  const std::size_t n = model.num_points();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Vec3 p{model.points[3 * i], model.points[3 * i + 1], model.points[3 * i + 2]};
      const Vec3 q = At(p).Apply(p);
      for (std::size_t k = 0; k < 3; ++k) out.points[3 * i + k] = float(q[k]);
    }
  });
  return out;
}

OrientedPoints StrandTransfer::Apply(const OrientedPoints& points) const {
  OrientedPoints out = points;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 1024), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Vec3 p{points.positions[3 * i], points.positions[3 * i + 1], points.positions[3 * i + 2]};
      const Vec3 t{points.tangents[3 * i], points.tangents[3 * i + 1], points.tangents[3 * i + 2]};
      const AffineMap transform = At(p);
      const Vec3 q = transform.Apply(p), u = NormalizedOr(transform.ApplyLinear(t), t);
      for (std::size_t k = 0; k < 3; ++k) out.positions[3 * i + k] = float(q[k]), out.tangents[3 * i + k] = float(u[k]);
    }
  });
  return out;
}

}  // namespace hair
