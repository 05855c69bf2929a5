// Reading and writing a 10,000-strand x 100-vertex model in each format, in memory and through
// the file system. Run: build/benchmarks/formats_benchmark (see benchmarks/RESULTS.md).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "base/file_io.h"
#include "formats/example_model.h"
#include "formats/strand_formats.h"

namespace hair {
namespace {

const HairModel& BenchmarkModel() {
  static const HairModel model = [] {
    ExampleModelOptions options;
    options.num_strands = 10'000;
    options.vertices_per_strand = 100;
    options.with_attributes = false;
    return MakeExampleHairModel(options);
  }();
  return model;
}

StrandFormat FormatOf(const benchmark::State& state) { return static_cast<StrandFormat>(state.range(0)); }

void BM_Write(benchmark::State& state) {
  const HairModel& model = BenchmarkModel();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string out = WriteStrands(model, FormatOf(state));
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  state.SetLabel(std::string(StrandFormatName(FormatOf(state))) + ", " + std::to_string(bytes / 1000) + " kB");
}

void BM_Read(benchmark::State& state) {
  const std::string bytes = WriteStrands(BenchmarkModel(), FormatOf(state));
  const std::span<const std::uint8_t> span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  for (auto _ : state) {
    HairModel model = ReadStrands(span, FormatOf(state), "bench");
    benchmark::DoNotOptimize(model.points.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
  state.SetLabel(std::string(StrandFormatName(FormatOf(state))) + ", " + std::to_string(bytes.size() / 1000) + " kB");
}

// From a file in the page cache: open, read, detect, parse (what `hairindex stats` does).
void BM_ReadFile(benchmark::State& state) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("hair_bench_" + std::to_string(::getpid()) + "." + std::string(StrandFormatName(FormatOf(state))));
  WriteHairModel(BenchmarkModel(), path, FormatOf(state));
  const auto size = std::filesystem::file_size(path);
  for (auto _ : state) {
    HairModel model = ReadHairModel(path);
    benchmark::DoNotOptimize(model.points.data());
  }
  std::filesystem::remove(path);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * size));
  state.SetLabel(std::string(StrandFormatName(FormatOf(state))) + ", " + std::to_string(size / 1000) + " kB");
}

void WritableFormats(benchmark::internal::Benchmark* b) {
  for (StrandFormat f : {StrandFormat::kUscData, StrandFormat::kCemYukselHair, StrandFormat::kPly, StrandFormat::kObj, StrandFormat::kUsda}) {
    b->Arg(static_cast<int>(f));
  }
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_Write)->Apply(WritableFormats);
BENCHMARK(BM_Read)->Apply(WritableFormats);
BENCHMARK(BM_ReadFile)->Apply(WritableFormats);

}  // namespace
}  // namespace hair

BENCHMARK_MAIN();
