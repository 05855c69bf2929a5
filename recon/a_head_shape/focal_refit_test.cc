#include "recon/a_head_shape/focal_refit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <random>
#include <unistd.h>

#include "base/errors.h"
#include "recon/a_head_shape/colmap_sfm.h"

namespace hair {
namespace {
namespace fs = std::filesystem;

constexpr double kTrueFocal = 500;
constexpr double kPi = 3.14159265358979323846;

// A head-sized cloud of points (radius 0.1 m) seen from 0.45 m by 24 cameras on a 100-degree arc
// about the vertical, every point seen where it faces the camera; observations exact or with
// Gaussian noise of `noise` pixels, and the `bad` fraction of the points with each observation
// off by a further 3 pixels at random (tracks that are not fixed points).
ColmapSparseModel Scene(double noise, double bad, unsigned seed = 1) {
  std::mt19937 random(seed);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> uniform(0, 1);
  ColmapSparseModel m;
  m.cameras.push_back({1, "SIMPLE_PINHOLE", 640, 480, {kTrueFocal, 320, 240}});
  for (int p = 0; p < 600; ++p) {
    double d[3] = {gauss(random), gauss(random), gauss(random)};
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    ColmapSparseModel::Point point;
    point.id = p + 1;
    point.xyz = {0.1 * d[0] / n, 0.1 * d[1] / n, 0.1 * d[2] / n};
    m.points.push_back(point);
  }
  std::vector<char> is_bad(m.points.size());
  for (char& b : is_bad) b = uniform(random) < bad;
  for (int c = 0; c < 24; ++c) {
    const double a = (-50 + 100.0 * c / 23) * kPi / 180;
    ColmapSparseModel::Image image;
    image.id = c + 1, image.camera = 1, image.name = "frame-" + std::to_string(c) + ".png";
    // World to camera: a rotation by -a about y (the camera at angle a looks at the origin), 0.45 m away.
    image.q = {std::cos(-a / 2), 0, std::sin(-a / 2), 0};
    image.t = {0, 0, 0.45};
    const double s = std::sin(-a), co = std::cos(-a);
    for (std::size_t p = 0; p < m.points.size(); ++p) {
      const auto& x = m.points[p].xyz;
      const double cam[3] = {co * x[0] + s * x[2], x[1], -s * x[0] + co * x[2] + 0.45};
      if (-s * x[0] + co * x[2] > 0.02) continue;  // The far side and the outline: not seen.
      ColmapSparseModel::Observation o;
      o.x = kTrueFocal * cam[0] / cam[2] + 320 + noise * gauss(random) + (is_bad[p] ? 3 * gauss(random) : 0);
      o.y = kTrueFocal * cam[1] / cam[2] + 240 + noise * gauss(random) + (is_bad[p] ? 3 * gauss(random) : 0);
      o.point = m.points[p].id;
      m.points[p].track += (m.points[p].track.empty() ? "" : " ") + std::to_string(image.id) + " " + std::to_string(image.observations.size());
      image.observations.push_back(o);
    }
    m.images.push_back(image);
  }
  return m;
}

// The same model with the focal length `factor` times the truth and the points and cameras moved
// a little (as a mapper would leave them).
ColmapSparseModel Perturbed(ColmapSparseModel m, double factor) {
  std::mt19937 random(7);
  std::normal_distribution<double> gauss(0, 1);
  m.cameras[0].params[0] *= factor;
  for (auto& p : m.points)
    for (double& v : p.xyz) v += 0.002 * gauss(random);
  for (std::size_t i = 1; i < m.images.size(); ++i)
    for (double& v : m.images[i].t) v += 0.003 * gauss(random);
  return m;
}

TEST(FocalRefit, RecoversTheFocalLengthAndKeepsEveryPoint) {
  ColmapSparseModel model = Perturbed(Scene(0.3, 0.3), 1.15);
  const std::size_t points = model.points.size();
  const FocalRefitReport report = RefitFocalOnTrustedPoints(model, FocalRefitOptions());
  ASSERT_TRUE(report.refitted) << report.why_not;
  EXPECT_NEAR(report.focal_before, 1.15 * kTrueFocal, 1e-9);
  // 0.3 px of noise on 70% of 600 points seen 24 times over 100 degrees pins the focal length to
  // well under 1% (measured 0.1%); 1.15 times it before.
  EXPECT_NEAR(report.focal_after / kTrueFocal, 1.0, 0.01) << report.focal_after;
  std::printf("focal length %.2f px (truth %.0f)\n", report.focal_after, kTrueFocal);
  EXPECT_NEAR(model.cameras[0].params[0], report.focal_after, 1e-12);
  EXPECT_EQ(report.points, int(points));
  EXPECT_EQ(report.trusted_points, int(std::llround(0.7 * double(points))));
  EXPECT_EQ(model.points.size(), points);  // The untrusted points stay, moved with the cameras.
  EXPECT_LT(report.mean_error_after, report.mean_error_before);
  EXPECT_GT(report.trusted_error_threshold, 0);
  // Deterministic: the same model again gives the same focal length to the bit.
  ColmapSparseModel again = Perturbed(Scene(0.3, 0.3), 1.15);
  EXPECT_EQ(RefitFocalOnTrustedPoints(again, FocalRefitOptions()).focal_after, report.focal_after);
}

TEST(FocalRefit, LeavesAModelItCannotRefitAsItWas) {
  FocalRefitOptions off;
  off.trusted_fraction = 0;
  ColmapSparseModel model = Perturbed(Scene(0.3, 0), 1.1);
  const double focal = model.cameras[0].params[0];
  FocalRefitReport r = RefitFocalOnTrustedPoints(model, off);
  EXPECT_FALSE(r.refitted);
  EXPECT_EQ(r.why_not, "off");
  EXPECT_EQ(model.cameras[0].params[0], focal);
  // Too few points.
  FocalRefitOptions strict;
  strict.min_trusted_points = 10000;
  r = RefitFocalOnTrustedPoints(model, strict);
  EXPECT_FALSE(r.refitted);
  EXPECT_EQ(r.focal_after, focal);
  // Another camera model.
  ColmapSparseModel radial = model;
  radial.cameras[0].model = "SIMPLE_RADIAL";
  radial.cameras[0].params.push_back(0);
  EXPECT_FALSE(RefitFocalOnTrustedPoints(radial, FocalRefitOptions()).refitted);
  FocalRefitOptions bad;
  bad.trusted_fraction = 1.5;
  EXPECT_THROW(RefitFocalOnTrustedPoints(model, bad), ValueError);
}

TEST(FocalRefit, ExactObservationsHaveNoErrorAndTheModelFilesRoundTrip) {
  ColmapSparseModel model = Scene(0, 0);
  EXPECT_NEAR(UpdateReprojectionErrors(model), 0, 1e-9);
  const fs::path folder = fs::temp_directory_path() / ("hair_focal_refit_" + std::to_string(::getpid()));
  fs::remove_all(folder);
  model = Perturbed(model, 1.2);
  RefitFocalOnTrustedPoints(model, FocalRefitOptions());
  WriteColmapSparseModel(model, folder);
  const ColmapSparseModel back = ReadColmapSparseModel(folder);
  ASSERT_EQ(back.images.size(), model.images.size());
  ASSERT_EQ(back.points.size(), model.points.size());
  EXPECT_EQ(back.cameras[0].params[0], model.cameras[0].params[0]);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(back.images[3].q[k], model.images[3].q[k], 1e-15);  // Normalised as read.
  EXPECT_EQ(back.images[3].observations.size(), model.images[3].observations.size());
  EXPECT_EQ(back.points[5].xyz, model.points[5].xyz);
  EXPECT_EQ(back.points[5].track, model.points[5].track);
  // The project's reader of COLMAP's models takes it: the same focal length and frames.
  std::vector<std::string> names;
  for (const auto& image : model.images) names.push_back(image.name);
  const ColmapResult read = ReadColmapTextModel(folder, names);
  EXPECT_EQ(read.rig.frames.size(), model.images.size());
  EXPECT_DOUBLE_EQ(read.rig.intrinsics.fx, model.cameras[0].params[0]);
  EXPECT_EQ(read.num_points, int(model.points.size()));
  // A broken file names itself and its line.
  std::ofstream(folder / "points3D.txt") << "# header\n1 0.1 0.2\n";
  try {
    ReadColmapSparseModel(folder);
    ADD_FAILURE() << "a short points3D.txt line was read";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("points3D.txt:2"), std::string::npos) << e.what();
  }
  fs::remove_all(folder);
}

// The reader refuses a mutated model with a FormatError naming it, or reads one that the refit
// takes without crashing and leaves finite.
TEST(FocalRefit, MutatedModelsGiveFormatErrorsNotCrashes) {
  const fs::path folder = fs::temp_directory_path() / ("hair_focal_refit_fuzz_" + std::to_string(::getpid()));
  fs::remove_all(folder);
  ColmapSparseModel small = Scene(0.3, 0.2);
  small.points.resize(150);  // Observations of the points left out stay: the refit skips them.
  WriteColmapSparseModel(small, folder);
  std::string texts[3];
  const char* names[3] = {"cameras.txt", "images.txt", "points3D.txt"};
  for (int k = 0; k < 3; ++k) {
    std::ifstream in(folder / names[k]);
    texts[k].assign(std::istreambuf_iterator<char>(in), {});
  }
  std::mt19937 random(5);
  std::uniform_real_distribution<double> uniform(0, 1);
  int parsed = 0, refused = 0;
  FocalRefitOptions options;
  options.min_trusted_points = 20;
  options.max_iterations = 10;
  for (int round = 0; round < 120; ++round) {
    std::string mutated[3] = {texts[0], texts[1], texts[2]};
    std::string& victim = mutated[round % 3];
    for (int edit = 0; edit < 1 + round % 4; ++edit) {
      // Near the start, where the cameras and the first images and points are.
      const std::size_t at = std::size_t(uniform(random) * double(std::min<std::size_t>(victim.size(), 2000)));
      const int kind = int(uniform(random) * 3);
      const char c = " 0123456789.-e\nxNAN#"[std::size_t(uniform(random) * 21)];
      if (kind == 0 && at < victim.size()) victim[at] = c;
      if (kind == 1 && at < victim.size()) victim.erase(at, 1 + std::size_t(uniform(random) * 8));
      if (kind == 2) victim.insert(at, 1, c);
    }
    for (int k = 0; k < 3; ++k) std::ofstream(folder / names[k]) << mutated[k];
    try {
      ColmapSparseModel model = ReadColmapSparseModel(folder);
      const FocalRefitReport r = RefitFocalOnTrustedPoints(model, options);
      ASSERT_TRUE(std::isfinite(r.focal_after));
      if (r.refitted) {
        for (const auto& image : model.images)
          for (double v : image.t) ASSERT_TRUE(std::isfinite(v));
      }
      ++parsed;
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find(".txt"), std::string::npos) << e.what();
      ++refused;
    }
  }
  EXPECT_GT(parsed, 0);
  EXPECT_GT(refused, 0);
  fs::remove_all(folder);
}

}  // namespace
}  // namespace hair
