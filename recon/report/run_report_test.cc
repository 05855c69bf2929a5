#include "recon/report/run_report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/json_file.h"
#include "formats/camera_geometry.h"
#include "formats/cameras.h"
#include "formats/example_model.h"
#include "formats/image_files.h"
#include "formats/strand_formats.h"
#include <nlohmann/json.hpp>

namespace hair {
namespace {

namespace fs = std::filesystem;

std::string Text(const fs::path& path) {
  const std::vector<std::uint8_t> bytes = ReadFileBytes(path);
  return {bytes.begin(), bytes.end()};
}

// A small run folder as `hairrecon run` leaves it: run.json with a warning, two cameras looking at
// an example hair model, their frames and hair masks, the hair and the query strands.
class RunReport : public ::testing::Test {
 protected:
  void SetUp() override {
    run_ = fs::temp_directory_path() / ("hair_run_report_test_" + std::to_string(::getpid()));
    fs::remove_all(run_);
    fs::create_directories(run_ / "frames");
    fs::create_directories(run_ / "hair_masks");
    CameraRig rig;
    rig.intrinsics = {160, 120, 150, 150, 79.5, 59.5};
    for (int i = 0; i < 2; ++i) {
      CameraFrame frame;
      frame.file = "frames/" + NumberedPngName("frame", i);
      frame.index = i, frame.time = 0.1 * i;
      frame.world_to_camera = LookAt({0.2 * i, 1.72, 0.6}, {0, 1.72, 0});  // The example model sits at the head centre.
      rig.frames.push_back(frame);
      cv::imwrite((run_ / frame.file).string(), cv::Mat(120, 160, CV_8UC3, cv::Scalar(90, 120, 150)));
      cv::Mat mask(120, 160, CV_8U, cv::Scalar(0));
      mask(cv::Rect(40, 20, 80, 60)).setTo(255);
      cv::imwrite((run_ / "hair_masks" / NumberedPngName("hair", i)).string(), mask);
    }
    WriteCamerasJson(rig, run_ / "cameras.json");
    ExampleModelOptions hair;
    hair.num_strands = 200;
    WriteHairModel(MakeExampleHairModel(hair), run_ / "hair.hair", StrandFormat::kCemYukselHair);
    hair.num_strands = 10;
    WriteHairModel(MakeExampleHairModel(hair), run_ / "query_strands.ply", StrandFormat::kPly);
    const nlohmann::json run = {{"video", "/videos/me & my <hair>.mp4"}, {"registered", 2}, {"coverage_degrees", 20.0},
                                {"warnings", {"views span only 20 degrees: the hull is a long cone"}},
                                {"stages", {{{"name", "frames"}, {"seconds", 0.5}, {"reused", false}}}},
                                {"hair", {{"warnings", {"X_h <is> empty & retrieval prunes by the strands"}}, {"stages", nlohmann::json::array()}}}};
    WriteJsonFile(run_ / "run.json", run, 1);
  }
  void TearDown() override { fs::remove_all(run_); }
  fs::path run_;
};

TEST_F(RunReport, ShowsTheFramesBesideTheOutputTheWarningsEscapedAndThe3dLayers) {
  RunReportOptions options;
  options.three_js = run_ / "no-three.min.js";  // Absent: the page says the 3D view is off.
  const RunReportResult r = WriteRunReport(run_, options);
  EXPECT_EQ(r.frames, 2u);
  EXPECT_EQ(r.styles, 0u);  // No retrieval.json: said in a note.
  EXPECT_FALSE(r.viewer);
  const std::string html = Text(run_ / "report.html");
  EXPECT_NE(html.find("me &amp; my &lt;hair&gt;.mp4"), std::string::npos);
  EXPECT_NE(html.find("warning: views span only 20 degrees"), std::string::npos);
  EXPECT_NE(html.find("warning: X_h &lt;is&gt; empty &amp; retrieval"), std::string::npos);
  EXPECT_EQ(html.find("<is>"), std::string::npos);
  EXPECT_NE(html.find("no retrieval.json"), std::string::npos);
  EXPECT_NE(html.find("three.js not found"), std::string::npos);
  for (const char* file : {"frame-0.jpg", "frame-0-output.jpg", "frame-0-hair.jpg", "frame-1-output.jpg", "viewer-data.js", "report-viewer.js"})
    EXPECT_TRUE(fs::exists(run_ / "report" / file)) << file;
  // The output drawn from the frame's camera shows the hair: part of the picture differs from its
  // corner, the background (the example model's 200 thin strands: 6.6% measured; blank: 0).
  const cv::Mat drawn = cv::imread((run_ / "report" / "frame-0-output.jpg").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(drawn.cols, 320);
  cv::Mat differs;
  cv::absdiff(drawn, cv::Scalar(drawn.at<std::uint8_t>(0, 0)), differs);
  EXPECT_GT(cv::countNonZero(differs > 30), drawn.total() / 33);
  const std::string data = Text(run_ / "report" / "viewer-data.js");
  EXPECT_NE(data.find("\"hair\""), std::string::npos);
  EXPECT_NE(data.find("\"query\""), std::string::npos);
  EXPECT_NE(data.find("\"cameras\""), std::string::npos);
  EXPECT_GT(r.bytes, 1000u);
  // Nothing temporary left beside it.
  for (const auto& entry : fs::directory_iterator(run_)) EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
}

TEST_F(RunReport, CopiesThreeJsWhenItIsThereAndIsRebuiltInPlace) {
  RunReportOptions options;
  options.three_js = run_ / "three.min.js";
  WriteFileAtomically(options.three_js, "window.THREE = {};\n");
  EXPECT_TRUE(WriteRunReport(run_, options).viewer);
  EXPECT_TRUE(fs::exists(run_ / "report" / "three.min.js"));
  EXPECT_NE(Text(run_ / "report.html").find("<script src=\"report/three.min.js\">"), std::string::npos);
  options.frames = 1;
  EXPECT_EQ(WriteRunReport(run_, options).frames, 1u);
  EXPECT_FALSE(fs::exists(run_ / "report" / "frame-1.jpg"));  // report/ replaced as a whole.
}

TEST_F(RunReport, AFolderThatIsNotARunIsAnErrorThatSaysSo) {
  EXPECT_THROW(WriteRunReport(run_ / "nowhere"), IoError);
  fs::remove(run_ / "run.json");
  try {
    WriteRunReport(run_);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("run.json"), std::string::npos) << e.what();
  }
  WriteFileAtomically(run_ / "run.json", "{\"video\": ");
  EXPECT_THROW(WriteRunReport(run_), FormatError);
  EXPECT_FALSE(fs::exists(run_ / "report.html"));
  RunReportOptions bad;
  bad.frame_width = 0;
  EXPECT_THROW(bad.Check(), ValueError);
}

}  // namespace
}  // namespace hair
