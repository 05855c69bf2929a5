#include "recon/a_head_shape/face_landmarks.h"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv.h>
#include <opencv2/imgproc.hpp>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "base/errors.h"

namespace hair {

std::vector<int> ChooseOnePerson(const std::vector<std::vector<FaceCandidate>>& candidates, cv::Size image_size) {
  std::vector<int> chosen(candidates.size(), -1);
  const cv::Point2d image_centre(0.5 * image_size.width, 0.5 * image_size.height);
  const double half_diagonal = std::max(1.0, 0.5 * std::hypot(image_size.width, image_size.height));
  const auto centre = [](const cv::Rect& r) { return cv::Point2d(r.x + 0.5 * r.width, r.y + 0.5 * r.height); };
  std::size_t anchor_frame = 0;
  int anchor = -1;
  bool anchor_sure = false;
  double anchor_prominence = -1;
  for (std::size_t f = 0; f < candidates.size(); ++f) {
    for (std::size_t c = 0; c < candidates[f].size(); ++c) {
      const FaceCandidate& candidate = candidates[f][c];
      const double offset = std::min(1.0, cv::norm(centre(candidate.box) - image_centre) / half_diagonal);
      const double prominence = double(candidate.box.area()) * (1 - 0.5 * offset);
      const bool sure = candidate.score >= 0;
      if ((sure && !anchor_sure) || (sure == anchor_sure && prominence > anchor_prominence)) {
        anchor_frame = f, anchor = int(c), anchor_sure = sure, anchor_prominence = prominence;
      }
    }
  }
  if (anchor < 0) return chosen;
  chosen[anchor_frame] = anchor;
  for (const long direction : {1L, -1L}) {
    cv::Rect last = candidates[anchor_frame][std::size_t(anchor)].box;
    int frames_since = 0;
    for (long f = long(anchor_frame) + direction; f >= 0 && f < long(candidates.size()); f += direction) {
      ++frames_since;
      const double gate = std::min(2.0, 0.75 + 0.25 * frames_since);
      double nearest = std::numeric_limits<double>::infinity();
      int pick = -1;
      const auto& here = candidates[std::size_t(f)];
      for (std::size_t c = 0; c < here.size(); ++c) {
        const double width = std::max(1, last.width);
        const double cost = cv::norm(centre(here[c].box) - centre(last)) / width + std::abs(std::log(std::max(1, here[c].box.width) / width));
        if (cost < nearest) nearest = cost, pick = int(c);
      }
      if (pick >= 0 && nearest <= gate) {
        chosen[std::size_t(f)] = pick;
        last = here[std::size_t(pick)].box;
        frames_since = 0;
      }
    }
  }
  return chosen;
}

std::vector<std::optional<FaceDetection>> DetectFaces(const std::vector<cv::Mat>& images, const FaceOptions& options) {
  if (!std::filesystem::is_regular_file(options.landmark_model)) {
    throw IoError(options.landmark_model + ": dlib's 68-point landmark model is missing (install Debian's libdlib-data, or pass its path)");
  }
  dlib::shape_predictor predictor;
  try {
    dlib::deserialize(options.landmark_model) >> predictor;
  } catch (const std::exception& e) {
    throw IoError(options.landmark_model + ": not a dlib shape predictor (" + e.what() + ")");
  }
  // The detector keeps scratch state: one per thread.
  tbb::enumerable_thread_specific<dlib::frontal_face_detector> detectors([] { return dlib::get_frontal_face_detector(); });
  std::vector<std::vector<FaceCandidate>> candidates(images.size());
  std::vector<cv::Mat> greys(images.size());
  tbb::task_arena arena(options.jobs > 0 ? options.jobs : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), images.size(), [&](std::size_t i) {
      if (images[i].channels() == 3) {
        cv::cvtColor(images[i], greys[i], cv::COLOR_BGR2GRAY);
      } else {
        greys[i] = images[i];
      }
      const dlib::cv_image<unsigned char> image(greys[i]);
      std::vector<std::pair<double, dlib::rectangle>> found;
      detectors.local()(image, found, options.min_score);
      for (const auto& [score, r] : found) candidates[i].push_back({cv::Rect(int(r.left()), int(r.top()), int(r.width()), int(r.height())), score});
    });
  });
  const std::vector<int> chosen = ChooseOnePerson(candidates, images.empty() ? cv::Size() : images.front().size());
  std::vector<std::optional<FaceDetection>> faces(images.size());
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), images.size(), [&](std::size_t i) {
      if (chosen[i] < 0) return;
      const FaceCandidate& candidate = candidates[i][std::size_t(chosen[i])];
      FaceDetection face;
      face.score = candidate.score;
      face.box = candidate.box;
      const dlib::cv_image<unsigned char> image(greys[i]);
      const dlib::rectangle r(candidate.box.x, candidate.box.y, candidate.box.x + candidate.box.width - 1, candidate.box.y + candidate.box.height - 1);
      const dlib::full_object_detection shape = predictor(image, r);
      if (shape.num_parts() != 68) return;
      for (unsigned k = 0; k < 68; ++k) face.landmarks[k] = cv::Point2f(float(shape.part(k).x()), float(shape.part(k).y()));
      faces[i] = face;
    });
  });
  return faces;
}

}  // namespace hair
