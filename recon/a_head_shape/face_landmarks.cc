#include "recon/a_head_shape/face_landmarks.h"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv.h>
#include <opencv2/imgproc.hpp>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <filesystem>

#include "base/errors.h"

namespace hair {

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
  std::vector<std::optional<FaceDetection>> faces(images.size());
  tbb::task_arena arena(options.jobs > 0 ? options.jobs : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), images.size(), [&](std::size_t i) {
      cv::Mat grey;
      if (images[i].channels() == 3) {
        cv::cvtColor(images[i], grey, cv::COLOR_BGR2GRAY);
      } else {
        grey = images[i];
      }
      const dlib::cv_image<unsigned char> image(grey);
      std::vector<std::pair<double, dlib::rectangle>> found;
      detectors.local()(image, found, options.min_score);
      if (found.empty()) return;
      const auto best = std::max_element(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      FaceDetection face;
      face.score = best->first;
      const dlib::rectangle& r = best->second;
      face.box = cv::Rect(int(r.left()), int(r.top()), int(r.width()), int(r.height()));
      const dlib::full_object_detection shape = predictor(image, r);
      if (shape.num_parts() != 68) return;
      for (unsigned k = 0; k < 68; ++k) face.landmarks[k] = cv::Point2f(float(shape.part(k).x()), float(shape.part(k).y()));
      faces[i] = face;
    });
  });
  return faces;
}

}  // namespace hair
