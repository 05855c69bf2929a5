#include "synth/synth.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "formats/strand_formats.h"
#include "indexer/contact_sheet.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

class Synth : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hair_synth_" + std::to_string(::getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  SynthOptions Small(const fs::path& out) const {
    SynthOptions options;
    options.count = 6;
    options.strands = 300;
    options.vertices = 12;
    options.seed = 9;
    options.output = out;
    return options;
  }
  static std::string Bytes(const fs::path& path) {
    const auto bytes = ReadFileBytes(path);
    return std::string(bytes.begin(), bytes.end());
  }
  fs::path dir_;
};

TEST_F(Synth, WritesHeadStylesAndAManifestWhoseChecksumsMatch) {
  const SynthReport report = SynthesizeDatabase(Small(dir_));
  EXPECT_EQ(report.generated, 6);
  EXPECT_FALSE(report.interrupted);
  for (const char* f : {"head/head.obj", "head/roots.obj", "head/head.json", "manifest.json"}) EXPECT_TRUE(fs::exists(dir_ / f)) << f;
  const auto manifest = nlohmann::json::parse(Bytes(dir_ / "manifest.json"));
  ASSERT_EQ(manifest["styles"].size(), 6u);
  EXPECT_EQ(manifest["strands"], 300);
  for (const auto& row : manifest["styles"]) {
    const auto bytes = ReadFileBytes(dir_ / row["file"].get<std::string>());
    EXPECT_EQ(row["checksum"], ChecksumHex(Checksum64(bytes)));
    const HairModel model = ReadCemYukselHair(bytes, row["file"]);
    EXPECT_EQ(model.num_strands(), 300u);
    EXPECT_EQ(model.num_points(), 300u * 12u);
    EXPECT_TRUE(row["parameters"].contains("category"));
  }
  const auto head = nlohmann::json::parse(Bytes(dir_ / "head/head.json"));
  EXPECT_EQ(head["landmarks"].size(), 66u);
}

TEST_F(Synth, ParallelAndSerialRunsGiveIdenticalFiles) {
  SynthOptions serial = Small(dir_ / "serial");
  serial.jobs = 1;
  SynthOptions parallel = Small(dir_ / "parallel");
  parallel.jobs = 2;
  SynthesizeDatabase(serial);
  SynthesizeDatabase(parallel);
  EXPECT_EQ(Bytes(dir_ / "serial/manifest.json"), Bytes(dir_ / "parallel/manifest.json"));
  for (int i = 0; i < 6; ++i) {
    const std::string name = "styles/style-00000" + std::to_string(i) + ".hair";
    EXPECT_EQ(Bytes(dir_ / "serial" / name), Bytes(dir_ / "parallel" / name)) << name;
  }
}

TEST_F(Synth, ResumeKeepsValidFilesAndRegeneratesMissingOrCorruptOnes) {
  SynthesizeDatabase(Small(dir_));
  const std::string manifest = Bytes(dir_ / "manifest.json");
  const std::string style3 = Bytes(dir_ / "styles/style-000003.hair");
  fs::remove(dir_ / "styles/style-000001.hair");
  fs::resize_file(dir_ / "styles/style-000003.hair", 1000);  // As if cut short by a full disk.
  const SynthReport report = SynthesizeDatabase(Small(dir_));
  EXPECT_EQ(report.kept, 4);
  EXPECT_EQ(report.generated, 2);
  EXPECT_EQ(Bytes(dir_ / "styles/style-000003.hair"), style3);
  EXPECT_EQ(Bytes(dir_ / "manifest.json"), manifest);
}

TEST_F(Synth, AStopRequestLeavesCompleteFilesAndNoManifest) {
  const SynthReport report = SynthesizeDatabase(Small(dir_), [](std::size_t done, std::size_t) { return done < 2; });
  EXPECT_TRUE(report.interrupted);
  EXPECT_FALSE(fs::exists(dir_ / "manifest.json"));
  for (const auto& entry : fs::directory_iterator(dir_ / "styles")) {
    EXPECT_EQ(entry.path().extension(), ".hair") << entry.path();  // No temporaries left.
    EXPECT_NO_THROW(ReadHairModel(entry.path()));
  }
  // A rerun completes the database.
  const SynthReport resumed = SynthesizeDatabase(Small(dir_));
  EXPECT_FALSE(resumed.interrupted);
  EXPECT_EQ(resumed.kept + resumed.generated, 6);
  EXPECT_GE(resumed.kept, 2);
}

TEST_F(Synth, ContactSheetShowsEveryStyle) {
  SynthesizeDatabase(Small(dir_));
  ContactSheetOptions options;
  options.grid = 2;
  options.thumbnail = 64;
  WriteDatabaseContactSheet(dir_, dir_ / "sheet.png", options);
  const cv::Mat image = cv::imread((dir_ / "sheet.png").string());
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 128);
  EXPECT_EQ(image.rows, 2 * (64 + 16));
  // Every thumbnail has hair-dark pixels on its light background.
  for (int cell = 0; cell < 4; ++cell) {
    const cv::Mat thumbnail = image(cv::Rect((cell % 2) * 64, (cell / 2) * 80, 64, 64));
    int dark = 0;
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 64; ++x) dark += thumbnail.at<cv::Vec3b>(y, x)[0] < 90;
    }
    EXPECT_GT(dark, 20) << "thumbnail " << cell;
  }
}

TEST_F(Synth, RefusesToResumeIntoADatabaseMadeWithOtherSettings) {
  SynthesizeDatabase(Small(dir_));
  SynthOptions other = Small(dir_);
  other.vertices = 13;
  EXPECT_THROW(SynthesizeDatabase(other), ValueError);
  other = Small(dir_);
  other.seed = 10;
  EXPECT_THROW(SynthesizeDatabase(other), ValueError);
  SynthOptions more = Small(dir_);
  more.count = 8;  // More styles of the same settings: a resume.
  EXPECT_EQ(SynthesizeDatabase(more).kept, 6);
}

TEST_F(Synth, RejectsBadOptions) {
  SynthOptions options = Small(dir_);
  options.vertices = 1;
  EXPECT_THROW(SynthesizeDatabase(options), ValueError);
  options = Small("");
  EXPECT_THROW(SynthesizeDatabase(options), ValueError);
}

}  // namespace
}  // namespace hair
