// Faces and dlib's 68 facial landmarks per frame (the paper uses IntraFace's 49 inner points;
// dlib's model ships in Debian's libdlib-data). They place the person's head in the canonical
// head frame (head_alignment.h) and seed the person masks (person_mask.h).
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace hair {

/// dlib's model, as Debian installs it.
inline constexpr const char* kDefaultLandmarkModel = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

struct FaceDetection {
  cv::Rect box;                            // Pixels.
  double score = 0;                        // HOG detector's score (higher is surer).
  std::array<cv::Point2f, 68> landmarks;  // Pixels, dlib numbering.
};

struct FaceOptions {
  std::string landmark_model = kDefaultLandmarkModel;
  /// Detections below this score are ignored. dlib's own threshold is 0; below it, turned faces
  /// are found too, and a wrong pick is rejected later by the landmarks' reprojection test.
  double min_score = -0.5;
  /// Worker threads; 0 uses every core.
  int jobs = 0;
};

/// The best face of each image (the highest score), or none. Throws IoError naming the model file
/// when it is missing or unreadable ("install libdlib-data").
std::vector<std::optional<FaceDetection>> DetectFaces(const std::vector<cv::Mat>& images, const FaceOptions& options);

}  // namespace hair
