// The deformation's steps on cases with a known answer (issue 18's tests).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <unistd.h>
#include <numbers>

#include "base/errors.h"
#include "formats/example_model.h"
#include "formats/strand_formats.h"
#include "index/hair_index.h"
#include "indexer/index_build.h"
#include "recon/d_hair_strands/deformable_registration.h"
#include "recon/d_hair_strands/hair_colour.h"
#include "recon/d_hair_strands/hair_deformation.h"
#include "recon/d_hair_strands/strand_transfer.h"
#include "recon/d_hair_strands/surface_queries.h"
#include "recon/d_hair_strands/view_correction.h"
#include "synth/procedural_head.h"
#include "synth/synth.h"

namespace hair {
namespace {

// A lumpy closed surface about 0.2 m across (an ellipsoid with a bump), so that closest points
// cannot slide along it freely as on a sphere. Counter-clockwise outward.
TriangleMesh LumpyMesh(int rings = 16, int segments = 24) {
  TriangleMesh mesh;
  auto add = [&](double theta, double phi) {
    const double bump = 1 + 0.25 * std::exp(-((theta - 1.0) * (theta - 1.0) + (phi - 1.5) * (phi - 1.5)) / 0.2);
    mesh.vertices.insert(mesh.vertices.end(), {float(0.10 * bump * std::sin(theta) * std::cos(phi)), float(1.70 + 0.12 * bump * std::cos(theta)),
                                               float(0.09 * bump * std::sin(theta) * std::sin(phi))});
  };
  add(0, 0);
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < segments; ++s) add(std::numbers::pi * r / rings, 2 * std::numbers::pi * s / segments);
  add(std::numbers::pi, 0);
  const std::uint32_t last = std::uint32_t(mesh.num_vertices() - 1);
  auto at = [&](int r, int s) { return std::uint32_t(1 + (r - 1) * segments + (s % segments)); };
  auto face = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) { mesh.faces.insert(mesh.faces.end(), {a, b, c}); };
  for (int s = 0; s < segments; ++s) face(0, at(1, s + 1), at(1, s));
  for (int r = 1; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) face(at(r, s), at(r, s + 1), at(r + 1, s)), face(at(r, s + 1), at(r + 1, s + 1), at(r + 1, s));
  for (int s = 0; s < segments; ++s) face(last, at(rings - 1, s), at(rings - 1, s + 1));
  return mesh;
}

AffineMap SmallAffine() {
  // About 5 degrees about y, 8% wider, 1.5 cm up and 1 cm forward (with the rotation's offset about the centre).
  const double c = std::cos(0.09), s = std::sin(0.09);
  AffineMap a;
  a.m = {1.08 * c, 0, s, 0, 0, 1, 0, 0.015, -1.08 * s, 0, c, 0.01};
  return a;
}

TriangleMesh Moved(const TriangleMesh& mesh, const AffineMap& a) {
  std::vector<Vec3> v = MeshVertices(mesh);
  for (Vec3& p : v) p = a.Apply(p);
  return WithVertices(mesh, v);
}

TEST(DeformableRegistration, RecoversAnAffineMoveOfTheMeshItself) {
  const TriangleMesh source = LumpyMesh();
  const AffineMap truth = SmallAffine();
  const TriangleMesh target = Moved(source, truth);
  // Closest points alone let vertices slide along a smooth surface: the term from the target's
  // vertices pins the correspondence, so it is on here (the defaults are checked below).
  RegistrationOptions options;
  options.reverse_weight = 0.5;
  const RegistrationResult r = RegisterMesh(source, target, options);
  const std::vector<Vec3> x = MeshVertices(source), got = MeshVertices(r.deformed);
  double worst = 0, sum = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = Norm(got[i] - truth.Apply(x[i]));
    worst = std::max(worst, e), sum += e;
  }
  EXPECT_LT(sum / double(x.size()), 0.0005) << "mean vertex error, metres";
  EXPECT_LT(worst, 0.002);
  EXPECT_GT(r.rms_before, 0.005);
  EXPECT_LT(r.rms_after, 0.001);
  EXPECT_GT(r.matched_fraction, 0.95);
  // The transforms themselves: applied to the vertex they belong to they give the deformed mesh,
  // and their linear part is near the true one where the data fixes it.
  double linear_error = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_LT(Norm(r.transforms[i].Apply(x[i]) - got[i]), 1e-6);
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) linear_error += std::abs(r.transforms[i].m[std::size_t(4 * row + col)] - truth.m[std::size_t(4 * row + col)]);
  }
  EXPECT_LT(linear_error / double(9 * x.size()), 0.01);
  EXPECT_LT(r.nodes, x.size());  // The deformation graph is coarser than the mesh.

  // The defaults (no reverse term) fit the surface, if not the correspondence.
  const RegistrationResult by_default = RegisterMesh(source, target, RegistrationOptions());
  EXPECT_LT(by_default.rms_after, 0.001);
  EXPECT_GT(by_default.matched_fraction, 0.95);
}

TEST(DeformableRegistration, AnOffsetKeepsTheMeshThatFarOutsideTheTarget) {
  const TriangleMesh source = LumpyMesh();
  const TriangleMesh target = Moved(source, SmallAffine());
  RegistrationOptions options;
  options.reverse_weight = 0;
  const RegistrationResult r = RegisterMesh(source, target, options, std::vector<double>(source.num_vertices(), 0.005));
  const ClosestSurfacePoint surface(target);
  double sum = 0;
  const std::vector<Vec3> got = MeshVertices(r.deformed);
  for (const Vec3& p : got) sum += surface.Closest(p).distance;
  EXPECT_NEAR(sum / double(got.size()), 0.005, 0.001);
  EXPECT_LT(r.rms_after, 0.001);  // The residual is measured to the offset targets.
  EXPECT_THROW(RegisterMesh(source, target, options, {0.1, 0.2}), ValueError);
}

TEST(DeformableRegistration, AnEmptyTargetLeavesTheMeshWhereItIs) {
  const TriangleMesh source = LumpyMesh(6, 8);
  const RegistrationResult r = RegisterMesh(source, TriangleMesh{}, RegistrationOptions());
  EXPECT_EQ(r.deformed.vertices, source.vertices);
}

TEST(ViewCorrection, FullConfidenceKeepsTheTargetsAndNoConfidenceRestoresTheOriginalShape) {
  const TriangleMesh original = LumpyMesh();
  const std::vector<Vec3> v = MeshVertices(original);
  // A stretched copy, as a registration to a hull stretched front to back would give.
  std::vector<Vec3> registered = v;
  for (Vec3& p : registered) p[2] *= 1.4, p[0] += 0.01;
  const std::vector<double> all(v.size(), 1.0), none(v.size(), 0.0);
  const std::vector<Vec3> kept = CorrectView(original, registered, all, registered, ViewCorrectionOptions());
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_LT(Norm(kept[i] - registered[i]), 1e-6);

  const std::vector<Vec3> restored = CorrectView(original, registered, none, registered, ViewCorrectionOptions());
  // The original shape, moved as a whole (by the mean offset, which the tiny kappa term decides).
  Vec3 offset{0, 0, 0};
  for (std::size_t i = 0; i < v.size(); ++i) offset += (restored[i] - v[i]) * (1.0 / double(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_LT(Norm(restored[i] - v[i] - offset), 1e-5);
  EXPECT_NEAR(offset[0], 0.01, 1e-4);
}

TEST(ViewCorrection, TheUnseenSideTakesTheOriginalShapeBetweenTheConfidentOnes) {
  const TriangleMesh original = LumpyMesh();
  const std::vector<Vec3> v = MeshVertices(original);
  // Confident where |x| is large (the sides); stretched front to back everywhere.
  std::vector<Vec3> registered = v;
  std::vector<double> confidence(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    registered[i][2] *= 1.5;
    confidence[i] = std::abs(v[i][0]) > 0.06 ? 1.0 : 0.0;
  }
  const std::vector<Vec3> corrected = CorrectView(original, registered, confidence, registered, ViewCorrectionOptions());
  double front_registered = 0, front_corrected = 0, front_original = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (confidence[i] == 1) {
      EXPECT_LT(Norm(corrected[i] - registered[i]), 1e-4);
    } else {
      front_registered = std::max(front_registered, registered[i][2]);
      front_corrected = std::max(front_corrected, corrected[i][2]);
      front_original = std::max(front_original, v[i][2]);
    }
  }
  // The front, unseen, comes back most of the way from the stretch towards the original.
  EXPECT_LT(front_corrected - front_original, 0.5 * (front_registered - front_original));
}

TEST(ViewCorrection, CorrectedTransformsTakeEachVertexToItsCorrectedPlace) {
  const TriangleMesh original = LumpyMesh(6, 8);
  const std::vector<Vec3> v = MeshVertices(original);
  std::vector<AffineMap> registration(v.size(), SmallAffine());
  std::vector<Vec3> corrected = v;
  std::vector<double> confidence(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) corrected[i][1] += 0.02 * double(i % 3), confidence[i] = double(i % 5) / 4;
  const std::vector<AffineMap> t = CorrectedTransforms(registration, v, corrected, confidence);
  for (std::size_t i = 0; i < v.size(); ++i) {
    EXPECT_LT(Norm(t[i].Apply(v[i]) - corrected[i]), 1e-9);
    // Linear part: the registration's where confident, the identity where not.
    EXPECT_NEAR(t[i].m[0], confidence[i] * registration[i].m[0] + (1 - confidence[i]), 1e-12);
  }
}

TEST(StrandTransfer, IsTheIdentityFarFromTheAnchorsAndTheirTransformWhenTheyAgree) {
  const TriangleMesh mesh = LumpyMesh();
  const std::vector<Vec3> anchors = MeshVertices(mesh);
  const AffineMap common = SmallAffine();
  const StrandTransfer transfer(anchors, std::vector<AffineMap>(anchors.size(), common), 10, 0.01, 0.015);
  const AffineMap far = transfer.At({1.0, 3.0, 1.0});
  const AffineMap identity;
  for (std::size_t e = 0; e < 12; ++e) EXPECT_NEAR(far.m[e], identity.m[e], 1e-12);
  // On the mesh a point's weights sum to at least 1, so the identity's share is at most 1%.
  for (std::size_t i = 0; i < anchors.size(); i += 37) {
    const AffineMap at = transfer.At(anchors[i]);
    for (std::size_t e = 0; e < 12; ++e) EXPECT_NEAR(at.m[e], common.m[e], 0.01 * std::abs(common.m[e] - identity.m[e]) + 1e-12);
  }
  // Strands and oriented points move alike, and tangents stay unit.
  HairModel strand;
  strand.points.assign(mesh.vertices.begin() + 15, mesh.vertices.begin() + 21);  // Vertices 5 and 6.
  strand.strand_offsets = {0, 2};
  const HairModel moved = transfer.Apply(strand);
  const Vec3 expected = transfer.At(anchors[5]).Apply(anchors[5]);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(moved.points[k], expected[k], 1e-6);
  const OrientedPoints points = transfer.Apply(StrandOrientedPoints(strand));
  EXPECT_NEAR(Norm({points.tangents[0], points.tangents[1], points.tangents[2]}), 1.0, 1e-6);
}

TEST(SurfaceQueries, ClosestPointAndNearestVerticesAgreeWithBruteForce) {
  const TriangleMesh mesh = LumpyMesh(8, 12);
  const ClosestSurfacePoint surface(mesh);
  const std::vector<Vec3> v = MeshVertices(mesh);
  const NearestPoints nearest(v);
  std::vector<std::pair<std::size_t, double>> found;
  for (const Vec3& q : std::vector<Vec3>{{0.3, 1.7, 0.0}, {0.0, 1.7, 0.0}, {0.05, 1.9, -0.05}}) {
    const ClosestSurfacePoint::Hit hit = surface.Closest(q);
    double best_vertex = 1e9;
    std::size_t best = 0;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (Norm(v[i] - q) < best_vertex) best_vertex = Norm(v[i] - q), best = i;
    EXPECT_LE(hit.distance, best_vertex + 1e-12);  // A surface point is never farther than the nearest vertex.
    EXPECT_NEAR(Norm(hit.point - q), hit.distance, 1e-12);
    nearest.Nearest(q, 3, found);
    ASSERT_EQ(found.size(), 3u);
    EXPECT_EQ(found[0].first, best);
    EXPECT_LE(found[0].second, found[1].second);
  }
  EXPECT_THROW(ClosestSurfacePoint(TriangleMesh{}), ValueError);
}

TEST(HairColour, SeenVerticesTakeTheFramesColourAndTheRestTheMeanOfTheSeen) {
  // One camera at the origin looking down +z (identity pose), 100 x 100 pixels.
  CameraRig rig;
  rig.intrinsics = {100, 100, 100, 100, 50, 50};
  rig.frames.resize(1);
  cv::Mat image(100, 100, CV_8UC3, cv::Scalar(0, 0, 255));  // BGR: red.
  image(cv::Rect(0, 0, 50, 100)).setTo(cv::Scalar(0, 188, 0));  // Left half green (sRGB 188 is linear 0.5).
  cv::Mat probability(100, 100, CV_32F, cv::Scalar(1.0f));
  probability(cv::Rect(0, 0, 100, 20)).setTo(0.0f);  // The top rows are not hair.
  const cv::Mat depth(100, 100, CV_32F, cv::Scalar(1.0f));
  HairModel hair;
  hair.points = {0.2f, 0.0f, 1.0f,     // Right half, on the surface: red.
                 -0.2f, 0.0f, 1.0f,    // Left half: green.
                 0.2f, 0.1f, 1.1f,     // 10 cm behind the surface: hidden.
                 0.0f, -0.4f, 1.0f,    // Where the mask says no hair.
                 3.0f, 0.0f, 1.0f};    // Outside the frame.
  hair.strand_offsets = {0, 5};
  const HairColourReport report = ColourHair(hair, rig, {image}, {probability}, {1}, {depth}, HairColourOptions());
  EXPECT_EQ(report.vertices, 5u);
  EXPECT_EQ(report.seen, 2u);
  ASSERT_EQ(hair.colors.size(), 15u);
  EXPECT_NEAR(hair.colors[0], 1.0, 1e-6);
  EXPECT_NEAR(hair.colors[1], 0.0, 1e-6);
  EXPECT_NEAR(hair.colors[4], 0.5, 0.01);
  for (std::size_t v = 2; v < 5; ++v)
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(hair.colors[3 * v + k], report.mean_linear_rgb[k], 1e-6) << v;
  EXPECT_NEAR(report.mean_linear_rgb[0], 0.5, 1e-6);
  // No camera used: nothing is seen and the colours stay empty.
  HairModel untouched = hair;
  untouched.colors.clear();
  EXPECT_EQ(ColourHair(untouched, rig, {image}, {probability}, {0}, {depth}, HairColourOptions()).seen, 0u);
  EXPECT_TRUE(untouched.colors.empty());
  EXPECT_THROW(ColourHair(untouched, rig, {}, {probability}, {1}, {depth}, HairColourOptions()), ValueError);
}

TEST(HairDeformation, PointsInsideTheHeadArePushedOutAndOthersLeftAlone) {
  const ProceduralHead head = BuildProceduralHead(ProceduralHeadOptions());
  std::vector<float> points = {float(kHeadCentre[0]), float(kHeadCentre[1] + 0.05), float(kHeadCentre[2]),  // Inside, near the crown.
                               0.0f, 2.5f, 0.0f};                                                              // Far above.
  const std::vector<float> far(points.begin() + 3, points.end());
  EXPECT_LT(head.distance->Distance(points.data()), 0.0f);
  EXPECT_EQ(PushOutOfHead(points, *head.distance, 0.001), 1u);
  EXPECT_NEAR(head.distance->Distance(points.data()), 0.001, 0.002);
  EXPECT_EQ(std::vector<float>(points.begin() + 3, points.end()), far);
}

// The cache a rerun reads back instead of deforming again gives the result it was made from.
TEST(HairDeformation, TheCacheGivesBackTheResultItWasWrittenFrom) {
  ExampleModelOptions example;
  example.num_strands = 30;
  HairDeformationResult r;
  r.rough = LumpyMesh(), r.registered = Moved(r.rough, SmallAffine()), r.corrected = LumpyMesh(8, 12);
  r.hair = MakeExampleHairModel(example);
  example.seed = 7;
  r.hair_undeformed = r.retrieved = MakeExampleHairModel(example);
  for (std::size_t i = 0; i < r.hair.colors.size(); ++i) r.hair.colors[i] = float(i % 7) / 8;
  r.hair_shift = {0.001, -0.0125, 1.0 / 3};
  r.chosen_by = "hair masks", r.mask_agreement_undeformed = 0.7123456789, r.mask_agreement_deformed = 0.75;
  for (int i = 0; i < 3; ++i) {
    DeformedStyle s;
    s.retrieval_rank = std::size_t(3 - i), s.style_id = 1000 + std::uint64_t(i), s.source_path = "styles/s" + std::to_string(i) + ".hair";
    s.distance_retrieved = 0.01 / 3 + i, s.distance_global = 0.002, s.distance_corrected = 0.0019, s.distance_ranked = 0.0019;
    s.registration_rms_before = 0.02, s.registration_rms_after = 0.006, s.matched_fraction = 0.4, s.invalid_fraction = 0.1 * i;
    s.deformed = i != 1, s.pushed_fraction = 1e-3, s.seconds_registration = 0.5, s.seconds_correction = 0.25, s.seconds_transfer = 0.125;
    if (i < 2) s.mask_agreement_retrieved = 0.7123456789 - 0.1 * i, s.mask_agreement_deformed = 0.75;  // The third was not judged.
    r.styles.push_back(s);
  }
  const std::filesystem::path folder = std::filesystem::temp_directory_path() / ("deformation_cache_" + std::to_string(::getpid()));
  std::filesystem::remove_all(folder);
  WriteDeformationCache(r, folder);
  EXPECT_FALSE(std::filesystem::exists(folder / "retrieved_global.hair"));  // No strands in that step: no file.
  const HairDeformationResult back = ReadDeformationCache(folder);
  EXPECT_EQ(back.rough.vertices, r.rough.vertices);
  EXPECT_EQ(back.rough.faces, r.rough.faces);
  EXPECT_EQ(back.registered.vertices, r.registered.vertices);
  EXPECT_EQ(back.corrected.faces, r.corrected.faces);
  const std::pair<const HairModel*, const HairModel*> pairs[] = {{&back.hair, &r.hair}, {&back.hair_undeformed, &r.hair_undeformed}, {&back.retrieved, &r.retrieved}};
  for (const auto& [a, b] : pairs) {
    EXPECT_EQ(a->points, b->points);
    EXPECT_EQ(a->strand_offsets, b->strand_offsets);
    EXPECT_EQ(a->colors, b->colors);
  }
  EXPECT_EQ(back.retrieved_global.num_strands(), 0u);
  EXPECT_EQ(back.hair_shift, r.hair_shift);
  EXPECT_EQ(back.chosen_by, r.chosen_by);
  EXPECT_EQ(back.mask_agreement_undeformed, r.mask_agreement_undeformed);
  EXPECT_EQ(back.mask_agreement_deformed, r.mask_agreement_deformed);
  ASSERT_EQ(back.styles.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.styles[i].style_id, r.styles[i].style_id);
    EXPECT_EQ(back.styles[i].retrieval_rank, r.styles[i].retrieval_rank);
    EXPECT_EQ(back.styles[i].source_path, r.styles[i].source_path);
    EXPECT_EQ(back.styles[i].distance_retrieved, r.styles[i].distance_retrieved);  // Exact: doubles round-trip through JSON.
    EXPECT_EQ(back.styles[i].deformed, r.styles[i].deformed);
    EXPECT_EQ(back.styles[i].invalid_fraction, r.styles[i].invalid_fraction);
    if (i < 2) {
      EXPECT_EQ(back.styles[i].mask_agreement_retrieved, r.styles[i].mask_agreement_retrieved);
      EXPECT_EQ(back.styles[i].mask_agreement_deformed, r.styles[i].mask_agreement_deformed);
    } else {
      EXPECT_TRUE(std::isnan(back.styles[i].mask_agreement_retrieved) && std::isnan(back.styles[i].mask_agreement_deformed));
    }
  }
  // No judge: the agreements stay NaN.
  r.chosen_by = "query distance", r.mask_agreement_undeformed = r.mask_agreement_deformed = std::numeric_limits<double>::quiet_NaN();
  WriteDeformationCache(r, folder);
  EXPECT_TRUE(std::isnan(ReadDeformationCache(folder).mask_agreement_deformed));
  // A broken cache is refused with the file's name.
  std::ofstream(folder / "result.json") << "{\"format\": \"hair-toolkit deformation cache\", \"version\": 1}";
  try {
    ReadDeformationCache(folder);
    ADD_FAILURE() << "a cache without styles was read";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("result.json"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(folder);
  EXPECT_THROW(ReadDeformationCache(folder), IoError);
}

// The masks' judge chooses the output among the first judged_styles, each as retrieved and
// deformed. A judge that scores a hair by how near its mean point lies to retrieval's third
// style's picks that style as retrieved (its own strands score 0, the most) where every frame
// agrees, not where the frames' differences are larger than the styles' (then the first stays);
// judging only the first two keeps one of them; a judge that cannot tell them apart keeps
// retrieval's best, as retrieved (deformed only where that agrees strictly better).
TEST(HairDeformation, TheHairMasksChooseAmongTheJudgedStyles) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("hair_deformation_choice_" + std::to_string(::getpid()));
  fs::remove_all(root);
  SynthOptions synth;
  synth.count = 4, synth.strands = 300, synth.vertices = 12, synth.output = root / "db";
  SynthesizeDatabase(synth);
  IndexBuildOptions build;
  build.database = root / "db", build.output = root / "index";
  BuildIndex(build);
  const HairIndex index(root / "index");
  ASSERT_EQ(index.size(), 4u);
  VideoRetrievalResult retrieval;
  for (std::size_t i = 0; i < 4; ++i) {
    RankedStyle r;
    r.index = i, r.style_id = index.style(i).style_id, r.source_path = index.style(i).source_path;
    retrieval.retrieval.ranked.push_back(r);
  }
  const HairModel retrieved = ReadHairModel(root / "db" / index.style(0).source_path);
  const HairModel target = ReadHairModel(root / "db" / index.style(2).source_path);
  auto mean_point = [](const HairModel& m) {
    Vec3 sum{};
    for (std::size_t v = 0; v < m.num_points(); ++v)
      for (std::size_t k = 0; k < 3; ++k) sum[k] += m.points[3 * v + k];
    for (double& x : sum) x /= double(m.num_points());
    return sum;
  };
  const Vec3 aim = mean_point(target);
  // Four frames that each score the hair by that distance, weighted by `weights` (mean 1).
  auto judge_near_the_third = [&](std::vector<double> weights) {
    return HairMaskJudge([&, weights](const HairModel& m) {
      const Vec3 d = mean_point(m) - aim;
      std::vector<double> frames;
      for (double w : weights) frames.push_back(-w * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
      return frames;
    });
  };
  const HairMaskJudge near_the_third = judge_near_the_third({1, 1, 1, 1});
  const TriangleMesh hull = index.ReadRoughMesh(1);  // X_h: the second style's outline.
  const std::array<double, 4> everywhere{-4, -4, 4, 4};  // Every azimuth confident.
  HairDeformationOptions options;
  options.styles = 4, options.judged_styles = 4;
  const HairDeformationResult all = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, near_the_third);
  EXPECT_EQ(all.chosen_by, "hair masks");
  ASSERT_EQ(all.styles.size(), 4u);
  EXPECT_EQ(all.styles[0].retrieval_rank, 3u);
  EXPECT_FALSE(all.styles[0].deformed);
  EXPECT_EQ(all.hair.points, target.points);
  EXPECT_EQ(all.mask_agreement_undeformed, 0.0);
  EXPECT_LT(all.mask_agreement_deformed, 0.0);
  const std::size_t rest[] = {1, 2, 4};  // The others keep the ranking's order.
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_EQ(all.styles[k].retrieval_rank, rest[k - 1]);
    EXPECT_FALSE(std::isnan(all.styles[k].mask_agreement_retrieved) || std::isnan(all.styles[k].mask_agreement_deformed)) << k;
    EXPECT_LT(std::max(all.styles[k].mask_agreement_retrieved, all.styles[k].mask_agreement_deformed), 0.0) << k;
  }

  EXPECT_EQ(all.preferred_rank, 0u);  // No finisher: nothing was judged again.
  // Finished (regrown) before they are judged again: a finisher that keeps the hair as it is
  // changes nothing; one that makes every style the first one's strands leaves the third no win.
  const HairDeformationResult kept = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, near_the_third,
                                                           [](const HairModel& hair, const HairModel&, const Vec3&) { return hair; });
  EXPECT_EQ(kept.styles[0].retrieval_rank, 3u);
  EXPECT_EQ(kept.preferred_rank, 3u);
  EXPECT_EQ(kept.finished_agreement_preferred, 0.0);
  EXPECT_LT(kept.finished_agreement_first, 0.0);
  // The strands' direction checks the masks' choice (the strands' lead off): a judge whose every
  // frame finds the strands running more like the first style's keeps the first; one that cannot
  // tell them apart, or no check, lets the third go on.
  options.orientation_lead = 0;
  const HairFinisher keep = [](const HairModel& hair, const HairModel&, const Vec3&) { return hair; };
  const Vec3 first_aim = mean_point(retrieved);
  // Strands scored by how near the hair lies to the first style, `weight` times the masks' scale.
  const auto strands_like_the_first = [&](double weight) {
    return HairOrientationJudge([&, weight](const HairModel& m) {
      const Vec3 d = mean_point(m) - first_aim;
      return std::vector<double>(4, -weight * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
    });
  };
  const HairOrientationJudge runs_like_the_first = strands_like_the_first(2);
  const HairDeformationResult checked = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, near_the_third, keep,
                                                              runs_like_the_first);
  EXPECT_EQ(checked.styles[0].retrieval_rank, 1u);
  EXPECT_EQ(checked.preferred_rank, 3u);
  EXPECT_GT(checked.finished_orientation_first, checked.finished_orientation_preferred);
  EXPECT_TRUE(checked.kept_by_orientation);
  EXPECT_EQ(checked.finished_agreement_preferred, 0.0);  // The masks still preferred the third.
  // Where the masks' lead outweighs the strands' (the two agreements summed favour the third),
  // the third goes on although the first's strands run significantly better.
  const HairDeformationResult outweighed = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, near_the_third,
                                                                 keep, strands_like_the_first(0.5));
  EXPECT_EQ(outweighed.styles[0].retrieval_rank, 3u);
  EXPECT_FALSE(outweighed.kept_by_orientation);
  EXPECT_GT(outweighed.finished_orientation_first, outweighed.finished_orientation_preferred);
  EXPECT_GT(outweighed.finished_agreement_preferred + outweighed.finished_orientation_preferred,
            outweighed.finished_agreement_first + outweighed.finished_orientation_first);
  const HairDeformationResult alike = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, near_the_third, keep,
                                                            [](const HairModel&) { return std::vector<double>(4, 0.5); });
  EXPECT_EQ(alike.styles[0].retrieval_rank, 3u);
  EXPECT_EQ(alike.finished_orientation_first, 0.5);
  EXPECT_FALSE(alike.kept_by_orientation);
  options.check_orientation = false;
  const HairDeformationResult unchecked = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, near_the_third, keep,
                                                                runs_like_the_first);
  EXPECT_EQ(unchecked.styles[0].retrieval_rank, 3u);
  EXPECT_TRUE(std::isnan(unchecked.finished_orientation_first));
  options.check_orientation = true;
  // The strands overrule the masks where another style's follow the maps better by the lead: with
  // masks that prefer the first, strands scored by how near the hair lies to the third style
  // (falling by `span` over 10 cm) put another style on where the span is wide (a lead of more
  // than 0.2 over the first), not where it is narrow, nor with the lead off.
  options.orientation_lead = 0.2;
  const HairMaskJudge masks_like_the_first = [&](const HairModel& m) { return runs_like_the_first(m); };
  const auto strands_like_the_third = [&](double top, double span) {
    return HairOrientationJudge([&, top, span](const HairModel& m) {
      const Vec3 d = mean_point(m) - aim;
      return std::vector<double>(4, top - span * std::min(1.0, std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / 0.1));
    });
  };
  const HairDeformationResult by_strands = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {},
                                                                 masks_like_the_first, keep, strands_like_the_third(0.9, 0.8));
  // The style whose strands lead goes on (here the fourth: deformed to X_h, its strands lie
  // nearest the third's).
  EXPECT_TRUE(by_strands.chosen_by_strands);
  EXPECT_NE(by_strands.styles[0].retrieval_rank, 1u);
  EXPECT_EQ(by_strands.preferred_rank, by_strands.styles[0].retrieval_rank);
  for (const DeformedStyle& st : by_strands.styles) {
    if (st.retrieval_rank == 1) {
      EXPECT_GE(by_strands.styles[0].orientation_agreement, st.orientation_agreement + 0.2);
    }
  }
  EXPECT_GT(by_strands.finished_agreement_first, by_strands.finished_agreement_preferred);  // The masks alone preferred the first.
  EXPECT_GE(by_strands.finished_orientation_preferred, by_strands.finished_orientation_first + 0.2);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_FALSE(std::isnan(by_strands.styles[k].orientation_agreement)) << k;  // Every judged style's strands.
  const HairDeformationResult small_lead = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {},
                                                                 masks_like_the_first, keep, strands_like_the_third(0.6, 0.2));
  EXPECT_EQ(small_lead.styles[0].retrieval_rank, 1u);
  EXPECT_FALSE(small_lead.chosen_by_strands);
  // Finished, the strands' lead carries the masks' choice that the masks no longer confirm: a
  // finisher that moves every hair to one place leaves the masks nothing to tell apart, and
  // strands scored by their spread about their mean point (which the move keeps) as near the
  // third's put the third on; checked by the masks alone, the first stays.
  auto spread = [&](const HairModel& m) {
    const Vec3 c = mean_point(m);
    double sum = 0;
    for (std::size_t v = 0; v < m.num_points(); ++v)
      for (std::size_t k = 0; k < 3; ++k) sum += (m.points[3 * v + k] - c[k]) * (m.points[3 * v + k] - c[k]);
    return std::sqrt(sum / double(std::max<std::size_t>(1, m.num_points())));
  };
  const double target_spread = spread(target), spread_scale = std::max(1e-6, std::abs(spread(retrieved) - target_spread));
  const HairFinisher to_one_place = [&](const HairModel& hair, const HairModel&, const Vec3&) {
    HairModel out = hair;
    const Vec3 c = mean_point(hair);
    for (std::size_t v = 0; v < out.num_points(); ++v)
      for (std::size_t k = 0; k < 3; ++k) out.points[3 * v + k] += float(first_aim[k] - c[k]);
    return out;
  };
  const HairOrientationJudge spread_like_the_third = [&](const HairModel& m) {
    return std::vector<double>(4, 0.9 - 0.8 * std::min(1.0, std::abs(spread(m) - target_spread) / spread_scale));
  };
  // The masks to a tenth of a millimetre, so that the move's rounding does not tell them apart.
  const HairMaskJudge near_the_third_rounded = [&](const HairModel& m) {
    std::vector<double> frames = near_the_third(m);
    for (double& f : frames) f = std::round(f * 1e4) / 1e4;
    return frames;
  };
  const HairDeformationResult carried = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {},
                                                              near_the_third_rounded, to_one_place, spread_like_the_third);
  EXPECT_EQ(carried.preferred_rank, 3u);
  EXPECT_EQ(carried.finished_agreement_preferred, carried.finished_agreement_first);  // The masks no longer tell them apart.
  EXPECT_GE(carried.finished_orientation_preferred, carried.finished_orientation_first + 0.2);
  EXPECT_EQ(carried.styles[0].retrieval_rank, 3u);
  EXPECT_TRUE(carried.chosen_by_strands);
  options.orientation_lead = 0, options.check_orientation = false;
  EXPECT_EQ(DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, near_the_third_rounded, to_one_place,
                                  spread_like_the_third)
                .styles[0]
                .retrieval_rank,
            1u);
  options.check_orientation = true;
  const HairDeformationResult masks_alone = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {},
                                                                  masks_like_the_first, keep, strands_like_the_third(0.9, 0.8));
  EXPECT_EQ(masks_alone.styles[0].retrieval_rank, 1u);
  EXPECT_TRUE(std::isnan(masks_alone.styles[2].orientation_agreement));
  options.orientation_lead = 0.2;
  // Cached with the rest.
  WriteDeformationCache(by_strands, root / "cache_by_strands");
  EXPECT_TRUE(ReadDeformationCache(root / "cache_by_strands").chosen_by_strands);
  options.orientation_lead = 0;
  // The check's outcome is cached with the rest.
  WriteDeformationCache(checked, root / "cache");
  const HairDeformationResult back = ReadDeformationCache(root / "cache");
  EXPECT_EQ(back.finished_orientation_first, checked.finished_orientation_first);
  EXPECT_EQ(back.finished_orientation_preferred, checked.finished_orientation_preferred);
  EXPECT_TRUE(back.kept_by_orientation);

  const HairDeformationResult undone = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {},
                                                             near_the_third, [&](const HairModel&, const HairModel&, const Vec3&) { return retrieved; });
  EXPECT_EQ(undone.styles[0].retrieval_rank, 1u);
  EXPECT_EQ(undone.preferred_rank, 3u);
  EXPECT_EQ(undone.finished_agreement_preferred, undone.finished_agreement_first);
  EXPECT_EQ(undone.hair_undeformed.points, retrieved.points);

  options.judged_styles = 2;
  const HairDeformationResult two = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, near_the_third);
  ASSERT_LE(two.styles[0].retrieval_rank, 2u);
  const DeformedStyle& other = two.styles[1];
  EXPECT_EQ(other.retrieval_rank, 3 - two.styles[0].retrieval_rank);
  EXPECT_GE(std::max(two.mask_agreement_undeformed, two.mask_agreement_deformed), std::max(other.mask_agreement_retrieved, other.mask_agreement_deformed));
  EXPECT_TRUE(std::isnan(two.styles[2].mask_agreement_retrieved) && std::isnan(two.styles[3].mask_agreement_deformed));

  // Frames that disagree by more than the styles differ: the first stays, unless any win counts.
  options.judged_styles = 4;
  const HairMaskJudge noisy = judge_near_the_third({3, -1, 3, -1});
  EXPECT_EQ(DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, noisy).styles[0].retrieval_rank, 1u);
  options.switch_standard_errors = 0;
  EXPECT_EQ(DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {}, noisy).styles[0].retrieval_rank, 3u);
  const HairDeformationResult tie = DeformRetrievedStyles(index, root / "db", retrieval, hull, everywhere, retrieved, retrieved, options, nullptr, {},
                                                          [](const HairModel&) { return std::vector<double>{0.5, 0.25}; });
  EXPECT_EQ(tie.styles[0].retrieval_rank, 1u);
  EXPECT_FALSE(tie.styles[0].deformed);
  EXPECT_EQ(tie.hair.points, retrieved.points);
  options.judged_styles = 0;
  EXPECT_THROW(options.Check(), ValueError);
  options.judged_styles = 1, options.switch_standard_errors = -1;
  EXPECT_THROW(options.Check(), ValueError);
  options.switch_standard_errors = 2, options.orientation_confidence = 1;
  EXPECT_THROW(options.Check(), ValueError);
  fs::remove_all(root);
}

TEST(HairDeformationOptions, TheDefaultHeadWidthIsTheGenericHeads) {
  const ProceduralHead head = BuildProceduralHead(ProceduralHeadOptions());
  const std::array<float, 6> bounds = MeshBounds(head.mesh);
  // The head frame is the generic head's; the strand transfer's sigma is scaled by its width
  // (the mesh's left-right extent, ears included).
  EXPECT_NEAR(HairDeformationOptions().head_width, bounds[3] - bounds[0], 0.005);
}

}  // namespace
}  // namespace hair
