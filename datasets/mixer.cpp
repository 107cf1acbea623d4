// Online training mixer (see mixer.h).
#include "datasets/mixer.h"

#include <algorithm>

#include "audio/crossfade.h"
#include "core/error.h"
#include "core/options.h"
#include "core/rng.h"

namespace skyear {

void MixerOptions::Validate() const {
  if (!(level_jitter_db >= 0)) throw ConfigError("mixer.level_jitter_db: expected >= 0, got " + std::to_string(level_jitter_db));
  if (!(switch_probability >= 0 && switch_probability <= 1))
    throw ConfigError("mixer.switch_probability: expected a share in [0, 1], got " + std::to_string(switch_probability));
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
  // Drawn after everything else, so that without switches every clip is what it was.
  if (options_.switch_probability > 0 && rng.Uniform() < options_.switch_probability) {
    const int64_t n = segment_samples_, fade = std::min<int64_t>(uav_.crossfade_samples(), n / 4);
    const int64_t cut = fade + static_cast<int64_t>(rng.Below(static_cast<uint64_t>(n - 2 * fade)));
    const double next_db = scenario_.levels.uav_db_spl + rng.Uniform(-j, j);
    const std::vector<float> next = uav_.DrawSegment(rng, n - cut + fade, next_db, full_scale_db_spl_);
    // Over the `fade` samples before the cut.
    EqualPowerCrossfade(mix.data() + (cut - fade), next.data(), fade);
    for (int64_t i = cut; i < n; ++i) mix[static_cast<size_t>(i)] = next[static_cast<size_t>(i - cut + fade)];
  }
  for (size_t i = 0; i < mix.size(); ++i) mix[i] += amb[i];
  return mix;
}

}  // namespace skyear
