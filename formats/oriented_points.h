// Oriented points: strand sample positions with unit tangents (root to tip). What the index
// stores per style and what the strand distance (the paper's Eq. 1) compares.
#pragma once

#include <vector>

#include "formats/hair_model.h"

namespace hair {

struct OrientedPoints {
  std::vector<float> positions;  // #P by 3, metres.
  std::vector<float> tangents;   // #P by 3, unit, pointing from root to tip.
  std::size_t size() const { return positions.size() / 3; }
};

/// Points and tangents of every strand vertex (tangent: central difference; one-sided at the
/// ends); strands of one vertex are skipped.
OrientedPoints StrandOrientedPoints(const HairModel& model);

/// Samples every strand at uniform arc-length `spacing` (metres) from its root, with tangents;
/// each strand of two or more vertices gives at least its root and its tip.
OrientedPoints SampleStrandsByArcLength(const HairModel& model, double spacing);

}  // namespace hair
