// Options of the detection experiment (see evaluate_options.h).
#include "evaluation/evaluate_options.h"

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void EvaluateOptions::Validate(int n_frames) const {
  if (count < 1) throw ConfigError("evaluate.count (--count): expected >= 1, got " + std::to_string(count));
  if (victim_free < 0)
    throw ConfigError("evaluate.victim_free (--victim-free): expected >= 0 (0: as count), got " + std::to_string(victim_free));
  for (const auto& b : baselines) RequireOneOf(b, {"band-energy", "dense-ae"}, "evaluate.baselines");
  band_energy.Validate();
  dense_ae.Validate(n_frames);
}

EvaluateOptions ReadEvaluateOptions(const LoadedConfig& config) {
  EvaluateOptions e;
  ReadOptions(config.root["evaluate"], config.file.string(), e, "evaluate");
  e.Validate(config.data.frontend.n_frames);
  return e;
}

}  // namespace skyear
