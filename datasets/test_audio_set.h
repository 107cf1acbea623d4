// Writes a folder of test audio (`skyear mix`): WAV files, labels.csv
// (file,label,victim_start_s,victim_end_s,distance_m,snr_db), the resolved config and a
// mix.json with provenance (config, seed, corpus, propagation law). With `snr_db` set
// (`--snr-db`) the victim is scaled to that victim-span SNR instead of attenuated for the
// height (TestAudioGenerator::MakeAtSnr): labels.csv leaves distance_m empty and mix.json
// says "mode": "snr".
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "datasets/corpus.h"
#include "datasets/data_config.h"

namespace skyear {

struct MixRequest {
  std::string scenario;
  double height_m = 5.0;  // the victim is directly below: distance = height
  std::optional<double> snr_db;  // SNR mode: the victim-span SNR in dB (height_m unused)
  int count = 10;
  bool victim_free = false;
  uint64_t seed = 0;
  std::filesystem::path out_dir;
  bool write_components = false;  // also <name>.background.wav and <name>.victim.wav
  int threads = 0;
  std::string recordings_note;    // provenance when the corpus was narrowed (e.g. --unseen-by)
};

struct MixSummary {
  int files = 0;
  double mean_snr_db = 0.0;
  double min_snr_db = 0.0;
  double max_snr_db = 0.0;
  std::string describe;  // one line of provenance for the console
};

// Seed of test audio `index` of a request (distinct per index, height and victim flag).
uint64_t TestAudioSeed(uint64_t seed, double height_m, bool victim_free, int index);
// SNR mode: seed of victim audio `index` at `snr_db` (no height's seed).
uint64_t TestAudioSnrSeed(uint64_t seed, double snr_db, int index);

MixSummary WriteTestAudioSet(const LoadedConfig& config, const Corpus& corpus, const MixRequest& request);

}  // namespace skyear
