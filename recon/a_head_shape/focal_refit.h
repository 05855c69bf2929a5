// The focal length of a short video, fitted again on the sparse points that fit best (issue 15).
//
// A head filmed from arm's length fills a small part of the frame, so bundle adjustment sees the
// focal length only through a small perspective effect, and the tracks that are not fixed points
// of the head (features on its moving outline, on shading that turns with it) pull it 10 to 25%
// off on clips of 36 to 48 frames (benchmarks/RESULTS.md, "The focal length on the points that fit
// best"). Those tracks are the ones COLMAP's model fits worst. So: a bundle adjustment (Ceres) of
// every camera, the trusted points and the one focal length on the best-fitting fraction of the
// points; then every camera and point adjusted again with that focal length held.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace hair {

/// A COLMAP sparse model as its text files hold it (cameras.txt, images.txt, points3D.txt), with
/// every observation: what the refit needs and writes back.
struct ColmapSparseModel {
  struct Camera {
    int id = 0;
    std::string model;  // SIMPLE_PINHOLE, SIMPLE_RADIAL, RADIAL, PINHOLE or OPENCV.
    int width = 0, height = 0;
    std::vector<double> params;
  };
  struct Observation {
    double x = 0, y = 0;  // Pixels, COLMAP's convention (the top-left pixel's centre at 0.5, 0.5).
    long point = -1;      // POINT3D_ID, -1 where none.
  };
  struct Image {
    int id = 0;
    std::array<double, 4> q{1, 0, 0, 0};  // World to camera, w x y z.
    std::array<double, 3> t{};
    int camera = 0;
    std::string name;
    std::vector<Observation> observations;
  };
  struct Point {
    long id = 0;
    std::array<double, 3> xyz{};
    std::array<int, 3> rgb{};
    double error = 0;   // Mean reprojection error over its track, pixels.
    std::string track;  // IMAGE_ID POINT2D_IDX pairs, as read.
  };
  std::vector<Camera> cameras;
  std::vector<Image> images;
  std::vector<Point> points;
};

/// Reads a text model. Throws IoError (a missing file) or FormatError naming the file and line.
ColmapSparseModel ReadColmapSparseModel(const std::filesystem::path& folder);
/// Writes one (each file atomically), readable by COLMAP and ReadColmapTextModel.
void WriteColmapSparseModel(const ColmapSparseModel& model, const std::filesystem::path& folder);
/// Each point's error recomputed from the cameras (SIMPLE_PINHOLE, PINHOLE: the models without
/// distortion; others are left as they are); returns the mean over the points.
double UpdateReprojectionErrors(ColmapSparseModel& model);

struct FocalRefitOptions {
  /// The fraction of the sparse points (lowest reprojection error first) the focal length is
  /// fitted on; 0 or 1: no refit. 0.7 halved the focal length's mean error on 31 rendered scenes
  /// (0.6 and 0.5 did about as well or worse; benchmarks/RESULTS.md).
  double trusted_fraction = 0.7;
  /// Fewer trusted points than this, no refit.
  int min_trusted_points = 100;
  /// A refit that moves the focal length by more than this factor either way is not taken.
  double max_change = 1.5;
  int max_iterations = 100;

  void Check() const;
};

struct FocalRefitReport {
  bool refitted = false;
  std::string why_not;  // Where not refitted.
  double focal_before = 0, focal_after = 0;  // Pixels.
  int points = 0, trusted_points = 0;
  double trusted_error_threshold = 0;  // Pixels: the trusted points' largest error.
  double mean_error_before = 0, mean_error_after = 0;  // Pixels, over every point.
  double seconds = 0;

  nlohmann::json ToJson() const;
};

/// Refits `model`'s focal length (one SIMPLE_PINHOLE camera) as above, in place: cameras, points
/// and the focal length. Deterministic (one thread). A model it cannot refit (another camera
/// model, too few points, a solve that fails or moves the focal length too far) is left as it
/// was, the report saying why. Throws ValueError on bad options.
FocalRefitReport RefitFocalOnTrustedPoints(ColmapSparseModel& model, const FocalRefitOptions& options);

}  // namespace hair
