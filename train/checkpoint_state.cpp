// Reading checkpoint state and trained-model identity (see checkpoint_state.h).
#include "train/checkpoint_state.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"
#include "core/options.h"

namespace skyear {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

EpochRecord RecordFromJson(const json& j) {
  EpochRecord e;
  e.epoch = j.at("epoch");
  e.step = j.at("step");
  e.lr = j.at("lr");
  e.train_loss = j.at("train_loss");
  e.val_loss = j.at("val_loss");
  e.samples_per_s = j.at("samples_per_s");
  e.seconds = j.at("seconds");
  e.step_seconds = j.value("step_seconds", 0.0);
  return e;
}

template <class T>
void ReadSection(const YAML::Node& root, const std::string& file, const std::string& path, T& options) {
  YAML::Node node;
  node.reset(root);
  std::string where;
  for (size_t begin = 0; begin <= path.size();) {
    const size_t dot = std::min(path.find('.', begin), path.size());
    const std::string key = path.substr(begin, dot - begin);
    where += (where.empty() ? "" : ".") + key;
    if (!node.IsMap() || !node[key]) throw InputError(file + ": missing section '" + where + "'");
    node.reset(node[key]);
    begin = dot + 1;
  }
  ReadOptions(node, file, options, path);
}

}  // namespace

std::string EpochRecordJson(const EpochRecord& e) {
  return json{{"epoch", e.epoch}, {"step", e.step}, {"lr", e.lr}, {"train_loss", e.train_loss},
              {"val_loss", e.val_loss}, {"samples_per_s", e.samples_per_s}, {"seconds", e.seconds},
               {"step_seconds", e.step_seconds}}
      .dump();
}

CheckpointState ReadCheckpointState(const fs::path& dir, const std::string& expected_hash) {
  const fs::path state_file = dir / "state.json";
  std::error_code ec;
  if (!fs::is_regular_file(state_file, ec)) throw InputError(dir.string() + ": not a checkpoint (no state.json)");
  json j;
  try {
    j = json::parse(ReadTextFile(state_file));
  } catch (const json::exception& e) {
    throw InputError(state_file.string() + ": corrupt checkpoint state (" + e.what() + ")");
  }
  try {
    if (j.at("format") != kCheckpointFormat)
      throw InputError(state_file.string() + ": format '" + j.at("format").get<std::string>() + "', expected " +
                       kCheckpointFormat);
    if (!expected_hash.empty() && j.at("config_hash") != expected_hash)
      throw InputError(state_file.string() + ": checkpoint of another run (config hash " +
                       j.at("config_hash").get<std::string>() + ", this run's is " + expected_hash +
                       "): scenario, model, data or seed differ; use a new --out or the same configuration");
    CheckpointState c;
    c.config_hash = j.at("config_hash");
    c.epoch = j.at("epoch");
    c.step = j.at("step");
    c.best_epoch = j.at("best_epoch");
    c.best_val_loss = j.at("best_val_loss");
    c.epochs_without_improvement = j.at("epochs_without_improvement");
    c.norm_mean = j.at("norm_mean");
    c.norm_std = j.at("norm_std");
    c.parent_run = j.value("parent_run", "");
    c.parent_config_hash = j.value("parent_config_hash", "");
    c.precision = j.value("precision", std::string("fp32"));
    for (const auto& e : j.at("history")) c.history.push_back(RecordFromJson(e));
    return c;
  } catch (const json::exception& e) {
    throw InputError(state_file.string() + ": corrupt checkpoint state (" + e.what() + ")");
  }
}

TrainedModelInfo ReadTrainedModelInfo(const fs::path& dir) {
  std::error_code ec;
  TrainedModelInfo info;
  if (fs::is_regular_file(dir / "config.yaml", ec)) {
    info.run_dir = dir;
    info.weights_dir = dir / "best";
  } else if (fs::is_regular_file(dir / "state.json", ec) && fs::is_regular_file(dir.parent_path() / "config.yaml", ec)) {
    info.run_dir = dir.parent_path();
    info.weights_dir = dir;
  } else {
    throw InputError(dir.string() + ": not a training run (expected config.yaml and best/ from `skyear train`)");
  }
  info.state = ReadCheckpointState(info.weights_dir);
  const fs::path config = info.run_dir / "config.yaml";
  const std::string file = config.string();
  const YAML::Node root = LoadYamlFile(config);
  ReadSection(root, file, "config.frontend", info.frontend);
  ReadSection(root, file, "config.patch", info.patch);
  ReadSection(root, file, "config.corpus", info.corpus);
  ReadSection(root, file, "scenario_resolved", info.scenario);
  ReadSection(root, file, "model_resolved", info.model);
  if (!root["manifest"] || !root["array_resolved"] || !root["array_resolved"]["full_scale_db_spl"] ||
      !root["train_resolved"] || !root["train_resolved"]["model_preset"] || !root["train_resolved"]["epochs"])
    throw InputError(file + ": missing 'manifest', 'array_resolved.full_scale_db_spl' or 'train_resolved.model_preset/epochs'");
  try {
    info.manifest = root["manifest"].as<std::string>();
    info.full_scale_db_spl = root["array_resolved"]["full_scale_db_spl"].as<double>();
    info.model_preset = root["train_resolved"]["model_preset"].as<std::string>();
    info.planned_epochs = root["train_resolved"]["epochs"].as<int>();
  } catch (const YAML::Exception& e) {
    throw InputError(file + ": " + e.what());
  }
  info.completed_epochs = fs::is_regular_file(info.run_dir / "last" / "state.json", ec)
                              ? ReadCheckpointState(info.run_dir / "last").epoch
                              : info.state.epoch;
  info.frontend.Validate();
  info.scenario.Validate();
  info.model.Validate();
  return info;
}

std::string TrainedModelInfo::Describe() const {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s (scenario %s, model %s, rho %.3f, epoch %d, config hash %s)",
                weights_dir.string().c_str(), scenario.name.c_str(), model_preset.c_str(), model.mask_ratio, state.epoch,
                state.config_hash.c_str());
  return buf;
}

}  // namespace skyear
