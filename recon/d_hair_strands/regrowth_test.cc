// The local deformation's orientation field and the regrowth on cases with a known answer
// (issue 18's tests).
#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "base/errors.h"
#include "recon/d_hair_strands/orientation_field.h"
#include "recon/d_hair_strands/regrowth.h"
#include "synth/test_head.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

void AddStrand(HairModel& model, const std::vector<Vec3>& points) {
  for (const Vec3& p : points) model.points.insert(model.points.end(), {float(p[0]), float(p[1]), float(p[2])});
  model.strand_offsets.push_back(std::uint32_t(model.num_points()));
}

std::vector<Vec3> Line(const Vec3& from, const Vec3& to, int vertices) {
  std::vector<Vec3> points;
  for (int i = 0; i < vertices; ++i) points.push_back(from + (to - from) * (double(i) / (vertices - 1)));
  return points;
}

double AngleDeg(const Vec3& a, const Vec3& b) { return std::acos(std::clamp(Dot(Normalized(a), Normalized(b)), -1.0, 1.0)) * 180 / std::numbers::pi; }

TEST(OrientationField, ReproducesAConstantFieldFromSparseConstraints) {
  // Straight strands along +y on a lattice 4 voxels apart: the voxels between them are
  // unconstrained, and the field must come out +y there as well (Delta of a constant is 0).
  HairModel strands;
  for (int i = 0; i <= 5; ++i)
    for (int k = 0; k <= 5; ++k) AddStrand(strands, Line({0.02 * i, 0.0, 0.02 * k}, {0.02 * i, 0.2, 0.02 * k}, 11));
  OrientationFieldOptions options;
  options.resolution = 40;  // 5 mm voxels: the strands are 4 voxels apart.
  const OrientationField field(strands, HairModel(), options);
  EXPECT_GT(field.report().unknowns, 2 * field.report().strand_voxels);
  std::size_t checked = 0;
  for (int k = 0; k < field.dims()[2]; ++k)
    for (int j = 0; j < field.dims()[1]; ++j)
      for (int i = 0; i < field.dims()[0]; ++i) {
        if (!field.InVolume(i, j, k)) continue;
        const Vec3 v = field.Value(i, j, k);
        ASSERT_NEAR(v[0], 0, 1e-3) << i << " " << j << " " << k;
        ASSERT_NEAR(v[1], 1, 1e-3) << i << " " << j << " " << k;
        ASSERT_NEAR(v[2], 0, 1e-3) << i << " " << j << " " << k;
        ++checked;
      }
  EXPECT_EQ(checked, field.report().unknowns);
  // Between two strands (2 voxels from each), and outside the volume.
  EXPECT_TRUE(field.Inside({0.03, 0.1, 0.02}));
  EXPECT_LT(AngleDeg(field.Direction({0.03, 0.1, 0.02}), {0, 1, 0}), 0.1);
  EXPECT_FALSE(field.Inside({0.05, 0.5, 0.05}));
  EXPECT_EQ(Norm(field.Direction({0.05, 0.5, 0.05})), 0);
}

TEST(OrientationField, MatchesAQueryStrandAtItsVoxelsAndFollowsACurvedStrand) {
  // A query strand alone: the field is its direction at its voxels and around them.
  HairModel query;
  AddStrand(query, Line({0, 0, 0}, {0.2, 0, 0}, 21));
  const OrientationField from_query(HairModel(), query, OrientationFieldOptions());
  EXPECT_GT(from_query.report().query_voxels, 0u);
  for (double x = 0.01; x < 0.2; x += 0.01) {
    EXPECT_TRUE(from_query.Inside({x, 0, 0}));
    EXPECT_LT(AngleDeg(from_query.Direction({x, 0, 0}), {1, 0, 0}), 1.0) << x;
  }
  // A quarter circle of radius 0.1 m: the field follows its tangent along it.
  HairModel arc;
  std::vector<Vec3> points;
  for (int i = 0; i <= 40; ++i) {
    const double a = std::numbers::pi / 2 * i / 40;
    points.push_back({0.1 * std::cos(a), 0.1 * std::sin(a), 0});
  }
  AddStrand(arc, points);
  const OrientationField from_arc(arc, HairModel(), OrientationFieldOptions());
  for (int i = 2; i <= 38; ++i) {
    const double a = std::numbers::pi / 2 * i / 40;
    EXPECT_LT(AngleDeg(from_arc.Direction({0.1 * std::cos(a), 0.1 * std::sin(a), 0}), {-std::sin(a), std::cos(a), 0}), 10.0) << i;
  }
}

TEST(OrientationField, TheQueryBendsTheFieldWhereTheStyleIsNot) {
  // The style's strands along +y fill a slab; a query strand along +x lies just outside it. With
  // w2 = 0.1 the query turns the field at its own voxels, and inside the slab the style stays.
  HairModel strands, query;
  for (int i = 0; i <= 10; ++i) AddStrand(strands, Line({0.01 * i, 0.0, 0.0}, {0.01 * i, 0.2, 0.0}, 21));
  AddStrand(query, Line({0.0, 0.1, 0.03}, {0.1, 0.1, 0.03}, 21));
  const OrientationField field(strands, query, OrientationFieldOptions());
  EXPECT_LT(AngleDeg(field.Direction({0.05, 0.05, 0.0}), {0, 1, 0}), 5.0);
  EXPECT_LT(AngleDeg(field.Direction({0.05, 0.1, 0.035}), {1, 0, 0}), 30.0);
}

TEST(OrientationField, IsWrittenAsAnOpenVdbVectorGrid) {
  HairModel strands;
  AddStrand(strands, Line({0, 0, 0}, {0, 0.1, 0}, 11));
  OrientationFieldOptions options;
  options.resolution = 20;
  const OrientationField field(strands, HairModel(), options);
  const fs::path path = fs::temp_directory_path() / "hair_orientation_field_test.vdb";
  field.WriteVdb(path);
  openvdb::initialize();
  openvdb::io::File file(path.string());
  file.open();
  const openvdb::GridBase::Ptr base = file.readGrid("orientation");
  file.close();
  const auto grid = openvdb::gridPtrCast<openvdb::Vec3SGrid>(base);
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->activeVoxelCount(), openvdb::Index64(field.report().unknowns));
  const openvdb::Vec3d index = grid->transform().worldToIndex(openvdb::Vec3d(0, 0.05, 0));
  const openvdb::Vec3s v = grid->getConstAccessor().getValue(openvdb::Coord::round(index));
  EXPECT_NEAR(v.y(), 1.0, 1e-3);
  // Written in another frame (a quarter turn about z, scale 2, a shift): the point (0, 0.05, 0)
  // is at (-0.1, 0, 0) + shift there, and its direction +y turned to -x.
  Similarity move;
  move.scale = 2;
  move.rotation = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  move.translation = {0.3, 0.2, 0.1};
  field.WriteVdb(path, move);
  openvdb::io::File moved_file(path.string());
  moved_file.open();
  const auto moved = openvdb::gridPtrCast<openvdb::Vec3SGrid>(moved_file.readGrid("orientation"));
  moved_file.close();
  ASSERT_TRUE(moved);
  const openvdb::Vec3d moved_index = moved->transform().worldToIndex(openvdb::Vec3d(0.3 - 0.1, 0.2, 0.1));
  EXPECT_NEAR(moved_index.x(), index.x(), 1e-6);
  EXPECT_NEAR(moved_index.y(), index.y(), 1e-6);
  EXPECT_NEAR(moved_index.z(), index.z(), 1e-6);
  const openvdb::Vec3s turned = moved->getConstAccessor().getValue(openvdb::Coord::round(moved_index));
  EXPECT_NEAR(turned.x(), -1.0, 1e-3);
  EXPECT_NEAR(turned.y(), 0.0, 1e-3);
  fs::remove(path);
  EXPECT_THROW(OrientationField(HairModel(), HairModel(), options), ValueError);
  options.resolution = 2;
  EXPECT_THROW(OrientationField(strands, HairModel(), options), ValueError);
}

TEST(Regrowth, FollowsTheFieldForTheStrandsLengthWithTheVerticesAsked) {
  HairModel strands;
  for (int i = 0; i <= 4; ++i) AddStrand(strands, Line({0.01 * i, 0.0, 0.0}, {0.01 * i, 0.3, 0.0}, 31));
  const OrientationField field(strands, HairModel(), OrientationFieldOptions());
  RegrowthOptions options;
  RegrowthReport report;
  const HairModel grown = GrowStrands(field, {{{0.02, 0.01, 0.0}, {0, 1, 0}, 0.15}, {{0.02, 0.2, 0.0}, {0, 1, 0}, 0.5}}, HairModel(), HeadSurface(), options, &report);
  ASSERT_EQ(grown.num_strands(), 2u);
  EXPECT_EQ(grown.strand_offsets[1], 50u);
  EXPECT_NEAR(StrandLength(grown, 0), 0.15, 1e-3);
  EXPECT_EQ(report.stopped_by_length, 1u);
  // The second one runs out of the volume at the strands' ends, 0.1 m on.
  EXPECT_EQ(report.stopped_by_volume, 1u);
  EXPECT_NEAR(StrandLength(grown, 1), 0.1, 0.02);
  for (std::size_t v = 0; v < grown.num_points(); ++v) {
    EXPECT_NEAR(grown.points[3 * v], 0.02, 1e-4);
    EXPECT_NEAR(grown.points[3 * v + 2], 0.0, 1e-4);
  }
}

TEST(Regrowth, AGuideKeepsTheStrandOnTheDeformedStrandItRegrows) {
  // V from strands along +y; the guide runs along +y too, 1 cm beside the root: the grown strand
  // merges into it over guide_merge_length and then stays on it.
  HairModel strands;
  for (int i = 0; i <= 4; ++i) AddStrand(strands, Line({0.01 * i, 0.0, 0.0}, {0.01 * i, 0.3, 0.0}, 31));
  const OrientationField field(strands, HairModel(), OrientationFieldOptions());
  HairModel guides;
  AddStrand(guides, Line({0.03, 0.0, 0.0}, {0.03, 0.3, 0.0}, 31));
  // A guide against V (along -y): where V opposes it, the strand takes the guide's direction.
  AddStrand(guides, Line({0.01, 0.3, 0.0}, {0.01, 0.05, 0.0}, 26));
  StrandRoot beside{{0.02, 0.0, 0.0}, {0, 1, 0}, 0.25, 0};
  StrandRoot against{{0.01, 0.3, 0.0}, {0, -1, 0}, 0.2, 1};
  RegrowthOptions options;
  const HairModel grown = GrowStrands(field, {beside, against}, guides, HeadSurface(), options);
  ASSERT_EQ(grown.num_strands(), 2u);
  const std::size_t tip = grown.strand_offsets[1] - 1;
  EXPECT_NEAR(grown.points[3 * tip], 0.03, 1e-3);
  EXPECT_NEAR(grown.points[3 * tip + 1], 0.25, 5e-3);
  EXPECT_NEAR(StrandLength(grown, 1), 0.2, 0.01);
  EXPECT_LT(grown.points[3 * (grown.num_points() - 1) + 1], 0.11);  // Went down, as its guide.
  // Without a pull V alone decides: the strand beside keeps its x, the one against V turns back.
  options.guide_pull = 0;
  RegrowthReport report;
  const HairModel free = GrowStrands(field, {beside, against}, guides, HeadSurface(), options, &report);
  ASSERT_GE(free.num_strands(), 1u);
  EXPECT_NEAR(free.points[3 * (free.strand_offsets[1] - 1)], 0.02, 1e-3);
  EXPECT_EQ(report.stopped_by_turn + (report.roots - report.grown), 1u);
  StrandRoot wrong = beside;
  wrong.guide = 7;
  EXPECT_THROW(GrowStrands(field, {wrong}, guides, HeadSurface(), RegrowthOptions()), ValueError);
}

TEST(Regrowth, RegrownStrandsNeverEnterTheHead) {
  const ProceduralHead& head = testing::TestHead();
  // A field that points straight down through the head: strands from the scalp must slide round it.
  HairModel strands;
  for (double x = -0.12; x <= 0.12; x += 0.01)
    for (double z = -0.14; z <= 0.14; z += 0.01) AddStrand(strands, Line({x, 1.95, z}, {x, 1.55, z}, 41));
  const OrientationField field(strands, HairModel(), OrientationFieldOptions());
  std::vector<StrandRoot> roots;
  for (std::size_t r = 0; r < head.num_roots(); r += 4)
    roots.push_back({{head.roots[3 * r], head.roots[3 * r + 1], head.roots[3 * r + 2]},
                     {head.root_normals[3 * r], head.root_normals[3 * r + 1], head.root_normals[3 * r + 2]}, 0.25});
  RegrowthOptions options;
  RegrowthReport report;
  const HairModel grown = GrowStrands(field, roots, HairModel(), HeadSurfaceOf(*head.distance), options, &report);
  EXPECT_GT(grown.num_strands(), roots.size() / 2);
  EXPECT_GT(report.steps_moved_out_of_head, 0u);
  std::size_t inside = 0;
  for (std::size_t v = 0; v < grown.num_points(); ++v) inside += head.distance->Distance(&grown.points[3 * v]) < 0;
  EXPECT_EQ(inside, 0u);
  // Without the head the same strands do go inside: the check above is not vacuous.
  const HairModel free = GrowStrands(field, roots, HairModel(), HeadSurface(), options);
  std::size_t free_inside = 0;
  for (std::size_t v = 0; v < free.num_points(); ++v) free_inside += head.distance->Distance(&free.points[3 * v]) < 0;
  EXPECT_GT(free_inside, free.num_points() / 10);
}

TEST(Regrowth, ScalpRootsGrowHairOnlyWhereTheStyleHasItWithItsLengths) {
  const ProceduralHead& head = testing::TestHead();
  // A style with strands on the head's left half only (x > 0), 0.1 m long, deformed to 0.2 m.
  HairModel style, deformed;
  for (std::size_t r = 0; r < head.num_roots(); ++r) {
    const Vec3 root{head.roots[3 * r], head.roots[3 * r + 1], head.roots[3 * r + 2]};
    if (root[0] < 0.02) continue;
    AddStrand(style, Line(root, root + Vec3{0, -0.1, 0}, 5));
    AddStrand(deformed, Line(root, root + Vec3{0, -0.2, 0}, 5));
  }
  std::vector<float> roots = head.roots;
  const std::vector<StrandRoot> chosen = ScalpRootsWithHair(roots, head.root_normals, style, deformed, RegrowthOptions());
  ASSERT_GT(chosen.size(), style.num_strands() / 2);
  for (const StrandRoot& r : chosen) {
    EXPECT_GT(r.position[0], 0.0);
    EXPECT_NEAR(r.length, 0.2, 1e-4);
    EXPECT_NEAR(Norm(r.normal), 1.0, 1e-6);
  }
  const std::vector<StrandRoot> own = RootsOfStrands(deformed);
  ASSERT_EQ(own.size(), deformed.num_strands());
  EXPECT_NEAR(own[0].length, 0.2, 1e-5);
  EXPECT_LT(AngleDeg(own[0].normal, {0, -1, 0}), 1e-3);
  HairModel fewer = deformed;
  fewer.strand_offsets.pop_back();
  EXPECT_THROW(ScalpRootsWithHair(roots, head.root_normals, style, fewer, RegrowthOptions()), ValueError);
}

}  // namespace
}  // namespace hair
