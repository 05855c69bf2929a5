// The small exception set every layer throws, and the exit codes the CLIs map them to.
//
// Untrusted input (every file, every video) fails with FormatError; a file that cannot be
// opened, read or written fails with IoError; a parameter outside its valid range fails with
// ValueError. Caller bugs are asserts, not exceptions (meshoptimizer's rule).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace hair {

/// Exit codes of hairindex and hairrecon; documented in the top README.
enum ExitCode : int {
  kExitOk = 0,
  kExitInternalError = 1,   // A bug or an unexpected exception.
  kExitUsage = 2,           // Bad command line: unknown subcommand, missing or malformed option.
  kExitIoError = 3,         // A file could not be opened, read or written.
  kExitFormatError = 4,     // An input file is malformed (says which file, where, what was expected).
  kExitValueError = 5,      // A value is out of range (an option, or a value inside a valid file).
  kExitPartial = 6,         // The job finished but some inputs were left out (see its report).
};

/// A file could not be opened, read, written or renamed.
class IoError : public std::runtime_error {
 public:
  explicit IoError(const std::string& message) : std::runtime_error(message) {}
};

/// Work stopped because its progress callback asked it to (ProgressCallback returned false).
/// An IoError to the CLI's exit codes; callers that retry on failure must let it through.
class StoppedError : public IoError {
 public:
  explicit StoppedError(const std::string& message) : IoError(message) {}
};

/// Untrusted input does not follow its format. The message names the file, the byte offset (or
/// line) and what was expected, e.g.
/// "strands.hair: byte 412: strand 37 has 0 segments; at least 1 is expected".
class FormatError : public std::runtime_error {
 public:
  explicit FormatError(const std::string& message) : std::runtime_error(message) {}
};

/// A value (an option, or a field of an otherwise well-formed file) is outside its valid range.
class ValueError : public std::runtime_error {
 public:
  explicit ValueError(const std::string& message) : std::runtime_error(message) {}
};

/// "name: byte N: what" -- the one way readers of binary formats word their errors.
[[noreturn]] void ThrowFormatErrorAt(const std::string& source_name, std::uint64_t byte_offset,
                                     const std::string& what);

/// "name: line N: what" -- the same for text formats.
[[noreturn]] void ThrowFormatErrorAtLine(const std::string& source_name, std::uint64_t line,
                                         const std::string& what);

}  // namespace hair
