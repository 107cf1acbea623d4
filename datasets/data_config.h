// The data-pipeline configuration file (configs/default.yaml): frontend, patch grid, corpus
// preparation, mixer and test audio, plus the array and scenario files it refers to.
// Paths inside the file are relative to the file's folder.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "audio/array.h"
#include "datasets/corpus.h"
#include "datasets/mixer.h"
#include "datasets/scenario.h"
#include "datasets/test_audio.h"
#include "frontend/frontend_options.h"

namespace skyear {

struct DataConfig {
  FrontendOptions frontend;
  PatchOptions patch;
  CorpusOptions corpus;
  MixerOptions mixer;
  TestAudioOptions test_audio;
  std::string array = "arrays/circular7.yaml";
  std::string scenarios_dir = "scenarios";

  template <class V>
  void Visit(V& v) {
    v("frontend", frontend);
    v("patch", patch);
    v("corpus", corpus);
    v("mixer", mixer);
    v("test_audio", test_audio);
    v("array", array);
    v("scenarios_dir", scenarios_dir);
  }
  void Validate() const;  // includes PatchGrid::From (P must divide F and T)
};

// A loaded configuration: the file, its options after overrides, and the array it names.
// Top-level sections owned by later stages (`model`, `train`, `calibrate`, `evaluate`) are kept in `root` for them
// to read; any other unknown key is an error.
struct LoadedConfig {
  std::filesystem::path file;
  std::vector<std::string> overrides;
  YAML::Node root;  // the whole file after overrides
  DataConfig data;
  ArrayConfig array;

  // Loads <scenarios_dir>/<name>.yaml, or `name` itself when it is a path to a YAML file.
  ScenarioConfig LoadScenario(const std::string& name) const;
  // The printable resolved form: config, array and (optionally) scenario, as YAML.
  std::string ResolvedYaml(const ScenarioConfig* scenario = nullptr) const;
};

inline const std::vector<std::string>& StageSections() {
  static const std::vector<std::string> kSections = {"model", "train", "calibrate", "evaluate", "search"};
  return kSections;
}

LoadedConfig LoadConfig(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

}  // namespace skyear
