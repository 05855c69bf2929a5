// Reproducible feature matching for COLMAP (issue 15). COLMAP 3.8's CPU matcher searches
// randomised FLANN k-d trees that draw from the C library's one global rand(), which its
// verification threads reseed when they first draw: two runs on the same features matched
// different features (130 of 217 pairs differed) and gave cameras 7% apart in scale. Here the
// features COLMAP extracted are read back from its database and matched exactly (all pairs of
// descriptors compared, in integer arithmetic), as COLMAP's sequential matcher pairs frames and
// with its ratio and distance tests; COLMAP then verifies the pairs geometrically
// (`matches_importer`) and maps them as before.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "base/progress.h"

namespace hair {

/// One image's SIFT features as COLMAP stores them.
struct SiftFeatures {
  std::vector<cv::Point2f> points;  // Keypoint positions, COLMAP's pixel convention.
  cv::Mat descriptors;              // CV_8U, one row of 128 per keypoint.
};

/// The features of `image_names` (in that order) from a COLMAP database. Throws IoError when the
/// database cannot be opened, FormatError naming the database and image when an image or its
/// features are missing or malformed.
std::vector<SiftFeatures> ReadColmapFeatures(const std::filesystem::path& database, const std::vector<std::string>& image_names);

struct FeatureMatchOptions {
  /// Largest angle between matched descriptors, radians (COLMAP's SiftMatching.max_distance).
  double max_distance = 0.7;
  /// Best angle at most this times the second best (Lowe's ratio test; COLMAP's max_ratio).
  double max_ratio = 0.8;
  /// Keep only mutual best matches (COLMAP's cross_check).
  bool cross_check = true;
  /// At most this many matches per pair (COLMAP's max_num_matches).
  int max_matches = 32768;

  void Check() const;
};

/// Matches of descriptors `a` to `b` (CV_8U, 128 columns): pairs (row of a, row of b) in the
/// order of a's rows. The same inputs always give the same matches: the dot products of 8-bit
/// descriptors are integers below 2^24, exact in single precision whatever the summation order.
std::vector<std::pair<int, int>> MatchSiftDescriptors(const cv::Mat& a, const cv::Mat& b, const FeatureMatchOptions& options);

/// The frame pairs COLMAP's sequential matcher forms for `count` frames in video order: each frame
/// with the next `overlap - 1` and, "quadratic overlap", with those 2^k after it for k < overlap.
std::vector<std::pair<int, int>> SequentialPairs(int count, int overlap);

/// The pairs that close a loop: each of the first `overlap` frames with each of the last
/// `overlap`, at least `overlap` frames apart (a clip that turns all the way round comes back to
/// where it began, and the sequential pairs do not reach that far). Pairs (i, j), i < j; some of
/// them may be sequential pairs as well (the quadratic overlap's longest reach).
std::vector<std::pair<int, int>> LoopClosingPairs(int count, int overlap);

/// Matches every pair of `pairs` (in parallel, each pair's result in its own place) and writes
/// them as COLMAP's raw match list (`matches_importer --match_type raw`): per pair a line with the
/// two image names, one line per match, an empty line. Returns the number of matches written.
std::size_t WriteMatchList(const std::vector<std::string>& image_names, const std::vector<SiftFeatures>& features,
                           const std::vector<std::pair<int, int>>& pairs, const FeatureMatchOptions& options,
                           const std::filesystem::path& match_list, const ProgressCallback& progress = {});

}  // namespace hair
