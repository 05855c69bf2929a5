#include "indexer/index_build.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "base/errors.h"
#include "base/file_io.h"
#include "formats/example_model.h"
#include "formats/strand_formats.h"
#include "index/index_shard.h"
#include "index/oriented_point_kdtree.h"
#include "synth/synth.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

class IndexBuild : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    database_ = fs::temp_directory_path() / ("hair_index_db_" + std::to_string(::getpid()));
    fs::remove_all(database_);
    SynthOptions synth;
    synth.count = 7;
    synth.strands = 300;
    synth.vertices = 16;
    synth.output = database_;
    SynthesizeDatabase(synth);
  }
  static void TearDownTestSuite() { fs::remove_all(database_); }
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hair_index_" + std::to_string(::getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  IndexBuildOptions Options(const fs::path& database, const fs::path& output) const {
    IndexBuildOptions options;
    options.database = database;
    options.output = output;
    options.styles_per_shard = 3;
    return options;
  }
  static std::string Bytes(const fs::path& p) {
    const auto b = ReadFileBytes(p);
    return std::string(b.begin(), b.end());
  }
  static inline fs::path database_;
  fs::path dir_;
};

TEST_F(IndexBuild, IndexesEveryStyleIntoShardsThatVerify) {
  const IndexBuildReport report = BuildIndex(Options(database_, dir_));
  EXPECT_EQ(report.styles_indexed, 7u);
  EXPECT_EQ(report.shards_built, 3);
  EXPECT_TRUE(report.skipped.empty());
  const IndexSummary summary = ReadIndexSummary(dir_);
  EXPECT_EQ(summary.styles, 7u);
  EXPECT_EQ(summary.shards, 3u);
  EXPECT_TRUE(VerifyIndex(dir_).empty());
  const IndexShard last = ReadIndexShard(dir_ / "shard-00002.h5");
  ASSERT_EQ(last.records.size(), 1u);
  EXPECT_EQ(last.records[0].style_id, 6u);
  EXPECT_EQ(last.records[0].strand_count, 300u);
  EXPECT_GT(last.records[0].mesh_area, 0.01f);
}

TEST_F(IndexBuild, AnInterruptedBuildResumedGivesTheSameIndexAsAnUninterruptedOne) {
  BuildIndex(Options(database_, dir_ / "whole"));
  // Stop after four styles (the middle of the second shard), then run again.
  const IndexBuildReport stopped = BuildIndex(Options(database_, dir_ / "resumed"), [](std::size_t done, std::size_t) { return done < 4; });
  EXPECT_TRUE(stopped.interrupted);
  EXPECT_FALSE(fs::exists(dir_ / "resumed" / "index.json"));
  const IndexBuildReport resumed = BuildIndex(Options(database_, dir_ / "resumed"));
  EXPECT_EQ(resumed.shards_kept, 1);
  EXPECT_EQ(resumed.shards_built, 2);
  for (const char* f : {"index.json", "shard-00000.h5", "shard-00001.h5", "shard-00002.h5"}) {
    EXPECT_EQ(Bytes(dir_ / "whole" / f), Bytes(dir_ / "resumed" / f)) << f;
  }
}

TEST_F(IndexBuild, VerifyFindsAFlippedByteAnywhereInAShard) {
  BuildIndex(Options(database_, dir_));
  const fs::path shard = dir_ / "shard-00001.h5";
  const std::string original = Bytes(shard);
  for (std::size_t at : {std::size_t(0), std::size_t(100), original.size() / 3, original.size() / 2, original.size() - 1}) {
    std::string flipped = original;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x20);
    WriteFileAtomically(shard, flipped);
    const auto problems = VerifyIndex(dir_);
    ASSERT_EQ(problems.size(), 1u) << "byte " << at;
    EXPECT_NE(problems[0].find("shard-00001.h5"), std::string::npos) << problems[0];
  }
  WriteFileAtomically(shard, original);
  EXPECT_TRUE(VerifyIndex(dir_).empty());
}

TEST_F(IndexBuild, ACorruptStyleFileIsLeftOutWithItsReasonAndTheRestIsIndexed) {
  const fs::path database = dir_ / "db";
  fs::create_directories(database);
  for (int i = 0; i < 3; ++i) fs::copy_file(database_ / "styles" / ("style-00000" + std::to_string(i) + ".hair"), database / ("s" + std::to_string(i) + ".hair"));
  WriteFileAtomically(database / "s1.hair", "HAIR\x01");  // Cut short.
  WriteFileAtomically(database / "README.txt", "not a strand file");
  const IndexBuildReport report = BuildIndex(Options(database, dir_ / "index"));
  EXPECT_EQ(report.styles_indexed, 2u);
  ASSERT_EQ(report.skipped.size(), 1u);
  EXPECT_EQ(report.skipped[0].path, "s1.hair");
  EXPECT_NE(report.skipped[0].reason.find("byte 4"), std::string::npos) << report.skipped[0].reason;
  EXPECT_TRUE(VerifyIndex(dir_ / "index").empty());
  EXPECT_EQ(ReadIndexSummary(dir_ / "index").skipped, 1u);
}

TEST_F(IndexBuild, RealUscGuideStylesIndex) {
  const char* env = std::getenv("HAIR_SHARED_DATA_DIR");
  const fs::path usc = fs::path(env ? env : HAIR_SHARED_DATA_DIR) / "strands" / "usc_guides";
  if (!fs::exists(usc)) GTEST_SKIP() << "../shared/data is absent";
  IndexBuildOptions options = Options(usc, dir_);
  options.styles_per_shard = 1000;
  const IndexBuildReport report = BuildIndex(options);
  EXPECT_EQ(report.styles_indexed, 343u);
  EXPECT_TRUE(report.skipped.empty());
  // Five guide strands make a rough "mesh" of five thin tubes: small area, few vertices.
  const IndexShard shard = ReadIndexShard(dir_ / "shard-00000.h5");
  for (const StyleRecord& r : shard.records) {
    EXPECT_EQ(r.strand_count, 5u);
    EXPECT_LT(r.mesh_area, 0.15f) << r.source_path;
    EXPECT_TRUE(r.flags & kStyleSparse) << r.source_path;
  }
  EXPECT_EQ(shard.sparse_styles, 343u);
  EXPECT_EQ(ReadIndexSummary(dir_).sparse, 343u);
}

TEST(StyleRecord, SamplesAreCappedByKeepingEveryKthStrandAndFewStrandsAreFlaggedSparse) {
  ExampleModelOptions example;
  example.num_strands = 400;
  const HairModel model = MakeExampleHairModel(example);
  StyleRecordOptions options;
  options.rough_mesh.remove_inner_layer = false;
  options.max_samples = 0;
  const StyleRecord all = ComputeStyleRecord(model, options);
  EXPECT_EQ(all.flags, 0);
  options.max_samples = int(all.samples.size() / 3);
  const StyleRecord capped = ComputeStyleRecord(model, options);
  EXPECT_LE(capped.samples.size(), std::size_t(options.max_samples));
  EXPECT_GT(capped.samples.size(), std::size_t(options.max_samples) / 2);  // The smallest stride that fits.
  // Every kept sample is one of the full set's (whole strands are kept).
  const OrientedPointKdTree tree(all.samples);
  for (std::size_t j = 0; j < capped.samples.size(); ++j) ASSERT_EQ(tree.Nearest(&capped.samples.positions[3 * j]).squared_distance, 0.0f);
  options.sparse_strand_count = 401;
  EXPECT_TRUE(ComputeStyleRecord(model, options).flags & kStyleSparse);
}

TEST(StyleRecord, CoarseSamplesAreAFewHundredOfTheSamplesSpreadOverTheStyle) {
  ExampleModelOptions example;
  example.num_strands = 2000;
  const HairModel model = MakeExampleHairModel(example);
  const OrientedPoints samples = SampleStrandsByArcLength(model, 0.005);
  const OrientedPoints coarse = CoarseSamples(samples, 512);
  EXPECT_LE(coarse.size(), 512u);
  EXPECT_GE(coarse.size(), 300u);  // Steps of 2^(1/4) in cell size land within a factor 1.4 of the limit.
  const OrientedPointKdTree all(samples), few(coarse);
  for (std::size_t j = 0; j < coarse.size(); ++j) ASSERT_EQ(all.Nearest(&coarse.positions[3 * j]).squared_distance, 0.0f);
  // Spread: every sample has a coarse sample with a compatible tangent within a few centimetres.
  for (std::size_t i = 0; i < samples.size(); i += 17) {
    const auto near = few.NearestCompatible(&samples.positions[3 * i], &samples.tangents[3 * i]);
    ASSERT_NE(near.index, OrientedPointKdTree::Neighbour::kNone);
    EXPECT_LT(std::sqrt(near.squared_distance), 0.05f) << "sample " << i;
  }
  EXPECT_EQ(CoarseSamples(samples, 0).size(), 0u);
}

TEST_F(IndexBuild, SlicesBuiltSeparatelyMergeIntoTheSameIndex) {
  BuildIndex(Options(database_, dir_ / "whole"));
  for (int k = 1; k <= 2; ++k) {
    IndexBuildOptions options = Options(database_, dir_ / "sliced");
    options.slice = k;
    options.slices = 2;
    BuildIndex(options);
  }
  EXPECT_FALSE(fs::exists(dir_ / "sliced" / "index.json"));
  EXPECT_THROW(ReadIndexSummary(dir_ / "sliced"), IoError);
  MergeIndexSlices(dir_ / "sliced");
  for (const char* f : {"index.json", "shard-00000.h5", "shard-00001.h5", "shard-00002.h5"}) {
    EXPECT_EQ(Bytes(dir_ / "whole" / f), Bytes(dir_ / "sliced" / f)) << f;
  }
  EXPECT_TRUE(VerifyIndex(dir_ / "sliced").empty());
  // A missing slice is named.
  fs::remove(dir_ / "sliced" / "slice-2-of-2.json");
  try {
    MergeIndexSlices(dir_ / "sliced");
    FAIL() << "expected a FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("slice 2 of 2"), std::string::npos) << e.what();
  }
}

TEST_F(IndexBuild, RejectsBadOptionsAndMissingDatabases) {
  IndexBuildOptions options = Options(dir_ / "absent", dir_ / "out");
  EXPECT_THROW(BuildIndex(options), IoError);
  options.styles_per_shard = 0;
  EXPECT_THROW(BuildIndex(options), ValueError);
  options = Options(database_, dir_ / "out");
  options.slice = 3;
  options.slices = 2;
  EXPECT_THROW(BuildIndex(options), ValueError);
  EXPECT_THROW(ReadIndexSummary(dir_ / "absent"), IoError);
}

}  // namespace
}  // namespace hair
