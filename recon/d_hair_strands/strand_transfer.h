// Strand transfer (the paper, section D, after the view correction): each vertex v_i of M_i is an
// anchor with its transform T_i, and every strand point p of H_i moves by
//   T_p = (alpha I + sum_{v_i in N(p)} w_i T_i) / (alpha + sum_{v_i in N(p)} w_i),
//   w_i = exp(-|p - v_i|^2 / (2 sigma^2)),
// N(p) the 10 anchors nearest p: near the mesh a point follows its anchors, and far from all of
// them (deep inside the hair, at the roots) it keeps its place.
#pragma once

#include <memory>
#include <vector>

#include "formats/hair_model.h"
#include "formats/oriented_points.h"
#include "formats/vec3.h"
#include "recon/d_hair_strands/deformable_registration.h"

namespace hair {

class NearestPoints;

struct StrandTransferOptions {
  int neighbours = 10;   // |N(p)|, the paper's.
  double alpha = 0.01;   // The paper's.
  /// The paper's sigma, 0.015 m for its reference head 0.2 m wide; the stage scales it by the
  /// head's width over `reference_head_width`.
  double sigma = 0.015;
  double reference_head_width = 0.2;

  void Check() const;
};

class StrandTransfer {
 public:
  /// `anchors` (M_i's vertices, before deformation) and their `transforms`, one each.
  /// `sigma` in metres (already scaled to the head).
  StrandTransfer(std::vector<Vec3> anchors, std::vector<AffineMap> transforms, int neighbours, double alpha, double sigma);
  ~StrandTransfer();
  StrandTransfer(const StrandTransfer&) = delete;
  StrandTransfer& operator=(const StrandTransfer&) = delete;

  /// T_p.
  AffineMap At(const Vec3& p) const;
  /// Every point moved by its T_p (in parallel; deterministic).
  HairModel Apply(const HairModel& model) const;
  /// Points moved by T_p, tangents by T_p's linear part, renormalised.
  OrientedPoints Apply(const OrientedPoints& points) const;

 private:
  std::vector<AffineMap> transforms_;
  std::unique_ptr<NearestPoints> anchors_;
  std::vector<Vec3> anchor_positions_;
  int neighbours_;
  double alpha_, sigma_;
};

}  // namespace hair
