// A rendered flight's ground truth (truth.json) and pose log (poses.csv): when each victim
// call reaches mic 0 and at what SNR, and per observation (hover point, or window of
// continuous flight) the UAV position, distance and SNR, with the provenance of everything
// that made the flight.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "datasets/corpus.h"
#include "sim/flight_config.h"
#include "sim/flight_plan.h"
#include "sim/flight_render.h"

namespace skyear {

// truth.json of a rendered flight; *best_call_snr_db receives the best call's SNR at mic 0.
nlohmann::json FlightTruthJson(const LoadedFlight& flight, const FlightPlan& plan, const RenderedFlight& rendered,
                               const Corpus& corpus, uint64_t seed, bool write_components, double* best_call_snr_db);

// poses.csv: t,x,y,z,roll,pitch,yaw every 1 / rate_hz s.
std::string PosesCsv(const FlightPlan& plan, double rate_hz);

nlohmann::json Vec3ToJson(const Vec3& v);

}  // namespace skyear
