// Camera poses P_i by structure from motion (the paper uses VisualSfM): COLMAP's command-line
// tools on the CPU, driven as subprocesses (Debian ships only the binary). Features are extracted
// inside the person masks, so that a still background behind a turning head does not pull the
// solution to a fixed camera; frames are matched sequentially, as a video is ordered.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "base/progress.h"
#include "formats/cameras.h"
#include "recon/a_head_shape/focal_refit.h"

namespace hair {

struct ColmapOptions {
  std::string binary = "colmap";  // Found on PATH when not a path.
  /// SIFT features per frame (COLMAP's default 8192). Features only inside the person: fewer are
  /// needed, and matching cost grows with their square.
  int max_features = 2048;
  /// Each frame is matched with this many following frames (COLMAP's default 10).
  int sequential_overlap = 6;
  /// Largest image side for feature extraction, pixels (COLMAP's default 3200).
  int max_image_size = 960;
  /// COLMAP's thread count (-1: every core), used when `reproducible` is off.
  int threads = -1;
  /// Reproducible runs: the same frames give the same cameras, byte for byte. COLMAP runs on one
  /// thread then, with a fixed `random_seed`. With several, its results depend on the order in
  /// which threads finish: the feature extractor numbers the images as their features are
  /// written (and the mapper's choices follow the numbers), and its random numbers come from one
  /// generator per thread, shared by whatever RANSAC problems that thread picks up. Its matcher is
  /// not reproducible even on one thread, so the project matches the features instead
  /// (recon/feature_matching.h). The cost and the run-to-run spread this removes are in
  /// benchmarks/RESULTS.md, "Reproducible runs".
  bool reproducible = true;
  unsigned random_seed = 1;
  /// The frames' focal length in pixels when it is known (a calibrated camera): it is then held
  /// fixed instead of refined by bundle adjustment. 0: estimated.
  double focal_length = 0;
  /// Where the focal length is estimated: after mapping, fitted again on the sparse points that
  /// fit best, then every camera and point adjusted with it held (focal_refit.h).
  /// `trusted_fraction` 0: COLMAP's own.
  FocalRefitOptions focal_refit;
  /// Whether features are limited to the person masks.
  bool use_masks = true;
  /// SIFT's peak threshold (COLMAP's default 0.0067): lower finds features on low-contrast skin
  /// and hair, which a webcam's compressed video of a face needs.
  double peak_threshold = 0.004;
  /// The mapper's first pair needs this many inliers (COLMAP's default 100) and this angle
  /// between rays, degrees (default 16): a head filmed by one camera gives few features and
  /// small baselines between neighbouring frames.
  int init_min_inliers = 50;
  double init_min_tri_angle = 6;
  /// The mapper drops observations that reproject further than this, pixels (its
  /// Mapper.filter_max_reproj_error); 0: COLMAP's default (4). The run's retry uses 2: a tighter
  /// filter stops a chain of weakly textured frames from folding away (benchmarks/RESULTS.md,
  /// "Cameras that fold").
  double filter_max_reproj_error = 0;
  /// Features that survive wider baselines: COLMAP's domain-size pooling (DSP-SIFT) and affine
  /// shape estimation. About 1.6 times the extraction time; the run's retry for clips whose
  /// frames lie far apart (HeadShapeOptions::wide_retry_below).
  bool wide_baseline_features = false;
  /// A new frame is registered with at least this many inlier points and this inlier ratio
  /// (COLMAP's Mapper.abs_pose_min_num_inliers and abs_pose_min_inlier_ratio, 30 and 0.25);
  /// 0: COLMAP's own.
  int abs_pose_min_inliers = 0;
  double abs_pose_min_inlier_ratio = 0;
  /// Each of the first this many frames is matched with each of the last as well, so that a clip
  /// that turns all the way round closes its loop (feature_matching.h, LoopClosingPairs); 0: not.
  int loop_overlap = 0;

  void Check() const;
};

struct ColmapResult {
  CameraRig rig;                 // Registered frames only; `index` is the position in the input list.
  std::vector<int> registered;   // Per input image: 1 when registered.
  int num_points = 0;            // Sparse 3D points.
  double mean_reprojection_error = 0;  // Pixels, from the sparse points.
  double seconds_features = 0, seconds_matching = 0, seconds_mapping = 0;
  std::string version;           // COLMAP's own first line of help ("COLMAP 3.8 -- ..."): other versions give other cameras.
  std::vector<std::array<double, 3>> points;  // The sparse points (model frame).
  FocalRefitReport focal_refit;  // What the refit did (not refitted where the focal length was given).
};

/// `base` made for frames far apart (the run's retry where too few frames were registered):
/// wide-baseline features, a peak threshold of at most 0.002, new frames registered from 15
/// inliers at a ratio of 0.15, and the loop closed over `sequential_overlap` frames. Two 40-frame
/// clips that turn all the way round (9 degrees between frames) registered 16 and 15 of their
/// frames with `base`, 40 and 30 with these. Wide-baseline features, the lower threshold or the
/// looser registration alone registered 18 to 20 of the first; any two with the features, 40.
/// The second's dark face side matches not even its neighbours: without the loop's pairs, 18
/// (benchmarks/RESULTS.md, "Frames far apart").
ColmapOptions WideBaselineColmapOptions(const ColmapOptions& base);

/// Runs COLMAP in `work_folder` on `images` (paths) with `masks` (same count, or empty): feature
/// extraction, sequential matching, mapping; the largest model's focal length refitted (the
/// mapper's model kept as model_mapped/, the refit's report in focal_refit.json); reads it back. Throws IoError when the
/// binary is missing or a step fails (naming the step and its log file), ValueError when no model
/// was made.
ColmapResult RunColmap(const std::vector<std::filesystem::path>& images, const std::vector<std::filesystem::path>& masks, const ColmapOptions& options,
                       const std::filesystem::path& work_folder, const ProgressCallback& progress = {});

/// COLMAP's mapper again, with `options`' mapper settings, on the features and matches of an
/// earlier RunColmap in `matched_work` (its database copied into `work_folder`, its images read
/// where they are); the rest as RunColmap. Throws as RunColmap.
ColmapResult RemapColmap(const std::vector<std::string>& image_names, const std::filesystem::path& matched_work, const ColmapOptions& options,
                         const std::filesystem::path& work_folder);

/// Reads a COLMAP text model (cameras.txt, images.txt, points3D.txt) in `model_folder`; images are
/// matched to `image_names` by name. Throws FormatError naming the file and line.
ColmapResult ReadColmapTextModel(const std::filesystem::path& model_folder, const std::vector<std::string>& image_names);

}  // namespace hair
