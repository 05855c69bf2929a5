// `hairrecon run` end to end, as a user runs it: a scene rendered by `hairrecon render` (a bob of a
// 40-style database, a selfie arc of 150 degrees, 36 frames at 480 x 360) goes through frames,
// masks, COLMAP, the head frame, the hull and depth (stage A), then hair masks, strands and
// retrieval from the database's index (stage B); the results are bounded against the scene's truth,
// a rerun reuses every stage, and each kind of bad input gives its error and exit code.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/json_file.h"
#include "benchmarks/measures/frontend_accuracy.h"
#include "benchmarks/measures/hair_accuracy.h"
#include "benchmarks/measures/head_accuracy.h"
#include "formats/cameras.h"
#include "formats/hair_model.h"
#include "formats/mesh.h"
#include "formats/strand_formats.h"
#include "tests/run_shell.h"

namespace hair {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

using Result = ShellResult;

Result Hairrecon(const std::string& args) { return RunShell(std::string(HAIRRECON_BINARY) + " " + args); }

json ReadJson(const fs::path& p) { return ReadJsonFile(p); }

// The database the scenes' style comes from, indexed for stage B's retrieval.
constexpr int kStyles = 40;

// Each test is its own process under ctest: each renders the scenes it needs.
class FrontEnd : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("hair_frontend_e2e_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    const Result synth = RunShell(std::string(HAIRINDEX_BINARY) + " synth -o " + (root_ / "db").string() + " --count " + std::to_string(kStyles) + " --strands 1500");
    ASSERT_EQ(synth.exit_code, 0) << synth.output;
    style_ = (root_ / "db" / "styles" / "style-000002.hair").string();  // A bob.
  }
  void TearDown() override { fs::remove_all(root_); }
  // A scene of the style along a selfie arc.
  std::string Render(const std::string& name, const std::string& options, const std::string& style = {}) const {
    const std::string scene = (root_ / name).string();
    const Result r = Hairrecon("render " + (style.empty() ? style_ : style) + " --path selfie " + options + " -o " + scene);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return scene;
  }
  static void ExpectNoResults(const fs::path& out) {
    for (const char* name : {"cameras.json", "hull.ply", "hull.vdb", "hull.json", "preview.png"}) EXPECT_FALSE(fs::exists(out / name)) << name;
    ASSERT_TRUE(fs::exists(out / "run.json"));
    EXPECT_TRUE(ReadJson(out / "run.json").contains("error"));
  }
  fs::path root_;
  std::string style_;
};

TEST_F(FrontEnd, ASelfieGivesCamerasHullAndDepthThatAgreeWithTheTruthAndARerunReusesThem) {
  const std::string scene = Render("scene", "--frames 36 --width 480 --height 360");
  const std::string out = (root_ / "run").string();
  const std::string index = (root_ / "index").string();
  const Result build = RunShell(std::string(HAIRINDEX_BINARY) + " build " + (root_ / "db").string() + " -o " + index);
  ASSERT_EQ(build.exit_code, 0) << build.output;
  const Result first = Hairrecon("run " + scene + "/video.mp4 --index " + index + " --deform-steps -o " + out);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const FrontEndAccuracy a = MeasureFrontEnd(scene, out);
  std::printf("registered %d of %d; aligned %.2f deg %.1f mm; scale %.4f; head frame %.2f deg; azimuths %.1f..%.1f (true %.1f..%.1f); "
              "mask IoU %.3f; hull IoU %.3f; skin depth %.1f mm\n",
              a.registered, a.kept, a.aligned.rotation_mean_deg, a.aligned.position_mean_mm, a.alignment_scale, a.head_frame.rotation_mean_deg,
              a.azimuth_min_deg, a.azimuth_max_deg, a.true_azimuth_min_deg, a.true_azimuth_max_deg, a.mask_iou_mean, a.hull_iou_true_mask_hull,
              a.skin_depth_scaled.median_mm);
  EXPECT_EQ(a.kept, 36);
  // Every bound below is set with a margin over the worst of 10 runs with COLMAP seeds 1 to 10
  // (each seed a different draw of RANSAC samples: the stand-in for another machine's floating
  // point, since runs on one machine are identical; benchmarks/RESULTS.md, "Reproducible runs").
  EXPECT_GE(a.registered, 32);  // 36 of 36 in all 10; COLMAP may drop an end frame.
  // The cameras' shape: within 3 degrees and 2.5 cm of the truth after a similarity (measured
  // 2.15 to 2.29 degrees and 9.8 to 10.5 mm).
  EXPECT_LT(a.aligned.rotation_mean_deg, 3.0);
  EXPECT_LT(a.aligned.position_mean_mm, 25.0);
  // The head frame from the landmarks: within 10% in scale (measured 1.024 to 1.037 with the focal
  // length refitted on COLMAP's best-fitting points, 3 to 4% short; 1.14 to 1.18 before, with
  // COLMAP's own 11 to 14% short), 8 degrees in rotation (5.5 to 6.1) and 8 degrees at each end of
  // the arc (0.6 to 6.4).
  EXPECT_NEAR(a.alignment_scale, 1.0, 0.10);
  EXPECT_LT(a.head_frame.rotation_mean_deg, 8.0);
  EXPECT_NEAR(a.azimuth_min_deg, a.true_azimuth_min_deg, 8.0);
  EXPECT_NEAR(a.azimuth_max_deg, a.true_azimuth_max_deg, 8.0);
  // Masks and hull: person masks 0.919; the hull from the estimate against the hull the true masks
  // and cameras give, 0.807 to 0.816 (a head frame 10 degrees off or a badly wrong mask falls
  // below 0.75).
  EXPECT_GT(a.mask_iou_mean, 0.8);
  EXPECT_GT(a.hull_iou_true_mask_hull, 0.75);
  // Depth on the skin within 1.5 cm (median) once the scale is corrected (measured 10.5 to 11.2 mm).
  EXPECT_GT(a.skin_depth_scaled.pixels, 1000u);
  EXPECT_LT(a.skin_depth_scaled.median_mm, 15.0);
  // The outputs read back with the project's own readers.
  const CameraRig cameras = ReadCamerasJson(fs::path(out) / "cameras.json");
  EXPECT_EQ(int(cameras.frames.size()), a.registered);
  EXPECT_TRUE(fs::exists(fs::path(out) / cameras.frames[0].file));
  const TriangleMesh hull = ReadTriangleMesh(fs::path(out) / "hull.ply");
  EXPECT_GT(hull.num_vertices(), 1000u);
  const json hull_json = ReadJson(fs::path(out) / "hull.json");
  EXPECT_EQ(hull_json["vertex_confidence"].size(), hull.num_vertices());
  EXPECT_TRUE(fs::exists(fs::path(out) / "preview.png"));
  json run = ReadJson(fs::path(out) / "run.json");
  EXPECT_FALSE(run.contains("error"));
  EXPECT_EQ(run["stages"].size(), 6u);
  EXPECT_NE(run["colmap"].value("version", std::string()).find("COLMAP"), std::string::npos) << run["colmap"].dump();
  // COLMAP's focal length was refitted on its best-fitting points (focal_refit.h), and moved: it
  // comes out 11 to 14% short without (433.6 px on seed 1), 3 to 4% with (479.9; the truth 494.5).
  ASSERT_TRUE(run["colmap"].contains("focal_refit")) << run["colmap"].dump();
  EXPECT_TRUE(run["colmap"]["focal_refit"].value("refitted", false)) << run["colmap"]["focal_refit"].dump();
  EXPECT_GT(run["colmap"]["focal_refit"].value("focal_after_px", 0.0), run["colmap"]["focal_refit"].value("focal_before_px", 0.0));
  EXPECT_GT(run["coverage_degrees"].get<double>(), 120);
  // The cameras explain the person's outline: no retry of the mapper (HeadShapeOptions::min_hull_coverage).
  EXPECT_GE(run["hull_silhouette_coverage"].get<double>(), 0.9) << run.dump();
  EXPECT_FALSE(run.contains("colmap_retry"));

  // Stage B: the hair files, the query strands and X_h read back with the project's readers.
  for (const char* name : {"hair.hair", "hair.data", "hair.usda", "hair.ply"}) {
    const HairModel model = ReadHairModel(fs::path(out) / name);
    EXPECT_GT(model.num_strands(), 1000u) << name;
  }
  EXPECT_EQ(ReadHairModel(fs::path(out) / "hair.hair").num_points(), ReadHairModel(fs::path(out) / "hair.usda").num_points());
  const HairModel query = ReadHairModel(fs::path(out) / "query_strands.ply");
  EXPECT_GE(query.num_strands(), 20u);
  EXPECT_LE(query.num_strands(), 100u);
  EXPECT_GT(ReadTriangleMesh(fs::path(out) / "hair_hull.ply").num_faces(), 100u);
  const json retrieval = ReadJson(fs::path(out) / "retrieval.json");
  EXPECT_EQ(retrieval["styles"].get<int>(), kStyles);
  EXPECT_EQ(retrieval["ranked"].size(), 20u);
  EXPECT_TRUE(fs::exists(fs::path(out) / "strands_2d"));
  const HairAccuracy h = MeasureHair(scene, out, 2);
  std::printf("hair mask IoU %.3f; orientation %.1f deg; query precision %.3f; true style rank %d; Table 1 IoU %.3f; F1 at 4 mm %.3f\n", h.mask_iou_mean,
              h.orientation_mean_deg, h.query_precision, h.true_style_rank, h.table1_iou_mean, h.strands.empty() ? 0.0 : h.strands.back().f1);
  for (const HairAccuracy::StepScore& step : h.steps)
    std::printf("  %-9s Table 1 IoU %.3f, behind the run's head %.3f, F1 at 4 mm %.3f\n", step.step.c_str(), step.table1_iou_mean,
                step.table1_behind_head_iou_mean, step.strands.empty() ? 0.0 : step.strands.back().f1);
  // Bounds under what this small, sparse scene (1,500 strands, 480 x 360) measures over the 10
  // seeds (with the graph cut: hair mask IoU 0.495 to 0.521, Table 1 IoU 0.602 to 0.606,
  // orientation error 30.6 to 30.8 degrees, the true style first of 40 in all 10; with the
  // network, seed 1: hair mask IoU 0.731, Table 1 IoU 0.607, orientation 31.0, first): a broken
  // stage B, hair masks that miss the hair or strands drawn elsewhere, falls below them. The
  // network sees these frames whole (the head fills them), so its masks depend on the frames
  // alone, not on the seed's cameras; only the frames registered could change them.
  EXPECT_GT(h.mask_iou_mean, 0.6);
  EXPECT_GT(h.table1_iou_mean, 0.45);
  EXPECT_LT(h.orientation_mean_deg, 40.0);
  EXPECT_GE(h.true_style_rank, 1);  // In the top 20 (first in all 10 runs).
  EXPECT_EQ(h.strands.size(), 3u);  // Precision and recall are printed: with the wrong style they measure 0.04 and 0.01.

  // The deformation (issue 18): the top 20 rough meshes registered to X_h, view-corrected and
  // ranked again. Measured on this scene: each mesh's matched vertices 10 to 29 mm (RMS) from
  // their targets on X_h before and 4.7 to 7.3 mm after (medians 22.1 and 6.2), 19% to 58% of the
  // vertices matched (the rest lie beyond X_h's border or face away from it); 19 of the 20 styles
  // come closer to the query strands by Eq. 1 deformed (by a median factor of 1.7). On this
  // sparse scene (1,500 strands) it leaves the hair's match to the truth about where it was:
  // retrieval's best deformed has Table 1 IoU 0.613 against 0.605, F1 at (4 mm, 40 deg) 0.115
  // against 0.132; the output (another style, deformed) 0.606 and 0.097. The bounds below hold
  // the registration and the re-ranking to what they do, and the hair to not getting worse.
  const json deformation = ReadJson(fs::path(out) / "deformation.json");
  ASSERT_EQ(deformation["ranked"].size(), 20u);
  std::vector<double> before, after;
  int closer = 0;
  for (const json& s : deformation["ranked"]) {
    before.push_back(s["registration_rms_m"]["before"].get<double>());
    after.push_back(s["registration_rms_m"]["after"].get<double>());
    EXPECT_GT(s["matched_fraction"].get<double>(), 0.1) << s.dump();
    closer += s["deformed"].get<bool>();
  }
  std::sort(before.begin(), before.end()), std::sort(after.begin(), after.end());
  EXPECT_LT(after[10], 0.5 * before[10]);
  EXPECT_LT(after[10], 0.01);
  EXPECT_GE(closer, 14);
  for (const char* name : {"retrieved.hair", "retrieved.ply", "rough_mesh.ply", "registered_mesh.ply", "corrected_mesh.ply"}) EXPECT_TRUE(fs::exists(fs::path(out) / name)) << name;
  ASSERT_EQ(h.steps.size(), 7u);
  EXPECT_EQ(h.steps[0].step, "retrieved");
  EXPECT_EQ(h.steps[1].step, "global");
  EXPECT_EQ(h.steps[4].step, "local");
  EXPECT_EQ(h.steps[5].step, "regrown");
  EXPECT_EQ(h.steps[6].step, "output");
  EXPECT_GT(h.steps[1].table1_iou_mean, h.steps[0].table1_iou_mean - 0.03);
  // The local deformation and the regrowth from the scalp (issue 18, steps 5 and 6). Measured on
  // this scene, where the output style is the true one undeformed: the field 67 x 91 x 68 voxels
  // of 6.4 mm, 94,510 unknowns, solved in about 1 s; 9,372 of the head's 10,000 roots regrown
  // (the style has 1,500 strands), none inside the head; Table 1 IoU 0.605 -> 0.609 and F1 at
  // (4 mm, 40 deg) 0.132 -> 0.135 against the deformed strands (the field alone, without the
  // guide's pull: 0.579 and 0.069). The bounds hold the regrown hair
  // to not losing what the deformation had, and to staying out of the head.
  EXPECT_GT(h.steps[5].table1_iou_mean, h.steps[3].table1_iou_mean - 0.02);
  EXPECT_GT(h.steps[5].strands.back().f1, 0.8 * h.steps[3].strands.back().f1);
  EXPECT_EQ(h.steps[5].inside_head_fraction, 0.0);
  EXPECT_EQ(h.steps[6].inside_head_fraction, 0.0);
  const json& regrown = run["hair"]["regrowth"]["regrown"];
  EXPECT_EQ(regrown["vertices_inside_head"].get<int>(), 0);
  EXPECT_GT(regrown["strands"].get<int>(), 3000);
  // The regrown strands trimmed to the person masks: measured 208 of 9,371 strands shortened,
  // none removed, the head-hidden IoU 0.733 -> 0.734. The bounds: none is lost but those
  // removed, none grows, and the trimming takes nothing the frames see as hair.
  const json& trimmed = run["hair"]["regrowth"]["trimmed"];
  const HairModel output_hair = ReadHairModel(fs::path(out) / "hair.hair");
  EXPECT_EQ(output_hair.num_strands(), regrown["strands"].get<std::size_t>() - trimmed["removed"].get<std::size_t>());
  EXPECT_EQ(output_hair.strand_offsets[1], 50u);
  EXPECT_LE(trimmed["mean_length_m"]["after"].get<double>(), trimmed["mean_length_m"]["before"].get<double>());
  EXPECT_GT(h.steps[6].table1_behind_head_iou_mean, h.steps[5].table1_behind_head_iou_mean - 0.01);
  EXPECT_TRUE(fs::exists(fs::path(out) / "orientation_field.vdb"));
  EXPECT_LT(run["hair"]["regrowth"]["field"]["relative_residual"].get<double>(), 1e-4);
  // The output style goes on deformed or as retrieved by which of the two agrees better with the
  // run's hair masks (its lines in front of the head); deformation.json has both agreements, and
  // the distance the output is ranked by is the chosen one's.
  ASSERT_EQ(deformation["chosen_by"].get<std::string>(), "hair masks");
  const double agree_undeformed = deformation["mask_agreement"]["undeformed"].get<double>();
  const double agree_deformed = deformation["mask_agreement"]["deformed"].get<double>();
  EXPECT_EQ(deformation["output_deformed"].get<bool>(), agree_deformed > agree_undeformed);
  const json& output_style = deformation["ranked"][0];
  // Every judged style's strands were judged by the frames' orientation maps as well.
  for (const json& style : deformation["ranked"]) {
    if (style.contains("mask_agreement")) {
      EXPECT_TRUE(style.contains("orientation_agreement")) << style.dump();
    }
  }
  EXPECT_DOUBLE_EQ(output_style["ranked_by_m"].get<double>(),
                   output_style["mean_distance_m"][agree_deformed > agree_undeformed ? "corrected" : "retrieved"].get<double>());
  // The output is retrieval's best unless the masks preferred another, or another's strands
  // followed the frames' orientation maps better by the lead (0.2), and still did once both were
  // regrown (the finisher): then that one, and deformation.json says by how much.
  if (deformation.contains("preferred_by_masks")) {
    const json& preferred = deformation["preferred_by_masks"];
    const bool went_on = preferred["went_on"].get<bool>();
    EXPECT_EQ(output_style["retrieval_rank"].get<int>(), went_on ? preferred["retrieval_rank"].get<int>() : 1);
    ASSERT_TRUE(preferred.contains("finished_orientation")) << preferred.dump();
    const json& followed = preferred["finished_orientation"];
    if (went_on && followed["chosen_by_strands"].get<bool>()) {
      EXPECT_GE(followed["preferred"].get<double>(), followed["first"].get<double>() + 0.2);
    } else if (went_on) {
      EXPECT_GT(preferred["finished_agreement"]["preferred"].get<double>(), preferred["finished_agreement"]["first"].get<double>());
    }
    // Where the check of the strands' direction kept the first, the first's strands followed the
    // frames' orientation maps better.
    if (followed["kept_the_first"].get<bool>()) {
      EXPECT_FALSE(went_on);
      EXPECT_GT(followed["first"].get<double>(), followed["preferred"].get<double>());
    }
  } else {
    EXPECT_EQ(output_style["retrieval_rank"].get<int>(), 1);
  }
  // Measured on this scene (seed 1; 9 frames): the masks prefer retrieval's 5th style deformed
  // to its first (the true one), and still do regrown and trimmed (0.823 against 0.788), so the
  // 5th goes on; Table 1 with the run's head hiding the lines behind it 0.721 retrieved, 0.734
  // output (with retrieval's first deformed, last round: 0.738; the true strands 0.902 with the
  // true cameras), F1 at 4 mm 0.124 retrieved, 0.116 output (0.117). The bounds hold the judge to
  // seeing the hair where the masks put it and the output to not losing the outline retrieval had.
  EXPECT_GT(std::max(agree_undeformed, agree_deformed), 0.6);
  EXPECT_GT(h.steps[6].table1_behind_head_iou_mean, h.steps[0].table1_behind_head_iou_mean - 0.03);
  EXPECT_GT(h.truth_table1_behind_head_iou, 0.85);
  EXPECT_GT(h.truth_table1_behind_head_iou, h.truth_table1_iou_true_cameras + 0.1);
  // Hair colour from the frames: every output vertex has one, about a third seen (measured 42,385
  // of 150,000), and the formats that carry colour carry it.
  EXPECT_EQ(ReadHairModel(fs::path(out) / "hair.hair").colors.size(), 3 * ReadHairModel(fs::path(out) / "hair.hair").num_points());
  EXPECT_FALSE(ReadHairModel(fs::path(out) / "hair.ply").colors.empty());
  EXPECT_GT(run["hair"]["hair_colour"]["seen"].get<double>(), 0.1 * run["hair"]["hair_colour"]["vertices"].get<double>());
  run = ReadJson(fs::path(out) / "run.json");
  ASSERT_TRUE(run.contains("hair"));
  EXPECT_FALSE(run["hair"].contains("error"));
  // No hat, and none found (issue 21's crown check).
  EXPECT_FALSE(run["hair"]["crown_covered"].value("head_covered", true)) << run["hair"]["crown_covered"].dump();
  EXPECT_EQ(run.value("head_frame_source", std::string()), "triangulated landmarks");
  EXPECT_EQ(run["hair"]["query_strands"].get<std::size_t>(), query.num_strands());
  // Part C: the generic head fitted to the triangulated landmarks and to the skin of the depth
  // maps. The skin (measured 3,211 patches) ends closer to the refitted head than to the
  // landmarks' fit (4.9 against 5.9 mm RMS); the landmarks, now one term of two, stay near the
  // generic head's distance (measured 10.6 mm RMS against 10.0; the landmarks alone fit to 7.9).
  // Its texture sees a good part of the head (measured 25%: the face and the sides; the scalp is
  // under the hair).
  EXPECT_GT(ReadTriangleMesh(fs::path(out) / "head.obj").num_faces(), 10000u);
  ASSERT_TRUE(run["hair"].contains("head_fit")) << run["hair"].dump();
  const json& head_fit = run["hair"]["head_fit"];
  EXPECT_GT(head_fit["skin"]["points"].get<int>(), 1000);
  EXPECT_LT(head_fit["skin"]["rms_m"]["refitted"].get<double>(), head_fit["skin"]["rms_m"]["landmark_fit"].get<double>());
  EXPECT_LT(head_fit["rms_m"]["fitted"].get<double>(), 1.3 * head_fit["rms_m"]["generic"].get<double>());
  EXPECT_GT(run["hair"]["head_texture"]["seen_fraction"].get<double>(), 0.1);
  for (const char* name : {"head.mtl", "head_texture.png", "head.ply", "landmarks.json", "scalp_roots.ply"}) EXPECT_TRUE(fs::exists(fs::path(out) / name)) << name;
  EXPECT_EQ(ReadJson(fs::path(out) / "landmarks.json")["fitted"].size(), 66u);
  // report.html with its pictures (the browser test opens it).
  ASSERT_TRUE(fs::exists(fs::path(out) / "report.html"));
  const std::vector<std::uint8_t> page = ReadFileBytes(fs::path(out) / "report.html");
  const std::string html(page.begin(), page.end());
  for (const char* part : {"report/frame-0.jpg", "report/frame-0-output.jpg", "report/style-1.jpg", "report/viewer-data.js", "report/report-viewer.js", "3D view"})
    EXPECT_NE(html.find(part), std::string::npos) << part;
  for (const json& w : run["hair"]["warnings"]) EXPECT_NE(html.find(w.get<std::string>().substr(0, 20)), std::string::npos) << w;
  EXPECT_TRUE(fs::exists(fs::path(out) / "report" / "frame-0-output.jpg"));
  // The run kept for the tests that open it in Blender and Chromium (tests/CMakeLists.txt), without
  // COLMAP's and the depth maps' folders, which they do not read.
  {
    const fs::path keep = HAIR_E2E_RUN_COPY;
    const fs::path staging = keep.string() + ".tmp-" + std::to_string(::getpid());
    fs::remove_all(staging);
    fs::create_directories(staging);
    for (const auto& entry : fs::directory_iterator(out))
      if (entry.path().filename() != "colmap" && entry.path().filename() != "depth" && entry.path().filename() != "feature_masks")
        fs::copy(entry.path(), staging / entry.path().filename(), fs::copy_options::recursive);
    fs::remove_all(keep);
    fs::rename(staging, keep);
  }

  // Reproducible: the same video and options, run again into a new folder, give the same
  // cameras, ranking and hair, byte for byte (COLMAP on one thread with a fixed seed, the
  // project's own matcher, seeded graph cuts; benchmarks/RESULTS.md, "Reproducible runs").
  const std::string out2 = (root_ / "run2").string();
  const Result second = Hairrecon("run " + scene + "/video.mp4 --index " + index + " -o " + out2);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  for (const char* name : {"frames.json", "faces.json", "cameras.json", "hull.json", "hair_hull.ply", "query_strands.ply", "retrieval.json", "deformation.json",
                           "registered_mesh.ply", "retrieved.hair", "hair.hair", "hair.data", "hair.usda", "hair.ply"}) {
    EXPECT_EQ(ReadFileBytes(fs::path(out) / name), ReadFileBytes(fs::path(out2) / name)) << name << " differs between two runs";
  }
  EXPECT_TRUE(ReadJson(fs::path(out2) / "run.json")["parameters"]["colmap"]["reproducible"].get<bool>());

  // A rerun: every costly stage is loaded, not redone. Without --index it retrieves from the
  // default procedural index, made in the cache folder (24 styles here, for time; 1,000 by default)
  // by the first run that needs it and reused by the next.
  const std::string cache = "HAIR_CACHE_DIR=" + (root_ / "cache").string() + " ";
  const Result again = RunShell(cache + HAIRRECON_BINARY + " run " + scene + "/video.mp4 --default-styles 24 --no-head-fit -o " + out);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  // Without part C the generic head is written under the hair, and nothing of the fitted one is left.
  EXPECT_EQ(ReadJson(fs::path(out) / "run.json")["hair"]["head"]["kind"].get<std::string>(), "generic");
  EXPECT_TRUE(fs::exists(fs::path(out) / "head.obj"));
  EXPECT_FALSE(fs::exists(fs::path(out) / "head_texture.png"));
  EXPECT_FALSE(fs::exists(fs::path(out) / "landmarks.json"));
  EXPECT_NE(again.output.find("default procedural index"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("made by this run"), std::string::npos) << again.output;
  EXPECT_EQ(ReadJson(fs::path(out) / "retrieval.json")["index"].get<std::string>().rfind((root_ / "cache").string(), 0), 0u);
  EXPECT_EQ(ReadJson(fs::path(out) / "retrieval.json")["styles"].get<int>(), 24);
  const Result reused_index = RunShell(cache + HAIRRECON_BINARY + " run " + scene + "/video.mp4 --default-styles 24 --no-report -o " + out);
  ASSERT_EQ(reused_index.exit_code, 0) << reused_index.output;
  EXPECT_EQ(reused_index.output.find("made by this run"), std::string::npos) << reused_index.output;
  EXPECT_EQ(reused_index.output.find("default database"), std::string::npos) << reused_index.output;
  run = ReadJson(fs::path(out) / "run.json");
  for (const json& stage : run["stages"]) {
    const std::string name = stage["name"];
    if (name == "frames" || name == "masks" || name == "cameras" || name == "depth") {
      EXPECT_TRUE(stage["reused"].get<bool>()) << name;
    }
  }
  EXPECT_NE(again.output.find("(reused)"), std::string::npos);
  // Part C ran again in that run (the one before had none); run once more, its fit is read back
  // from head_fit.json and the head is built again, the same to the byte.
  const std::vector<std::uint8_t> head_before = ReadFileBytes(fs::path(out) / "head.ply");
  std::vector<std::vector<std::uint8_t>> hair_before;
  const char* hair_files[] = {"hair.hair", "hair.usda", "retrieved.hair", "deformation.json", "registered_mesh.ply"};
  for (const char* name : hair_files) hair_before.push_back(ReadFileBytes(fs::path(out) / name));
  const Result fit_again = RunShell(cache + HAIRRECON_BINARY + " run " + scene + "/video.mp4 --default-styles 24 --no-report -o " + out);
  ASSERT_EQ(fit_again.exit_code, 0) << fit_again.output;
  bool fit_reused = false;
  const json fit_again_run = ReadJson(fs::path(out) / "run.json");
  for (const json& stage : fit_again_run["hair"]["stages"])
    if (stage["name"] == "head fit") fit_reused = stage["reused"].get<bool>();
  EXPECT_TRUE(fit_reused) << fit_again_run.dump();
  EXPECT_EQ(ReadFileBytes(fs::path(out) / "head.ply"), head_before);
  // The deformation too is read back from its cache, and the hair is the same to the byte.
  bool deformation_reused = false;
  for (const json& stage : fit_again_run["hair"]["stages"])
    if (stage["name"] == "deformation") deformation_reused = stage["reused"].get<bool>();
  EXPECT_TRUE(deformation_reused) << fit_again_run["hair"]["stages"].dump();
  EXPECT_TRUE(fit_again_run["hair"]["deformation"].contains("chosen_by")) << fit_again_run["hair"].dump();
  for (std::size_t i = 0; i < hair_before.size(); ++i) EXPECT_EQ(ReadFileBytes(fs::path(out) / hair_files[i]), hair_before[i]) << hair_files[i];
  // Stage B on the reused stage A (depth loaded from its files) gives the X_h of the run that made
  // them (the query strands may differ: another index's styles vote on their directions).
  EXPECT_EQ(ReadFileBytes(fs::path(out) / "hair_hull.ply"), ReadFileBytes(fs::path(out2) / "hair_hull.ply"));

  // An index that is not there: stage A's results stay, stage B's are withdrawn and run.json says why.
  const Result no_index = Hairrecon("run " + scene + "/video.mp4 --index " + (root_ / "no_index").string() + " -o " + out);
  EXPECT_EQ(no_index.exit_code, kExitIoError) << no_index.output;
  EXPECT_TRUE(fs::exists(fs::path(out) / "cameras.json"));
  for (const char* name : {"hair.hair", "hair.data", "hair.usda", "hair.ply", "retrieval.json", "query_strands.ply", "hair_hull.ply", "deformation.json", "retrieved.hair",
                           "registered_mesh.ply", "steps/global.hair", "orientation_field.vdb", "head.obj", "head.ply", "head_texture.png", "landmarks.json",
                           "scalp_roots.ply"}) {
    EXPECT_FALSE(fs::exists(fs::path(out) / name)) << name;
  }
  run = ReadJson(fs::path(out) / "run.json");
  ASSERT_TRUE(run.contains("hair"));
  EXPECT_NE(run["hair"].value("error", std::string()).find("no_index"), std::string::npos) << run["hair"].dump();
  // Its report shows stage A and the error.
  const std::vector<std::uint8_t> failed_page = ReadFileBytes(fs::path(out) / "report.html");
  EXPECT_NE(std::string(failed_page.begin(), failed_page.end()).find("error: "), std::string::npos);

  // COLMAP missing.
  const Result no_colmap = Hairrecon("run " + scene + "/video.mp4 --colmap /nonexistent/colmap -o " + (root_ / "no_colmap").string());
  EXPECT_EQ(no_colmap.exit_code, kExitIoError) << no_colmap.output;
  EXPECT_NE(no_colmap.output.find("install Debian's colmap"), std::string::npos) << no_colmap.output;
  ExpectNoResults(root_ / "no_colmap");

  // The mapper's retry, forced (no hull covers every pixel of its masks): it maps the same matches
  // again with the stricter filter, and keeps its cameras only where their hull covers 2% more;
  // else the first cameras stand, the same to the byte.
  const std::vector<std::uint8_t> cameras_before = ReadFileBytes(fs::path(out2) / "cameras.json");
  const Result retry = Hairrecon("run " + scene + "/video.mp4 --no-index --no-report --min-hull-coverage 1 -o " + out2);
  ASSERT_EQ(retry.exit_code, 0) << retry.output;
  EXPECT_NE(retry.output.find("COLMAP's mapper again with a 2.0 px filter"), std::string::npos) << retry.output;
  const json retried = ReadJson(fs::path(out2) / "run.json");
  ASSERT_TRUE(retried.contains("colmap_retry")) << retried.dump();
  const json& r = retried["colmap_retry"];
  EXPECT_LT(r["coverage_before"].get<double>(), 1.0);
  EXPECT_GT(r["coverage_after"].get<double>(), 0.5);
  EXPECT_TRUE(fs::exists(fs::path(out2) / "colmap_strict" / "model" / "images.txt"));
  std::vector<std::string> stage_names;
  for (const json& stage : retried["stages"]) stage_names.push_back(stage["name"]);
  EXPECT_NE(std::find(stage_names.begin(), stage_names.end(), "hull, stricter cameras"), stage_names.end()) << retried["stages"].dump();
  EXPECT_EQ(r["kept"].get<bool>(), r["coverage_after"].get<double>() >= r["coverage_before"].get<double>() + 0.02) << r.dump();
  if (r["kept"].get<bool>()) {
    EXPECT_EQ(retried["colmap"]["folder"].get<std::string>(), "colmap_strict");
  } else {
    EXPECT_EQ(retried["colmap"]["folder"].get<std::string>(), "colmap");
    EXPECT_EQ(ReadFileBytes(fs::path(out2) / "cameras.json"), cameras_before);
  }

  // The wide-baseline retry, forced: COLMAP again from the features on (colmap_wide/), its
  // cameras kept only where they register more frames; all 36 were, so the first cameras stand.
  // (The default hull check, which this selfie passes: the cameras are those of the first run.)
  const Result wide = Hairrecon("run " + scene + "/video.mp4 --no-index --no-report --wide-retry-below 1 -o " + out2);
  ASSERT_EQ(wide.exit_code, 0) << wide.output;
  EXPECT_NE(wide.output.find("again with wide-baseline features and the loop closed"), std::string::npos) << wide.output;
  const json widened = ReadJson(fs::path(out2) / "run.json");
  ASSERT_TRUE(widened.contains("colmap_wide_retry")) << widened.dump();
  const json& w = widened["colmap_wide_retry"];
  EXPECT_EQ(w["registered_before"].get<int>(), 36) << w.dump();
  EXPECT_GT(w["registered_after"].get<int>(), 0) << w.dump();
  EXPECT_TRUE(fs::exists(fs::path(out2) / "colmap_wide" / "model" / "images.txt"));
  EXPECT_TRUE(fs::exists(fs::path(out2) / "colmap_wide" / "matches.txt"));
  EXPECT_EQ(w["kept"].get<bool>(), w["registered_after"].get<int>() > w["registered_before"].get<int>()) << w.dump();
  EXPECT_FALSE(w["kept"].get<bool>());
  EXPECT_EQ(widened["colmap"]["folder"].get<std::string>(), "colmap");
  EXPECT_EQ(ReadFileBytes(fs::path(out2) / "cameras.json"), cameras_before);
}

TEST_F(FrontEnd, VideosThatShowTheFaceLittleOrNotAtAllGiveAResultAndSayWhatItRestsOn) {
  // Issue 21. The head's right side, 14 to 100 degrees from the face, with a crop: dlib finds the
  // face in 4 frames, too few to triangulate well, so the head frame is the generic head fitted to
  // their detections, and part C's fit to the skin refines it. Then the back only, with hair to
  // the shoulders: no face at all. (The crop's back, a sparse spiky style, gave COLMAP too few
  // features once its masks were cut without a face; lit from the front, the back is in shadow and
  // COLMAP registered 16 of 40 frames.)
  const std::string crop = (root_ / "db" / "styles" / "style-000001.hair").string();
  const std::string side = Render("side", "--frames 24 --width 480 --height 360 --azimuth-min -100 --azimuth-max -14", crop);
  const fs::path side_run = root_ / "side_run";
  Result r = Hairrecon("run " + side + "/video.mp4 --no-index -o " + side_run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  json run = ReadJson(side_run / "run.json");
  const std::string source = run.value("head_frame_source", std::string());
  EXPECT_EQ(source, "landmarks of few frames");
  EXPECT_NE(r.output.find("warning: "), std::string::npos) << r.output;
  EXPECT_NE(run["warnings"].dump().find("too few to triangulate"), std::string::npos) << run["warnings"].dump();
  // The face in every registered frame: dlib's in the four, the head frame's projection elsewhere.
  const json tracked = ReadJson(side_run / "faces_tracked.json");
  EXPECT_EQ(tracked["frames"].size(), run["registered"].get<std::size_t>());
  EXPECT_GE(run["faces_tracked"]["detected"].get<int>(), 3);
  EXPECT_GE(run["faces_tracked"]["projected"].get<int>(), 15);
  FrontEndAccuracy a = MeasureFrontEnd(side, side_run);
  std::printf("side: %s, %d frames with a face; head frame %.2f deg (yaw %+.2f, tilt %.2f), centre %.1f mm, scale %.4f\n", source.c_str(),
              a.frames_with_face, a.frame_rotation_deg, a.frame_yaw_deg, a.frame_tilt_deg, a.frame_centre_mm, a.alignment_scale);
  EXPECT_LT(a.frame_tilt_deg, 8);
  EXPECT_LT(a.frame_centre_mm, 50);
  EXPECT_NEAR(a.alignment_scale, 1.0, 0.15);
  for (const char* name : {"cameras.json", "hull.ply", "hull.json", "hair_masks", "head.ply"}) EXPECT_TRUE(fs::exists(side_run / name)) << name;
  // Part C refits that frame to the skin the depth maps see (4.50 -> 2.03 degrees measured).
  const HeadAccuracy head = MeasureHead(side, side_run);
  std::printf("side: the fitted head's frame %.2f deg, %.1f mm\n", head.fitted_rotation_deg, head.fitted_position_mm);
  EXPECT_TRUE(head.fitted);
  EXPECT_LT(head.fitted_rotation_deg, 5.0);
  EXPECT_LT(head.fitted_position_mm, 50);

  const std::string back = Render("back", "--frames 40 --width 480 --height 360 --azimuth-min 120 --azimuth-max 240 --light 0.3 0.75 -0.6",
                                  (root_ / "db" / "styles" / "style-000003.hair").string());
  const fs::path back_run = root_ / "back_run";
  r = Hairrecon("run " + back + "/video.mp4 --no-index -o " + back_run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  run = ReadJson(back_run / "run.json");
  EXPECT_EQ(run.value("head_frame_source", std::string()), "silhouette and cameras");
  EXPECT_EQ(run.value("frames_with_face", -1), 0);
  EXPECT_NE(run["warnings"].dump().find("person masks are cut from the middle frame"), std::string::npos) << run["warnings"].dump();
  a = MeasureFrontEnd(back, back_run);
  std::printf("back: head frame %.2f deg (yaw %+.2f, tilt %.2f), centre %.1f mm, scale %.4f; mask IoU %.3f\n", a.frame_rotation_deg, a.frame_yaw_deg,
              a.frame_tilt_deg, a.frame_centre_mm, a.alignment_scale, a.mask_iou_mean);
  // The face's direction is a guess without a face (the warning says so): only up, the centre
  // and the scale are bounded.
  EXPECT_LT(a.frame_tilt_deg, 5);
  EXPECT_LT(a.frame_centre_mm, 50);
  EXPECT_NEAR(a.alignment_scale, 1.0, 0.35);  // 1.23: the silhouette's top is the hair's.
  EXPECT_GT(a.mask_iou_mean, 0.85);
}

TEST_F(FrontEnd, AWholeTurnInFortyFramesGivesCamerasThroughTheWideBaselineRetry) {
  // Issue 21: a bob turning all the way round in 40 frames, 9 degrees apart. Only neighbouring
  // frames match and its dark face side matches hardly at all: the first mapping made no model
  // (measured), which was a refusal. COLMAP again with wide-baseline features, a looser
  // registration and the clip's ends matched registered 28 of the 40 (cameras 9 mm from the truth
  // after a similarity).
  const std::string scene = (root_ / "turn").string();
  const Result rendered = Hairrecon("render " + style_ + " --path turntable --frames 40 --width 480 --height 360 --azimuth-min -180 --azimuth-max 180 -o " + scene);
  ASSERT_EQ(rendered.exit_code, 0) << rendered.output;
  const fs::path out = root_ / "turn_run";
  const Result r = Hairrecon("run " + scene + "/video.mp4 --no-index --no-report -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json run = ReadJson(out / "run.json");
  ASSERT_TRUE(run.contains("colmap_wide_retry")) << run.dump();
  const json& w = run["colmap_wide_retry"];
  std::printf("turn: registered %d -> %d of 40\n", w["registered_before"].get<int>(), w["registered_after"].get<int>());
  EXPECT_TRUE(w["kept"].get<bool>()) << w.dump();
  EXPECT_GE(run["registered"].get<int>(), 20);
  EXPECT_EQ(run["colmap"]["folder"].get<std::string>(), "colmap_wide");
  EXPECT_NE(run["warnings"].dump().find("wide-baseline features"), std::string::npos) << run["warnings"].dump();
  const FrontEndAccuracy a = MeasureFrontEnd(scene, out);
  std::printf("turn: cameras %.1f mm after a similarity; head frame %.2f deg, %.1f mm\n", a.aligned.position_mean_mm, a.frame_rotation_deg, a.frame_centre_mm);
  EXPECT_LT(a.aligned.position_mean_mm, 20);
  for (const char* name : {"cameras.json", "hull.ply", "hair_masks"}) EXPECT_TRUE(fs::exists(out / name)) << name;
}

TEST_F(FrontEnd, AHatOverTheHairIsFoundAndWhatItCoversCountsAsUnseenHair) {
  // Issue 21: a red beanie over shoulder-length hair (the wear set's wear-1, shorter). The hair
  // network does not call the hat hair, so the masks show none on top; stage B finds the crown
  // covered, says so, and part D counts the covered pixels as hair for X_h.
  const std::string shoulder = (root_ / "db" / "styles" / "style-000003.hair").string();
  const std::string scene = Render("hat", "--frames 24 --width 480 --height 360 --azimuth-min -60 --azimuth-max 60 --hat 0.3 0.05 0.05", shoulder);
  ASSERT_TRUE(fs::exists(fs::path(scene) / "truth" / "wear-hat.ply"));
  const fs::path out = root_ / "hat_run";
  const Result r = Hairrecon("run " + scene + "/video.mp4 --no-index -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json run = ReadJson(out / "run.json");
  const json& covered = run["hair"]["crown_covered"];
  std::printf("hat: the crown covered in %d of %d frames that show it\n", covered.value("frames_covered", -1), covered.value("frames_showing_crown", -1));
  EXPECT_TRUE(covered.value("head_covered", false)) << covered.dump();
  EXPECT_GE(2 * covered.value("frames_covered", 0), covered.value("frames_showing_crown", 0)) << covered.dump();
  EXPECT_NE(run["hair"]["warnings"].dump().find("a hat?"), std::string::npos) << run["hair"]["warnings"].dump();
  EXPECT_NE(r.output.find("warning: the crown is covered"), std::string::npos) << r.output;
  // The person masks keep the hair below the brim (the hair network's sure hair seeds the first
  // cut): measured 0.949.
  const FrontEndAccuracy a = MeasureFrontEnd(scene, out);
  std::printf("hat: person mask IoU %.3f\n", a.mask_iou_mean);
  EXPECT_GT(a.mask_iou_mean, 0.9);
  int covered_masks = 0;
  for (const auto& entry : fs::directory_iterator(out / "hair_masks")) covered_masks += entry.path().filename().string().rfind("covered-", 0) == 0;
  EXPECT_EQ(covered_masks, covered.value("frames_covered", -1));
  // Without the check (stage A reused from the run above), nothing is said.
  const fs::path unchecked = root_ / "hat_unchecked";
  fs::copy(out, unchecked, fs::copy_options::recursive);
  const Result u = Hairrecon("run " + scene + "/video.mp4 --no-index --no-hat-check -o " + unchecked.string());
  ASSERT_EQ(u.exit_code, 0) << u.output;
  EXPECT_EQ(u.output.find("the crown is covered"), std::string::npos) << u.output;
}

TEST_F(FrontEnd, BadVideosTooFewFramesNoFaceAndNarrowViewsGiveTheirErrors) {
  const fs::path out = root_ / "bad";
  // Missing, not a video.
  Result r = Hairrecon("run " + (root_ / "missing.mp4").string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, kExitIoError) << r.output;
  EXPECT_NE(r.output.find("no such video"), std::string::npos) << r.output;
  std::ofstream(root_ / "notes.mp4") << "these are notes, not a video";
  r = Hairrecon("run " + (root_ / "notes.mp4").string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, kExitIoError) << r.output;
  EXPECT_NE(r.output.find("cannot open it as a video"), std::string::npos) << r.output;
  ExpectNoResults(out);
  // Four frames (one or two may count as blurred among so few).
  const std::string few = Render("few", "--frames 4 --width 320 --height 240");
  r = Hairrecon("run " + few + "/video.mp4 -o " + (root_ / "few_run").string());
  EXPECT_EQ(r.exit_code, kExitValueError) << r.output;
  EXPECT_NE(r.output.find("sharp frames in"), std::string::npos) << r.output;
  ExpectNoResults(root_ / "few_run");
  // Truncated.
  fs::copy_file(fs::path(few) / "video.mp4", root_ / "cut.mp4");
  fs::resize_file(root_ / "cut.mp4", fs::file_size(root_ / "cut.mp4") / 2);
  r = Hairrecon("run " + (root_ / "cut.mp4").string() + " -o " + (root_ / "cut_run").string());
  EXPECT_TRUE(r.exit_code == kExitIoError || r.exit_code == kExitFormatError) << r.output;
  EXPECT_NE(r.output.find("truncated"), std::string::npos) << r.output;
  // The back of the head only: no face to start from, an error when faces are required.
  const std::string back = Render("back", "--frames 10 --width 320 --height 240 --azimuth-min 150 --azimuth-max 210");
  r = Hairrecon("run " + back + "/video.mp4 --faces-required -o " + (root_ / "back_run").string());
  EXPECT_EQ(r.exit_code, kExitValueError) << r.output;
  EXPECT_NE(r.output.find("no face"), std::string::npos) << r.output;
  ExpectNoResults(root_ / "back_run");
  // A head that hardly turns: 6 degrees (with --fast: COLMAP's own multi-threaded matcher).
  const std::string narrow = Render("narrow", "--frames 16 --width 480 --height 360 --azimuth-min -3 --azimuth-max 3");
  r = Hairrecon("run " + narrow + "/video.mp4 --fast -o " + (root_ / "narrow_run").string());
  EXPECT_EQ(r.exit_code, kExitValueError) << r.output;
  EXPECT_TRUE(r.output.find("turn the head further") != std::string::npos || r.output.find("registered only") != std::string::npos) << r.output;
  ExpectNoResults(root_ / "narrow_run");
  EXPECT_FALSE(ReadJson(root_ / "narrow_run" / "run.json")["parameters"]["colmap"]["reproducible"].get<bool>());
  EXPECT_TRUE(fs::exists(root_ / "narrow_run" / "colmap" / "matching.log"));
  EXPECT_FALSE(fs::exists(root_ / "narrow_run" / "colmap" / "matches.txt"));  // COLMAP matched.
}

}  // namespace
}  // namespace hair
