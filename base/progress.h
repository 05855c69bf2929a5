// Progress reporting from libraries, which never print: long work calls a ProgressCallback and
// the CLI draws the bar (OpenVDB's interrupter pattern).
#pragma once

#include <cstddef>
#include <functional>
#include <string_view>

namespace hair {

/// Called with the units done so far and the total. Returning false asks the work to stop early
/// (it stops at the next safe point, with everything written so far complete and valid).
using ProgressCallback = std::function<bool(std::size_t done, std::size_t total)>;

}  // namespace hair
