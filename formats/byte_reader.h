// Bounds-checked little/big-endian reads over untrusted bytes. Every read names the field, so a
// short file fails with "file: byte N: expected <field> (4 bytes), 2 bytes left".
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>

#include "base/errors.h"

namespace hair {

/// True when `value` is finite and stays finite as a float32 (text and float64 inputs are
/// narrowed to float32, and 1e39 would become infinity).
inline bool IsFiniteAsFloat32(double value) { return std::isfinite(value) && std::abs(value) <= 3.4028234663852886e38; }

class ByteReader {
 public:
  /// @param bytes        the whole file; must outlive the reader.
  /// @param source_name  how errors name the input (usually its path).
  ByteReader(std::span<const std::uint8_t> bytes, std::string source_name)
      : bytes_(bytes), source_name_(std::move(source_name)) {}

  std::size_t offset() const { return offset_; }
  std::size_t size() const { return bytes_.size(); }
  std::size_t remaining() const { return bytes_.size() - offset_; }
  const std::string& source_name() const { return source_name_; }
  bool big_endian() const { return big_endian_; }
  void set_big_endian(bool big_endian) { big_endian_ = big_endian; }

  /// Reads one arithmetic value in the reader's byte order.
  template <typename T>
  T Read(const char* field) {
    static_assert(std::is_arithmetic_v<T>);
    Require(sizeof(T), field);
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    if (big_endian_ != (std::endian::native == std::endian::big)) value = ByteSwap(value);
    offset_ += sizeof(T);
    return value;
  }

  /// Reads a float and rejects NaN and infinity.
  float ReadFiniteFloat(const char* field) {
    const std::size_t at = offset_;
    const float value = Read<float>(field);
    if (!std::isfinite(value)) Fail(at, std::string(field) + " is not a finite number");
    return value;
  }

  /// Reads a double and rejects NaN, infinity and values outside float32's range.
  double ReadFiniteFloat64(const char* field) {
    const std::size_t at = offset_;
    const double value = Read<double>(field);
    if (!IsFiniteAsFloat32(value)) Fail(at, std::string(field) + " is not a finite float32-range number");
    return value;
  }

  /// Checks that `count` elements of `element_size` bytes fit in what is left, before anything
  /// is allocated for them. Overflow-safe for any 64-bit count.
  void RequireElements(std::uint64_t count, std::uint64_t element_size, const char* what) const {
    if (element_size != 0 && count > remaining() / element_size) {
      Fail(offset_, "expected " + std::to_string(count) + " " + what + " (" +
                        std::to_string(element_size) + " bytes each), but only " +
                        std::to_string(remaining()) + " bytes are left");
    }
  }

  /// Copies `count` values of type T, converting byte order, into `out` (which must hold them);
  /// when `finite_check` is set, rejects NaN/Inf and says at which element.
  template <typename T>
  void ReadArray(T* out, std::size_t count, const char* what, bool finite_check) {
    RequireElements(count, sizeof(T), what);
    if (count == 0) return;  // memcpy must not see the null pointer of an empty vector.
    const std::size_t start = offset_;
    std::memcpy(out, bytes_.data() + offset_, count * sizeof(T));
    if (big_endian_ != (std::endian::native == std::endian::big)) {
      for (std::size_t i = 0; i < count; ++i) out[i] = ByteSwap(out[i]);
    }
    offset_ += count * sizeof(T);
    if constexpr (std::is_floating_point_v<T>) {
      if (finite_check) {
        for (std::size_t i = 0; i < count; ++i) {
          if (!std::isfinite(out[i])) {
            Fail(start + i * sizeof(T), std::string(what) + " value " + std::to_string(i) +
                                            " is not a finite number");
          }
        }
      }
    }
  }

  void Skip(std::uint64_t count, const char* what) {
    Require(count, what);
    offset_ += static_cast<std::size_t>(count);
  }

  void Seek(std::uint64_t offset, const char* what) {
    if (offset > bytes_.size()) {
      Fail(offset_, std::string(what) + " points to byte " + std::to_string(offset) +
                        ", past the end of the file (" + std::to_string(bytes_.size()) + " bytes)");
    }
    offset_ = static_cast<std::size_t>(offset);
  }

  [[noreturn]] void Fail(std::uint64_t at, const std::string& what) const {
    ThrowFormatErrorAt(source_name_, at, what);
  }

 private:
  void Require(std::uint64_t count, const char* field) const {
    if (count > remaining()) {
      Fail(offset_, std::string("expected ") + field + " (" + std::to_string(count) +
                        " bytes), but only " + std::to_string(remaining()) + " bytes are left");
    }
  }

  template <typename T>
  static T ByteSwap(T value) {
    if constexpr (sizeof(T) == 1) {
      return value;
    } else {
      std::uint8_t raw[sizeof(T)];
      std::memcpy(raw, &value, sizeof(T));
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
      std::memcpy(&value, raw, sizeof(T));
      return value;
    }
  }

  std::span<const std::uint8_t> bytes_;
  std::string source_name_;
  std::size_t offset_ = 0;
  bool big_endian_ = false;
};

/// Appends little-endian binary values to a byte string (all our binary writers are LE).
class ByteWriter {
 public:
  template <typename T>
  void Write(T value) {
    static_assert(std::is_arithmetic_v<T>);
    static_assert(std::endian::native == std::endian::little, "writers assume a little-endian host");
    const auto* raw = reinterpret_cast<const char*>(&value);
    bytes_.append(raw, sizeof(T));
  }
  template <typename T>
  void WriteArray(const T* values, std::size_t count) {
    bytes_.append(reinterpret_cast<const char*>(values), count * sizeof(T));
  }
  void WriteBytes(const void* data, std::size_t count) {
    bytes_.append(static_cast<const char*>(data), count);
  }
  void Reserve(std::size_t count) { bytes_.reserve(count); }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

}  // namespace hair
