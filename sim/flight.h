// Flight simulation (`skyear simulate-flight`): from a loaded flight config
// (sim/flight_config.h) and a corpus, renders what the M-channel array hears along the planned
// route (sim/flight_plan.h, sim/flight_render.h): the victim by the array scene simulator
// (sim/array_scene.h), the UAV's ego-noise from body-fixed rotors, the ambience as a diffuse
// field of plane waves. It writes array.wav, poses.csv and truth.json (sim/flight_truth.h) and,
// optionally, victim-only and noise-only WAVs, atomically.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "datasets/corpus.h"
#include "sim/flight_config.h"
#include "sim/flight_plan.h"

namespace skyear {

struct FlightRequest {
  std::filesystem::path out_dir;
  std::optional<uint64_t> seed;  // overrides the flight's seed
  bool write_components = false;  // also victim.wav (victim only) and noise.wav (UAV + ambience)
  int threads = 1;
};

struct FlightSummary {
  uint64_t seed = 0;
  int64_t frames = 0;
  int channels = 0;
  int sample_rate = 0;
  double duration_s = 0.0;
  int hover_points = 0;
  int victim_calls = 0;
  double max_call_snr_db = -300.0;  // best victim call at mic 0
  double uav_db_spl_mic0 = 0.0;     // measured active levels at mic 0
  double ambience_db_spl_mic0 = 0.0;
  std::string describe;  // one line of provenance
};

// Loads the scenario's recordings from `corpus`, renders the flight and writes the output
// folder. Inputs are all read and checked before anything is written.
FlightSummary SimulateFlight(const LoadedFlight& flight, const Corpus& corpus, const FlightRequest& request);

}  // namespace skyear
