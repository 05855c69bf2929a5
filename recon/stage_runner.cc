#include "recon/stage_runner.h"

#include <algorithm>
#include <span>

#include "base/checksum.h"
#include "base/errors.h"
#include "base/json_file.h"
#include "base/timer.h"

namespace hair {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

std::string Hash(const std::string& text) {
  return ChecksumHex(Checksum64(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size())));
}

constexpr const char* kKeysFile = "stages.json";

}  // namespace

StageRunner::StageRunner(fs::path folder, StageCallbacks callbacks) : folder_(std::move(folder)), callbacks_(std::move(callbacks)) {
  fs::create_directories(folder_);
  fs::remove(folder_ / "run.json");
  // An unreadable or older stages.json: every stage is computed.
  try {
    const json keys = ReadJsonFile(folder_ / kKeysFile);
    for (const json& s : keys.at("stages")) earlier_.push_back({s.at("name").get<std::string>(), s.at("key").get<std::string>(), s.at("outputs").get<std::vector<std::string>>()});
  } catch (const std::exception&) {
    earlier_.clear();
  }
  sections_.push_back({"", {}, {}});
}

void StageRunner::BeginSection(const std::string& name, const json& parameters) {
  if (!name.empty()) sections_.push_back({name, {}, {}});
  Report()["parameters"] = parameters;
}

json& StageRunner::Report() {
  const std::string& name = sections_.back().name;
  if (name.empty()) return run_;
  if (!run_.contains(name)) run_[name] = json::object();
  return run_[name];
}

void StageRunner::Warn(const std::string& warning) { sections_.back().warnings.push_back(warning); }
const std::vector<std::string>& StageRunner::warnings() const { return sections_.back().warnings; }
const std::vector<StageRecord>& StageRunner::records() const { return sections_.back().records; }

double StageRunner::seconds() const {
  double total = 0;
  for (const StageRecord& s : sections_.back().records) total += s.seconds;
  return total;
}

void StageRunner::Withdraw(const std::vector<std::string>& outputs) const {
  for (const std::string& output : outputs) fs::remove_all(folder_ / output);
}

void StageRunner::SaveKeys() const {
  json stages = json::array();
  // This run's stages, then what is left of the earlier run's (the later stages not yet run).
  for (const auto* list : {&now_, &earlier_}) {
    for (const KeyRecord& k : *list) stages.push_back({{"name", k.name}, {"key", k.key}, {"outputs", k.outputs}});
  }
  WriteJsonFile(folder_ / kKeysFile, json{{"stages", stages}}, 1);
}

void StageRunner::Run(const Stage& stage) {
  if (std::any_of(now_.begin(), now_.end(), [&](const KeyRecord& k) { return k.name == stage.name; })) {
    throw ValueError("stage runner: stage \"" + stage.name + "\" runs twice");
  }
  if (callbacks_.stage) callbacks_.stage(stage.name);
  const Stopwatch clock;
  const std::string key = Hash(previous_key_ + stage.inputs.dump());
  const auto earlier = std::find_if(earlier_.begin(), earlier_.end(), [&](const KeyRecord& k) { return k.name == stage.name; });
  bool reuse = stage.load && earlier != earlier_.end() && earlier->key == key;
  for (const std::string& output : stage.outputs) reuse = reuse && fs::exists(folder_ / output);
  if (reuse) {
    // Outputs that cannot be read back (damaged, or from another version) are computed again.
    try {
      stage.load();
      earlier_.erase(earlier);
    } catch (const std::exception& e) {
      Warn(stage.name + ": the earlier run's outputs could not be read back (" + e.what() + "); computed again");
      reuse = false;
    }
  }
  StageRecord record{stage.name, 0, reuse};
  try {
    if (!reuse) {
      if (earlier != earlier_.end()) earlier_.erase(earlier);
      // A stage recomputed from stored results may differ from what later stages were made from.
      if (stage.load) {
        for (const KeyRecord& k : earlier_) Withdraw(k.outputs);
        earlier_.clear();
      }
      SaveKeys();
      Withdraw(stage.outputs);
      stage.compute();
    }
  } catch (...) {
    record.seconds = clock.Seconds();
    sections_.back().records.push_back(record);
    throw;
  }
  now_.push_back({stage.name, key, stage.outputs});
  SaveKeys();
  previous_key_ = key;
  record.seconds = clock.Seconds();
  sections_.back().records.push_back(record);
}

void StageRunner::WriteRunJson() {
  json& section = Report();
  json stages = json::array();
  for (const StageRecord& s : sections_.back().records) stages.push_back({{"name", s.name}, {"seconds", s.seconds}, {"reused", s.reused}});
  section["stages"] = stages;
  section["warnings"] = sections_.back().warnings;
  WriteJsonFile(folder_ / "run.json", run_, 1);
}

void StageRunner::WriteReport() {
  Report()["seconds"] = seconds();
  WriteRunJson();
}

void StageRunner::WriteFailure(const std::string& error) {
  Report()["error"] = error;
  WriteRunJson();
}

void StageRunner::Finish() {
  for (const KeyRecord& k : earlier_) Withdraw(k.outputs);
  earlier_.clear();
  SaveKeys();
}

}  // namespace hair
