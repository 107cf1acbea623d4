// Online training mixer (see mixer.h).
#include "datasets/mixer.h"

#include "core/error.h"
#include "core/options.h"
#include "core/rng.h"

namespace skyear {

void MixerOptions::Validate() const {
  if (!(level_jitter_db >= 0)) throw ConfigError("mixer.level_jitter_db: expected >= 0, got " + std::to_string(level_jitter_db));
}

TrainingMixer::TrainingMixer(const AudioPool& uav, const AudioPool& ambience, const ScenarioConfig& scenario,
                             double full_scale_db_spl, const MixerOptions& options, int64_t segment_samples)
    : uav_(uav),
      ambience_(ambience),
      scenario_(scenario),
      full_scale_db_spl_(full_scale_db_spl),
      options_(options),
      segment_samples_(segment_samples) {
  options_.Validate();
  if (uav_.empty()) throw InputError("training mixer: no UAV recordings");
  if (ambience_.empty()) throw InputError("training mixer: no ambience recordings for scenario " + scenario.name);
  if (uav_.sample_rate() != ambience_.sample_rate()) throw Error("training mixer: pools at different sample rates");
}

std::vector<float> TrainingMixer::Sample(uint64_t index) const {
  static const uint64_t kStream = HashString("training-mixer");
  Rng rng(DeriveSeed(static_cast<uint64_t>(options_.seed), {kStream, index}));
  const double j = options_.level_jitter_db;
  const double uav_db = scenario_.levels.uav_db_spl + rng.Uniform(-j, j);
  const double amb_db = scenario_.levels.ambience_db_spl + rng.Uniform(-j, j);
  std::vector<float> mix = uav_.DrawSegment(rng, segment_samples_, uav_db, full_scale_db_spl_);
  const std::vector<float> amb = ambience_.DrawSegment(rng, segment_samples_, amb_db, full_scale_db_spl_);
  for (size_t i = 0; i < mix.size(); ++i) mix[i] += amb[i];
  return mix;
}

}  // namespace skyear
