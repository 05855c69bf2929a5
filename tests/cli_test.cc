// hairindex and hairrecon as a user runs them: exit codes, outputs, and no partial files.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "base/errors.h"
#include "base/file_io.h"
#include "formats/cameras.h"
#include "formats/strand_formats.h"
#include "tests/run_shell.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

using Result = ShellResult;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hair_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  Result Hairindex(const std::string& args) const { return RunShell(std::string(HAIRINDEX_BINARY) + " " + args); }
  Result Hairrecon(const std::string& args) const { return RunShell(std::string(HAIRRECON_BINARY) + " " + args); }
  std::size_t FileCount() const { return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator())); }
  fs::path dir_;
};

TEST_F(Cli, UsageErrorsExitWithTwoAndHelpWithZero) {
  EXPECT_EQ(Hairindex("").exit_code, kExitUsage);
  EXPECT_EQ(Hairindex("no-such-command").exit_code, kExitUsage);
  EXPECT_EQ(Hairindex("convert").exit_code, kExitUsage);
  EXPECT_EQ(Hairindex("stats --no-such-flag x").exit_code, kExitUsage);
  const Result help = Hairindex("help");
  EXPECT_EQ(help.exit_code, kExitOk);
  EXPECT_NE(help.output.find("convert"), std::string::npos);
  EXPECT_EQ(Hairindex("convert --help").exit_code, kExitOk);
  EXPECT_EQ(Hairrecon("").exit_code, kExitUsage);
  EXPECT_EQ(Hairrecon("help").exit_code, kExitOk);
}

TEST_F(Cli, ExampleConvertsToEveryWritableFormatAndStatsAgree) {
  ASSERT_EQ(Hairindex("example " + Path("model.hair") + " --strands 300 --vertices 20").exit_code, kExitOk);
  for (const char* ext : {"data", "hair", "ply", "obj", "usda"}) {
    const std::string out = Path(std::string("copy.") + ext);
    const Result convert = Hairindex("convert " + Path("model.hair") + " " + out);
    ASSERT_EQ(convert.exit_code, kExitOk) << convert.output;
    const Result stats = Hairindex("stats --json " + out);
    ASSERT_EQ(stats.exit_code, kExitOk) << stats.output;
    const auto json = nlohmann::json::parse(stats.output);
    EXPECT_EQ(json["strands"], 300) << ext;
    EXPECT_EQ(json["points"], 300 * 20) << ext;
    EXPECT_EQ(json["format"], ext);
    EXPECT_GT(json["strand_length"]["mean"].get<double>(), 0.1);
  }
  std::string why;
  EXPECT_TRUE(SameGeometry(ReadHairModel(Path("model.hair")), ReadHairModel(Path("copy.usda")), 0.0f, &why)) << why;
}

TEST_F(Cli, ConvertScalesUnits) {
  ASSERT_EQ(Hairindex("example " + Path("m.data") + " --strands 10").exit_code, kExitOk);
  ASSERT_EQ(Hairindex("convert --scale 1000 " + Path("m.data") + " " + Path("mm.data")).exit_code, kExitOk);
  const HairModel metres = ReadHairModel(Path("m.data"));
  const HairModel millimetres = ReadHairModel(Path("mm.data"));
  ASSERT_EQ(metres.points.size(), millimetres.points.size());
  EXPECT_NEAR(millimetres.points[1], 1000.0f * metres.points[1], 1e-2f);
}

TEST_F(Cli, BadInputMapsToDocumentedExitCodesAndLeavesNoOutput) {
  EXPECT_EQ(Hairindex("stats " + Path("absent.hair")).exit_code, kExitIoError);
  {
    std::ofstream garbage(Path("garbage.hair"), std::ios::binary);
    garbage << "HAIR\x05";  // A header cut short inside the strand count.
  }
  const Result bad = Hairindex("convert " + Path("garbage.hair") + " " + Path("out.data"));
  EXPECT_EQ(bad.exit_code, kExitFormatError);
  EXPECT_NE(bad.output.find("garbage.hair: byte 4: expected strand count"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(Path("out.data")));
  ASSERT_EQ(Hairindex("example " + Path("m.data") + " --strands 5").exit_code, kExitOk);
  EXPECT_EQ(Hairindex("convert " + Path("m.data") + " " + Path("out.xyz")).exit_code, kExitValueError);
  EXPECT_EQ(Hairindex("convert " + Path("m.data") + " " + Path("out.tfx")).exit_code, kExitValueError);
  EXPECT_EQ(Hairindex("convert --scale -1 " + Path("m.data") + " " + Path("out.data")).exit_code, kExitValueError);
  EXPECT_EQ(Hairindex("convert " + Path("m.data") + " " + Path("no-folder/out.data")).exit_code, kExitIoError);
  // Only the inputs remain: no partial outputs, no temporaries.
  EXPECT_EQ(FileCount(), 2u);
}

TEST_F(Cli, ConvertNeverReplacesAnExistingOutputWithAPartialOne) {
  ASSERT_EQ(Hairindex("example " + Path("m.data") + " --strands 5").exit_code, kExitOk);
  ASSERT_EQ(Hairindex("convert " + Path("m.data") + " " + Path("out.hair")).exit_code, kExitOk);
  const auto before = fs::file_size(Path("out.hair"));
  {
    std::ofstream garbage(Path("bad.data"), std::ios::binary);
    garbage << "\x02\x00\x00\x00\x01\x00\x00\x00";
  }
  EXPECT_EQ(Hairindex("convert " + Path("bad.data") + " " + Path("out.hair")).exit_code, kExitFormatError);
  EXPECT_EQ(fs::file_size(Path("out.hair")), before);
}

TEST_F(Cli, SynthBuildVerifyAndTheirExitCodes) {
  ASSERT_EQ(Hairindex("synth -o " + Path("db") + " --count 3 --strands 200 --vertices 10").exit_code, kExitOk);
  ASSERT_EQ(Hairindex("build " + Path("db") + " -o " + Path("index")).exit_code, kExitOk);
  EXPECT_EQ(Hairindex("verify " + Path("index")).exit_code, kExitOk);
  const Result info = Hairindex("info --json " + Path("index"));
  ASSERT_EQ(info.exit_code, kExitOk) << info.output;
  EXPECT_EQ(nlohmann::json::parse(info.output)["styles"], 3);
  // A folder with one broken style: the others are indexed and the exit code says some were left out.
  fs::create_directories(dir_ / "loose");
  fs::copy_file(dir_ / "db/styles/style-000000.hair", dir_ / "loose/a.hair");
  {
    std::ofstream broken(Path("loose/b.data"), std::ios::binary);
    broken << "\x05";
  }
  const Result partial = Hairindex("build " + Path("loose") + " -o " + Path("loose-index"));
  EXPECT_EQ(partial.exit_code, kExitPartial) << partial.output;
  EXPECT_NE(partial.output.find("left out: b.data"), std::string::npos) << partial.output;
  // A flipped byte in a shard: verify fails with a format error.
  const fs::path shard = dir_ / "index/shard-00000.h5";
  std::fstream file(shard, std::ios::in | std::ios::out | std::ios::binary);
  file.seekg(200);
  char byte = 0;
  file.read(&byte, 1);
  file.seekp(200);
  byte = static_cast<char>(byte ^ 1);
  file.write(&byte, 1);
  file.close();
  EXPECT_EQ(Hairindex("verify " + Path("index")).exit_code, kExitFormatError);
}

TEST_F(Cli, MakeQueryAndQueryRankTheTrueStyleFirst) {
  ASSERT_EQ(Hairindex("synth -o " + Path("db") + " --count 4 --strands 400 --vertices 16").exit_code, kExitOk);
  ASSERT_EQ(Hairindex("build " + Path("db") + " -o " + Path("index")).exit_code, kExitOk);
  const Result made = Hairrecon("make-query --index " + Path("index") + " --style 2 -o " + Path("q.ply") + " --hull-output " + Path("xh.obj"));
  ASSERT_EQ(made.exit_code, kExitOk) << made.output;
  const Result query = Hairrecon("query --json -k 4 --index " + Path("index") + " --strands " + Path("q.ply") + " --hull " + Path("xh.obj"));
  ASSERT_EQ(query.exit_code, kExitOk) << query.output;
  const nlohmann::json ranked = nlohmann::json::parse(query.output)["ranked"];
  ASSERT_FALSE(ranked.empty());
  EXPECT_EQ(ranked[0]["index"], 2) << query.output;
  // The exhaustive baseline ranks every candidate exactly and agrees on the top.
  const Result exhaustive = Hairrecon("query --json --exhaustive -k 4 --index " + Path("index") + " --strands " + Path("q.ply") + " --hull " + Path("xh.obj"));
  ASSERT_EQ(exhaustive.exit_code, kExitOk) << exhaustive.output;
  const nlohmann::json all = nlohmann::json::parse(exhaustive.output);
  EXPECT_EQ(all["exact"], all["candidates"]);
  EXPECT_EQ(all["ranked"][0]["index"], 2);
  EXPECT_EQ(Hairrecon("query --exact-candidates 0 --index " + Path("index") + " --strands " + Path("q.ply")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("query --exact-ratio -1 --index " + Path("index") + " --strands " + Path("q.ply")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("query --index " + Path("absent") + " --strands " + Path("q.ply")).exit_code, kExitIoError);
  EXPECT_EQ(Hairrecon("query --index " + Path("index") + " --strands " + Path("xh.obj")).exit_code, kExitFormatError);
  EXPECT_EQ(Hairrecon("make-query --index " + Path("index") + " --style 9 -o " + Path("q2.ply")).exit_code, kExitValueError);
}

TEST_F(Cli, HairreconChecksCamerasJson) {
  CameraRig rig;
  rig.intrinsics = {640, 480, 500, 500, 319.5, 239.5};
  CameraFrame frame;
  frame.file = "f.png";
  frame.world_to_camera = {-1, 0, 0, 0, 0, 1, 0, -1.72, 0, 0, -1, 1, 0, 0, 0, 1};
  rig.frames.push_back(frame);
  WriteCamerasJson(rig, Path("cameras.json"));
  const Result ok = Hairrecon("cameras --json " + Path("cameras.json"));
  ASSERT_EQ(ok.exit_code, kExitOk) << ok.output;
  const auto json = nlohmann::json::parse(ok.output);
  EXPECT_EQ(json["frames"], 1);
  EXPECT_NEAR(json["distance_m"]["min"].get<double>(), 1.0, 1e-9);
  {
    std::ofstream broken(Path("broken.json"));
    broken << R"({"width": 640})";
  }
  EXPECT_EQ(Hairrecon("cameras " + Path("broken.json")).exit_code, kExitFormatError);
}

TEST_F(Cli, ReportRefusesAFolderThatIsNotARunWithItsExitCode) {
  const Result absent = Hairrecon("report " + Path("no-run"));
  EXPECT_EQ(absent.exit_code, kExitIoError) << absent.output;
  EXPECT_NE(absent.output.find("no such run folder"), std::string::npos) << absent.output;
  std::filesystem::create_directories(Path("empty-run"));
  const Result empty = Hairrecon("report " + Path("empty-run"));
  EXPECT_EQ(empty.exit_code, kExitIoError) << empty.output;
  EXPECT_NE(empty.output.find("run.json"), std::string::npos) << empty.output;
  {
    std::ofstream broken(Path("empty-run/run.json"));
    broken << R"({"video": "v.mp4", "registered": "many"})";
  }
  const Result wrong = Hairrecon("report " + Path("empty-run"));
  EXPECT_EQ(wrong.exit_code, kExitFormatError) << wrong.output;
  EXPECT_FALSE(std::filesystem::exists(Path("empty-run/report.html")));
  EXPECT_EQ(Hairrecon("report --frame-width 0 " + Path("empty-run")).exit_code, kExitValueError);
}

TEST_F(Cli, SegmentWritesMasksForAPhotoAFolderAndAVideoAndNothingForBadInput) {
  ASSERT_EQ(Hairindex("example " + Path("m.hair") + " --strands 300 --vertices 12").exit_code, kExitOk);
  ASSERT_EQ(Hairrecon("render " + Path("m.hair") + " --path selfie --frames 3 --width 160 --height 120 --samples 1 -o " + Path("scene")).exit_code, kExitOk);
  const Result photo = Hairrecon("segment " + Path("scene/frames/frame-00001.png") + " -o " + Path("photo"));
  ASSERT_EQ(photo.exit_code, kExitOk) << photo.output;
  for (const char* f : {"frame-00001-hair.png", "frame-00001-mask.png", "frame-00001-overlay.jpg", "segment.json"}) {
    EXPECT_TRUE(fs::exists(dir_ / "photo" / f)) << f;
  }
  const Result folder = Hairrecon("segment " + Path("scene/frames") + " --json --no-overlay -o " + Path("folder"));
  ASSERT_EQ(folder.exit_code, kExitOk) << folder.output;
  const auto report = nlohmann::json::parse(folder.output.substr(folder.output.find('{')));
  ASSERT_EQ(report["images"].size(), 3u);
  EXPECT_EQ(report["images"][2]["name"], "frame-00002");
  EXPECT_EQ(report["images"][2]["width"], 160);
  EXPECT_FALSE(fs::exists(dir_ / "folder" / "frame-00000-overlay.jpg"));
  const Result video = Hairrecon("segment " + Path("scene/video.mp4") + " --fps 100 -o " + Path("video"));
  ASSERT_EQ(video.exit_code, kExitOk) << video.output;
  EXPECT_TRUE(fs::exists(dir_ / "video" / "frame-00000-mask.png"));
  const Result cut = Hairrecon("segment " + Path("scene/frames/frame-00000.png") + " --graph-cut -o " + Path("cut"));
  ASSERT_EQ(cut.exit_code, kExitOk) << cut.output;
  EXPECT_NE(cut.output.find("graph cut"), std::string::npos);

  // Bad input: a clear error, its exit code, and no output folder at all.
  { std::ofstream(Path("text.png")) << "not a picture"; }
  const std::vector<std::uint8_t> png = ReadFileBytes(dir_ / "scene" / "frames" / "frame-00000.png");
  { std::ofstream(Path("truncated.png"), std::ios::binary).write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size() / 2)); }
  fs::create_directories(dir_ / "mixed");
  fs::copy_file(dir_ / "scene" / "frames" / "frame-00000.png", dir_ / "mixed" / "a.png");
  fs::copy_file(Path("truncated.png"), dir_ / "mixed" / "b.png");
  const Result text = Hairrecon("segment " + Path("text.png") + " -o " + Path("x"));
  EXPECT_EQ(text.exit_code, kExitFormatError);
  EXPECT_NE(text.output.find("text.png"), std::string::npos) << text.output;
  const Result truncated = Hairrecon("segment " + Path("truncated.png") + " -o " + Path("x"));
  EXPECT_EQ(truncated.exit_code, kExitFormatError);
  EXPECT_NE(truncated.output.find("truncated PNG"), std::string::npos) << truncated.output;
  EXPECT_EQ(Hairrecon("segment " + Path("mixed") + " -o " + Path("x")).exit_code, kExitFormatError);
  EXPECT_EQ(Hairrecon("segment " + Path("absent.jpg") + " -o " + Path("x")).exit_code, kExitIoError);
  EXPECT_EQ(Hairrecon("segment " + Path("scene/frames/frame-00000.png") + " --hair-network " + Path("absent.onnx") + " -o " + Path("x")).exit_code,
            kExitIoError);
  EXPECT_EQ(Hairrecon("segment " + Path("scene/frames/frame-00000.png") + " --head-crop -2 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}

TEST_F(Cli, RenderWritesASceneWithItsTruthAndRefusesBadInput) {
  ASSERT_EQ(Hairindex("example " + Path("m.hair") + " --strands 200 --vertices 12").exit_code, kExitOk);
  const Result render = Hairrecon("render " + Path("m.hair") + " --path interview --frames 3 --width 80 --height 60 --samples 1 -o " + Path("scene"));
  ASSERT_EQ(render.exit_code, kExitOk) << render.output;
  const CameraRig rig = ReadCamerasJson(dir_ / "scene" / "cameras.json");
  EXPECT_EQ(rig.frames.size(), 3u);
  EXPECT_EQ(rig.intrinsics.width, 80);
  for (const char* f : {"video.mp4", "scene.json", "frames/frame-00002.png", "truth/hair-00002.png", "truth/depth-00000.png", "truth/strands.hair"}) {
    EXPECT_TRUE(fs::exists(dir_ / "scene" / f)) << f;
  }
  // Following the cameras of a scene reproduces its path.
  // (with the hair's colours given as three numbers each, as --help says).
  const Result again = Hairrecon("render " + Path("m.hair") + " --path " + Path("scene/cameras.json") +
                                 " --samples 1 --no-blur --root-colour 0.1 0.05 0.02 --tip-colour 0.2 0.1 0.05 --light 0 1 1 -o " + Path("again"));
  ASSERT_EQ(again.exit_code, kExitOk) << again.output;
  EXPECT_EQ(ReadCamerasJson(dir_ / "again" / "cameras.json").frames.size(), 3u);
  EXPECT_EQ(Hairrecon("render " + Path("m.hair") + " --path orbit -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("render " + Path("absent.hair") + " -o " + Path("x")).exit_code, kExitIoError);
  EXPECT_EQ(Hairrecon("render " + Path("scene/scene.json") + " -o " + Path("x")).exit_code, kExitFormatError);
  EXPECT_EQ(Hairrecon("render " + Path("m.hair") + " --frames 2 -o " + Path("scene/frames")).exit_code, kExitIoError);  // Not a scene folder.
  EXPECT_FALSE(fs::exists(dir_ / "x"));
  EXPECT_FALSE(fs::exists(dir_ / "x.partial"));
  EXPECT_EQ(Hairrecon("render-set nope -o " + Path("x")).exit_code, kExitValueError);
  // The run's options are checked before any work: a negative focal length, a fraction of points
  // above 1 to refit it on, a SIFT peak threshold of 0, a margin beyond the face, a seed that is
  // not a number.
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --focal -5 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --feature-margin 2 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --focal-refit 1.5 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --peak-threshold 0 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --deform-styles 0 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --deform-smoothness 5,-1 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --head-clearance 0.1 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --field-resolution 2 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --guide-pull 1.5 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --strand-vertices 1 -o " + Path("x")).exit_code, kExitValueError);
  EXPECT_EQ(Hairrecon("run " + Path("m.hair") + " --seed many -o " + Path("x")).exit_code, kExitUsage);
  EXPECT_FALSE(fs::exists(dir_ / "x" / "cameras.json"));
}

}  // namespace
}  // namespace hair
