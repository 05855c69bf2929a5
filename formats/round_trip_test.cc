// Writer -> reader round trips for every format pair that can carry the data, and readers fed
// layouts other writers produce (big-endian and ascii PLY, edge-only PLY, segment-per-line OBJ,
// TressFX v3/v4 and CT2Hair .bin built byte by byte).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <unistd.h>

#include "base/errors.h"
#include "base/file_io.h"
#include "formats/byte_reader.h"
#include "formats/strand_formats.h"
#include "formats/test_support.h"

namespace hair {
namespace {

using testing::AsBytes;
using testing::MakeSmallModel;

void ExpectNear(const std::vector<float>& a, const std::vector<float>& b, float tolerance, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], tolerance) << what << " value " << i;
}

HairModel RoundTrip(const HairModel& model, StrandFormat format) {
  const std::string bytes = WriteStrands(model, format);
  EXPECT_EQ(DetectStrandFormat(AsBytes(bytes), "noext"), format);
  return ReadStrands(AsBytes(bytes), format, "round-trip");
}

TEST(RoundTrip, UscDataKeepsGeometryExactly) {
  const HairModel model = MakeSmallModel();
  const HairModel back = RoundTrip(model, StrandFormat::kUscData);
  std::string why;
  EXPECT_TRUE(SameGeometry(model, back, 0.0f, &why)) << why;
  EXPECT_FALSE(back.has_colors());
}

TEST(RoundTrip, CemYukselHairKeepsEveryArrayExactly) {
  const HairModel model = MakeSmallModel();
  const HairModel back = RoundTrip(model, StrandFormat::kCemYukselHair);
  std::string why;
  EXPECT_TRUE(SameGeometry(model, back, 0.0f, &why)) << why;
  EXPECT_EQ(back.colors, model.colors);
  EXPECT_EQ(back.thickness, model.thickness);
  EXPECT_EQ(back.transparency, model.transparency);
}

TEST(RoundTrip, CemYukselHairStoresUniformDataInTheHeader) {
  ExampleModelOptions options;
  options.num_strands = 5;
  options.vertices_per_strand = 4;
  options.with_attributes = false;
  HairModel model = MakeExampleHairModel(options);
  model.thickness.assign(model.num_points(), 0.5f);
  const std::string bytes = WriteCemYukselHair(model);
  // Header (128) + points only: no segment, thickness, transparency or colour arrays.
  EXPECT_EQ(bytes.size(), 128u + 12u * model.num_points());
  std::uint32_t flags, default_segments;
  float default_thickness;
  std::memcpy(&flags, bytes.data() + 12, 4);
  std::memcpy(&default_segments, bytes.data() + 16, 4);
  std::memcpy(&default_thickness, bytes.data() + 20, 4);
  EXPECT_EQ(flags, 2u);
  EXPECT_EQ(default_segments, 3u);
  EXPECT_EQ(default_thickness, 0.5f);
  const HairModel back = ReadCemYukselHair(AsBytes(bytes), "uniform.hair");
  EXPECT_TRUE(SameGeometry(model, back, 0.0f));
  EXPECT_FALSE(back.has_thickness());  // Header defaults are not materialised per vertex...
  EXPECT_EQ(back.defaults.thickness, 0.5f);  // ...but kept, so .hair -> .hair is lossless.
  EXPECT_EQ(WriteCemYukselHair(back), bytes);
}

TEST(RoundTrip, CemYukselHairAcceptsLowercaseMagic) {
  std::string bytes = WriteCemYukselHair(MakeSmallModel());
  std::memcpy(bytes.data(), "hair", 4);
  EXPECT_EQ(DetectStrandFormat(AsBytes(bytes), "x"), StrandFormat::kCemYukselHair);
  EXPECT_EQ(ReadCemYukselHair(AsBytes(bytes), "x").num_strands(), 12u);
}

TEST(RoundTrip, BinaryPlyKeepsGeometryAndThicknessExactlyAndColourTo8Bits) {
  const HairModel model = MakeSmallModel();
  const HairModel back = RoundTrip(model, StrandFormat::kPly);
  std::string why;
  EXPECT_TRUE(SameGeometry(model, back, 0.0f, &why)) << why;
  EXPECT_EQ(back.thickness, model.thickness);
  ExpectNear(back.colors, model.colors, 0.5f / 255.0f + 1e-6f, "colour");
}

TEST(RoundTrip, ObjKeepsGeometryExactly) {
  const HairModel model = MakeSmallModel();
  const HairModel back = RoundTrip(model, StrandFormat::kObj);
  std::string why;
  EXPECT_TRUE(SameGeometry(model, back, 0.0f, &why)) << why;
  ExpectNear(back.colors, model.colors, 1e-5f, "colour");
}

TEST(RoundTrip, UsdaKeepsGeometryWidthsAndColoursExactly) {
  const HairModel model = MakeSmallModel();
  const HairModel back = RoundTrip(model, StrandFormat::kUsda);
  std::string why;
  EXPECT_TRUE(SameGeometry(model, back, 0.0f, &why)) << why;
  EXPECT_EQ(back.thickness, model.thickness);
  EXPECT_EQ(back.colors, model.colors);
}

TEST(RoundTrip, EveryWritableFormatPairPreservesGeometry) {
  const StrandFormat writable[] = {StrandFormat::kUscData, StrandFormat::kCemYukselHair, StrandFormat::kPly,
                                   StrandFormat::kObj, StrandFormat::kUsda};
  const HairModel model = MakeSmallModel(false);
  for (StrandFormat a : writable) {
    const HairModel via_a = RoundTrip(model, a);
    for (StrandFormat b : writable) {
      const HairModel via_b = RoundTrip(via_a, b);
      std::string why;
      EXPECT_TRUE(SameGeometry(model, via_b, 0.0f, &why)) << StrandFormatName(a) << " -> " << StrandFormatName(b) << ": " << why;
    }
  }
}

TEST(PlyReader, ReadsBigEndianBinary) {
  std::string bytes = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                      "element strand 1\nproperty uint nsegs\nend_header\n";
  auto put_be = [&](const void* p, int n) {
    const auto* c = static_cast<const char*>(p);
    for (int i = n - 1; i >= 0; --i) bytes.push_back(c[i]);
  };
  const float coords[] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  for (float f : coords) put_be(&f, 4);
  const std::uint32_t nsegs = 2;
  put_be(&nsegs, 4);
  const HairModel model = ReadPlyStrands(AsBytes(bytes), "be.ply");
  ASSERT_EQ(model.num_strands(), 1u);
  EXPECT_EQ(model.points, std::vector<float>(coords, coords + 9));
}

TEST(PlyReader, ReadsAsciiWithColourAndRadius) {
  const std::string text =
      "ply\r\nformat ascii 1.0\r\ncomment hand made\r\nelement vertex 4\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n"
      "property uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\nproperty float radius\r\n"
      "element strand 2\r\nproperty ushort nsegs\r\nend_header\r\n"
      "0 0 0 255 0 0 0.5\r\n0 1 0 0 255 0 0.5\r\n1 0 0 0 0 255 0.25\r\n1 1.5 0 255 255 255 0.25\r\n1\r\n1\r\n";
  const HairModel model = ReadPlyStrands(AsBytes(text), "a.ply");
  ASSERT_EQ(model.num_strands(), 2u);
  EXPECT_FLOAT_EQ(model.points[10], 1.5f);
  EXPECT_FLOAT_EQ(model.colors[0], 1.0f);
  EXPECT_FLOAT_EQ(model.colors[4], 1.0f);
  EXPECT_FLOAT_EQ(model.thickness[0], 1.0f);  // Diameter = 2 x radius.
}

TEST(PlyReader, ChainsEdgesIntoStrandsWhenThereIsNoStrandElement) {
  // Two strands, 0-1-2 and 3-4, with edges listed out of order.
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
      "element edge 3\nproperty int vertex1\nproperty int vertex2\nend_header\n"
      "0 0 0\n0 1 0\n0 2 0\n5 0 0\n5 1 0\n1 2\n3 4\n0 1\n";
  const HairModel model = ReadPlyStrands(AsBytes(text), "e.ply");
  ASSERT_EQ(model.num_strands(), 2u);
  EXPECT_EQ(model.strand_size(0), 3u);
  EXPECT_FLOAT_EQ(model.points[3 * 2 + 1], 2.0f);
  EXPECT_FLOAT_EQ(model.points[3 * 3], 5.0f);
}

TEST(PlyReader, ReadsStrandVertexIndexLists) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element strand 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n2 0 0\n3 2 0 1\n";
  const HairModel model = ReadPlyStrands(AsBytes(text), "l.ply");
  ASSERT_EQ(model.num_points(), 3u);
  EXPECT_FLOAT_EQ(model.points[0], 2.0f);
  EXPECT_FLOAT_EQ(model.points[6], 1.0f);
}

TEST(PlyReader, RejectsEdgesThatBranch) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element edge 2\nproperty int vertex1\nproperty int vertex2\nend_header\n0 0 0\n1 0 0\n2 0 0\n0 1\n0 2\n";
  EXPECT_THROW(ReadPlyStrands(AsBytes(text), "b.ply"), FormatError);
}

TEST(ObjReader, JoinsOneSegmentPerLineAndResolvesNegativeIndices) {
  const std::string text = "# exporter writing segments\nv 0 0 0\nv 0 1 0\nv 0 2 0\nl 1 2\nl 2 3\nv 1 0 0\nv 1 1 0\nl -2 -1\n";
  const HairModel model = ReadObjStrands(AsBytes(text), "s.obj");
  ASSERT_EQ(model.num_strands(), 2u);
  EXPECT_EQ(model.strand_size(0), 3u);
  EXPECT_EQ(model.strand_size(1), 2u);
  EXPECT_FLOAT_EQ(model.points[3 * 3], 1.0f);
}

TEST(ObjReader, RejectsUndefinedVertexIndex) {
  EXPECT_THROW(ReadObjStrands(AsBytes("v 0 0 0\nl 1 2\n"), "u.obj"), FormatError);
}

TEST(UsdaReader, FindsCurvesInsideAnXformAndSkipsOtherAttributes) {
  const std::string text = R"(#usda 1.0
(
    upAxis = "Y"
)
def Xform "root" (
    kind = "component"
)
{
    double3 xformOp:translate = (0, 1, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]
    def BasisCurves "hair" (
        prepend apiSchemas = ["MaterialBindingAPI"]
    )
    {
        uniform token type = "linear"
        int[] curveVertexCounts = [2, 3]
        point3f[] points = [(0, 0, 0), (0, 1, 0), (1, 0, 0), (1, 1, 0), (1, 2, 0)]
        float[] widths = [0.01] (
            interpolation = "constant"
        )
        rel material:binding = </root/mat>
    }
}
)";
  const HairModel model = ReadUsdaCurves(AsBytes(text), "x.usda");
  ASSERT_EQ(model.num_strands(), 2u);
  EXPECT_EQ(model.num_points(), 5u);
  EXPECT_FALSE(model.has_thickness());  // Constant widths are not per-vertex data.
  EXPECT_FLOAT_EQ(model.points[3 * 4 + 1], 2.0f);
}

TEST(UsdaReader, RejectsCountsThatDisagreeWithPoints) {
  const std::string text = "#usda 1.0\ndef BasisCurves \"c\"\n{\n int[] curveVertexCounts = [3]\n point3f[] points = [(0,0,0), (1,1,1)]\n}\n";
  EXPECT_THROW(ReadUsdaCurves(AsBytes(text), "c.usda"), FormatError);
}

std::string MakeTressFx(float version, std::uint32_t strands, std::uint32_t per_strand) {
  ByteWriter writer;
  writer.Write<float>(version);
  writer.Write<std::uint32_t>(strands);
  writer.Write<std::uint32_t>(per_strand);
  const std::uint32_t offset = version == 3.0f ? 296 : 160;
  if (version == 4.0f) writer.Write<std::uint32_t>(offset);
  while (writer.bytes().size() < 0x90) writer.Write<std::uint8_t>(0);
  if (version == 3.0f) writer.Write<std::uint32_t>(offset);
  while (writer.bytes().size() < offset) writer.Write<std::uint8_t>(0);
  for (std::uint32_t v = 0; v < strands * per_strand; ++v) {
    writer.Write<float>(float(v));
    writer.Write<float>(float(v) + 0.5f);
    writer.Write<float>(-float(v));
    if (version == 4.0f) writer.Write<float>(1.0f);
  }
  return std::move(writer.bytes());
}

TEST(TressFxReader, ReadsVersion3And4Layouts) {
  for (float version : {3.0f, 4.0f}) {
    const std::string bytes = MakeTressFx(version, 3, 4);
    EXPECT_EQ(DetectStrandFormat(AsBytes(bytes), "t"), StrandFormat::kTressFx);
    const HairModel model = ReadTressFx(AsBytes(bytes), "t.tfx");
    ASSERT_EQ(model.num_strands(), 3u) << version;
    EXPECT_EQ(model.num_points(), 12u);
    EXPECT_FLOAT_EQ(model.points[3 * 5 + 1], 5.5f);
    EXPECT_FLOAT_EQ(model.points[3 * 11 + 2], -11.0f);
  }
}

TEST(Ct2HairBinReader, ReadsPositionsAndDropsTangentsAndLabels) {
  ByteWriter writer;
  writer.Write<std::int32_t>(2);
  for (int s = 0; s < 2; ++s) {
    writer.Write<std::int32_t>(s + 1);
    for (int v = 0; v <= s; ++v) {
      const float record[7] = {float(s), float(v), 1, 0, 0, 1, 7};
      writer.WriteArray(record, 7);
    }
  }
  const std::string bytes = writer.bytes();
  EXPECT_EQ(DetectStrandFormat(AsBytes(bytes), "c.bin"), StrandFormat::kCt2HairBin);
  const HairModel model = ReadCt2HairBin(AsBytes(bytes), "c.bin");
  ASSERT_EQ(model.num_strands(), 2u);
  EXPECT_EQ(model.strand_size(1), 2u);
  EXPECT_EQ(model.points, (std::vector<float>{0, 0, 1, 1, 0, 1, 1, 1, 1}));
}

TEST(NumpyReader, ReadsFloat32StrandArrays) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 3), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string bytes = "\x93NUMPY\x01";
  bytes.push_back('\0');
  const std::uint16_t length = static_cast<std::uint16_t>(header.size());
  bytes.append(reinterpret_cast<const char*>(&length), 2);
  bytes += header;
  for (int i = 0; i < 18; ++i) {
    const float f = float(i);
    bytes.append(reinterpret_cast<const char*>(&f), 4);
  }
  EXPECT_EQ(DetectStrandFormat(AsBytes(bytes), "a"), StrandFormat::kNumpy);
  const HairModel model = ReadNumpyStrands(AsBytes(bytes), "a.npy");
  ASSERT_EQ(model.num_strands(), 2u);
  EXPECT_EQ(model.strand_size(0), 3u);
  EXPECT_FLOAT_EQ(model.points[17], 17.0f);
}

TEST(WriteHairModel, WritesAtomicallyAndLeavesNoTemporaryFileOnFailure) {
  const auto dir = std::filesystem::temp_directory_path() / ("hair_atomic_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const HairModel model = MakeSmallModel();
  WriteHairModel(model, dir / "ok.hair", StrandFormat::kCemYukselHair);
  EXPECT_TRUE(std::filesystem::exists(dir / "ok.hair"));
  HairModel broken = model;
  broken.points[0] = std::nanf("");
  EXPECT_THROW(WriteHairModel(broken, dir / "broken.hair", StrandFormat::kCemYukselHair), ValueError);
  EXPECT_THROW(WriteHairModel(model, dir / "missing-folder" / "x.hair", StrandFormat::kCemYukselHair), IoError);
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "ok.hair");
  }
  EXPECT_EQ(files, 1u);
  std::filesystem::remove_all(dir);
}

TEST(DetectStrandFormat, FallsBackToTheExtensionsReaderForPreciseErrors) {
  // A truncated .data fits no layout: the .data reader reports where it broke.
  std::string bytes = WriteUscData(MakeSmallModel());
  bytes.resize(bytes.size() - 3);
  EXPECT_EQ(DetectStrandFormat(AsBytes(bytes), "cut.data"), StrandFormat::kUscData);
  EXPECT_THROW(DetectStrandFormat(AsBytes(std::string("\x01\x02\x03\x04\x05", 5)), "mystery"), FormatError);
}

}  // namespace
}  // namespace hair
