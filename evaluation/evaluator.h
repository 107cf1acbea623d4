// The paper's detection experiment with honest metrics (`skyear evaluate`): for each model
// (one checkpoint, or every run of a sweep) and height, fresh test audio with and without a
// victim, built from recordings neither training nor calibration used, scored at the
// calibrated threshold; the baselines go through the same harness on the same audio.
//
// SNR mode (--snr-db, exclusive with --heights): the victim audio is made at each asked
// victim-span SNR instead (TestAudioGenerator::MakeAtSnr: the victim scaled so that its
// span SNR is exactly that value; no propagation law), at the same calibrated thresholds;
// summary.json gives each detector's SNR50/SNR90 (evaluation/snr_curve.h).
//
// Writes to the output folder: results.csv (scenario,mask_ratio,height_m,snr_db,
// detection_rate,false_alarm_rate,balanced_accuracy,auc,pauc: one row per model and height,
// or per model and SNR in SNR mode; height_m is empty on SNR rows and snr_db on height
// rows), baselines.csv (the same with `detector` in place of mask_ratio),
// evaluation_audio.csv (one row per test audio: seed, height (empty in SNR mode), victim
// span, measured span SNR, victim files), summary.json (provenance and per-detector
// metrics; in SNR mode snr50_db, snr90_db, detection_by_snr, auc_by_snr), accuracy_vs_rho.png
// and auc_vs_rho.png (a line per height, or per SNR), and in SNR mode detection_vs_snr.png
// and auc_vs_snr.png.
#pragma once

#include <cmath>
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
  std::optional<int> victim_free;     // --victim-free (default: evaluate.victim_free, 0: as count)
  std::vector<double> heights_m;      // empty: each scenario's heights
  std::vector<double> snr_db;         // SNR mode: victim-span SNRs in dB (exclusive with heights_m)
  bool baselines = true;
  std::filesystem::path out;
  int threads = 0;
};

struct EvaluateResult {
  std::string table;     // the results as a text table
  std::string describe;  // how they were obtained
  std::filesystem::path out;
  std::vector<std::string> files;            // names of the files written into `out`
  std::vector<std::string> missing_figures;  // figures that could not be drawn (each warned)
};

// One row of results.csv or baselines.csv, as the plots need it. Height rows have snr_db
// NaN, SNR rows height_m NaN.
struct ResultRow {
  std::string detector;  // "mae" or a baseline
  std::string scenario;
  double mask_ratio = 0, height_m = 0, detection_rate = 0, auc = 0;
  double snr_db = NAN;
};
// Reads both the current header and the one before snr_db (no SNR rows).
std::vector<ResultRow> ReadResultRows(const std::filesystem::path& dir);

// Redraws accuracy_vs_rho.png and auc_vs_rho.png (and, when there are SNR rows,
// detection_vs_snr.png and auc_vs_snr.png) into `out` from the results.csv and
// baselines.csv of one or more evaluation folders (e.g. one per scenario: one panel each).
// Drawing them is the command's whole job, so a figure that cannot be drawn (gnuplot missing
// or failing) is an OutputError. Returns the names of the files written.
std::vector<std::string> WriteEvaluationPlots(const std::vector<std::filesystem::path>& result_dirs,
                                              const std::filesystem::path& out);

// Runs that lack a calib.json are calibrated first (on their training corpus, with the
// config's calibrate section), writing <run>/calib.json.
EvaluateResult Evaluate(const EvaluateRequest& request);

}  // namespace skyear
