// Data-pipeline subcommands that need no model: synth-corpus, corpus, features. Torch-free:
// registered by `skyear` and by `skyear-data` (apps/skyear_data.cpp), which links no LibTorch.
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "apps/cli_checks.h"
#include "apps/commands.h"
#include "core/error.h"
#include "core/files.h"
#include "core/options.h"
#include "datasets/audio_pool.h"
#include "datasets/corpus.h"
#include "datasets/corpus_report.h"
#include "datasets/data_config.h"
#include "datasets/feature_extraction.h"
#include "datasets/feature_store.h"
#include "datasets/mixer.h"
#include "datasets/synth_corpus.h"
#include "frontend/log_mel.h"
#include "skyear/version.h"

namespace skyear {
namespace fs = std::filesystem;

void AddConfigOptions(CLI::App* cmd, std::string* config, GlobalOptions* global) {
  cmd->add_option("--config", *config, "configuration YAML (e.g. configs/default.yaml)")->check(CLI::ExistingFile);
  cmd->add_option("--set", global->overrides, "override a config value: section.key=value (repeatable)");
}

namespace {

struct SynthArgs {
  std::string out;
  double seconds = 40.0;
  uint64_t seed = 0;
};

struct CorpusArgs {
  std::string manifest, dir, scenario, config, json;
};

struct FeatureArgs {
  std::string config, input, manifest, output, scenario, split = "train";
  int64_t count = 512;
  int64_t first_index = 0;
  int channel = -1;
  double hop = 0.0;
};

Corpus LoadCorpus(const std::string& manifest, const std::string& dir) {
  return manifest.empty() ? ScanCorpusFolder(dir) : LoadManifest(manifest);
}

void RunSynth(const SynthArgs& a) {
  SynthCorpusOptions o;
  o.seconds_per_class = a.seconds;
  o.seed = a.seed;
  const auto entries = WriteSyntheticCorpus(a.out, o);
  std::cout << "synth-corpus: wrote " << entries.size() << " files (" << a.seconds << " s per class, "
            << o.file_seconds << " s files, " << o.sample_rate << " Hz, seed " << a.seed << ") and "
            << (fs::path(a.out) / "manifest.csv").string() << "\n";
}

void RunCorpus(const CorpusArgs& a, const GlobalOptions& g) {
  DataConfig data;
  if (!a.config.empty()) data = LoadConfig(a.config, g.overrides).data;
  Corpus corpus = LoadCorpus(a.manifest, a.dir);
  if (!a.scenario.empty()) corpus = corpus.ForScenario(a.scenario);
  const CorpusReport report = InspectCorpus(corpus, data.corpus, {}, g.threads);
  std::cout << report.ToText();
  const CorpusSplit split = SplitByRecording(corpus.entries, data.corpus.split);
  std::cout << "split by recording (group_regex '" << data.corpus.split.group_regex << "', seed "
            << data.corpus.split.seed << ", validation fraction " << data.corpus.split.validation_fraction
            << "): train " << split.train.size() << " files, validation " << split.validation.size() << " files\n";
  if (!a.json.empty()) WriteTextFileAtomic(a.json, report.ToJson());
}

void RunFeatures(const FeatureArgs& a, const GlobalOptions& g) {
  const LoadedConfig config = LoadConfig(a.config, g.overrides);
  const auto frontend = std::make_shared<LogMel>(config.data.frontend);
  std::optional<ScenarioConfig> scenario_used;
  nlohmann::json prov;
  prov["toolkit_version"] = SKYEAR_VERSION;
  prov["config"] = config.file.string();
  prov["overrides"] = config.overrides;
  int64_t clips = 0;
  double norm_mean = 0, norm_std = 1;
  if (!a.input.empty()) {
    RefuseOutputOverInput(a.input, a.output);
    prov["input"] = a.input;
    prov["channel"] = a.channel;
    prov["hop_seconds"] = a.hop > 0 ? a.hop : config.data.frontend.ClipSeconds();
    // Streamed: read, resampled, computed and written block by block (bounded memory).
    const AudioFeatureSummary s = WriteFeaturesFromAudioFile(*frontend, a.input, a.channel, a.hop, a.output, prov.dump(), g.threads);
    clips = s.clips, norm_mean = s.norm_mean, norm_std = s.norm_std;
  } else {
    RefuseOutputOverInput(a.manifest, a.output);
    if (a.scenario.empty()) throw ConfigError("features --manifest: --scenario is required to mix training samples");
    const ScenarioConfig scenario = config.LoadScenario(a.scenario);
    scenario_used = scenario;
    const Corpus corpus = LoadManifest(a.manifest).ForScenario(scenario.name);
    const CorpusSplit split = SplitByRecording(corpus.entries, config.data.corpus.split);
    const auto& chosen = a.split == "validation" ? split.validation : split.train;
    const int sr = config.data.frontend.stft.sample_rate;
    const AudioPool uav(EntriesOfRole(chosen, Role::kUav), sr, config.data.corpus, g.threads),
        amb(EntriesOfRole(chosen, Role::kAmbience), sr, config.data.corpus, g.threads);
    const TrainingMixer mixer(uav, amb, scenario, config.array.full_scale_db_spl, config.data.mixer,
                              config.data.frontend.ClipSamples());
    FeatureStore store = FeaturesFromMixer(*frontend, mixer, a.first_index, a.count, g.threads);
    prov["manifest"] = a.manifest;
    prov["scenario"] = scenario.name;
    prov["split"] = a.split;
    prov["mixer_seed"] = config.data.mixer.seed;
    prov["first_index"] = a.first_index;
    prov["recordings"] = {{"uav", uav.size()}, {"ambience", amb.size()}};
    store.provenance_json = prov.dump();
    WriteFeatureStore(a.output, store);
    clips = store.clips, norm_mean = store.norm_mean, norm_std = store.norm_std;
  }
  fs::path resolved = a.output;
  resolved.replace_extension(".resolved_config.yaml");
  WriteTextFileAtomic(resolved, config.ResolvedYaml(scenario_used ? &*scenario_used : nullptr));
  std::cout << "features: " << clips << " clips of [" << config.data.frontend.mel.n_mels << " x "
            << config.data.frontend.n_frames << "] log-Mel (" << config.data.frontend.mel.mel_scale << " scale, "
            << config.data.frontend.stft.sample_rate << " Hz) -> " << a.output << "; norm mean " << norm_mean
            << " dB, std " << norm_std << " dB; provenance " << prov.dump() << "\n";
}

}  // namespace

void RegisterDataCommands(CLI::App& app, GlobalOptions& global) {
  static SynthArgs synth;
  auto* s = app.add_subcommand("synth-corpus", "write the built-in synthetic corpus (WAV + manifest.csv)");
  s->add_option("--out", synth.out, "output folder")->required();
  s->add_option("--seconds", synth.seconds, "seconds per sound class (uav, wind, birds, insects, cry, shout)")
      ->check(Positive("s", 3600))->capture_default_str();
  s->add_option("--seed", synth.seed, "random seed")->capture_default_str();
  s->callback([] { RunSynth(synth); });

  static CorpusArgs corpus;
  auto* c = app.add_subcommand("corpus", "inspect a corpus: files, seconds per role and scenario, problems");
  auto* m = c->add_option("--manifest", corpus.manifest, "manifest CSV (file,role,scenario,source,licence)");
  auto* d = c->add_option("--dir", corpus.dir, "folder laid out as uav/, ambience/<scenario>/, victim/");
  m->excludes(d);
  c->add_option("--scenario", corpus.scenario, "only what a scenario uses");
  c->add_option("--json", corpus.json, "also write the report as JSON");
  AddConfigOptions(c, &corpus.config, &global);
  c->callback([c, &global] {
    if (corpus.manifest.empty() && corpus.dir.empty()) throw CLI::RequiredError("--manifest or --dir");
    RunCorpus(corpus, global);
  });

  static FeatureArgs feat;
  auto* f = app.add_subcommand("features", "log-Mel features to an HDF5 store, from one file or mixed from a corpus");
  if (app.get_name() == "skyear")
    f->footer("`skyear-data features` is the same command without LibTorch's start-up (0.8 s of every skyear command on the 2-core dev machine).");
  AddConfigOptions(f, &feat.config, &global);
  f->get_option("--config")->required();
  auto* in = f->add_option("--input", feat.input, "one audio file: its clips")->check(CLI::ExistingFile);
  auto* man = f->add_option("--manifest", feat.manifest, "corpus manifest: training mixes of UAV + ambience")
                  ->check(CLI::ExistingFile);
  in->excludes(man);
  f->add_option("--output", feat.output, "output HDF5 file")->required();
  f->add_option("--scenario", feat.scenario, "scenario (with --manifest)");
  f->add_option("--count", feat.count, "mixed samples (with --manifest)")->check(Positive("", 1e6))->capture_default_str();
  f->add_option("--first-index", feat.first_index, "first mixer sample index (with --manifest)")->capture_default_str();
  f->add_option("--split", feat.split, "corpus side (with --manifest)")->check(CLI::IsMember({"train", "validation"}))
      ->capture_default_str();
  f->add_option("--channel", feat.channel, "channel of --input; -1 averages channels")->capture_default_str();
  f->add_option("--hop", feat.hop, "seconds between clips of --input; 0: one clip length")
      ->check(NumberIn(0, 3600, false, "s"))->capture_default_str();
  f->callback([&global] {
    if (feat.input.empty() && feat.manifest.empty()) throw CLI::RequiredError("--input or --manifest");
    RunFeatures(feat, global);
  });
}

}  // namespace skyear
