#include "recon/b_strands_2d/hair_training_crops.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/errors.h"
#include "formats/cameras.h"
#include "formats/image_files.h"

namespace hair {

int WriteHairTrainingCrops(const std::filesystem::path& scene, const std::filesystem::path& output,
                           const HairSegmentationOptions& options, int every) {
  if (every < 1) throw ValueError("training crops: every must be at least 1");
  options.Check();
  const CameraRig rig = ReadCamerasJson(scene / "cameras.json");
  const std::string name = scene.filename().string();
  std::filesystem::create_directories(output / "images");
  std::filesystem::create_directories(output / "masks");
  int pairs = 0;
  for (std::size_t f = 0; f < rig.frames.size(); f += std::size_t(every)) {
    const cv::Mat image = ReadImageFile(scene / rig.frames[f].file, cv::IMREAD_COLOR);
    const cv::Mat truth = ReadImageFile(scene / "truth" / NumberedPngName("hair", long(f)), cv::IMREAD_GRAYSCALE);
    if (truth.size() != image.size()) {
      throw FormatError((scene / "truth" / NumberedPngName("hair", long(f))).string() + ": expected a mask of the frame's size " +
                        std::to_string(image.cols) + " x " + std::to_string(image.rows));
    }
    HairCues cues;
    ProjectCranium(rig, f, cues);
    const cv::Rect2d crop = HeadCrop(image.size(), cues, options);
    const std::string file = NumberedPngName(name.c_str(), long(f));
    WritePngAtomically(HeadCropPixels(image, crop), output / "images" / file);
    WritePngAtomically(HeadCropPixels(truth > 127, crop), output / "masks" / file);
    ++pairs;
  }
  return pairs;
}

}  // namespace hair
