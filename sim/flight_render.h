// Rendering a planned flight from a corpus: the M-channel mix at the array (ambience as a
// diffuse field of plane waves, rotors as body-fixed point sources, the victim's calls as a
// world-fixed point source with exact moving-array delays), with mic 0's components kept for
// the ground truth.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "audio/audio_file.h"
#include "datasets/corpus.h"
#include "sim/flight_config.h"
#include "sim/flight_plan.h"

namespace skyear {

// Everything rendered, in memory: the M-channel mix (noise only until the victim is added
// when components are kept separately), the victim component (only with components), and
// mic 0's components for the truth.
struct RenderedFlight {
  AudioBuffer mix;
  AudioBuffer victim;  // empty unless components are written
  std::vector<float> victim_mic0, noise_mic0;
  std::vector<VictimCall> calls;
  std::vector<std::vector<std::string>> call_files;
  double rotor_level_db_spl = 0.0;
  double ambience_wave_level_db_spl = 0.0;
  double uav_active_db_spl = 0.0, uav_rms_db_spl = 0.0;
  double ambience_active_db_spl = 0.0, ambience_rms_db_spl = 0.0;
  std::vector<Vec3> ambience_directions;
  nlohmann::json seeds;
  nlohmann::json recordings;
};

// Loads the scenario's recordings from `corpus` and renders `plan`. With separate_victim the
// victim goes to RenderedFlight::victim instead of the mix.
RenderedFlight RenderFlight(const LoadedFlight& flight, const Corpus& corpus, const FlightPlan& plan, uint64_t seed,
                            bool separate_victim, int threads);

}  // namespace skyear
