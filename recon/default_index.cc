#include "recon/default_index.h"

#include <cstdlib>

#include "base/errors.h"
#include "base/timer.h"
#include "indexer/index_build.h"
#include "synth/synth.h"

namespace hair {

namespace fs = std::filesystem;

fs::path DefaultCacheFolder() {
  if (const char* dir = std::getenv("HAIR_CACHE_DIR"); dir && *dir) return dir;
  if (const char* dir = std::getenv("XDG_CACHE_HOME"); dir && *dir) return fs::path(dir) / "hair-toolkit";
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "hair-toolkit";
  return fs::temp_directory_path() / "hair-toolkit-cache";
}

void DefaultIndexOptions::Check() const {
  if (styles < 1 || styles > 1'000'000) throw ValueError("default index: styles must be in [1, 1000000], got " + std::to_string(styles));
  if (strands < 1 || strands > 10'000) throw ValueError("default index: strands must be in [1, 10000], got " + std::to_string(strands));
  if (vertices < 2 || vertices > 1000) throw ValueError("default index: vertices must be in [2, 1000], got " + std::to_string(vertices));
  if (cache.empty()) throw ValueError("default index: no cache folder (set HAIR_CACHE_DIR or HOME)");
}

fs::path DefaultIndexOptions::Folder() const {
  return cache / ("procedural-s" + std::to_string(seed) + "-" + std::to_string(styles) + "-styles-" + std::to_string(strands) + "x" + std::to_string(vertices));
}

DefaultIndex EnsureDefaultIndex(const DefaultIndexOptions& options, const std::function<void(const std::string&)>& step, const ProgressCallback& progress) {
  options.Check();
  const Stopwatch clock;
  DefaultIndex result;
  const fs::path folder = options.Folder();
  result.database = folder / "database";
  result.index = folder / "index";
  if (fs::exists(result.index / "index.json") && fs::exists(result.database / "manifest.json")) return result;
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) throw IoError(folder.string() + ": cannot create the default index's folder (" + error.message() + "); set HAIR_CACHE_DIR or pass --index");
  result.made = true;
  if (step) step("default database");
  SynthOptions synth;
  synth.count = options.styles, synth.strands = options.strands, synth.vertices = options.vertices, synth.seed = options.seed;
  synth.output = result.database;
  synth.jobs = options.jobs;
  SynthesizeDatabase(synth, progress);
  if (step) step("default index");
  IndexBuildOptions build;
  build.database = result.database;
  build.output = result.index;
  build.jobs = options.jobs;
  const IndexBuildReport report = BuildIndex(build, progress);
  if (report.interrupted || !fs::exists(result.index / "index.json"))
    throw IoError(result.index.string() + ": the default index was not completed; run again to resume it");
  result.seconds = clock.Seconds();
  return result;
}

}  // namespace hair
