#include "formats/byte_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace hair {
namespace {

TEST(ByteReader, ReadsLittleAndBigEndian) {
  const std::uint8_t bytes[] = {0x01, 0x02, 0x03, 0x04};
  ByteReader little(bytes, "x");
  EXPECT_EQ(little.Read<std::uint32_t>("v"), 0x04030201u);
  ByteReader big(bytes, "x");
  big.set_big_endian(true);
  EXPECT_EQ(big.Read<std::uint32_t>("v"), 0x01020304u);
}

TEST(ByteReader, ShortReadNamesFileOffsetAndField) {
  const std::uint8_t bytes[] = {1, 2, 3, 4, 5, 6};
  ByteReader reader(bytes, "f.bin");
  reader.Read<std::uint32_t>("count");
  try {
    reader.Read<std::uint32_t>("second count");
    FAIL() << "expected a FormatError";
  } catch (const FormatError& e) {
    EXPECT_STREQ(e.what(), "f.bin: byte 4: expected second count (4 bytes), but only 2 bytes are left");
  }
}

TEST(ByteReader, RequireElementsRejectsCountsThatOverflow) {
  const std::uint8_t bytes[16] = {};
  ByteReader reader(bytes, "x");
  EXPECT_NO_THROW(reader.RequireElements(4, 4, "floats"));
  EXPECT_THROW(reader.RequireElements(5, 4, "floats"), FormatError);
  EXPECT_THROW(reader.RequireElements(std::numeric_limits<std::uint64_t>::max(), 12, "points"), FormatError);
}

TEST(ByteReader, ReadArrayRejectsNaNAndSaysWhichElement) {
  float values[3] = {1.0f, std::numeric_limits<float>::quiet_NaN(), 2.0f};
  ByteReader reader(std::span(reinterpret_cast<const std::uint8_t*>(values), sizeof(values)), "n.data");
  float out[3];
  try {
    reader.ReadArray(out, 3, "points", true);
    FAIL() << "expected a FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("byte 4: points value 1 is not a finite number"), std::string::npos) << e.what();
  }
}

TEST(ByteReader, SeekPastEndIsRejected) {
  const std::uint8_t bytes[8] = {};
  ByteReader reader(bytes, "x");
  EXPECT_NO_THROW(reader.Seek(8, "offset"));
  EXPECT_THROW(reader.Seek(9, "offset"), FormatError);
}

}  // namespace
}  // namespace hair
