// `skyear mix`: test audio by the paper's protocol. Not in skyear-data: --unseen-by reads a
// model's calib.json through evaluation/ (which links LibTorch).
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "apps/cli_checks.h"
#include "apps/commands.h"
#include "core/error.h"
#include "core/options.h"
#include "datasets/corpus.h"
#include "datasets/data_config.h"
#include "datasets/test_audio_set.h"
#include "evaluation/unseen_corpus.h"

namespace skyear {
namespace {

struct MixArgs {
  std::string config, manifest, scenario, out, unseen_by;
  double height = 0.0;
  std::optional<double> snr_db;  // set from snr_value when --snr-db is given
  double snr_value = 0.0;
  int count = 0;
  bool victim_free = false;
  bool write_components = false;
  uint64_t seed = 0;
};

void RunMix(const MixArgs& a, const GlobalOptions& g) {
  const LoadedConfig config = LoadConfig(a.config, g.overrides);
  std::string note;
  const Corpus corpus = a.unseen_by.empty() ? LoadManifest(a.manifest)
                                            : UnseenCorpus(LoadManifest(a.manifest), config.LoadScenario(a.scenario).name, a.unseen_by, &note);
  MixRequest r;
  r.recordings_note = note;
  r.scenario = a.scenario;
  r.height_m = a.height;
  r.snr_db = a.snr_db;
  r.count = a.count;
  r.victim_free = a.victim_free;
  r.seed = a.seed;
  r.out_dir = a.out;
  r.write_components = a.write_components;
  r.threads = g.threads;
  const MixSummary s = WriteTestAudioSet(config, corpus, r);
  std::cout << "mix: wrote " << s.files << " x " << config.data.test_audio.duration_seconds << " s "
            << (a.victim_free ? "victim-free" : "victim") << " test audio to " << a.out << " (" << s.describe << ")";
  if (!a.victim_free)
    std::printf("; victim-span SNR mean %.2f dB, range [%.2f, %.2f] dB", s.mean_snr_db, s.min_snr_db, s.max_snr_db);
  std::cout << "\n";
}

}  // namespace

void RegisterMixCommand(CLI::App& app, GlobalOptions& global) {
  static MixArgs mix;
  auto* x = app.add_subcommand("mix", "test audio by the paper's protocol: 12 s background, 2 s victim, labels.csv");
  AddConfigOptions(x, &mix.config, &global);
  x->get_option("--config")->required();
  x->add_option("--manifest", mix.manifest, "corpus manifest")->required()->check(CLI::ExistingFile);
  x->add_option("--scenario", mix.scenario, "scenario name (configs/scenarios/<name>.yaml) or YAML path")->required();
  auto* height = x->add_option("--height", mix.height, "flight height in m (victim directly below); or --snr-db")
                     ->check(Positive("m", 10000));
  auto* snr = x->add_option("--snr-db", mix.snr_value,
                            "instead of --height: the victim scaled so that its victim-span SNR is this many dB (no "
                            "propagation law; labels.csv leaves distance_m empty)");
  height->excludes(snr);
  x->add_option("--count", mix.count, "number of test audios")->required()->check(Positive("", 1e6));
  x->add_flag("--victim-free", mix.victim_free, "background only, for false-alarm measurement");
  x->add_option("--seed", mix.seed, "random seed")->capture_default_str();
  x->add_option("--out", mix.out, "output folder")->required();
  x->add_option("--unseen-by", mix.unseen_by,
                "calib.json: draw only recordings that neither trained nor calibrated its model (as `skyear evaluate` does)")
      ->check(CLI::ExistingFile);
  x->add_flag("--write-components", mix.write_components, "also write <name>.background.wav and <name>.victim.wav");
  x->callback([&global, height, snr] {
    if (!height->count() && !snr->count()) throw CLI::RequiredError("--height or --snr-db");
    if (snr->count() && mix.victim_free) throw CLI::ValidationError("--snr-db", "sets the victim's level; not with --victim-free");
    if (snr->count()) mix.snr_db = mix.snr_value;
    RunMix(mix, global);
  });
}

}  // namespace skyear
