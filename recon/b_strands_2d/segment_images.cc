#include "recon/b_strands_2d/segment_images.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <set>
#include <unistd.h>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/timer.h"
#include "formats/image_files.h"
#include "recon/a_head_shape/segmentation_network.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace hair {

void SegmentImagesOptions::Check() const {
  segmentation.Check();
  frames.Check();
  if (!(min_face_width >= 0 && min_face_width < 1)) throw ValueError("segment: the smallest face width must be in [0, 1) of the image");
}

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

bool IsPhotoName(const fs::path& p) {
  static const std::set<std::string> kPhoto{".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp"};
  return kPhoto.count(Lower(p.extension().string())) > 0;
}

bool IsVideoName(const fs::path& p) {
  static const std::set<std::string> kVideo{".mp4", ".avi", ".mkv", ".mov", ".webm", ".m4v"};
  return kVideo.count(Lower(p.extension().string())) > 0;
}

struct Item {
  fs::path file;       // The photo, or the extracted frame.
  std::string name, source;
};

// Detection on at most this width: dlib's detector on a 4K photo takes seconds.
constexpr int kDetectionWidth = 960;

HairCues FaceCues(const cv::Mat& image, const SegmentImagesOptions& options, bool* face) {
  const double scale = std::min(1.0, double(kDetectionWidth) / image.cols);
  cv::Mat small = image;
  if (scale < 1) cv::resize(image, small, cv::Size(), scale, scale, cv::INTER_AREA);
  FaceOptions faces = options.faces;
  faces.jobs = 1;
  const std::vector<std::optional<FaceDetection>> found = DetectFaces({small}, faces);
  HairCues cues;
  *face = found[0] && found[0]->box.width >= options.min_face_width * small.cols;
  if (*face) {
    for (const cv::Point2f& p : found[0]->landmarks) cues.face.push_back(p * float(1 / scale));
  }
  return cues;
}

cv::Mat Overlay(const cv::Mat& image, const cv::Mat& probability) {
  cv::Mat overlay = image.clone();
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const float p = probability.at<float>(y, x);
      cv::Vec3b& c = overlay.at<cv::Vec3b>(y, x);
      c = cv::Vec3b(cv::saturate_cast<std::uint8_t>(c[0] * (1 - 0.6 * p)), cv::saturate_cast<std::uint8_t>(c[1] * (1 - 0.6 * p)),
                    cv::saturate_cast<std::uint8_t>(c[2] * (1 - 0.6 * p) + 255 * 0.6 * p));
    }
  }
  return overlay;
}

void WriteJpegAtomically(const cv::Mat& image, const fs::path& path) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, 90})) throw IoError(path.string() + ": OpenCV could not encode the image as JPEG");
  WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace

SegmentImagesResult SegmentImages(const fs::path& input, const fs::path& output, const SegmentImagesOptions& options,
                                  const ProgressCallback& progress) {
  options.Check();
  std::error_code error;
  if (!fs::exists(input, error)) throw IoError(input.string() + ": no such file or folder (expected a photo, a folder of photos or a video)");
  const Stopwatch clock;
  SegmentImagesResult result;
  result.method = options.segmentation.network.empty() ? "graph cut" : "network " + options.segmentation.network;
  if (!options.segmentation.network.empty()) (void)ReadSegmentationNetwork(options.segmentation.network);

  // Work in a private folder beside the outputs; only whole results are moved into place.
  const bool created = !fs::exists(output, error);
  fs::create_directories(output, error);
  if (error) throw IoError(output.string() + ": cannot create the output folder (" + error.message() + ")");
  const fs::path work = output / (".segment-partial-" + std::to_string(::getpid()));
  fs::remove_all(work, error);
  fs::create_directories(work);
  try {
    std::vector<Item> items;
    if (fs::is_directory(input)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(input)) {
        if (e.is_regular_file() && IsPhotoName(e.path())) files.push_back(e.path());
      }
      std::sort(files.begin(), files.end());
      if (files.empty()) throw FormatError(input.string() + ": no photos in the folder (expected .jpg, .jpeg, .png, .bmp, .tif, .tiff or .webp files)");
      std::set<std::string> names;
      for (const fs::path& f : files) {
        std::string name = f.stem().string();
        if (!names.insert(name).second) name = f.filename().string(), std::replace(name.begin(), name.end(), '.', '_'), names.insert(name);
        items.push_back({f, name, f.string()});
      }
    } else if (IsVideoName(input)) {
      const FrameTable table = ExtractFrames(input, options.frames, work / "frames");
      for (const FrameRecord* f : table.Kept()) {
        items.push_back({work / "frames" / f->file, fs::path(f->file).stem().string(), input.string() + " frame " + std::to_string(f->index)});
      }
      if (items.empty()) throw FormatError(input.string() + ": no sharp frames to segment");
    } else {
      items.push_back({input, input.stem().string(), input.string()});
    }
    // Every photo is checked before any is segmented: a bad one in a folder writes nothing.
    for (const Item& item : items) (void)DecodePhoto(item.file);

    for (std::size_t i = 0; i < items.size(); ++i) {
      const Item& item = items[i];
      const cv::Mat image = DecodePhoto(item.file);
      SegmentedImage s;
      s.name = item.name, s.source = item.source, s.width = image.cols, s.height = image.rows;
      const Stopwatch watch;
      cv::Mat probability;
      if (options.segmentation.network.empty()) {
        probability = SegmentHairInPhoto(image, options.faces, options.segmentation, &s.face);
      } else {
        const HairCues cues = FaceCues(image, options, &s.face);
        s.cropped = !HeadCrop(image.size(), cues, options.segmentation).empty();
        probability = SegmentHair(image, cues, options.segmentation);
      }
      s.seconds = watch.Seconds();
      const cv::Mat mask = probability > 0.5f;
      s.hair_fraction = double(cv::countNonZero(mask)) / double(image.total());
      cv::Mat probability8;
      probability.convertTo(probability8, CV_8U, 255);
      WritePngAtomically(probability8, work / (item.name + "-hair.png"));
      WritePngAtomically(mask, work / (item.name + "-mask.png"));
      if (options.overlay) WriteJpegAtomically(Overlay(image, probability), work / (item.name + "-overlay.jpg"));
      result.images.push_back(s);
      if (progress && !progress(i + 1, items.size())) throw IoError(output.string() + ": stopped before every image was segmented");
    }
    result.seconds = clock.Seconds();

    json report = {{"input", input.string()}, {"method", result.method}, {"seconds", result.seconds}, {"images", json::array()}};
    for (const SegmentedImage& s : result.images) {
      report["images"].push_back({{"name", s.name}, {"source", s.source}, {"width", s.width}, {"height", s.height}, {"face", s.face},
                                  {"cropped", s.cropped}, {"hair_fraction", s.hair_fraction}, {"seconds", s.seconds}});
    }
    WriteFileAtomically(work / "segment.json", report.dump(1) + "\n");
    for (const SegmentedImage& s : result.images) {
      for (const char* suffix : {"-hair.png", "-mask.png", "-overlay.jpg"}) {
        const fs::path from = work / (s.name + suffix);
        if (fs::exists(from)) fs::rename(from, output / (s.name + suffix));
      }
    }
    fs::rename(work / "segment.json", output / "segment.json");
    fs::remove_all(work, error);
  } catch (...) {
    fs::remove_all(work, error);
    // An output folder this call created and left empty is removed too.
    if (created && fs::is_empty(output, error)) fs::remove(output, error);
    throw;
  }
  return result;
}

}  // namespace hair
