// Tests of the reproducible matcher: descriptors matched to their true partners and ambiguous
// ones rejected, the same pairs COLMAP's sequential matcher forms, and COLMAP databases read
// back, with errors that name the database and image.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "base/errors.h"
#include "recon/a_head_shape/feature_matching.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

// `count` random SIFT-like descriptors: unit vectors times 512, clamped to a byte, as COLMAP stores them.
cv::Mat RandomDescriptors(int count, std::mt19937& random) {
  std::uniform_real_distribution<float> uniform(0, 1);
  cv::Mat d(count, 128, CV_8U);
  for (int i = 0; i < count; ++i) {
    std::vector<float> v(128);
    double norm = 0;
    for (float& x : v) x = uniform(random) * uniform(random), norm += double(x) * x;
    for (int k = 0; k < 128; ++k) d.at<std::uint8_t>(i, k) = std::uint8_t(std::min(255.0, std::round(512 * v[std::size_t(k)] / std::sqrt(norm))));
  }
  return d;
}

TEST(FeatureMatching, DescriptorsFindTheirNoisyCopiesAndAmbiguousOnesAreRejected) {
  std::mt19937 random(7);
  const cv::Mat a = RandomDescriptors(300, random);
  // b: a's rows shuffled, each with noise, plus 200 unrelated descriptors.
  std::vector<int> order(300);
  for (int i = 0; i < 300; ++i) order[std::size_t(i)] = i;
  std::shuffle(order.begin(), order.end(), random);
  cv::Mat b = RandomDescriptors(500, random);
  std::uniform_int_distribution<int> noise(-6, 6);
  for (int i = 0; i < 300; ++i) {
    for (int k = 0; k < 128; ++k) b.at<std::uint8_t>(order[std::size_t(i)], k) = std::uint8_t(std::clamp(a.at<std::uint8_t>(i, k) + noise(random), 0, 255));
  }
  // Row 0 of a gets a second, identical partner: the ratio test cannot choose, so no match.
  a.row(0).copyTo(b.row(order[0]));
  const int twin = order[0] == 499 ? 498 : 499;
  a.row(0).copyTo(b.row(twin));
  const auto matches = MatchSiftDescriptors(a, b, FeatureMatchOptions());
  int right = 0, wrong = 0;
  for (const auto& [i, j] : matches) {
    EXPECT_NE(i, 0);
    (order[std::size_t(i)] == j ? right : wrong) += 1;
  }
  EXPECT_GE(right, 290);
  EXPECT_EQ(wrong, 0);
  // In a's order, each row and each partner at most once.
  std::set<int> partners;
  for (std::size_t m = 0; m < matches.size(); ++m) {
    if (m > 0) {
      EXPECT_LT(matches[m - 1].first, matches[m].first);
    }
    EXPECT_TRUE(partners.insert(matches[m].second).second);
  }
  // The same again, and the same the other way round.
  EXPECT_EQ(MatchSiftDescriptors(a, b, FeatureMatchOptions()), matches);
  auto reverse = MatchSiftDescriptors(b, a, FeatureMatchOptions());
  for (auto& [i, j] : reverse) std::swap(i, j);
  std::sort(reverse.begin(), reverse.end());
  EXPECT_EQ(reverse, matches);
  // A stricter distance limit keeps a subset; unrelated descriptors hardly match (the ratio
  // test); no descriptors, no matches.
  FeatureMatchOptions strict;
  strict.max_distance = 0.01;
  const auto fewer = MatchSiftDescriptors(a, b, strict);
  EXPECT_LT(fewer.size(), matches.size());
  for (const auto& m : fewer) EXPECT_TRUE(std::binary_search(matches.begin(), matches.end(), m));
  EXPECT_LE(MatchSiftDescriptors(a, RandomDescriptors(500, random), FeatureMatchOptions()).size(), 9u);
  EXPECT_TRUE(MatchSiftDescriptors(cv::Mat(0, 128, CV_8U), b, FeatureMatchOptions()).empty());
  EXPECT_THROW(MatchSiftDescriptors(cv::Mat(3, 64, CV_8U, cv::Scalar(1)), b, FeatureMatchOptions()), ValueError);
  FeatureMatchOptions bad;
  bad.max_ratio = 1.5;
  EXPECT_THROW(bad.Check(), ValueError);
}

TEST(FeatureMatching, SequentialPairsAreThoseOfColmapsSequentialMatcher) {
  // COLMAP 3.8's sequential_matcher with overlap 6 (quadratic overlap on) matched 217 pairs of the
  // 36-frame end-to-end scene, at frame offsets 1 to 5, 8, 16 and 32.
  const auto pairs = SequentialPairs(36, 6);
  EXPECT_EQ(pairs.size(), 217u);
  std::set<int> offsets;
  for (const auto& [i, j] : pairs) {
    EXPECT_LT(i, j);
    offsets.insert(j - i);
  }
  EXPECT_EQ(offsets, (std::set<int>{1, 2, 3, 4, 5, 8, 16, 32}));
  EXPECT_TRUE(SequentialPairs(1, 6).empty());
  EXPECT_EQ(SequentialPairs(3, 2).size(), 3u);  // (0,1) (0,2) (1,2).
}

TEST(FeatureMatching, LoopClosingPairsJoinTheClipsEnds) {
  // 40 frames of a whole turn, 6 at each end: every one of the first 6 with every one of the last 6.
  const auto pairs = LoopClosingPairs(40, 6);
  EXPECT_EQ(pairs.size(), 36u);
  for (const auto& [i, j] : pairs) {
    EXPECT_LT(i, 6);
    EXPECT_GE(j, 34);
  }
  // Ends that near each other: only pairs at least `overlap` apart (the sequential ones are closer).
  EXPECT_EQ(LoopClosingPairs(8, 6), (std::vector<std::pair<int, int>>{{0, 6}, {0, 7}, {1, 7}}));
  EXPECT_TRUE(LoopClosingPairs(40, 0).empty());
  EXPECT_TRUE(LoopClosingPairs(3, 6).empty());
}

class ColmapDatabase : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() / ("hair_feature_matching_" + std::to_string(::getpid()));
    fs::remove_all(folder_);
    fs::create_directories(folder_);
    path_ = folder_ / "database.db";
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db_), SQLITE_OK);
    Exec("CREATE TABLE images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT NOT NULL UNIQUE, camera_id INTEGER NOT NULL)");
    Exec("CREATE TABLE keypoints (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, cols INTEGER NOT NULL, data BLOB)");
    Exec("CREATE TABLE descriptors (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, cols INTEGER NOT NULL, data BLOB)");
  }
  void TearDown() override {
    sqlite3_close(db_);
    fs::remove_all(folder_);
  }
  void Exec(const std::string& sql) { ASSERT_EQ(sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db_); }
  // An image with `n` keypoints (x = k, y = 2k; `cols` floats each) and descriptors of value k.
  void AddImage(int id, const std::string& name, int n, int cols = 6, int descriptor_bytes = -1) {
    Exec("INSERT INTO images VALUES (" + std::to_string(id) + ", '" + name + "', 1)");
    std::vector<float> keys(std::size_t(n * cols), 0.5f);
    for (int k = 0; k < n; ++k) keys[std::size_t(k * cols)] = float(k), keys[std::size_t(k * cols + 1)] = float(2 * k);
    std::vector<std::uint8_t> descriptors(std::size_t(descriptor_bytes >= 0 ? descriptor_bytes : n * 128));
    for (std::size_t b = 0; b < descriptors.size(); ++b) descriptors[b] = std::uint8_t(b / 128);
    Insert("keypoints", id, n, cols, keys.data(), int(keys.size() * sizeof(float)));
    Insert("descriptors", id, n, 128, descriptors.data(), int(descriptors.size()));
  }
  void Insert(const std::string& table, int id, int rows, int cols, const void* data, int bytes) {
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db_, ("INSERT INTO " + table + " VALUES (?, ?, ?, ?)").c_str(), -1, &s, nullptr), SQLITE_OK);
    sqlite3_bind_int(s, 1, id);
    sqlite3_bind_int(s, 2, rows);
    sqlite3_bind_int(s, 3, cols);
    sqlite3_bind_blob(s, 4, data, bytes, SQLITE_TRANSIENT);
    EXPECT_EQ(sqlite3_step(s), SQLITE_DONE);
    sqlite3_finalize(s);
  }
  fs::path folder_, path_;
  sqlite3* db_ = nullptr;
};

TEST_F(ColmapDatabase, FeaturesReadBackInTheOrderAsked) {
  AddImage(1, "frame-00001.png", 4);
  AddImage(2, "frame-00000.png", 3, 2);
  AddImage(3, "other.png", 5);
  const auto features = ReadColmapFeatures(path_, {"frame-00000.png", "frame-00001.png"});
  ASSERT_EQ(features.size(), 2u);
  ASSERT_EQ(features[0].points.size(), 3u);
  ASSERT_EQ(features[1].points.size(), 4u);
  EXPECT_EQ(features[1].points[3], cv::Point2f(3, 6));
  EXPECT_EQ(features[0].points[2], cv::Point2f(2, 4));
  ASSERT_EQ(features[1].descriptors.rows, 4);
  EXPECT_EQ(features[1].descriptors.at<std::uint8_t>(2, 5), 2);
}

TEST_F(ColmapDatabase, MissingAndMalformedFeaturesNameTheDatabaseAndImage) {
  AddImage(1, "a.png", 4);
  AddImage(2, "short.png", 4, 6, 100);  // 100 descriptor bytes for 4 keypoints.
  try {
    ReadColmapFeatures(path_, {"a.png", "b.png"});
    FAIL() << "a missing image was accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("b.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path_.string()), std::string::npos) << e.what();
  }
  try {
    ReadColmapFeatures(path_, {"short.png"});
    FAIL() << "a short descriptor blob was accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("short.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadColmapFeatures(folder_ / "none.db", {"a.png"}), IoError);
  std::ofstream(folder_ / "notes.db") << "these are notes, not a database, and they go on for a while to fill a page";
  EXPECT_THROW(ReadColmapFeatures(folder_ / "notes.db", {"a.png"}), FormatError);
}

TEST_F(ColmapDatabase, TheMatchListIsCOLMAPsRawFormat) {
  std::mt19937 random(3);
  std::vector<SiftFeatures> features(3);
  const cv::Mat shared = RandomDescriptors(50, random);
  for (SiftFeatures& f : features) {
    cv::vconcat(shared, RandomDescriptors(20, random), f.descriptors);
    f.points.assign(70, cv::Point2f(1, 1));
  }
  const fs::path list = folder_ / "matches.txt";
  const std::size_t total = WriteMatchList({"a.png", "b.png", "c.png"}, features, SequentialPairs(3, 2), FeatureMatchOptions(), list);
  EXPECT_GE(total, 3u * 50u);
  std::ifstream in(list);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "a.png b.png");
  std::getline(in, line);
  EXPECT_EQ(line, "0 0");
  int blank = 0, lines = 0;
  while (std::getline(in, line)) blank += line.empty() ? 1 : 0, ++lines;
  EXPECT_EQ(blank, 3);
  EXPECT_EQ(std::size_t(lines), total - 1 + 3 + 2);  // The other matches, three blank lines, two more headers.
}

}  // namespace
}  // namespace hair
