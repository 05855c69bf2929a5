// Fast number formatting for the text writers (OBJ, USDA): std::to_chars gives the shortest
// text that reads back to the same float32, several times faster than printf("%.9g").
#pragma once

#include <charconv>
#include <cstdint>
#include <string>

namespace hair {

inline void AppendFloat(std::string& out, float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, result.ptr);
}

inline void AppendUnsigned(std::string& out, std::uint64_t value) {
  char buffer[24];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, result.ptr);
}

/// "(x, y, z)"
inline void AppendTuple3(std::string& out, const float* xyz) {
  out += '(';
  AppendFloat(out, xyz[0]);
  out += ", ";
  AppendFloat(out, xyz[1]);
  out += ", ";
  AppendFloat(out, xyz[2]);
  out += ')';
}

}  // namespace hair
