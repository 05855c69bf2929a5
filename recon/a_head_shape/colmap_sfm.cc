#include "recon/a_head_shape/colmap_sfm.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "base/errors.h"
#include "base/json_file.h"
#include "base/timer.h"
#include "recon/a_head_shape/feature_matching.h"

namespace hair {
namespace fs = std::filesystem;

void ColmapOptions::Check() const {
  if (binary.empty()) throw ValueError("colmap: the binary must be named");
  if (max_features < 64 || max_features > 65536) throw ValueError("colmap: max_features must be in [64, 65536]");
  if (sequential_overlap < 1 || sequential_overlap > 100) throw ValueError("colmap: the sequential overlap must be in [1, 100]");
  if (!(filter_max_reproj_error == 0 || (filter_max_reproj_error >= 0.5 && filter_max_reproj_error <= 20)))
    throw ValueError("colmap: the mapper's filter must be 0 (COLMAP's own) or in [0.5, 20] pixels");
  if (max_image_size < 64) throw ValueError("colmap: max_image_size must be at least 64 pixels");
  if (!(peak_threshold > 0 && peak_threshold < 0.1)) throw ValueError("colmap: the peak threshold must be in (0, 0.1)");
  if (!(focal_length == 0 || (focal_length > 0 && std::isfinite(focal_length)))) throw ValueError("colmap: the focal length must be positive pixels, or 0 to estimate it");
  if (init_min_inliers < 10 || !(init_min_tri_angle > 0 && init_min_tri_angle < 60)) throw ValueError("colmap: bad mapper initialisation thresholds");
  if (abs_pose_min_inliers != 0 && (abs_pose_min_inliers < 6 || abs_pose_min_inliers > 1000))
    throw ValueError("colmap: abs_pose_min_inliers must be 0 (COLMAP's own) or in [6, 1000]");
  if (!(abs_pose_min_inlier_ratio == 0 || (abs_pose_min_inlier_ratio > 0 && abs_pose_min_inlier_ratio < 1)))
    throw ValueError("colmap: abs_pose_min_inlier_ratio must be 0 (COLMAP's own) or in (0, 1)");
  if (loop_overlap < 0 || loop_overlap > 100) throw ValueError("colmap: the loop overlap must be in [0, 100] frames");
  focal_refit.Check();
}

ColmapOptions WideBaselineColmapOptions(const ColmapOptions& base) {
  ColmapOptions wide = base;
  wide.wide_baseline_features = true;
  wide.peak_threshold = std::min(base.peak_threshold, 0.002);
  wide.abs_pose_min_inliers = 15;
  wide.abs_pose_min_inlier_ratio = 0.15;
  wide.loop_overlap = base.sequential_overlap;
  return wide;
}

namespace {

std::string Quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

bool BinaryExists(const std::string& binary) {
  if (binary.find('/') != std::string::npos) return fs::exists(binary);
  return std::system(("command -v " + Quoted(binary) + " >/dev/null 2>&1").c_str()) == 0;
}

double Step(const std::string& binary, const std::string& name, const std::string& arguments, const fs::path& log) {
  const Stopwatch start;
  const std::string command = Quoted(binary) + " " + name + " " + arguments + " >" + Quoted(log.string()) + " 2>&1";
  const int status = std::system(command.c_str());
  if (status != 0) {
    throw IoError("colmap " + name + " failed (status " + std::to_string(status) + "); its output is in " + log.string());
  }
  return start.Seconds();
}

// Lines of a COLMAP text file without comments; empty lines too when `keep_empty` (images.txt
// gives each image two lines, the second empty when it has no 2D points).
std::vector<std::string> DataLines(const fs::path& path, std::vector<int>* line_numbers, bool keep_empty = false) {
  std::ifstream in(path);
  if (!in) throw IoError(path.string() + ": cannot open the COLMAP model file");
  std::vector<std::string> lines;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if ((line.empty() && !keep_empty) || (!line.empty() && line[0] == '#')) continue;
    lines.push_back(line);
    if (line_numbers) line_numbers->push_back(number);
  }
  return lines;
}

// The first line COLMAP prints of its help, which names its version.
std::string ColmapVersion(const std::string& binary) {
  FILE* pipe = popen((Quoted(binary) + " help 2>&1").c_str(), "r");
  if (!pipe) return "";
  char line[256] = {};
  const bool read = std::fgets(line, sizeof line, pipe) != nullptr;
  pclose(pipe);
  std::string version = read ? line : "";
  while (!version.empty() && (version.back() == '\n' || version.back() == '\r' || version.back() == ' ')) version.pop_back();
  return version;
}

}  // namespace

ColmapResult ReadColmapTextModel(const fs::path& model_folder, const std::vector<std::string>& image_names) {
  ColmapResult result;
  result.registered.assign(image_names.size(), 0);
  // cameras.txt: CAMERA_ID MODEL WIDTH HEIGHT PARAMS...
  std::map<int, CameraIntrinsics> cameras;
  {
    std::vector<int> numbers;
    const fs::path file = model_folder / "cameras.txt";
    const auto lines = DataLines(file, &numbers);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::istringstream s(lines[i]);
      int id = 0;
      std::string model;
      CameraIntrinsics k;
      std::vector<double> params;
      s >> id >> model >> k.width >> k.height;
      for (double p; s >> p;) params.push_back(p);
      auto fail = [&](const std::string& what) {
        throw FormatError(file.string() + ":" + std::to_string(numbers[i]) + ": " + what);
      };
      if (k.width <= 0 || k.height <= 0) fail("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS");
      if ((model == "SIMPLE_PINHOLE" || model == "SIMPLE_RADIAL" || model == "RADIAL") && params.size() >= 3) {
        k.fx = k.fy = params[0], k.cx = params[1], k.cy = params[2];
      } else if ((model == "PINHOLE" || model == "OPENCV") && params.size() >= 4) {
        k.fx = params[0], k.fy = params[1], k.cx = params[2], k.cy = params[3];
      } else {
        fail("camera model " + model + " with " + std::to_string(params.size()) + " parameters is not supported");
      }
      if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) && std::isfinite(k.cy))) fail("the focal length must be positive");
      // COLMAP puts the centre of the top-left pixel at (0.5, 0.5), cameras.json at (0, 0).
      k.cx -= 0.5, k.cy -= 0.5;
      cameras[id] = k;
    }
  }
  if (cameras.empty()) throw FormatError((model_folder / "cameras.txt").string() + ": no camera");
  // images.txt: IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then a line of 2D points.
  {
    std::vector<int> numbers;
    const fs::path file = model_folder / "images.txt";
    const auto lines = DataLines(file, &numbers, true);
    std::map<std::string, int> position;
    for (std::size_t i = 0; i < image_names.size(); ++i) position[image_names[i]] = int(i);
    result.rig.intrinsics = cameras.begin()->second;
    for (std::size_t i = 0; i < lines.size(); i += 2) {  // The image line; its points line follows.
      std::istringstream s(lines[i]);
      int id = 0, camera = 0;
      double q[4], t[3];
      std::string name;
      if (!(s >> id >> q[0] >> q[1] >> q[2] >> q[3] >> t[0] >> t[1] >> t[2] >> camera >> name)) {
        if (lines[i].empty() && i + 1 == lines.size()) break;  // A trailing empty line.
        throw FormatError(file.string() + ":" + std::to_string(numbers[i]) + ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
      }
      const auto found = position.find(fs::path(name).filename().string());
      if (found == position.end()) throw FormatError(file.string() + ":" + std::to_string(numbers[i]) + ": image " + name + " is not one of the frames");
      if (!cameras.count(camera)) throw FormatError(file.string() + ":" + std::to_string(numbers[i]) + ": unknown camera " + std::to_string(camera));
      const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (!(std::isfinite(t[0]) && std::isfinite(t[1]) && std::isfinite(t[2]))) {
        throw FormatError(file.string() + ":" + std::to_string(numbers[i]) + ": the translation is not finite");
      }
      if (!(n > 0.5 && n < 2)) throw FormatError(file.string() + ":" + std::to_string(numbers[i]) + ": the rotation is not a unit quaternion");
      const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
      CameraFrame frame;
      frame.file = image_names[std::size_t(found->second)];
      frame.index = found->second;
      frame.world_to_camera = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),     t[0],
                               2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),     t[1],
                               2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y), t[2],
                               0, 0, 0, 1};
      const CameraIntrinsics& k = cameras[camera];
      if (camera != cameras.begin()->first) frame.intrinsics = k;
      result.rig.frames.push_back(frame);
      result.registered[std::size_t(found->second)] = 1;
    }
    std::sort(result.rig.frames.begin(), result.rig.frames.end(), [](const CameraFrame& a, const CameraFrame& b) { return a.index < b.index; });
  }
  // points3D.txt: POINT3D_ID X Y Z R G B ERROR TRACK...
  {
    const auto lines = DataLines(model_folder / "points3D.txt", nullptr);
    double error_sum = 0;
    for (const std::string& line : lines) {
      std::istringstream s(line);
      long id;
      double x, y, z, r, g, b, error;
      if (!(s >> id >> x >> y >> z >> r >> g >> b >> error)) continue;
      result.points.push_back({x, y, z});
      error_sum += error;
    }
    result.num_points = int(result.points.size());
    result.mean_reprojection_error = result.points.empty() ? 0 : error_sum / double(result.points.size());
  }
  return result;
}

namespace {

// The mapper on `work`'s database (features and verified matches in it), the largest model's
// focal length refitted, read back: RunColmap's last steps, and RemapColmap's.
ColmapResult MapMatches(const std::vector<std::string>& names, const fs::path& image_folder, const ColmapOptions& options, const fs::path& work) {
  const std::string threads = options.reproducible ? "1" : std::to_string(options.threads);
  const std::string seed = " --random_seed " + std::to_string(options.random_seed);
  const std::string database = Quoted((work / "database.db").string());
  const fs::path sparse = work / "sparse", text = work / "model";
  fs::create_directories(sparse);
  fs::create_directories(text);
  const double seconds_mapping = Step(options.binary, "mapper",
                                "--database_path " + database + " --image_path " + Quoted(image_folder.string()) + " --output_path " + Quoted(sparse.string()) +
                                    " --Mapper.num_threads " + threads + seed + " --Mapper.ba_refine_principal_point 0" +
                                    (options.focal_length > 0 ? " --Mapper.ba_refine_focal_length 0" : "") +
                                    " --Mapper.init_min_num_inliers " + std::to_string(options.init_min_inliers) +
                                    " --Mapper.init_min_tri_angle " + std::to_string(options.init_min_tri_angle) +
                                    (options.filter_max_reproj_error > 0 ? " --Mapper.filter_max_reproj_error " + std::to_string(options.filter_max_reproj_error) : "") +
                                    (options.abs_pose_min_inliers > 0 ? " --Mapper.abs_pose_min_num_inliers " + std::to_string(options.abs_pose_min_inliers) : "") +
                                    (options.abs_pose_min_inlier_ratio > 0 ? " --Mapper.abs_pose_min_inlier_ratio " + std::to_string(options.abs_pose_min_inlier_ratio) : ""),
                                work / "mapping.log");
  // The largest model (the mapper numbers them 0, 1, ...).
  fs::path best;
  std::uintmax_t best_size = 0;
  for (const auto& entry : fs::directory_iterator(sparse)) {
    const fs::path images_bin = entry.path() / "images.bin";
    if (fs::exists(images_bin) && fs::file_size(images_bin) > best_size) best = entry.path(), best_size = fs::file_size(images_bin);
  }
  if (best.empty()) {
    throw ValueError("colmap: no frame could be registered (too few features match between frames: the person needs texture and the video "
                     "needs overlap between consecutive frames); see " + (work / "mapping.log").string());
  }
  // With the refit, the mapper's model is kept beside the refit one (model_mapped/, model/).
  const bool refit_focal = options.focal_length == 0 && options.focal_refit.trusted_fraction > 0 && options.focal_refit.trusted_fraction < 1;
  const fs::path converted = refit_focal ? work / "model_mapped" : text;
  fs::create_directories(converted);
  Step(options.binary, "model_converter", "--input_path " + Quoted(best.string()) + " --output_path " + Quoted(converted.string()) + " --output_type TXT",
       work / "convert.log");
  FocalRefitReport refit;
  if (refit_focal) {
    ColmapSparseModel sparse_model = ReadColmapSparseModel(converted);
    refit = RefitFocalOnTrustedPoints(sparse_model, options.focal_refit);
    WriteColmapSparseModel(sparse_model, text);
  } else {
    refit.why_not = options.focal_length > 0 ? "the focal length was given" : "off";
  }
  WriteJsonFile(work / "focal_refit.json", refit.ToJson(), 1);
  ColmapResult model = ReadColmapTextModel(text, names);
  model.focal_refit = refit;
  model.seconds_mapping = seconds_mapping;
  model.version = ColmapVersion(options.binary);
  return model;
}

}  // namespace

ColmapResult RunColmap(const std::vector<fs::path>& images, const std::vector<fs::path>& masks, const ColmapOptions& options, const fs::path& work,
                       const ProgressCallback& progress) {
  options.Check();
  if (!BinaryExists(options.binary)) {
    throw IoError("colmap: the binary '" + options.binary + "' was not found (install Debian's colmap package, or pass its path)");
  }
  if (!masks.empty() && masks.size() != images.size()) throw ValueError("colmap: one mask per image is needed");
  fs::remove_all(work);
  const fs::path image_folder = work / "images", mask_folder = work / "masks";
  fs::create_directories(image_folder);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string name = images[i].filename().string();
    names.push_back(name);
    fs::copy_file(images[i], image_folder / name);
    if (options.use_masks && !masks.empty()) {
      fs::create_directories(mask_folder);
      // COLMAP's naming: the mask of "a.png" is "a.png.png"; black pixels are ignored.
      fs::copy_file(masks[i], mask_folder / (name + ".png"));
    }
  }
  const std::string threads = options.reproducible ? "1" : std::to_string(options.threads);
  const std::string seed = " --random_seed " + std::to_string(options.random_seed);
  const std::string database = Quoted((work / "database.db").string());
  ColmapResult result;
  std::string extract = "--database_path " + database + " --image_path " + Quoted(image_folder.string()) +
                        " --ImageReader.single_camera 1 --ImageReader.camera_model SIMPLE_PINHOLE --SiftExtraction.use_gpu 0" +
                        " --SiftExtraction.num_threads " + threads + " --SiftExtraction.max_num_features " + std::to_string(options.max_features) +
                        " --SiftExtraction.max_image_size " + std::to_string(options.max_image_size) +
                        " --SiftExtraction.peak_threshold " + std::to_string(options.peak_threshold);
  if (options.use_masks && !masks.empty()) extract += " --ImageReader.mask_path " + Quoted(mask_folder.string());
  if (options.wide_baseline_features) extract += " --SiftExtraction.domain_size_pooling 1 --SiftExtraction.estimate_affine_shape 1";
  if (options.focal_length > 0) {
    // SIMPLE_PINHOLE's f, cx, cy with COLMAP's pixel-centre convention (the image centre).
    const cv::Mat first = cv::imread(images.front().string(), cv::IMREAD_UNCHANGED);
    if (first.empty()) throw IoError(images.front().string() + ": cannot read the frame");
    extract += " --ImageReader.camera_params " + std::to_string(options.focal_length) + "," + std::to_string(0.5 * first.cols) + "," + std::to_string(0.5 * first.rows);
  }
  extract += seed;
  result.seconds_features = Step(options.binary, "feature_extractor", extract, work / "features.log");
  if (progress && !progress(1, 3)) throw StoppedError("colmap: stopped");
  const std::string matching_options = " --SiftMatching.use_gpu 0 --SiftMatching.num_threads " + threads + seed;
  const Stopwatch matching_start;
  if (options.reproducible) {
    // COLMAP's own matcher is not reproducible (recon/feature_matching.h): the features it
    // extracted are matched exactly here, in the pairs its sequential matcher forms, and COLMAP
    // verifies them geometrically.
    std::vector<std::pair<int, int>> pairs = SequentialPairs(int(names.size()), options.sequential_overlap);
    for (const auto& pair : LoopClosingPairs(int(names.size()), options.loop_overlap)) pairs.push_back(pair);
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    const std::vector<SiftFeatures> features = ReadColmapFeatures(work / "database.db", names);
    const fs::path match_list = work / "matches.txt";
    WriteMatchList(names, features, pairs, FeatureMatchOptions(), match_list);
    Step(options.binary, "matches_importer", "--database_path " + database + " --match_list_path " + Quoted(match_list.string()) + " --match_type raw" + matching_options,
         work / "matching.log");
  } else {
    Step(options.binary, "sequential_matcher",
         "--database_path " + database + matching_options + " --SequentialMatching.overlap " + std::to_string(options.sequential_overlap) +
             " --SequentialMatching.loop_detection 0",
         work / "matching.log");
    // The loop's pairs, which the sequential matcher does not form, matched here.
    const std::vector<std::pair<int, int>> loop = LoopClosingPairs(int(names.size()), options.loop_overlap);
    std::vector<std::pair<int, int>> new_pairs;
    const std::vector<std::pair<int, int>> sequential = SequentialPairs(int(names.size()), options.sequential_overlap);
    for (const auto& pair : loop) {
      if (std::find(sequential.begin(), sequential.end(), pair) == sequential.end()) new_pairs.push_back(pair);
    }
    if (!new_pairs.empty()) {
      const fs::path match_list = work / "loop_matches.txt";
      WriteMatchList(names, ReadColmapFeatures(work / "database.db", names), new_pairs, FeatureMatchOptions(), match_list);
      Step(options.binary, "matches_importer", "--database_path " + database + " --match_list_path " + Quoted(match_list.string()) + " --match_type raw" + matching_options,
           work / "loop_matching.log");
    }
  }
  result.seconds_matching = matching_start.Seconds();
  if (progress && !progress(2, 3)) throw StoppedError("colmap: stopped");
  ColmapResult model = MapMatches(names, image_folder, options, work);
  if (progress) progress(3, 3);
  model.seconds_features = result.seconds_features, model.seconds_matching = result.seconds_matching;
  return model;
}

ColmapResult RemapColmap(const std::vector<std::string>& image_names, const fs::path& matched_work, const ColmapOptions& options, const fs::path& work) {
  options.Check();
  if (!BinaryExists(options.binary)) {
    throw IoError("colmap: the binary '" + options.binary + "' was not found (install Debian's colmap package, or pass its path)");
  }
  if (!fs::is_regular_file(matched_work / "database.db")) throw IoError((matched_work / "database.db").string() + ": no COLMAP database to map again");
  fs::remove_all(work);
  fs::create_directories(work);
  fs::copy_file(matched_work / "database.db", work / "database.db");
  return MapMatches(image_names, matched_work / "images", options, work);
}

}  // namespace hair
