// The online training mixer: each sample is a random UAV segment plus a random ambience
// segment of the scenario, each calibrated to its scenario level with a uniform jitter,
// summed. Optionally the UAV background switches to another segment inside the clip, as test
// audio does where a recording ends. Deterministic per (seed, sample index), whatever the
// thread or call order.
#pragma once

#include <cstdint>
#include <vector>

#include "datasets/audio_pool.h"
#include "datasets/scenario.h"

namespace skyear {

struct MixerOptions {
  int64_t seed = 0;
  double level_jitter_db = 3.0;  // each source's level is drawn in nominal +- jitter
  double switch_probability = 0.0;  // share of clips whose UAV background goes on, from a uniform
                                    // point, in another random segment at its own level (corpus crossfade)

  template <class V>
  void Visit(V& v) {
    v("seed", seed);
    v("level_jitter_db", level_jitter_db);
    v("switch_probability", switch_probability);
  }
  void Validate() const;
};

class TrainingMixer {
 public:
  // The pools must outlive the mixer. segment_samples: usually FrontendOptions::ClipSamples().
  TrainingMixer(const AudioPool& uav, const AudioPool& ambience, const ScenarioConfig& scenario,
                double full_scale_db_spl, const MixerOptions& options, int64_t segment_samples);

  int64_t segment_samples() const { return segment_samples_; }
  std::vector<float> Sample(uint64_t index) const;

 private:
  const AudioPool& uav_;
  const AudioPool& ambience_;
  ScenarioConfig scenario_;
  double full_scale_db_spl_;
  MixerOptions options_;
  int64_t segment_samples_;
};

}  // namespace skyear
