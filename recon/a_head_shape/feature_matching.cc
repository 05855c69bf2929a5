#include "recon/a_head_shape/feature_matching.h"

#include <sqlite3.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>

#include "base/errors.h"

namespace hair {
namespace fs = std::filesystem;

void FeatureMatchOptions::Check() const {
  if (!(max_distance > 0 && max_distance <= 3.15)) throw ValueError("matching: max_distance must be an angle in (0, pi] radians");
  if (!(max_ratio > 0 && max_ratio <= 1)) throw ValueError("matching: max_ratio must be in (0, 1]");
  if (max_matches < 1) throw ValueError("matching: max_matches must be positive");
}

namespace {

struct DatabaseCloser {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct StatementFinaliser {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Statement = std::unique_ptr<sqlite3_stmt, StatementFinaliser>;

Statement Prepare(sqlite3* db, const fs::path& path, const char* sql) {
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &statement, nullptr) != SQLITE_OK) {
    throw FormatError(path.string() + ": not a COLMAP database (" + sqlite3_errmsg(db) + ")");
  }
  return Statement(statement);
}

// A blob of `rows` x `cols` values of `T` from column `column` of the current row.
template <typename T>
const T* BlobOf(sqlite3_stmt* s, int column, long rows, long cols, const std::string& where) {
  const void* data = sqlite3_column_blob(s, column);
  const long bytes = sqlite3_column_bytes(s, column);
  if (rows < 0 || cols < 0 || bytes != rows * cols * long(sizeof(T)) || (rows > 0 && !data)) {
    throw FormatError(where + ": expected " + std::to_string(rows) + " x " + std::to_string(cols) + " values of " + std::to_string(sizeof(T)) +
                      " bytes, found " + std::to_string(bytes) + " bytes");
  }
  return static_cast<const T*>(data);
}

// For each row of `dots` (a x b dot products), the best column and the best and second-best dot.
struct Best {
  int index = -1;
  float best = 0, second = 0;
};

std::vector<Best> BestPerRow(const cv::Mat& dots) {
  std::vector<Best> out(std::size_t(dots.rows));
  for (int i = 0; i < dots.rows; ++i) {
    const float* row = dots.ptr<float>(i);
    Best& b = out[std::size_t(i)];
    for (int j = 0; j < dots.cols; ++j) {
      if (row[j] > b.best) b.second = b.best, b.best = row[j], b.index = j;
      else if (row[j] > b.second) b.second = row[j];
    }
  }
  return out;
}

}  // namespace

std::vector<SiftFeatures> ReadColmapFeatures(const fs::path& database, const std::vector<std::string>& image_names) {
  if (!fs::is_regular_file(database)) throw IoError(database.string() + ": no such COLMAP database");
  sqlite3* raw = nullptr;
  if (sqlite3_open_v2(database.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string why = raw ? sqlite3_errmsg(raw) : "out of memory";
    sqlite3_close(raw);
    throw IoError(database.string() + ": cannot open the COLMAP database (" + why + ")");
  }
  const std::unique_ptr<sqlite3, DatabaseCloser> db(raw);
  std::map<std::string, std::size_t> position;
  for (std::size_t i = 0; i < image_names.size(); ++i) position[image_names[i]] = i;
  std::vector<SiftFeatures> features(image_names.size());
  std::vector<int> found(image_names.size(), 0);
  const Statement s = Prepare(db.get(), database,
                              "SELECT images.name, keypoints.rows, keypoints.cols, keypoints.data, descriptors.rows, descriptors.cols, descriptors.data "
                              "FROM images JOIN keypoints ON keypoints.image_id = images.image_id JOIN descriptors ON descriptors.image_id = images.image_id");
  int step = 0;
  while ((step = sqlite3_step(s.get())) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(s.get(), 0);
    const std::string name = text ? reinterpret_cast<const char*>(text) : "";
    const auto at = position.find(name);
    if (at == position.end()) continue;
    const std::string where = database.string() + ": image " + name;
    const long key_rows = sqlite3_column_int64(s.get(), 1), key_cols = sqlite3_column_int64(s.get(), 2);
    const long descriptor_rows = sqlite3_column_int64(s.get(), 4), descriptor_cols = sqlite3_column_int64(s.get(), 5);
    if (key_cols != 2 && key_cols != 4 && key_cols != 6) throw FormatError(where + ": keypoints with 2, 4 or 6 columns expected, found " + std::to_string(key_cols));
    if (descriptor_rows != key_rows || (descriptor_rows > 0 && descriptor_cols != 128)) {
      throw FormatError(where + ": one 128-byte descriptor per keypoint expected (" + std::to_string(key_rows) + " keypoints, " + std::to_string(descriptor_rows) +
                        " x " + std::to_string(descriptor_cols) + " descriptors)");
    }
    const float* keys = BlobOf<float>(s.get(), 3, key_rows, key_cols, where + " keypoints");
    const std::uint8_t* descriptors = BlobOf<std::uint8_t>(s.get(), 6, descriptor_rows, descriptor_cols, where + " descriptors");
    SiftFeatures& f = features[at->second];
    f.points.resize(std::size_t(key_rows));
    for (long k = 0; k < key_rows; ++k) {
      f.points[std::size_t(k)] = {keys[k * key_cols], keys[k * key_cols + 1]};
      if (!std::isfinite(f.points[std::size_t(k)].x) || !std::isfinite(f.points[std::size_t(k)].y)) throw FormatError(where + ": keypoint " + std::to_string(k) + " is not finite");
    }
    f.descriptors = cv::Mat(int(descriptor_rows), 128, CV_8U);
    if (descriptor_rows > 0) std::memcpy(f.descriptors.data, descriptors, std::size_t(descriptor_rows) * 128);
    found[at->second] = 1;
  }
  if (step != SQLITE_DONE) throw FormatError(database.string() + ": reading the features failed (" + sqlite3_errmsg(db.get()) + ")");
  for (std::size_t i = 0; i < image_names.size(); ++i) {
    if (!found[i]) throw FormatError(database.string() + ": no features for image " + image_names[i]);
  }
  return features;
}

std::vector<std::pair<int, int>> MatchSiftDescriptors(const cv::Mat& a, const cv::Mat& b, const FeatureMatchOptions& options) {
  options.Check();
  if (a.empty() || b.empty()) return {};
  if (a.type() != CV_8U || b.type() != CV_8U || a.cols != 128 || b.cols != 128) throw ValueError("matching: descriptors must be 8-bit rows of 128");
  cv::Mat fa, fb, dots;
  a.convertTo(fa, CV_32F);
  b.convertTo(fb, CV_32F);
  cv::gemm(fa, fb, 1.0, cv::noArray(), 0.0, dots, cv::GEMM_2_T);
  // COLMAP stores descriptors as unit vectors times 512; their angle is acos(dot / 512^2).
  const auto angle = [](float dot) { return std::acos(std::min(1.0, double(dot) / (512.0 * 512.0))); };
  const auto passes = [&](const Best& m) { return m.index >= 0 && angle(m.best) <= options.max_distance && angle(m.best) < options.max_ratio * angle(m.second); };
  const std::vector<Best> forward = BestPerRow(dots);
  std::vector<Best> backward;
  if (options.cross_check) backward = BestPerRow(dots.t());
  std::vector<std::pair<int, int>> matches;
  for (int i = 0; i < a.rows && int(matches.size()) < options.max_matches; ++i) {
    const Best& m = forward[std::size_t(i)];
    if (!passes(m)) continue;
    if (options.cross_check && (!passes(backward[std::size_t(m.index)]) || backward[std::size_t(m.index)].index != i)) continue;
    matches.emplace_back(i, m.index);
  }
  return matches;
}

std::vector<std::pair<int, int>> SequentialPairs(int count, int overlap) {
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < count; ++i) {
    std::vector<int> after;
    for (int d = 1; d < overlap; ++d) after.push_back(d);
    for (int k = 0; k < overlap && k < 31; ++k) after.push_back(1 << k);
    std::sort(after.begin(), after.end());
    after.erase(std::unique(after.begin(), after.end()), after.end());
    for (int d : after) {
      if (i + d < count) pairs.emplace_back(i, i + d);
    }
  }
  return pairs;
}

std::vector<std::pair<int, int>> LoopClosingPairs(int count, int overlap) {
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < std::min(overlap, count); ++i) {
    for (int j = std::max(count - overlap, i + overlap); j < count; ++j) pairs.emplace_back(i, j);
  }
  return pairs;
}

std::size_t WriteMatchList(const std::vector<std::string>& image_names, const std::vector<SiftFeatures>& features, const std::vector<std::pair<int, int>>& pairs,
                           const FeatureMatchOptions& options, const fs::path& match_list, const ProgressCallback& progress) {
  options.Check();
  if (features.size() != image_names.size()) throw ValueError("matching: one feature set per image is needed");
  std::vector<std::vector<std::pair<int, int>>> matches(pairs.size());
  std::mutex progress_mutex;
  std::size_t done = 0;
  tbb::parallel_for(std::size_t(0), pairs.size(), [&](std::size_t p) {
    const auto [i, j] = pairs[p];
    if (i < 0 || j < 0 || std::size_t(i) >= features.size() || std::size_t(j) >= features.size()) throw ValueError("matching: a pair names an image that is not there");
    matches[p] = MatchSiftDescriptors(features[std::size_t(i)].descriptors, features[std::size_t(j)].descriptors, options);
    if (progress) {
      std::lock_guard lock(progress_mutex);
      progress(++done, pairs.size());
    }
  });
  std::ofstream out(match_list);
  if (!out) throw IoError(match_list.string() + ": cannot write the match list");
  std::size_t total = 0;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    out << image_names[std::size_t(pairs[p].first)] << ' ' << image_names[std::size_t(pairs[p].second)] << '\n';
    for (const auto& [a, b] : matches[p]) out << a << ' ' << b << '\n';
    out << '\n';
    total += matches[p].size();
  }
  out.flush();
  if (!out) throw IoError(match_list.string() + ": writing the match list failed");
  return total;
}

}  // namespace hair
