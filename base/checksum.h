// A 64-bit content hash (FNV-1a, 8 bytes at a time) for manifests and index shards: stable
// across platforms and releases, so a checksum written once can be verified forever.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>

namespace hair {

inline std::uint64_t Checksum64(std::span<const std::uint8_t> bytes) {
  std::uint64_t hash = 0xcbf29ce484222325ull;
  constexpr std::uint64_t kPrime = 0x100000001b3ull;
  std::size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    std::uint64_t word;
    std::memcpy(&word, bytes.data() + i, 8);
    hash = (hash ^ word) * kPrime;
    hash ^= hash >> 29;
  }
  for (; i < bytes.size(); ++i) hash = (hash ^ bytes[i]) * kPrime;
  return hash ^ (hash >> 32);
}

/// 16 lowercase hex digits.
inline std::string ChecksumHex(std::uint64_t checksum) {
  static const char* kDigits = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i, checksum >>= 4) out[i] = kDigits[checksum & 0xf];
  return out;
}

}  // namespace hair
