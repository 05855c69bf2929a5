// The stage runner: a changed input reruns that stage and the later ones and nothing earlier; an
// interrupted run resumes; a failing stage leaves the earlier outputs and a run.json naming it;
// a stage that no longer runs leaves no stale outputs.
#include "recon/stage_runner.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

#include "base/errors.h"
#include "base/file_io.h"
#include "base/json_file.h"

namespace hair {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

fs::path TestFolder(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("hair_stage_runner_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p;
}

// Three cached stages a -> b -> c, each writing one file holding its input and the previous
// stage's value; `computed` counts the computations, `fail_at` makes one stage throw.
struct Pipeline {
  explicit Pipeline(fs::path f) : folder(std::move(f)) {}

  fs::path folder;
  std::map<std::string, int> computed;
  std::string value;  // What the last stage made.

  void Run(const std::map<std::string, int>& inputs, const std::string& fail_at = "", bool only_two = false) {
    StageRunner runner(folder);
    runner.BeginSection("", json{{"inputs", inputs}});
    value.clear();
    try {
      for (const std::string name : {"a", "b", "c"}) {
        if (only_two && name == "c") break;
        const std::string file = name + ".txt";
        runner.Run({name, inputs.at(name), {file},
                    [&, name, file] {
                      if (name == fail_at) throw ValueError("stage " + name + " failed on purpose");
                      ++computed[name];
                      value = value + name + std::to_string(inputs.at(name));
                      WriteFileAtomically(folder / file, value);
                    },
                    [&, file] {
                      const auto bytes = ReadFileBytes(folder / file);
                      const std::string read(bytes.begin(), bytes.end());
                      if (read == "damaged") throw FormatError((folder / file).string() + ": damaged");
                      value = read;
                    }});
      }
      runner.Report()["value"] = value;
      runner.WriteReport();
    } catch (const std::exception& e) {
      runner.WriteFailure(e.what());
      throw;
    }
    runner.Finish();
  }
};

TEST(StageRunner, AChangedInputRerunsThatStageAndTheLaterOnesOnly) {
  Pipeline p(TestFolder("change"));
  p.Run({{"a", 1}, {"b", 1}, {"c", 1}});
  EXPECT_EQ(p.value, "a1b1c1");
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 1}, {"b", 1}, {"c", 1}}));
  // Same inputs: everything loaded.
  p.Run({{"a", 1}, {"b", 1}, {"c", 1}});
  EXPECT_EQ(p.value, "a1b1c1");
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 1}, {"b", 1}, {"c", 1}}));
  const json run = ReadJsonFile(p.folder / "run.json");
  ASSERT_EQ(run["stages"].size(), 3u);
  for (const json& s : run["stages"]) EXPECT_TRUE(s["reused"].get<bool>()) << s.dump();
  // b's input changes: b and c rerun, a does not.
  p.Run({{"a", 1}, {"b", 2}, {"c", 1}});
  EXPECT_EQ(p.value, "a1b2c1");
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 1}, {"b", 2}, {"c", 2}}));
  // A lost output reruns its stage and the later ones, even with the same inputs.
  fs::remove(p.folder / "b.txt");
  p.Run({{"a", 1}, {"b", 2}, {"c", 1}});
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 1}, {"b", 3}, {"c", 3}}));
  // So does one that cannot be read back, with a warning that says which.
  WriteFileAtomically(p.folder / "b.txt", "damaged");
  p.Run({{"a", 1}, {"b", 2}, {"c", 1}});
  EXPECT_EQ(p.value, "a1b2c1");
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 1}, {"b", 4}, {"c", 4}}));
  const json damaged = ReadJsonFile(p.folder / "run.json");
  ASSERT_EQ(damaged["warnings"].size(), 1u) << damaged.dump();
  EXPECT_NE(damaged["warnings"][0].get<std::string>().find("b: the earlier run's outputs could not be read back"), std::string::npos) << damaged.dump();
  EXPECT_FALSE(damaged["stages"][1]["reused"].get<bool>());
  fs::remove_all(p.folder);
}

TEST(StageRunner, AFailingStageLeavesTheEarlierOutputsAndARunJsonNamingItAndTheRunResumes) {
  Pipeline p(TestFolder("fail"));
  EXPECT_THROW(p.Run({{"a", 1}, {"b", 1}, {"c", 1}}, "b"), ValueError);
  EXPECT_TRUE(fs::exists(p.folder / "a.txt"));
  EXPECT_FALSE(fs::exists(p.folder / "b.txt"));
  const json run = ReadJsonFile(p.folder / "run.json");
  EXPECT_NE(run.value("error", std::string()).find("stage b failed"), std::string::npos) << run.dump();
  ASSERT_EQ(run["stages"].size(), 2u);  // a, and b as far as it got.
  EXPECT_EQ(run["stages"][1]["name"], "b");
  EXPECT_FALSE(run.contains("seconds"));
  // Resumed: a is loaded, b and c computed.
  p.Run({{"a", 1}, {"b", 1}, {"c", 1}});
  EXPECT_EQ(p.value, "a1b1c1");
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 1}, {"b", 1}, {"c", 1}}));
  EXPECT_FALSE(ReadJsonFile(p.folder / "run.json").contains("error"));
  fs::remove_all(p.folder);
}

TEST(StageRunner, AnInterruptedStageIsComputedAgainAndAStageThatNoLongerRunsLeavesNoOutputs) {
  Pipeline p(TestFolder("interrupt"));
  p.Run({{"a", 1}, {"b", 1}, {"c", 1}});
  // A run killed inside c: c's key is gone from stages.json before c computes; its old file stays.
  json keys = ReadJsonFile(p.folder / "stages.json");
  keys["stages"].erase(2);
  WriteJsonFile(p.folder / "stages.json", keys);
  p.Run({{"a", 1}, {"b", 1}, {"c", 1}});
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 1}, {"b", 1}, {"c", 2}}));
  // A run without c removes c's output and forgets it; the next full run computes it.
  p.Run({{"a", 1}, {"b", 1}, {"c", 1}}, "", true);
  EXPECT_FALSE(fs::exists(p.folder / "c.txt"));
  EXPECT_TRUE(fs::exists(p.folder / "b.txt"));
  p.Run({{"a", 1}, {"b", 1}, {"c", 1}});
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 1}, {"b", 1}, {"c", 3}}));
  // An unreadable stages.json: every stage is computed.
  WriteFileAtomically(p.folder / "stages.json", "not json");
  p.Run({{"a", 1}, {"b", 1}, {"c", 1}});
  EXPECT_EQ(p.computed, (std::map<std::string, int>{{"a", 2}, {"b", 2}, {"c", 4}}));
  fs::remove_all(p.folder);
}

TEST(StageRunner, SectionsKeepTheirOwnStagesAndAStageRunsOnce) {
  const fs::path folder = TestFolder("sections");
  StageRunner runner(folder);
  runner.BeginSection("", json{{"x", 1}});
  runner.Run({"one", json(1), {}, [] {}, kAlwaysCompute});
  runner.Warn("top warning");
  runner.WriteReport();
  runner.BeginSection("hair", json{{"y", 2}});
  runner.Run({"two", json(2), {}, [] {}, kAlwaysCompute});
  EXPECT_THROW(runner.Run({"two", json(2), {}, [] {}, kAlwaysCompute}), ValueError);
  runner.WriteReport();
  const json run = ReadJsonFile(folder / "run.json");
  EXPECT_EQ(run["parameters"]["x"], 1);
  EXPECT_EQ(run["stages"].size(), 1u);
  EXPECT_EQ(run["warnings"].size(), 1u);
  EXPECT_EQ(run["hair"]["parameters"]["y"], 2);
  ASSERT_EQ(run["hair"]["stages"].size(), 1u);
  EXPECT_EQ(run["hair"]["stages"][0]["name"], "two");
  EXPECT_TRUE(run["hair"]["warnings"].empty());
  fs::remove_all(folder);
}

}  // namespace
}  // namespace hair
