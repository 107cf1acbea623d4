// The paper's detection experiment with honest metrics (`skyear evaluate`): for each model
// (one checkpoint, or every run of a sweep) and height, fresh test audio with and without a
// victim, built from recordings neither training nor calibration used, scored at the
// calibrated threshold; the baselines go through the same harness on the same audio.
//
// Writes to the output folder: results.csv (scenario,mask_ratio,height_m,detection_rate,
// false_alarm_rate,balanced_accuracy,auc,pauc), baselines.csv (the same with `detector`
// in place of mask_ratio), evaluation_audio.csv (one row per test audio: seed, height,
// victim span, SNR, victim files), summary.json (provenance), accuracy_vs_rho.png and
// auc_vs_rho.png.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace skyear {

struct EvaluateRequest {
  std::filesystem::path checkpoint;   // one run, or
  std::filesystem::path sweep_dir;    // every completed run folder below it
  std::string scenario;               // optional: only this scenario's models
  std::filesystem::path calibration;  // calib.json for --checkpoint (default: <run>/calib.json)
  std::filesystem::path config_file;
  std::vector<std::string> overrides;
  std::string manifest;               // evaluation corpus (may differ from training's)
  std::optional<int> count;           // --count (default: evaluate.count)
  std::vector<double> heights_m;      // empty: each scenario's heights
  bool baselines = true;
  std::filesystem::path out;
  int threads = 0;
};

struct EvaluateResult {
  std::string table;     // the results as a text table
  std::string describe;  // how they were obtained
  std::filesystem::path out;
};

// One row of results.csv or baselines.csv, as the plots need it.
struct ResultRow {
  std::string detector;  // "mae" or a baseline
  std::string scenario;
  double mask_ratio = 0, height_m = 0, detection_rate = 0, auc = 0;
};
std::vector<ResultRow> ReadResultRows(const std::filesystem::path& dir);

// Redraws accuracy_vs_rho.png and auc_vs_rho.png into `out` from the results.csv and
// baselines.csv of one or more evaluation folders (e.g. one per scenario: one panel each).
void WriteEvaluationPlots(const std::vector<std::filesystem::path>& result_dirs, const std::filesystem::path& out);

// Runs that lack a calib.json are calibrated first (on their training corpus, with the
// config's calibrate section), writing <run>/calib.json.
EvaluateResult Evaluate(const EvaluateRequest& request);

}  // namespace skyear
