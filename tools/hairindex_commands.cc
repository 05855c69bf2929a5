#include "tools/hairindex_commands.h"

#include <cstdio>
#include <iostream>

#include "base/cli_parse.h"
#include "base/errors.h"
#include "base/file_io.h"
#include "base/progress_bar.h"
#include "formats/example_model.h"
#include "indexer/contact_sheet.h"
#include "indexer/convert.h"
#include "indexer/index_build.h"
#include "synth/synth.h"

namespace hair {

int RunConvert(int argc, char** argv) {
  CLI::App app("Convert a strand file to another format (chosen by the output's extension).", argv[0]);
  ConvertOptions options;
  std::string format;
  app.add_option("input", options.input, "Input strand file (.data .hair .ply .obj .tfx .bin .usda; detected by content)")->required();
  app.add_option("output", options.output, "Output file (.data .hair .ply .obj .usda); written atomically")->required();
  app.add_option("--scale", options.scale, "Multiply positions and thickness, e.g. 0.001 for mm -> m")->capture_default_str();
  app.add_option("--format", format, "Output format overriding the extension: data, hair, ply, obj, usda");
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  if (!format.empty()) options.output_format = StrandFormatFromExtension("x." + format);
  const ConvertSummary summary = ConvertStrandFile(options);
  std::printf("%s (%.*s) -> %s (%.*s): %zu strands, %zu points\n", options.input.c_str(),
              int(StrandFormatName(summary.input_format).size()), StrandFormatName(summary.input_format).data(),
              options.output.c_str(), int(StrandFormatName(summary.output_format).size()),
              StrandFormatName(summary.output_format).data(), summary.num_strands, summary.num_points);
  return kExitOk;
}

int RunStats(int argc, char** argv) {
  CLI::App app("Print strand, point, bounding-box and length statistics of a strand file.", argv[0]);
  std::string input;
  bool json = false;
  app.add_option("file", input, "Strand file (any supported format; detected by content)")->required();
  app.add_flag("--json", json, "Print JSON instead of text");
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  const auto bytes = ReadFileBytes(input);
  const StrandFormat format = DetectStrandFormat(bytes, input);
  const HairModel model = ReadStrands(bytes, format, input);
  std::fputs(FormatHairStats(ComputeHairStats(model), input, StrandFormatName(format), json).c_str(), stdout);
  return kExitOk;
}

int RunExample(int argc, char** argv) {
  CLI::App app("Write a small analytic hair model (strands on a head-sized sphere) for trying the tools.", argv[0]);
  ExampleModelOptions options;
  std::string output;
  app.add_option("output", output, "Output strand file (.data .hair .ply .obj .usda)")->required();
  app.add_option("--strands", options.num_strands, "Number of strands")->capture_default_str();
  app.add_option("--vertices", options.vertices_per_strand, "Vertices per strand")->capture_default_str();
  app.add_option("--length", options.length, "Strand length, metres")->capture_default_str();
  app.add_option("--seed", options.seed, "Random seed")->capture_default_str();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  const StrandFormat format = StrandFormatFromExtension(output);
  const HairModel model = MakeExampleHairModel(options);
  WriteHairModel(model, output, format);
  std::printf("%s: %zu strands, %zu points\n", output.c_str(), model.num_strands(), model.num_points());
  return kExitOk;
}

int RunSynth(int argc, char** argv) {
  CLI::App app("Make a procedural hairstyle database: the head, one .hair file per style and a manifest.", argv[0]);
  SynthOptions options;
  app.add_option("-o,--output", options.output, "Database folder (created; a rerun keeps valid style files)")->required();
  app.add_option("--count", options.count, "Number of styles")->capture_default_str();
  app.add_option("--strands", options.strands, "Strands per style (one per scalp root)")->capture_default_str();
  app.add_option("--vertices", options.vertices, "Vertices per strand")->capture_default_str();
  app.add_option("--seed", options.seed, "Database seed: style i depends only on (seed, i)")->capture_default_str();
  app.add_option("--jobs", options.jobs, "Worker threads (0: every core)")->capture_default_str();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  ProgressBar bar("synth");
  const SynthReport report = SynthesizeDatabase(options, [&](std::size_t done, std::size_t total) {
    bar.Update(done, total);
    return true;
  });
  bar.Finish();
  std::printf("%s: %d styles (%d generated, %d kept from an earlier run), %.1f MB, %.1f s", options.output.c_str(), report.generated + report.kept,
              report.generated, report.kept, report.bytes / 1e6, report.seconds);
  if (report.generated > 0) std::printf(" (%.2f styles/s)", report.generated / std::max(report.seconds, 1e-9));
  std::printf("\n");
  return report.interrupted ? kExitPartial : kExitOk;
}

int RunSheet(int argc, char** argv) {
  CLI::App app("Render a contact sheet (a grid of thumbnails) of a synth database to PNG.", argv[0]);
  std::string database, output;
  ContactSheetOptions options;
  app.add_option("database", database, "Database folder written by hairindex synth")->required();
  app.add_option("-o,--output", output, "PNG file")->required();
  app.add_option("--grid", options.grid, "Thumbnails per row and column")->capture_default_str();
  app.add_option("--size", options.thumbnail, "Thumbnail size, pixels")->capture_default_str();
  app.add_option("--yaw", options.yaw_degrees, "View yaw from the front, degrees")->capture_default_str();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  WriteDatabaseContactSheet(database, output, options);
  std::printf("%s: %d x %d contact sheet\n", output.c_str(), options.grid, options.grid);
  return kExitOk;
}

int RunBuild(int argc, char** argv) {
  CLI::App app("Index a hairstyle database: rough meshes, metadata and strand samples into HDF5 shards.", argv[0]);
  IndexBuildOptions options;
  app.add_option("database", options.database, "Database folder (a synth database, or any folder of strand files)")->required();
  app.add_option("-o,--output", options.output, "Index folder (created; a rerun keeps finished shards)")->required();
  app.add_option("--styles-per-shard", options.styles_per_shard, "Styles per HDF5 shard")->capture_default_str();
  app.add_option("--jobs", options.jobs, "Worker threads (0: every core)")->capture_default_str();
  app.add_option("--voxel-size", options.features.rough_mesh.voxel_size, "Rough-mesh voxel edge, metres")->capture_default_str();
  app.add_option("--sample-spacing", options.features.sample_spacing, "Arc-length spacing of strand samples, metres")->capture_default_str();
  app.add_option("--max-samples", options.features.max_samples, "Most strand samples per style (every k-th strand beyond it; 0: no limit)")->capture_default_str();
  app.add_option("--coarse-samples", options.features.coarse_samples, "Coarse samples per style for retrieval's fast stage (0: none)")->capture_default_str();
  app.add_option("--max-vertices", options.features.rough_mesh.max_vertices, "Most rough-mesh vertices (coarser voxels beyond it; 0: no limit)")->capture_default_str();
  std::string slice;
  app.add_option("--shard", slice, "Build slice K of N (K from 1), then join the slices with hairindex merge");
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  if (!slice.empty()) {
    if (std::sscanf(slice.c_str(), "%d/%d", &options.slice, &options.slices) != 2) throw ValueError("build: --shard expects K/N, e.g. 3/16");
  }
  ProgressBar bar("build");
  const IndexBuildReport report = BuildIndex(options, [&](std::size_t done, std::size_t total) {
    bar.Update(done, total);
    return true;
  });
  bar.Finish();
  std::printf("%s: %zu styles indexed (%zu sparse), %zu left out, %d shards built, %d kept, %.1f s\n", options.output.c_str(), report.styles_indexed,
              report.sparse, report.skipped.size(), report.shards_built, report.shards_kept, report.seconds);
  for (const SkippedStyle& s : report.skipped) std::fprintf(stderr, "left out: %s: %s\n", s.path.c_str(), s.reason.c_str());
  if (report.interrupted) return kExitPartial;
  return report.skipped.empty() ? kExitOk : kExitPartial;
}

int RunMerge(int argc, char** argv) {
  CLI::App app("Join the slices of a sliced build (hairindex build --shard K/N) into one index.", argv[0]);
  std::string index;
  app.add_option("index", index, "Index folder holding the shards and slice-K-of-N.json files")->required();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  MergeIndexSlices(index);
  const IndexSummary s = ReadIndexSummary(index);
  std::printf("%s: merged %zu shards, %zu styles\n", index.c_str(), s.shards, s.styles);
  return kExitOk;
}

int RunInfo(int argc, char** argv) {
  CLI::App app("Print an index's styles, shards, size and build parameters.", argv[0]);
  std::string index;
  bool json = false;
  app.add_option("index", index, "Index folder (with index.json)")->required();
  app.add_flag("--json", json, "Print JSON");
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  const IndexSummary s = ReadIndexSummary(index);
  if (json) {
    std::printf("{\"version\": %u, \"shard_format_version\": %u, \"styles\": %zu, \"skipped\": %zu, \"sparse\": %zu, \"shards\": %zu, \"bytes\": %llu, \"build_parameters\": %s}\n",
                s.format_version, s.shard_format_version, s.styles, s.skipped, s.sparse, s.shards, static_cast<unsigned long long>(s.bytes), s.build_parameters.c_str());
  } else {
    std::printf("index            %s (index format %u, shard format %u)\nstyles           %zu (%zu left out; %zu sparse: fewer strands than sparse_strand_count)\nshards           %zu, %.1f MB (%.1f kB per style)\nbuild parameters %s\n",
                index.c_str(), s.format_version, s.shard_format_version, s.styles, s.skipped, s.sparse, s.shards, s.bytes / 1e6, s.styles ? s.bytes / 1e3 / s.styles : 0.0,
                s.build_parameters.c_str());
  }
  return kExitOk;
}

int RunVerify(int argc, char** argv) {
  CLI::App app("Check an index: every shard's checksum, schema and datasets.", argv[0]);
  std::string index;
  app.add_option("index", index, "Index folder (with index.json)")->required();
  int code = 0;
  if (!ParseCommandLine(app, argc, argv, &code)) return code;
  const std::vector<std::string> problems = VerifyIndex(index);
  for (const std::string& p : problems) std::fprintf(stderr, "%s\n", p.c_str());
  if (!problems.empty()) {
    std::fprintf(stderr, "%s: %zu problem(s)\n", index.c_str(), problems.size());
    return kExitFormatError;
  }
  std::printf("%s: ok\n", index.c_str());
  return kExitOk;
}

std::span<const Command> HairindexCommands() {
  static const Command commands[] = {
      {"convert", "Convert a strand file between formats (with a unit scale)", &RunConvert},
      {"stats", "Strand, point, bounding-box and length statistics of a strand file", &RunStats},
      {"example", "Write a small analytic hair model", &RunExample},
      {"synth", "Make a procedural hairstyle database (head, styles, manifest)", &RunSynth},
      {"sheet", "Render a contact sheet of a database to PNG", &RunSheet},
      {"build", "Index a database into HDF5 shards (resumable)", &RunBuild},
      {"merge", "Join the slices of a build made with --shard K/N", &RunMerge},
      {"info", "Styles, shards, size and build parameters of an index", &RunInfo},
      {"verify", "Check an index's checksums, schema and datasets", &RunVerify},
  };
  return commands;
}

}  // namespace hair
