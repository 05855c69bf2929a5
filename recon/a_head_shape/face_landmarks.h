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

/// The person's face in each image, or none: with several people in frame, the one person whose
/// face is the most prominent (ChooseOnePerson), followed from frame to frame. Throws IoError naming
/// the model file when it is missing or unreadable ("install libdlib-data").
std::vector<std::optional<FaceDetection>> DetectFaces(const std::vector<cv::Mat>& images, const FaceOptions& options);

struct FaceCandidate {
  cv::Rect box;      // Pixels.
  double score = 0;  // The detector's.
};

/// Which candidate of each frame (an index, or -1 for none) is the filmed person's, for frames in
/// time order. The person is the one of the most prominent sure face (score >= 0; the largest box,
/// times 1 - 0.5 of its centre's distance from the image centre over the half diagonal): the
/// largest or most central face, as a selfie or an interview frames it. From that frame the face
/// is followed forwards and backwards: each frame takes the candidate nearest the last one taken
/// (centre distance in face widths plus the log of their size ratio), when within 0.75 widths
/// plus 0.25 a frame since (at most 2); a frame whose candidates are all further gets none, so
/// that a bystander, or a false detection in the hair, never takes the person's place.
std::vector<int> ChooseOnePerson(const std::vector<std::vector<FaceCandidate>>& candidates, cv::Size image_size);

}  // namespace hair
