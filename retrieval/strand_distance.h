// The tangent-constrained strand distance, the paper's Eq. 1: the distance from query strands Q
// to a style H is the sum, over the points of Q, of the distance to the nearest point of H whose
// tangent points the same way (dot product > 0).
#pragma once

#include <array>
#include <limits>

#include "formats/oriented_points.h"
#include "index/oriented_point_kdtree.h"
#include "index/stored_kdtree.h"

namespace hair {

/// Eq. 1, metres, exact, with each query point's distance capped at `point_cap` metres: a point
/// with no compatible point in the style (infinity by the definition), or one farther than the
/// cap, says only that the style is wrong there, and one wrongly oriented query strand must not
/// outweigh the rest. Returns +infinity as soon as the partial sum exceeds `give_up_above`: the
/// style cannot enter a top K whose K-th distance is that (exact pruning).
double StrandDistance(const OrientedPoints& query, const OrientedPointKdTree& style, double point_cap,
                      double give_up_above = std::numeric_limits<double>::infinity());
/// The same on samples as the index stores them (in stored k-d tree order): no tree to build.
double StrandDistance(const OrientedPoints& query, const StoredKdTree& style, double point_cap,
                      double give_up_above = std::numeric_limits<double>::infinity());

/// The translation (metres, added to the query) that brings `query` onto `style`: a few rounds of
/// matching each query point to its nearest compatible style point within `match_distance` and
/// moving by the median offset (robust to the wrong matches), at most `max_shift` in all. For a
/// head frame that is a few millimetres to centimetres off the database's.
std::array<float, 3> AlignQueryTranslation(const OrientedPoints& query, const StoredKdTree& style, int rounds, double match_distance, double max_shift);

/// `points` moved by `shift`.
OrientedPoints Translated(const OrientedPoints& points, const std::array<float, 3>& shift);

}  // namespace hair
