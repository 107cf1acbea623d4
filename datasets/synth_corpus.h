// The built-in synthetic corpus, so that the toolkit runs end to end with no external data:
// procedural UAV ego-noise (blade-pass harmonics with RPM wander, motor whine, broadband),
// desert wind (gusty low-passed noise), forest ambience (bird chirps, insect buzz) and
// victim sounds (cry-like and shout-like harmonic vocalisations with pitch contours and
// formants). Written as WAV files plus manifest.csv in the corpus format. Deterministic by seed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "datasets/corpus.h"

namespace skyear {

struct SynthCorpusOptions {
  double seconds_per_class = 40.0;  // per sound class (uav, wind, birds, insects, cry, shout)
  double file_seconds = 4.0;
  int sample_rate = 16000;
  uint64_t seed = 0;
  void Validate() const;
};

// One sound of `samples` samples of the named class (uav|wind|birds|insects|cry|shout).
std::vector<float> SynthesizeSound(const std::string& sound_class, int64_t samples, int sample_rate, uint64_t seed);

// Writes the corpus under `dir` and returns its manifest entries (manifest at dir/manifest.csv).
std::vector<CorpusEntry> WriteSyntheticCorpus(const std::filesystem::path& dir, const SynthCorpusOptions& options);

}  // namespace skyear
