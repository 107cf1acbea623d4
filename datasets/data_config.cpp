// Loading the data-pipeline configuration (see data_config.h).
#include "datasets/data_config.h"

#include "core/error.h"
#include "core/options.h"

namespace skyear {
namespace fs = std::filesystem;

void ScenarioConfig::Validate() const {
  if (name.empty()) throw ConfigError("scenario.name: expected a non-empty name");
  propagation.Validate();
  for (double h : heights_m)
    if (!(h > 0)) throw ConfigError("scenario.heights_m: expected positive heights, got " + std::to_string(h));
}

void DataConfig::Validate() const {
  frontend.Validate();
  PatchGrid::From(frontend, patch);
  corpus.Validate();
  mixer.Validate();
  test_audio.Validate();
  if (test_audio.duration_seconds < frontend.ClipSeconds())
    throw ConfigError("test_audio.duration_seconds: expected at least one clip (" +
                      std::to_string(frontend.ClipSeconds()) + " s)");
}

LoadedConfig LoadConfig(const fs::path& file, const std::vector<std::string>& overrides) {
  LoadedConfig c;
  c.file = file;
  c.overrides = overrides;
  c.root = LoadYamlFile(file);
  for (const auto& o : overrides) ApplyOverride(c.root, o);
  if (!c.root.IsMap()) throw ConfigError(file.string() + ": expected a mapping of options at the top level");
  YamlOptionReader reader(c.root, file.string(), "");
  for (const auto& section : StageSections()) reader.Ignore(section);
  c.data.Visit(reader);
  reader.CheckNoUnknownKeys();
  c.data.Validate();
  const fs::path array_path = file.parent_path() / c.data.array;
  try {
    c.array = LoadOptionsFile<ArrayConfig>(array_path);
  } catch (const InputError&) {
    throw ConfigError(file.string() + ": array: cannot read array file " + array_path.string());
  }
  return c;
}

ScenarioConfig LoadedConfig::LoadScenario(const std::string& name) const {
  if (name.empty()) throw ConfigError("--scenario: expected a scenario name (e.g. desert, forest)");
  fs::path path = fs::path(name);
  if (path.extension() != ".yaml" && path.extension() != ".yml")
    path = file.parent_path() / data.scenarios_dir / (name + ".yaml");
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw ConfigError("--scenario '" + name + "': no scenario file " + path.string());
  ScenarioConfig s = LoadOptionsFile<ScenarioConfig>(path);
  return s;
}

std::string LoadedConfig::ResolvedYaml(const ScenarioConfig* scenario) const {
  YAML::Node root(YAML::NodeType::Map);
  root["config_file"] = file.string();
  YAML::Node ov(YAML::NodeType::Sequence);
  for (const auto& o : overrides) ov.push_back(o);
  root["overrides"] = ov;
  root["config"] = OptionsToYaml(data);
  for (const auto& section : StageSections())
    if (this->root[section]) root["config"][section] = YAML::Clone(this->root[section]);
  root["array_resolved"] = OptionsToYaml(array);
  if (scenario) root["scenario_resolved"] = OptionsToYaml(*scenario);
  return YamlToString(root);
}

}  // namespace skyear
