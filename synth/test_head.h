// One procedural head per test binary: building it takes about a second.
#pragma once

#include "synth/procedural_head.h"

namespace hair::testing {

inline const ProceduralHead& TestHead(int num_roots = 2000) {
  static const ProceduralHead head = [num_roots] {
    ProceduralHeadOptions options;
    options.num_roots = num_roots;
    return BuildProceduralHead(options);
  }();
  return head;
}

}  // namespace hair::testing
