#include "base/errors.h"

namespace hair {
namespace {

// Appends piece by piece: GCC 12 warns (-Wrestrict, a false positive) on chains of operator+.
std::string Located(const std::string& source_name, const char* unit, std::uint64_t where, const std::string& what) {
  std::string message;
  message.reserve(source_name.size() + what.size() + 32);
  message.append(source_name).append(": ").append(unit).append(" ").append(std::to_string(where)).append(": ").append(what);
  return message;
}

}  // namespace

void ThrowFormatErrorAt(const std::string& source_name, std::uint64_t byte_offset, const std::string& what) {
  throw FormatError(Located(source_name, "byte", byte_offset, what));
}

void ThrowFormatErrorAtLine(const std::string& source_name, std::uint64_t line, const std::string& what) {
  throw FormatError(Located(source_name, "line", line, what));
}

}  // namespace hair
