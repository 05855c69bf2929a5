#include "synth/synth.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "base/timer.h"
#include "formats/strand_formats.h"
#include "synth/hairstyle_generator.h"
#include "synth/procedural_head.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

std::string StyleFileName(int index) {
  char name[32];
  std::snprintf(name, sizeof(name), "style-%06d.hair", index);
  return name;
}

// An existing style file is kept when it parses and has the requested shape and roots: files are
// written atomically, so one that exists is complete unless something else changed it.
bool ExistingStyleIsValid(const fs::path& path, const ProceduralHead& head, int vertices) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  try {
    const auto bytes = ReadFileBytes(path);
    const HairModel model = ReadCemYukselHair(bytes, path.string());
    if (model.num_strands() != head.num_roots()) return false;
    for (std::size_t s = 0; s < model.num_strands(); ++s) {
      if (model.strand_size(s) != static_cast<std::uint32_t>(vertices)) return false;
      const float* p = model.point(model.strand_begin(s));
      const float* root = &head.roots[3 * s];
      if (std::abs(p[0] - root[0]) > 1e-3f || std::abs(p[1] - root[1]) > 1e-3f || std::abs(p[2] - root[2]) > 1e-3f) return false;
    }
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

struct StyleRow {
  bool done = false;
  std::uint64_t checksum = 0;
  std::uint64_t bytes = 0;
  std::string parameters_json;
};

}  // namespace

void SynthOptions::Check() const {
  if (count < 1 || count > 1'000'000) throw ValueError("synth: --count must be in [1, 10^6]");
  if (strands < 1 || strands > 1'000'000) throw ValueError("synth: --strands must be in [1, 10^6]");
  if (vertices < 2 || vertices > 10'000) throw ValueError("synth: --vertices must be in [2, 10^4]");
  if (output.empty()) throw ValueError("synth: an output folder (-o) is required");
  if (jobs < 0 || jobs > 1024) throw ValueError("synth: --jobs must be in [0, 1024]");
}

SynthReport SynthesizeDatabase(const SynthOptions& options, const ProgressCallback& progress) {
  options.Check();
  const Stopwatch start;
  std::error_code ec;
  fs::create_directories(options.output / "styles", ec);
  if (ec) throw IoError(options.output.string() + ": cannot create the database folder: " + ec.message());
  fs::create_directories(options.output / "head", ec);
  if (ec) throw IoError((options.output / "head").string() + ": cannot create: " + ec.message());

  // What the style files depend on. A rerun resumes only into a folder made with the same;
  // anything else would mix styles from two generators or two settings.
  const std::string identity = nlohmann::json{{"generator_version", kHairstyleGeneratorVersion}, {"seed", options.seed},
                                              {"strands", options.strands}, {"vertices", options.vertices}}.dump() + "\n";
  const fs::path identity_path = options.output / "synth.json";
  if (fs::exists(identity_path, ec)) {
    const auto existing = ReadFileBytes(identity_path);
    if (std::string(existing.begin(), existing.end()) != identity) {
      throw ValueError(options.output.string() + ": this folder holds a database made with other settings (" + identity_path.string() +
                       " says " + std::string(existing.begin(), existing.end()).substr(0, 200) + "); use another folder or delete it");
    }
  } else {
    WriteFileAtomically(identity_path, identity);
  }

  ProceduralHeadOptions head_options;
  head_options.num_roots = options.strands;
  const ProceduralHead head = BuildProceduralHead(head_options);
  WriteProceduralHead(head, (options.output / "head").string());

  HairGrowthOptions growth;
  growth.vertices_per_strand = options.vertices;
  std::vector<StyleRow> rows(options.count);
  std::atomic<int> done{0}, generated{0}, kept{0};
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> total_bytes{0};
  std::mutex progress_mutex;
  std::exception_ptr failure;

  tbb::task_arena arena(options.jobs > 0 ? options.jobs : tbb::task_arena::automatic);
  arena.execute([&] {
    // Grain 1: a style is seconds of work; TBB's work stealing balances long and short styles.
    tbb::parallel_for(tbb::blocked_range<int>(0, options.count, 1), [&](const tbb::blocked_range<int>& range) {
      for (int i = range.begin(); i < range.end(); ++i) {
        if (stop.load()) return;
        try {
          const HairstyleParameters parameters = DefaultDatabaseStyle(options.seed, static_cast<std::uint64_t>(i));
          const fs::path path = options.output / "styles" / StyleFileName(i);
          std::string bytes;
          if (ExistingStyleIsValid(path, head, options.vertices)) {
            const auto existing = ReadFileBytes(path);
            bytes.assign(existing.begin(), existing.end());
            ++kept;
          } else {
            bytes = WriteCemYukselHair(GrowHairstyle(head, parameters, growth));
            WriteFileAtomically(path, bytes);
            ++generated;
          }
          StyleRow& row = rows[i];
          row.checksum = Checksum64(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
          row.bytes = bytes.size();
          row.parameters_json = nlohmann::json(parameters).dump();
          row.done = true;
          total_bytes += bytes.size();
        } catch (...) {
          std::lock_guard lock(progress_mutex);
          if (!failure) failure = std::current_exception();
          stop = true;
          return;
        }
        const int finished = ++done;
        if (progress) {
          std::lock_guard lock(progress_mutex);
          if (!progress(static_cast<std::size_t>(finished), static_cast<std::size_t>(options.count))) stop = true;
        }
      }
    });
  });
  if (failure) std::rethrow_exception(failure);

  SynthReport report;
  report.generated = generated;
  report.kept = kept;
  report.bytes = total_bytes;
  report.interrupted = done.load() < options.count;
  if (!report.interrupted) {
    // The manifest is assembled as text: at 35,000 styles a JSON DOM would take gigabytes.
    std::string manifest = "{\n\"format\": \"hair-toolkit synth manifest\",\n\"version\": 1,\n";
    manifest += "\"seed\": " + std::to_string(options.seed) + ",\n\"count\": " + std::to_string(options.count) +
                ",\n\"strands\": " + std::to_string(options.strands) + ",\n\"vertices\": " + std::to_string(options.vertices) +
                ",\n\"style_format\": \"hair\",\n\"head\": {\"mesh\": \"head/head.obj\", \"roots\": \"head/roots.obj\", \"landmarks\": \"head/head.json\"},\n\"styles\": [\n";
    for (int i = 0; i < options.count; ++i) {
      const StyleRow& row = rows[i];
      manifest += "{\"id\": " + std::to_string(i) + ", \"file\": \"styles/" + StyleFileName(i) + "\", \"checksum\": \"" +
                  ChecksumHex(row.checksum) + "\", \"bytes\": " + std::to_string(row.bytes) + ", \"parameters\": " + row.parameters_json + "}";
      manifest += i + 1 < options.count ? ",\n" : "\n";
    }
    manifest += "]\n}\n";
    WriteFileAtomically(options.output / "manifest.json", manifest);
  }
  report.seconds = start.Seconds();
  return report;
}

}  // namespace hair
