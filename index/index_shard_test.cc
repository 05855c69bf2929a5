#include "index/index_shard.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <thread>

#include "base/errors.h"
#include "base/file_io.h"
#include "index/oriented_point_kdtree.h"
#include "index/stored_kdtree.h"
#include "indexer/style_record_builder.h"
#include "synth/hairstyle_generator.h"
#include "synth/test_head.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

void ExpectWithinHalfAStep(const std::vector<float>& read, const std::vector<float>& written, const std::array<float, 6>& box) {
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    const int k = int(i % 3);
    const double step = (double(box[3 + k]) - box[k]) / 65535.0;
    ASSERT_LE(std::abs(double(read[i]) - written[i]), 0.5 * step + 1e-6) << "value " << i;
  }
}

class Shard : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hair_shard_" + std::to_string(::getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static IndexShard SmallShard() {
    IndexShard shard;
    shard.build_parameters = R"({"voxel_size": 0.006})";
    shard.inputs_signature = "abc";
    shard.skipped = "[]";
    HairGrowthOptions growth;
    growth.vertices_per_strand = 12;
    for (std::uint64_t i = 0; i < 3; ++i) {
      StyleRecord record = ComputeStyleRecord(GrowHairstyle(testing::TestHead(), DefaultDatabaseStyle(1, i + 2), growth), StyleRecordOptions());
      record.style_id = 100 + i;
      record.source_path = "styles/style-" + std::to_string(i) + ".hair";
      record.content_hash = 0x1234567890abcdefull + i;
      shard.records.push_back(std::move(record));
    }
    return shard;
  }
  fs::path dir_;
};

TEST_F(Shard, RoundTripKeepsEveryField) {
  const IndexShard shard = SmallShard();
  ASSERT_GT(shard.records[0].rough_mesh.num_faces(), 100u);
  ASSERT_GT(shard.records[0].samples.size(), 100u);
  WriteIndexShard(dir_ / "shard-00000.h5", shard);
  const IndexShard back = ReadIndexShard(dir_ / "shard-00000.h5");
  EXPECT_EQ(back.version, kIndexShardVersionCurrent);
  EXPECT_EQ(back.build_parameters, shard.build_parameters);
  EXPECT_EQ(back.inputs_signature, "abc");
  ASSERT_EQ(back.records.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const StyleRecord& a = shard.records[i];
    const StyleRecord& b = back.records[i];
    EXPECT_EQ(b.style_id, a.style_id);
    EXPECT_EQ(b.source_path, a.source_path);
    EXPECT_EQ(b.content_hash, a.content_hash);
    EXPECT_EQ(b.mesh_bounds, a.mesh_bounds);
    EXPECT_EQ(b.strand_bounds, a.strand_bounds);
    EXPECT_EQ(b.mesh_area, a.mesh_area);
    EXPECT_EQ(b.mesh_voxel_size, a.mesh_voxel_size);
    EXPECT_EQ(b.strand_count, a.strand_count);
    EXPECT_EQ(b.rough_mesh.faces, a.rough_mesh.faces);
    // Quantised storage: positions within half a step of extent / 65535, tangents within a degree.
    ExpectWithinHalfAStep(b.rough_mesh.vertices, a.rough_mesh.vertices, a.mesh_bounds);
    // The samples come back in stored k-d tree order: each is matched to the written one nearest
    // it, and every written one is matched once.
    ASSERT_EQ(b.samples.tangents.size(), a.samples.tangents.size());
    EXPECT_EQ(StoredKdTree(b.samples).CheckOrder(), "");
    const OrientedPointKdTree written(a.samples);
    std::vector<float> matched_positions(a.samples.positions.size());
    std::set<std::uint32_t> matched;
    for (std::size_t j = 0; j < b.samples.size(); ++j) {
      const std::uint32_t k = written.Nearest(&b.samples.positions[3 * j]).index;
      matched.insert(k);
      std::copy_n(&a.samples.positions[3 * std::size_t(k)], 3, &matched_positions[3 * j]);
    }
    EXPECT_EQ(matched.size(), a.samples.size());
    ExpectWithinHalfAStep(b.samples.positions, matched_positions, a.strand_bounds);
    for (std::size_t j = 0; j < b.samples.size(); ++j) {
      const float* u = &a.samples.tangents[3 * std::size_t(written.Nearest(&b.samples.positions[3 * j]).index)];
      const float* v = &b.samples.tangents[3 * j];
      ASSERT_GT(u[0] * v[0] + u[1] * v[1] + u[2] * v[2], std::cos(1.0 * M_PI / 180)) << "sample " << j;
      ASSERT_NEAR(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], 1.0f, 1e-5f);
    }
  }
}

TEST_F(Shard, PerStyleReaderGivesWhatTheBulkReaderGives) {
  WriteIndexShard(dir_ / "shard.h5", SmallShard());
  const IndexShard bulk = ReadIndexShard(dir_ / "shard.h5");
  const IndexShardReader reader(dir_ / "shard.h5");
  ASSERT_EQ(reader.size(), bulk.records.size());
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const StyleRecord& a = bulk.records[i];
    const StyleRecord& m = reader.metadata().records[i];
    EXPECT_EQ(m.style_id, a.style_id);
    EXPECT_EQ(m.source_path, a.source_path);
    EXPECT_EQ(m.mesh_bounds, a.mesh_bounds);
    EXPECT_TRUE(m.samples.positions.empty());  // Metadata only.
    EXPECT_EQ(reader.sample_count(i), a.samples.size());
    const OrientedPoints samples = reader.ReadSamples(i);
    EXPECT_EQ(samples.positions, a.samples.positions);
    EXPECT_EQ(samples.tangents, a.samples.tangents);
    const TriangleMesh mesh = reader.ReadRoughMesh(i);
    EXPECT_EQ(mesh.vertices, a.rough_mesh.vertices);
    EXPECT_EQ(mesh.faces, a.rough_mesh.faces);
  }
  EXPECT_THROW(IndexShardReader(dir_ / "absent.h5"), IoError);
}

// The reader reads samples straight from the file's chunks (5,461 rows each), outside HDF5's lock:
// styles that straddle chunks, read by several threads at once, must come back as HDF5 reads them.
TEST_F(Shard, ConcurrentReadsAcrossChunksGiveWhatTheBulkReaderGives) {
  WriteIndexShard(dir_ / "shard.h5", SmallShard());
  const IndexShard bulk = ReadIndexShard(dir_ / "shard.h5");
  const IndexShardReader reader(dir_ / "shard.h5");
  std::size_t rows = 0;
  for (std::size_t i = 0; i < reader.size(); ++i) rows += reader.sample_count(i);
  ASSERT_GT(rows, 2u * 5461u);  // At least three chunks.
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 20; ++round) {
        const std::size_t i = std::size_t(t + round) % reader.size();
        const OrientedPoints samples = reader.ReadSamples(i);
        if (samples.positions != bulk.records[i].samples.positions || samples.tangents != bulk.records[i].samples.tangents) ++mismatches[std::size_t(t)];
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(mismatches, std::vector<int>(4, 0));
}

TEST_F(Shard, TheSameShardGivesTheSameBytes) {
  const IndexShard shard = SmallShard();
  WriteIndexShard(dir_ / "a.h5", shard);
  WriteIndexShard(dir_ / "b.h5", shard);
  EXPECT_EQ(ReadFileBytes(dir_ / "a.h5"), ReadFileBytes(dir_ / "b.h5"));
}

TEST_F(Shard, BadFilesAreRejectedWithTheirPath) {
  EXPECT_THROW(ReadIndexShard(dir_ / "absent.h5"), IoError);
  WriteFileAtomically(dir_ / "text.h5", "not hdf5 at all");
  EXPECT_THROW(ReadIndexShard(dir_ / "text.h5"), FormatError);
  WriteIndexShard(dir_ / "whole.h5", SmallShard());
  const auto bytes = ReadFileBytes(dir_ / "whole.h5");
  for (std::size_t cut : {bytes.size() / 2, bytes.size() - 100, std::size_t(600)}) {
    WriteFileAtomically(dir_ / "cut.h5", std::string_view(reinterpret_cast<const char*>(bytes.data()), cut));
    EXPECT_THROW(ReadIndexShard(dir_ / "cut.h5"), FormatError) << "cut at " << cut;
  }
}

}  // namespace
}  // namespace hair
