// Real third-party files from ../shared/data (see its MANIFEST.md); skipped when it is absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "base/errors.h"
#include "base/file_io.h"
#include "formats/mesh.h"
#include "formats/strand_formats.h"
#include "formats/test_support.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

TEST(RealData, EveryStrandFileParses) {
  HAIR_REQUIRE_SHARED_DATA(data);
  std::size_t parsed = 0;
  for (const auto& entry : fs::recursive_directory_iterator(data / "strands")) {
    if (!entry.is_regular_file()) continue;
    const fs::path& path = entry.path();
    const std::string name = path.filename().string();
    const std::string ext = path.extension().string();
    // Not strand files: licences and readmes, the Alembic copy (no Alembic reader), and the
    // two head meshes stored beside the hair (read by the mesh test below).
    if (ext == ".txt" || ext == ".md" || ext == ".abc" || name == "Bangs_head.ply" || name == "sintel.obj") continue;
    SCOPED_TRACE(path.string());
    HairModel model;
    ASSERT_NO_THROW(model = ReadHairModel(path));
    EXPECT_GT(model.num_strands(), 0u);
    EXPECT_NO_THROW(model.Validate(path.string()));
    ++parsed;
  }
  EXPECT_GE(parsed, 343u + 12u);
}

TEST(RealData, BangsInEveryFormatHasTheSameGeometry) {
  HAIR_REQUIRE_SHARED_DATA(data);
  const fs::path dir = data / "strands" / "ct2hair";
  const HairModel reference = ReadHairModel(dir / "Bangs_100.data");
  EXPECT_EQ(reference.num_strands(), 100u);
  EXPECT_EQ(reference.num_points(), 1165u);
  for (const char* file : {"Bangs_100.hair", "Bangs_100.bin", "Bangs_100_ascii.ply", "Bangs_100_binary.ply"}) {
    const HairModel other = ReadHairModel(dir / file);
    std::string why;
    // Units are millimetres; the ascii PLY prints 9 significant digits.
    EXPECT_TRUE(SameGeometry(reference, other, 1e-3f, &why)) << file << ": " << why;
  }
}

TEST(RealData, UscGuideStylesEachHaveFiveStrandsOfOneHundredVertices) {
  HAIR_REQUIRE_SHARED_DATA(data);
  std::size_t styles = 0;
  for (const auto& entry : fs::directory_iterator(data / "strands" / "usc_guides")) {
    if (entry.path().extension() != ".data") continue;
    const HairModel model = ReadHairModel(entry.path());
    ASSERT_EQ(model.num_strands(), 5u) << entry.path();
    for (std::size_t s = 0; s < 5; ++s) ASSERT_EQ(model.strand_size(s), 100u) << entry.path();
    // USC frame: metres, head between y = 1.55 and 1.89; strands hang below it.
    const BoundingBox box = ComputeBoundingBox(model);
    EXPECT_GT(box.max[1], 1.4f) << entry.path();
    EXPECT_LT(box.max[1], 2.1f) << entry.path();
    ++styles;
  }
  EXPECT_EQ(styles, 343u);
}

TEST(RealData, LowercaseMagicHairHasItsCounts) {
  HAIR_REQUIRE_SHARED_DATA(data);
  const HairModel model = ReadHairModel(data / "strands" / "edge_cases" / "lowercase_magic.hair");
  EXPECT_EQ(model.num_strands(), 1659u);
  EXPECT_EQ(model.num_points(), 86344u);
}

TEST(RealData, TressFxFilesHaveTheManifestsCounts) {
  HAIR_REQUIRE_SHARED_DATA(data);
  const fs::path dir = data / "strands" / "tressfx";
  const struct {
    const char* file;
    std::size_t strands, per_strand;
  } expected[] = {{"sintel_hair.tfx", 228, 32}, {"back.tfx", 517, 16}, {"front_top.tfx", 876, 16}, {"side.tfx", 3066, 16}, {"tail.tfx", 255, 16}};
  for (const auto& e : expected) {
    const HairModel model = ReadHairModel(dir / e.file);
    EXPECT_EQ(model.num_strands(), e.strands) << e.file;
    EXPECT_EQ(model.num_points(), e.strands * e.per_strand) << e.file;
  }
}

TEST(RealData, CurlyPlyAndNumpyArrayAndSmallBinHaveTheirShapes) {
  HAIR_REQUIRE_SHARED_DATA(data);
  const fs::path dir = data / "strands" / "ct2hair";
  const HairModel curly = ReadHairModel(dir / "Curly_100.ply");
  EXPECT_EQ(curly.num_strands(), 100u);
  EXPECT_EQ(curly.num_points(), 2528u);
  EXPECT_TRUE(curly.has_colors());
  const HairModel npy = ReadHairModel(dir / "base_0_idx_17453.npy");
  EXPECT_EQ(npy.num_strands(), 156u);
  EXPECT_EQ(npy.num_points(), 156u * 32u);
  EXPECT_EQ(ReadHairModel(dir / "Bangs_20.bin").num_strands(), 20u);
}

TEST(RealData, RealFilesSurviveConversionToEveryWritableFormat) {
  HAIR_REQUIRE_SHARED_DATA(data);
  const HairModel model = ReadHairModel(data / "strands" / "edge_cases" / "lowercase_magic.hair");
  for (StrandFormat format : {StrandFormat::kUscData, StrandFormat::kCemYukselHair, StrandFormat::kPly, StrandFormat::kObj, StrandFormat::kUsda}) {
    const std::string bytes = WriteStrands(model, format);
    const HairModel back = ReadStrands(testing::AsBytes(bytes), format, "converted");
    std::string why;
    EXPECT_TRUE(SameGeometry(model, back, 0.0f, &why)) << StrandFormatName(format) << ": " << why;
  }
}

TEST(RealData, HeadMeshesReadThroughOpenMesh) {
  HAIR_REQUIRE_SHARED_DATA(data);
  const TriangleMesh usc = ReadTriangleMesh(data / "heads" / "usc_head" / "head_model.obj");
  EXPECT_EQ(usc.num_vertices(), 6918u);
  EXPECT_GT(usc.num_faces(), 10000u);
  const double area = SurfaceArea(usc);
  EXPECT_GT(area, 0.05);  // A head is a few tenths of a square metre.
  EXPECT_LT(area, 1.0);
  const TriangleMesh bangs_head = ReadTriangleMesh(data / "strands" / "ct2hair" / "Bangs_head.ply");
  EXPECT_GT(bangs_head.num_faces(), 0u);
  const TriangleMesh sintel = ReadTriangleMesh(data / "strands" / "tressfx" / "sintel.obj");
  EXPECT_GT(sintel.num_faces(), 0u);
}

}  // namespace
}  // namespace hair
