// Test-audio folders (see test_audio_set.h).
#include "datasets/test_audio_set.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>

#include "audio/audio_file.h"
#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/rng.h"
#include "datasets/audio_pool.h"
#include "datasets/test_audio.h"
#include "skyear/version.h"

namespace skyear {
namespace fs = std::filesystem;

uint64_t TestAudioSeed(uint64_t seed, double height_m, bool victim_free, int index) {
  uint64_t h_bits;
  std::memcpy(&h_bits, &height_m, sizeof h_bits);
  return DeriveSeed(seed, {HashString("mix"), h_bits, victim_free ? 1u : 0u, static_cast<uint64_t>(index)});
}

uint64_t TestAudioSnrSeed(uint64_t seed, double snr_db, int index) {
  uint64_t s_bits;
  std::memcpy(&s_bits, &snr_db, sizeof s_bits);
  return DeriveSeed(seed, {HashString("mix"), HashString("span-snr"), s_bits, static_cast<uint64_t>(index)});
}

MixSummary WriteTestAudioSet(const LoadedConfig& config, const Corpus& corpus, const MixRequest& request) {
  if (request.count < 1) throw ConfigError("--count: expected >= 1, got " + std::to_string(request.count));
  const bool snr_mode = request.snr_db.has_value();
  if (snr_mode) {
    if (!std::isfinite(*request.snr_db)) throw ConfigError("--snr-db: expected a finite SNR in dB");
    if (request.victim_free) throw ConfigError("--snr-db sets the victim's level; --victim-free audio has no victim");
  } else if (!(request.height_m > 0)) {
    throw ConfigError("--height: expected > 0 m, got " + std::to_string(request.height_m));
  }
  const ScenarioConfig scenario = config.LoadScenario(request.scenario);
  const Corpus scoped = corpus.ForScenario(scenario.name);
  const int sr = config.data.frontend.stft.sample_rate;
  const auto& copts = config.data.corpus;
  spdlog::info("mix: loading corpus {} for scenario {}", corpus.origin, scenario.name);
  const AudioPool uav(scoped.OfRole(Role::kUav), sr, copts, request.threads);
  const AudioPool amb(scoped.OfRole(Role::kAmbience), sr, copts, request.threads);
  const std::vector<CorpusEntry> victim_entries = request.victim_free ? std::vector<CorpusEntry>{} : scoped.OfRole(Role::kVictim);
  if (!request.victim_free && victim_entries.empty())
    throw InputError(corpus.origin + ": no victim recordings (role 'victim'); use --victim-free for background only");
  const AudioPool victims(victim_entries, sr, copts, request.threads);
  const TestAudioGenerator gen(uav, amb, victims, scenario, config.array.full_scale_db_spl, config.data.test_audio);

  EnsureDirectory(request.out_dir);
  std::ostringstream labels;
  labels << "file,label,victim_start_s,victim_end_s,distance_m,snr_db\n";
  MixSummary summary;
  summary.min_snr_db = 1e9;
  summary.max_snr_db = -1e9;
  double snr_sum = 0;
  Progress progress("mix", request.count);
  for (int i = 0; i < request.count; ++i) {
    const TestAudio t = snr_mode ? gen.MakeAtSnr(TestAudioSnrSeed(request.seed, *request.snr_db, i), *request.snr_db)
                                 : gen.Make(TestAudioSeed(request.seed, request.height_m, request.victim_free, i),
                                            request.height_m, !request.victim_free);
    char stem[128];
    if (snr_mode)
      std::snprintf(stem, sizeof stem, "%s_snr%g_victim_%05d", scenario.name.c_str(), *request.snr_db, i);
    else
      std::snprintf(stem, sizeof stem, "%s_h%g_%s_%05d", scenario.name.c_str(), request.height_m,
                    request.victim_free ? "free" : "victim", i);
    AudioBuffer out{sr, 1, t.mix};
    WriteAudio(request.out_dir / (std::string(stem) + ".wav"), out);
    if (request.write_components) {
      WriteAudio(request.out_dir / (std::string(stem) + ".background.wav"), AudioBuffer{sr, 1, t.background});
      WriteAudio(request.out_dir / (std::string(stem) + ".victim.wav"), AudioBuffer{sr, 1, t.victim});
    }
    char row[256];
    if (t.has_victim && t.snr_mode()) {  // no distance: the victim is scaled to the SNR
      std::snprintf(row, sizeof row, "%s.wav,1,%.6f,%.6f,,%.4f\n", stem, t.victim_start_s, t.victim_end_s, t.snr_db);
    } else if (t.has_victim) {
      std::snprintf(row, sizeof row, "%s.wav,1,%.6f,%.6f,%g,%.4f\n", stem, t.victim_start_s, t.victim_end_s,
                    t.distance_m, t.snr_db);
    } else {
      std::snprintf(row, sizeof row, "%s.wav,0,,,%g,\n", stem, t.distance_m);
    }
    if (t.has_victim) {
      snr_sum += t.snr_db;
      summary.min_snr_db = std::min(summary.min_snr_db, t.snr_db);
      summary.max_snr_db = std::max(summary.max_snr_db, t.snr_db);
    }
    labels << row;
    summary.files++;
    progress.Update(i + 1);
  }
  progress.Finish();
  if (!request.victim_free) summary.mean_snr_db = snr_sum / summary.files;
  WriteTextFileAtomic(request.out_dir / "labels.csv", labels.str());
  WriteTextFileAtomic(request.out_dir / "resolved_config.yaml", config.ResolvedYaml(&scenario));
  nlohmann::json j;
  j["toolkit_version"] = SKYEAR_VERSION;
  j["config"] = config.file.string();
  j["overrides"] = config.overrides;
  j["corpus"] = corpus.origin;
  j["scenario"] = scenario.name;
  j["mode"] = snr_mode ? "snr" : "height";
  if (snr_mode)
    j["snr_db_target"] = *request.snr_db;
  else
    j["height_m"] = request.height_m;
  j["count"] = request.count;
  j["victim_free"] = request.victim_free;
  j["seed"] = request.seed;
  j["propagation"] = snr_mode ? std::string("none: victim scaled to span SNR; no propagation law")
                              : scenario.propagation.Describe();
  j["levels_db_spl"] = {{"uav", scenario.levels.uav_db_spl}, {"ambience", scenario.levels.ambience_db_spl},
                        {"victim_at_1m", scenario.levels.victim_db_spl}};
  j["full_scale_db_spl"] = config.array.full_scale_db_spl;
  j["sample_rate"] = sr;
  j["recordings"] = {{"uav", uav.size()}, {"ambience", amb.size()}, {"victim", victims.size()}};
  if (!request.recordings_note.empty()) j["recordings_note"] = request.recordings_note;
  if (!request.victim_free) j["snr_db"] = {{"mean", summary.mean_snr_db}, {"min", summary.min_snr_db}, {"max", summary.max_snr_db}};
  WriteTextFileAtomic(request.out_dir / "mix.json", j.dump(2) + "\n");
  char line[512];
  char level[96];
  if (snr_mode)
    std::snprintf(level, sizeof level, "victim-span SNR %g dB", *request.snr_db);
  else
    std::snprintf(level, sizeof level, "height %g m", request.height_m);
  std::snprintf(line, sizeof line, "scenario %s, %s, %s, seed %llu, corpus %s, config %s", scenario.name.c_str(), level,
                snr_mode ? "victim scaled to span SNR; no propagation law" : scenario.propagation.Describe().c_str(),
                static_cast<unsigned long long>(request.seed), corpus.origin.c_str(), config.file.string().c_str());
  summary.describe = line;
  if (!request.recordings_note.empty()) summary.describe += "; " + request.recordings_note;
  return summary;
}

}  // namespace skyear
