// Decoder robustness, named as sentences (meshoptimizer's style): every truncation of a valid
// file is rejected with a FormatError, negative and huge counts are rejected before anything is
// allocated, and NaN is rejected.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <limits>

#include "base/errors.h"
#include "formats/byte_reader.h"
#include "formats/image_files.h"
#include "formats/strand_formats.h"
#include "formats/test_support.h"

namespace hair {
namespace {

using testing::AsBytes;
using testing::MakeSmallModel;

using Reader = HairModel (*)(std::span<const std::uint8_t>, const std::string&);

// Binary layouts need every byte: each shorter prefix must fail with a FormatError.
void ExpectEveryTruncationRejected(const std::string& bytes, Reader reader, const char* what) {
  for (std::size_t length = 0; length < bytes.size(); ++length) {
    const std::span<const std::uint8_t> prefix(reinterpret_cast<const std::uint8_t*>(bytes.data()), length);
    try {
      reader(prefix, "cut");
      ADD_FAILURE() << what << ": truncation to " << length << " of " << bytes.size() << " bytes was accepted";
      return;
    } catch (const FormatError&) {
    }
  }
}

// Text layouts can be valid when cut at a line end: each prefix either fails with a FormatError
// or reads as a valid model with no more vertices than the whole file.
void ExpectEveryTruncationRejectedOrValid(const std::string& bytes, Reader reader, std::size_t full_points) {
  for (std::size_t length = 0; length < bytes.size(); ++length) {
    const std::span<const std::uint8_t> prefix(reinterpret_cast<const std::uint8_t*>(bytes.data()), length);
    try {
      const HairModel model = reader(prefix, "cut");
      EXPECT_NO_THROW(model.Validate("cut"));
      EXPECT_LE(model.num_points(), full_points);
    } catch (const FormatError&) {
    }
  }
}

template <typename T>
void Poke(std::string& bytes, std::size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

TEST(DecoderRobustness, ReadUscDataRejectsEveryTruncation) {
  ExpectEveryTruncationRejected(WriteUscData(MakeSmallModel()), &ReadUscData, "data");
}

TEST(DecoderRobustness, ReadUscDataRejectsNegativeStrandCount) {
  std::string bytes = WriteUscData(MakeSmallModel());
  Poke<std::int32_t>(bytes, 0, -1);
  EXPECT_THROW(ReadUscData(AsBytes(bytes), "neg.data"), FormatError);
}

TEST(DecoderRobustness, ReadUscDataRejectsHugeCountsBeforeAllocating) {
  std::string bytes = WriteUscData(MakeSmallModel());
  Poke<std::int32_t>(bytes, 0, std::numeric_limits<std::int32_t>::max());
  EXPECT_THROW(ReadUscData(AsBytes(bytes), "huge.data"), FormatError);
  bytes = WriteUscData(MakeSmallModel());
  Poke<std::int32_t>(bytes, 4, std::numeric_limits<std::int32_t>::max());
  EXPECT_THROW(ReadUscData(AsBytes(bytes), "huge.data"), FormatError);
  Poke<std::int32_t>(bytes, 4, -7);
  EXPECT_THROW(ReadUscData(AsBytes(bytes), "neg.data"), FormatError);
  Poke<std::int32_t>(bytes, 4, 0);
  EXPECT_THROW(ReadUscData(AsBytes(bytes), "zero.data"), FormatError);
}

TEST(DecoderRobustness, ReadUscDataRejectsNaNAndInfinity) {
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    std::string bytes = WriteUscData(MakeSmallModel());
    Poke<float>(bytes, 8 + 4, bad);
    try {
      ReadUscData(AsBytes(bytes), "nan.data");
      ADD_FAILURE() << "non-finite value accepted";
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("nan.data: byte 12"), std::string::npos) << e.what();
    }
  }
}

TEST(DecoderRobustness, ReadCemYukselHairRejectsEveryTruncation) {
  ExpectEveryTruncationRejected(WriteCemYukselHair(MakeSmallModel()), &ReadCemYukselHair, "hair");
}

TEST(DecoderRobustness, ReadCemYukselHairRejectsHugeCountsUnknownBitsAndMissingPoints) {
  const std::string good = WriteCemYukselHair(MakeSmallModel());
  std::string bytes = good;
  Poke<std::uint32_t>(bytes, 8, std::numeric_limits<std::uint32_t>::max());
  EXPECT_THROW(ReadCemYukselHair(AsBytes(bytes), "huge.hair"), FormatError);
  bytes = good;
  Poke<std::uint32_t>(bytes, 4, std::numeric_limits<std::uint32_t>::max());
  EXPECT_THROW(ReadCemYukselHair(AsBytes(bytes), "huge.hair"), FormatError);
  bytes = good;
  Poke<std::uint32_t>(bytes, 12, 0x21);
  EXPECT_THROW(ReadCemYukselHair(AsBytes(bytes), "bits.hair"), FormatError);
  bytes = good;
  Poke<std::uint32_t>(bytes, 12, 0x1);
  EXPECT_THROW(ReadCemYukselHair(AsBytes(bytes), "nopoints.hair"), FormatError);
  bytes = good;
  Poke<std::uint32_t>(bytes, 8, 5);  // Point count disagrees with the segments.
  EXPECT_THROW(ReadCemYukselHair(AsBytes(bytes), "count.hair"), FormatError);
}

// Found by fuzz_detect_and_read: without a segment array nothing but the point count bounds the
// strand count, and 2^32 strand offsets were allocated before the counts were compared.
TEST(DecoderRobustness, ReadCemYukselHairRejectsHugeStrandCountWithoutSegmentArray) {
  ExampleModelOptions options;
  options.num_strands = 3;
  options.vertices_per_strand = 4;
  options.with_attributes = false;
  std::string bytes = WriteCemYukselHair(MakeExampleHairModel(options));
  std::uint32_t flags;
  std::memcpy(&flags, bytes.data() + 12, 4);
  ASSERT_EQ(flags & 1u, 0u);
  Poke<std::uint32_t>(bytes, 4, std::numeric_limits<std::uint32_t>::max());
  EXPECT_THROW(ReadCemYukselHair(AsBytes(bytes), "many.hair"), FormatError);
}

TEST(DecoderRobustness, ReadCemYukselHairRejectsNaNInPointsAndDefaults) {
  std::string bytes = WriteCemYukselHair(MakeSmallModel());
  Poke<float>(bytes, 20, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW(ReadCemYukselHair(AsBytes(bytes), "nan.hair"), FormatError);
  bytes = WriteCemYukselHair(MakeSmallModel());
  Poke<float>(bytes, 128 + 2 * 12 + 4, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW(ReadCemYukselHair(AsBytes(bytes), "nan.hair"), FormatError);
}

TEST(DecoderRobustness, ReadPlyStrandsRejectsEveryTruncationOfBinary) {
  ExpectEveryTruncationRejected(WritePlyStrands(MakeSmallModel()), &ReadPlyStrands, "ply");
}

TEST(DecoderRobustness, ReadPlyStrandsRejectsHugeElementCounts) {
  const std::string text = "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\nproperty float x\n"
                           "property float y\nproperty float z\nelement strand 1\nproperty uint nsegs\nend_header\n";
  EXPECT_THROW(ReadPlyStrands(AsBytes(text), "huge.ply"), FormatError);
  const std::string list = "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
                           "element strand 1\nproperty list uint int vertex_indices\nend_header\n\xff\xff\xff\x7f";
  EXPECT_THROW(ReadPlyStrands(AsBytes(list), "list.ply"), FormatError);
}

TEST(DecoderRobustness, ReadPlyStrandsRejectsNaNAndNegativeSegmentCounts) {
  const std::string nan = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                          "element strand 1\nproperty int nsegs\nend_header\n0 0 nan\n0 0 1\n1\n";
  EXPECT_THROW(ReadPlyStrands(AsBytes(nan), "nan.ply"), FormatError);
  const std::string negative = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                               "element strand 1\nproperty int nsegs\nend_header\n0 0 0\n0 0 1\n-1\n";
  EXPECT_THROW(ReadPlyStrands(AsBytes(negative), "neg.ply"), FormatError);
  const std::string mismatch = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                               "element strand 1\nproperty int nsegs\nend_header\n0 0 0\n0 0 1\n5\n";
  EXPECT_THROW(ReadPlyStrands(AsBytes(mismatch), "mismatch.ply"), FormatError);
}

TEST(DecoderRobustness, ReadObjStrandsRejectsOrSurvivesEveryTruncation) {
  const HairModel model = MakeSmallModel();
  ExpectEveryTruncationRejectedOrValid(WriteObjStrands(model), &ReadObjStrands, model.num_points());
}

TEST(DecoderRobustness, ReadObjStrandsRejectsNaNAndZeroIndex) {
  EXPECT_THROW(ReadObjStrands(AsBytes("v 0 nan 0\nv 0 0 0\nl 1 2\n"), "nan.obj"), FormatError);
  EXPECT_THROW(ReadObjStrands(AsBytes("v 0 0 0\nv 0 0 0\nl 0 1\n"), "zero.obj"), FormatError);
  EXPECT_THROW(ReadObjStrands(AsBytes("v 0 0 0\nv 0 0 0\nl -3 1\n"), "neg.obj"), FormatError);
}

// Found by fuzz_obj_strands: a finite double such as 1e76 overflows to infinity as float32.
TEST(DecoderRobustness, TextReadersRejectNumbersThatOverflowFloat32) {
  EXPECT_THROW(ReadObjStrands(AsBytes("v 0 -0.17E76 0\nv 0 0 0\nl 1 2\n"), "big.obj"), FormatError);
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
                          "element strand 1\nproperty int nsegs\nend_header\n0 0 1e39\n0 0 1\n1\n";
  EXPECT_THROW(ReadPlyStrands(AsBytes(ply), "big.ply"), FormatError);
  const std::string usda = "#usda 1.0\ndef BasisCurves \"c\"\n{\n int[] curveVertexCounts = [1]\n point3f[] points = [(1e39, 0, 0)]\n}\n";
  EXPECT_THROW(ReadUsdaCurves(AsBytes(usda), "big.usda"), FormatError);
}

// Found by fuzz_tressfx: zero strands meant a memcpy from an empty vector's null pointer.
TEST(DecoderRobustness, ReadersAcceptFilesWithNoStrands) {
  std::string bytes(16, '\0');
  const float version = 4.0f;
  const std::uint32_t per_strand = 1, offset = 16;
  std::memcpy(bytes.data(), &version, 4);
  std::memcpy(bytes.data() + 8, &per_strand, 4);
  std::memcpy(bytes.data() + 12, &offset, 4);
  EXPECT_EQ(ReadTressFx(AsBytes(bytes), "empty.tfx").num_strands(), 0u);
  EXPECT_EQ(ReadUsdaCurves(AsBytes(WriteUsdaCurves(HairModel())), "empty.usda").num_strands(), 0u);
  EXPECT_EQ(ReadCemYukselHair(AsBytes(WriteCemYukselHair(HairModel())), "empty.hair").num_strands(), 0u);
  EXPECT_EQ(ReadUscData(AsBytes(WriteUscData(HairModel())), "empty.data").num_strands(), 0u);
}

TEST(DecoderRobustness, ReadUsdaCurvesRejectsOrSurvivesEveryTruncation) {
  const HairModel model = MakeSmallModel();
  ExpectEveryTruncationRejectedOrValid(WriteUsdaCurves(model), &ReadUsdaCurves, model.num_points());
}

TEST(DecoderRobustness, ReadUsdaCurvesRejectsNaNAndNonPositiveCounts) {
  const std::string nan = "#usda 1.0\ndef BasisCurves \"c\"\n{\n int[] curveVertexCounts = [1]\n point3f[] points = [(nan, 0, 0)]\n}\n";
  EXPECT_THROW(ReadUsdaCurves(AsBytes(nan), "nan.usda"), FormatError);
  const std::string zero = "#usda 1.0\ndef BasisCurves \"c\"\n{\n int[] curveVertexCounts = [0]\n point3f[] points = []\n}\n";
  EXPECT_THROW(ReadUsdaCurves(AsBytes(zero), "zero.usda"), FormatError);
}

std::string SmallTressFx() {
  ByteWriter writer;
  writer.Write<float>(4.0f);
  writer.Write<std::uint32_t>(2);
  writer.Write<std::uint32_t>(3);
  writer.Write<std::uint32_t>(16);
  for (int i = 0; i < 24; ++i) writer.Write<float>(float(i));
  return std::move(writer.bytes());
}

TEST(DecoderRobustness, ReadTressFxRejectsEveryTruncation) {
  ExpectEveryTruncationRejected(SmallTressFx(), &ReadTressFx, "tfx");
}

TEST(DecoderRobustness, ReadTressFxRejectsHugeCountsBadVersionAndOffsetsInsideTheHeader) {
  std::string bytes = SmallTressFx();
  Poke<std::uint32_t>(bytes, 4, 0x7fffffff);
  EXPECT_THROW(ReadTressFx(AsBytes(bytes), "huge.tfx"), FormatError);
  bytes = SmallTressFx();
  Poke<float>(bytes, 0, 5.0f);
  EXPECT_THROW(ReadTressFx(AsBytes(bytes), "v5.tfx"), FormatError);
  bytes = SmallTressFx();
  Poke<std::uint32_t>(bytes, 12, 4);
  EXPECT_THROW(ReadTressFx(AsBytes(bytes), "offset.tfx"), FormatError);
  bytes = SmallTressFx();
  Poke<float>(bytes, 16 + 4, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW(ReadTressFx(AsBytes(bytes), "nan.tfx"), FormatError);
}

std::string SmallCt2HairBin() {
  ByteWriter writer;
  writer.Write<std::int32_t>(2);
  for (int s = 0; s < 2; ++s) {
    writer.Write<std::int32_t>(2);
    for (int i = 0; i < 14; ++i) writer.Write<float>(float(i));
  }
  return std::move(writer.bytes());
}

TEST(DecoderRobustness, ReadCt2HairBinRejectsEveryTruncation) {
  ExpectEveryTruncationRejected(SmallCt2HairBin(), &ReadCt2HairBin, "bin");
}

TEST(DecoderRobustness, ReadCt2HairBinRejectsNegativeHugeCountsAndNaN) {
  std::string bytes = SmallCt2HairBin();
  Poke<std::int32_t>(bytes, 0, -2);
  EXPECT_THROW(ReadCt2HairBin(AsBytes(bytes), "neg.bin"), FormatError);
  bytes = SmallCt2HairBin();
  Poke<std::int32_t>(bytes, 4, 1 << 30);
  EXPECT_THROW(ReadCt2HairBin(AsBytes(bytes), "huge.bin"), FormatError);
  bytes = SmallCt2HairBin();
  Poke<float>(bytes, 8 + 16, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW(ReadCt2HairBin(AsBytes(bytes), "nan.bin"), FormatError);
}

TEST(DecoderRobustness, ReadNumpyStrandsRejectsBadHeadersAndHugeShapes) {
  auto make = [](const std::string& dict, std::size_t payload) {
    std::string bytes = "\x93NUMPY\x01";
    bytes.push_back('\0');
    const std::uint16_t length = static_cast<std::uint16_t>(dict.size());
    bytes.append(reinterpret_cast<const char*>(&length), 2);
    bytes += dict;
    bytes.append(payload, '\0');
    return bytes;
  };
  const std::string good = make("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 2, 3), }\n", 24);
  EXPECT_NO_THROW(ReadNumpyStrands(AsBytes(good), "ok.npy"));
  ExpectEveryTruncationRejected(good, &ReadNumpyStrands, "npy");
  EXPECT_THROW(ReadNumpyStrands(AsBytes(make("{'descr': '<f4', 'fortran_order': False, 'shape': (99999999, 99999, 3), }\n", 24)), "h.npy"), FormatError);
  EXPECT_THROW(ReadNumpyStrands(AsBytes(make("{'descr': '<i4', 'fortran_order': False, 'shape': (1, 2, 3), }\n", 24)), "i.npy"), FormatError);
  EXPECT_THROW(ReadNumpyStrands(AsBytes(make("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 2, 4), }\n", 32)), "s.npy"), FormatError);
}

// Photos: OpenCV decodes a cut JPEG or PNG as far as it goes and greys the rest, so every
// prefix of a whole photo is rejected before decoding; a foreign file is rejected by signature.
TEST(DecoderRobustness, DecodePhotoRejectsEveryTruncationAndForeignFiles) {
  cv::Mat image(24, 32, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  for (const char* ext : {".png", ".jpg"}) {
    std::vector<std::uint8_t> bytes;
    ASSERT_TRUE(cv::imencode(ext, image, bytes));
    const cv::Mat decoded = DecodePhotoBytes(bytes, "whole");
    EXPECT_EQ(decoded.size(), image.size());
    EXPECT_EQ(decoded.type(), CV_8UC3);
    for (std::size_t length = 0; length < bytes.size(); ++length) {
      const std::vector<std::uint8_t> prefix(bytes.begin(), bytes.begin() + std::ptrdiff_t(length));
      EXPECT_THROW(DecodePhotoBytes(prefix, "cut"), FormatError) << ext << " cut to " << length << " of " << bytes.size();
    }
  }
  const std::string text = "P6 not really";
  EXPECT_THROW(DecodePhotoBytes(std::vector<std::uint8_t>(text.begin(), text.end()), "text"), FormatError);
  // A valid signature with garbage after it.
  std::vector<std::uint8_t> garbage{0xFF, 0xD8, 0xFF, 0x00, 0x01, 0x02, 0xFF, 0xD9};
  EXPECT_THROW(DecodePhotoBytes(garbage, "garbage"), FormatError);
}

// A header that claims a gigantic image is refused before anything is allocated: the photo
// fuzzer's find, a 138-byte JPEG whose frame header says 20,558 x 35,209 pixels (OpenCV would
// allocate 2.2 GB for it), and a PNG and a BMP header saying 40,000 x 40,000.
TEST(DecoderRobustness, DecodePhotoRefusesAHeaderThatClaimsMoreThan100Megapixels) {
  const std::string jpeg_base64 =
      "/9j/4AAQSkZJRgABAgABADcuMTAwAP/bAEMACAQEBAQEBQUFBQUFBggIBwcHBgYHBwgICAgJCQkIckMlR4W4JEe/zColmQzaTrjkfFVx4u+f9+baERIhBwBCExRB/8AAEQiJiVBOAwESAAISAAMSAP/"
      "aAAwDAQACEQMRAD8ARq3Hy2lEhEhZXf/Z";
  std::vector<std::uint8_t> jpeg;
  {
    static const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    unsigned value = 0;
    int bits = 0;
    for (char c : jpeg_base64) {
      value = (value << 6) | unsigned(alphabet.find(c));
      bits += 6;
      if (bits >= 8) bits -= 8, jpeg.push_back(std::uint8_t((value >> bits) & 0xFF));
    }
  }
  ASSERT_EQ(jpeg.size(), 138u);
  try {
    DecodePhotoBytes(jpeg, "huge.jpg");
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("20558 x 35209"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("huge.jpg"), std::string::npos) << e.what();
  }
  cv::Mat small(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  for (const char* ext : {".png", ".bmp"}) {
    std::vector<std::uint8_t> bytes;
    ASSERT_TRUE(cv::imencode(ext, small, bytes));
    EXPECT_EQ(DecodePhotoBytes(bytes, "small").size(), small.size());
    const std::uint32_t side = 40000;
    if (std::string(ext) == ".png") {
      for (int k = 0; k < 4; ++k) bytes[std::size_t(16 + k)] = bytes[std::size_t(20 + k)] = std::uint8_t(side >> (24 - 8 * k));
    } else {
      std::memcpy(&bytes[18], &side, 4);
      std::memcpy(&bytes[22], &side, 4);
    }
    EXPECT_THROW(DecodePhotoBytes(bytes, "huge"), FormatError) << ext;
  }
}

}  // namespace
}  // namespace hair
