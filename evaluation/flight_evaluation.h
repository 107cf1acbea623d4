// Flight evaluation (`skyear evaluate-flight`): a run's events (runtime/search_pipeline.h,
// written by `skyear run`) scored against the truth of a simulated flight
// (sim/flight.h, `skyear simulate-flight`). Per observation of the truth (a hover point,
// or a stretch of continuous flight): the victim's SNR at mic 0, the Sentinel's highest D_re,
// whether it triggered, the DoA error of the Responder's observations and the error of the
// position known at its end. Writes observations.csv, summary.json and flyover.png (the
// paper's flyover figure: route with triggers and rays; SNR and D_re along x; localisation
// error along x), all atomically.
#pragma once

#include <filesystem>
#include <string>

namespace skyear {

struct FlightEvaluation {
  std::filesystem::path out;
  std::string summary;  // a few lines for the console
};

// Throws InputError naming the file, line and key for malformed events or truth.
FlightEvaluation EvaluateFlight(const std::filesystem::path& events, const std::filesystem::path& truth,
                                const std::filesystem::path& out_dir);

}  // namespace skyear
