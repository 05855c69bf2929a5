// libFuzzer target for one reader, chosen at compile time by HAIR_FUZZ_READER (see
// CMakeLists.txt). A reader may reject input only with FormatError; anything else -- a crash, a
// sanitizer report, another exception, a model that fails its own invariants -- is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>
#include <vector>

#include "base/errors.h"
#include "formats/cameras.h"
#include "formats/image_files.h"
#include "formats/strand_formats.h"

namespace {

[[maybe_unused]] void CheckModel(const hair::HairModel& model) {
  try {
    model.Validate("fuzz");
  } catch (const hair::ValueError&) {
    std::abort();  // A reader returned a model that breaks the invariants.
  }
}

[[maybe_unused]] void FuzzDetectAndRead(std::span<const std::uint8_t> bytes) {
  const hair::StrandFormat format = hair::DetectStrandFormat(bytes, "fuzz");
  CheckModel(hair::ReadStrands(bytes, format, "fuzz"));
}

[[maybe_unused]] void FuzzCamerasJson(std::span<const std::uint8_t> bytes) {
  hair::ParseCamerasJson(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), "fuzz");
}

[[maybe_unused]] void FuzzDecodePhoto(std::span<const std::uint8_t> bytes) {
  hair::DecodePhotoBytes(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), "fuzz");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  try {
#if defined(HAIR_FUZZ_MODEL_READER)
    CheckModel(hair::HAIR_FUZZ_MODEL_READER(bytes, "fuzz"));
#elif defined(HAIR_FUZZ_FUNCTION)
    HAIR_FUZZ_FUNCTION(bytes);
#else
#error "define HAIR_FUZZ_MODEL_READER or HAIR_FUZZ_FUNCTION"
#endif
  } catch (const hair::FormatError&) {
    // Rejected cleanly: the expected outcome for most inputs.
  }
  return 0;
}
