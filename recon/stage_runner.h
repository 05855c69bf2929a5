// The runner of the reconstruction's stages: it owns what every stage would otherwise do by hand,
// so that each part of the pipeline reads as the paper's steps in order (recon/pipeline.h).
//
//   caching      A stage's key hashes its inputs (options, file checksums) with the previous stage's
//                key, so a change anywhere reruns that stage and every later one. A stage with a
//                `load` whose key and outputs are those of an earlier run is loaded instead of
//                computed; a stage that computes anew drops the earlier run's keys of every later
//                stage (a recomputed result need not equal the old one), with no lists by hand.
//                The keys live in stages.json, rewritten after each stage, so a killed run resumes.
//                A load that throws (damaged outputs) is warned about and the stage computed.
//   outputs      A stage's outputs are removed before it computes; at Finish(), the outputs of
//                stages an earlier run ran and this one did not are removed (no stale files).
//   timing, progress, warnings, run.json
//                Each stage is timed and announced through the callbacks; run.json holds, per
//                section (stage A at the top level, stage B under "hair"), the parameters, the
//                stages with their seconds and whether they were reused, the warnings, what the
//                stages reported, and on failure the error.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "base/progress.h"

namespace hair {

struct StageCallbacks {
  std::function<void(const std::string& stage)> stage;  // A stage begins.
  ProgressCallback progress;                           // Within the stage.
};

struct StageRecord {
  std::string name;
  double seconds = 0;
  bool reused = false;  // Loaded from an earlier run's outputs.
};

struct Stage {
  std::string name;
  /// What the result depends on besides the earlier stages' results (options, checksums of input
  /// files, results of earlier stages that are not outputs of the previous one).
  nlohmann::json inputs;
  /// Files and folders the stage writes, relative to the output folder.
  std::vector<std::string> outputs;
  /// Computes the result and writes the outputs.
  std::function<void()> compute;
  /// Reads the result back from an earlier run's outputs. Empty: the stage is computed every run,
  /// and must then give the same result from the same inputs (it does not invalidate later stages).
  /// Where it throws, the stage is computed instead (with a warning), so `compute` must not build
  /// on what a failed load left behind.
  std::function<void()> load;
};

/// Stage::load of a stage computed every run.
inline constexpr std::nullptr_t kAlwaysCompute = nullptr;

class StageRunner {
 public:
  /// Runs stages into `folder` (created). run.json is removed until this run writes it.
  explicit StageRunner(std::filesystem::path folder, StageCallbacks callbacks = {});

  /// Starts run.json's section `name` ("" is the top level) with its parameters; the stages,
  /// warnings and Report() that follow belong to it.
  void BeginSection(const std::string& name, const nlohmann::json& parameters);
  /// Runs `stage` (see the file comment). Exceptions pass through after the stage is recorded.
  void Run(const Stage& stage);
  /// Removes these outputs of an earlier run until this run writes them again (results written last).
  void Withdraw(const std::vector<std::string>& outputs) const;

  /// The current section of run.json, for what the stages measured.
  nlohmann::json& Report();
  void Warn(const std::string& warning);
  const std::vector<std::string>& warnings() const;
  /// The current section's stages so far.
  const std::vector<StageRecord>& records() const;
  /// The current section's stage seconds, summed.
  double seconds() const;

  /// Writes run.json with the current section complete (its total seconds).
  void WriteReport();
  /// Writes run.json with `error` in the current section.
  void WriteFailure(const std::string& error);
  /// Ends the run: removes the outputs of stages an earlier run ran and this one did not, and
  /// forgets their keys.
  void Finish();

  const std::filesystem::path& folder() const { return folder_; }
  const StageCallbacks& callbacks() const { return callbacks_; }

 private:
  struct Section {
    std::string name;
    std::vector<StageRecord> records;
    std::vector<std::string> warnings;
  };
  struct KeyRecord {
    std::string name, key;
    std::vector<std::string> outputs;
  };
  void SaveKeys() const;
  void WriteRunJson();

  std::filesystem::path folder_;
  StageCallbacks callbacks_;
  nlohmann::json run_ = nlohmann::json::object();
  std::vector<Section> sections_;
  std::vector<KeyRecord> earlier_;  // stages.json of the earlier run, less what this run dropped.
  std::vector<KeyRecord> now_;      // This run's stages so far.
  std::string previous_key_;
};

}  // namespace hair
