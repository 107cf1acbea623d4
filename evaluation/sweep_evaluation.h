// The stages of `skyear sweep` after training, and its report: every trained run of the grid
// calibrated (as child processes, `jobs` at a time), each scenario's models evaluated
// together at its heights (the paper's figure) and at victim-span SNRs (SNR90 against rho),
// then the report folder: the paper's figure (detection vs masking ratio, a line per height, a
// panel per scenario, baselines dashed), AUC vs rho, SNR50 / SNR90 vs rho, a table of every
// model's threshold, AUC and false alarms per hour, and which rho is best with the sampling
// error of the test set. Every stage skips what is done, so an interrupted sweep resumes; the
// wall time of each stage is kept in <out>/timing.json across invocations.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "train/sweep.h"

namespace skyear {

struct SweepEvaluationRequest {
  std::string manifest;                // corpus manifest CSV (training's: calibration and evaluation use its held-out split)
  std::vector<std::string> overrides;  // --set of the base config
  int jobs = 1;                        // calibrations at once
  int threads = 0;                     // in all (split between the calibration jobs; evaluation uses all)
  std::string log_level = "info";      // for the calibration children
  std::string program = "/proc/self/exe";  // the skyear program the calibration children run
};

struct SweepEvaluationResult {
  std::filesystem::path report_dir;
  std::string report;  // report.md's text
};

// Calibrates each trained run that has no calib.json, evaluates each scenario (heights, then
// SNRs when sweep.evaluate.snr_db is not empty) into <out>/eval/<scenario>_{heights,snr}
// unless that folder already holds the evaluation of exactly these models, and writes the
// report into <out>/report. `train_seconds`: the wall time this invocation spent training
// (added to timing.json's train stage when over a second, so a skip is not recorded). Throws Error naming failed calibrations.
SweepEvaluationResult EvaluateSweep(const LoadedSweep& sweep, const SweepEvaluationRequest& request, double train_seconds);

// The report alone, from finished evaluation folders (<out>/eval/...) and the runs'
// checkpoints and calib.json; also what EvaluateSweep ends with. Throws InputError naming a
// missing or malformed file.
SweepEvaluationResult WriteSweepReport(const LoadedSweep& sweep, const std::filesystem::path& report_dir);

}  // namespace skyear
