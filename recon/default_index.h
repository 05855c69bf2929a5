// The index `hairrecon run` retrieves from when the user names none (issue 20: a user's first
// `hairrecon run my_video.mp4 -o out/` gives hair): a procedural database of about 1,000 styles
// and its index, made once with progress and kept in the user's cache folder, then reused.
// Both steps resume where an interrupted first run stopped (synth keeps valid style files, the
// build keeps finished shards), and the index is only taken once `index.json` exists.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "base/progress.h"

namespace hair {

/// $HAIR_CACHE_DIR, else $XDG_CACHE_HOME/hair-toolkit, else $HOME/.cache/hair-toolkit.
std::filesystem::path DefaultCacheFolder();

struct DefaultIndexOptions {
  /// Styles of the procedural database (hairindex synth --count).
  int styles = 1000;
  /// Strands per style and vertices per strand: the output is regrown from the generic head's
  /// 10,000 roots, so the styles need only enough strands for their shape (about 0.4 MB a style).
  int strands = 1500;
  int vertices = 24;
  std::uint64_t seed = 1;
  /// Where the database and the index live: CACHE/procedural-S-STYLES-N-STRANDS-V-VERTICES/.
  std::filesystem::path cache = DefaultCacheFolder();
  int jobs = 0;

  /// Throws ValueError on counts out of range or an empty cache folder.
  void Check() const;
  /// The folder of this database and index (different options, different folder).
  std::filesystem::path Folder() const;
};

struct DefaultIndex {
  std::filesystem::path index, database;
  bool made = false;        // Made (or finished) by this call, not found ready.
  double seconds = 0;
};

/// The default index, made first if it is not there. `step` is told "default database" and
/// "default index" before each part that runs; `progress` within it. Throws IoError when the
/// cache folder cannot be written, and what synth and the build throw.
DefaultIndex EnsureDefaultIndex(const DefaultIndexOptions& options, const std::function<void(const std::string&)>& step = {},
                                const ProgressCallback& progress = {});

}  // namespace hair
