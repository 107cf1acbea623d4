// The `calibrate` and `evaluate` subcommands: thin layers over skyear::Calibrate and
// skyear::Evaluate.
#include <iostream>

#include "apps/cli_checks.h"
#include "apps/commands.h"
#include "calibrate/calibrator.h"
#include "evaluation/evaluator.h"

namespace skyear {

namespace {
struct CalibrateArgs {
  std::string checkpoint, config, manifest, scenario, policy, tail, out;
  double target_far = 1.0;
  CLI::Option *policy_opt = nullptr, *far_opt = nullptr, *tail_opt = nullptr;
};
struct EvaluateArgs {
  std::string checkpoint, sweep, scenario, calibration, config, manifest, out;
  int count = 100, victim_free = 0;
  std::vector<double> heights, snr_db;
  bool no_baselines = false;
  CLI::Option *count_opt = nullptr, *victim_free_opt = nullptr;
};
}  // namespace

void RegisterCalibrateCommands(CLI::App& app, GlobalOptions& global) {
  static CalibrateArgs c;
  auto* cal = app.add_subcommand(
      "calibrate",
      "choose the scoring and the detection threshold D_th of a trained MAE on held-out test audio (victims at the "
      "span SNRs of calibrate.snr_db, default -10 -5 0 5 dB, or at the scenario heights with calibrate.snr_db=[])");
  cal->add_option("--checkpoint", c.checkpoint, "training run folder (its best/ is used), or a best/ or last/ folder")->required();
  AddConfigOptions(cal, &c.config, &global);
  cal->get_option("--config")->required();
  cal->add_option("--manifest", c.manifest, "corpus manifest CSV to build calibration audio from (training files are excluded)")
      ->required();
  cal->add_option("--scenario", c.scenario, "if given, must be the checkpoint's scenario");
  c.policy_opt = cal->add_option("--policy", c.policy, "target-far | max-balanced-accuracy | gamma-quantile (default: calibrate.policy)")
                     ->check(CLI::IsMember({"target-far", "max-balanced-accuracy", "gamma-quantile"}));
  c.far_opt = cal->add_option("--target-far", c.target_far, "target-far: false alarms per hour of victim-free audio (default: 1)")
                  ->check(NonNegative("per hour"));
  c.tail_opt = cal->add_option("--tail", c.tail,
                               "target-far: empirical (the calibration audio's own false alarms), or no lower than where "
                               "recording-shift (audio from new background recordings) or an exponential or gpd fit to the "
                               "false-alarm peaks puts the target rate (default: calibrate.tail)")
                   ->check(CLI::IsMember({"empirical", "exponential", "gpd", "recording-shift"}));
  cal->add_option("--out", c.out, "calibration file (default: <run>/calib.json); scores go beside it as <stem>_scores.h5");
  cal->callback([&global] {
    CalibrateRequest r;
    r.checkpoint = c.checkpoint;
    r.config_file = c.config;
    r.overrides = global.overrides;
    r.manifest = c.manifest;
    r.scenario = c.scenario;
    if (c.policy_opt->count()) r.policy = c.policy;
    if (c.far_opt->count()) r.target_far_per_hour = c.target_far;
    if (c.tail_opt->count()) r.tail = c.tail;
    r.out = c.out;
    r.threads = global.threads;
    const std::string summary = Calibrate(r).summary;  // nothing is printed before it succeeds
    std::cout << "calibrate: " << summary << "\n";
  });

  static EvaluateArgs e;
  auto* ev = app.add_subcommand("evaluate",
                                "detection rate, false alarms, balanced accuracy, AUC and pAUC per model and height (or per "
                                "victim-span SNR with --snr-db), with baselines");
  auto* ck = ev->add_option("--checkpoint", e.checkpoint, "one training run folder");
  auto* sw = ev->add_option("--sweep", e.sweep,
                            "a sweep folder: every completed run in it (runs without calib.json are calibrated first)");
  ev->add_option("--scenario", e.scenario, "only the models of this scenario");
  ck->excludes(sw);
  ev->add_option("--calibration", e.calibration, "calib.json of --checkpoint (default: <run>/calib.json)")->needs(ck);
  AddConfigOptions(ev, &e.config, &global);
  ev->get_option("--config")->required();
  ev->add_option("--manifest", e.manifest, "evaluation corpus manifest CSV (may be a different corpus from training's)")->required();
  e.count_opt = ev->add_option("--count", e.count,
                               "victim audios per height (or per SNR), and victim-free audios (default: evaluate.count)")
                    ->check(Positive("", 1e6));
  e.victim_free_opt = ev->add_option("--victim-free", e.victim_free,
                                     "victim-free audios, if not --count: a false-alarm rate near 1 per hour needs hours "
                                     "of them (default: evaluate.victim_free, 0: as --count)")
                          ->check(Positive("", 1e6));
  ev->add_option("--heights", e.heights, "heights in m (default: the scenario's); mutually exclusive with --snr-db");
  ev->add_option("--snr-db", e.snr_db,
                 "detection against SNR: victim audio at each of these victim-span SNRs in dB (e.g. -15 -10 -5 0 5 10 15), "
                 "the victim scaled to the SNR instead of attenuated for a height (no propagation law); thresholds stay "
                 "calibrated; adds snr50_db/snr90_db to summary.json and detection_vs_snr.png; mutually exclusive with "
                 "--heights");
  ev->add_flag("--no-baselines", e.no_baselines, "skip the band-energy and dense-autoencoder baselines");
  ev->add_option("--out", e.out, "output folder")->required();
  ev->callback([&global] {
    if (!e.heights.empty() && !e.snr_db.empty())
      throw CLI::ValidationError("--snr-db", "mutually exclusive with --heights (victims are either attenuated for a "
                                             "height or scaled to a span SNR); give one of them");
    EvaluateRequest r;
    r.checkpoint = e.checkpoint;
    r.sweep_dir = e.sweep;
    r.scenario = e.scenario;
    r.calibration = e.calibration;
    r.config_file = e.config;
    r.overrides = global.overrides;
    r.manifest = e.manifest;
    if (e.count_opt->count()) r.count = e.count;
    if (e.victim_free_opt->count()) r.victim_free = e.victim_free;
    r.heights_m = e.heights;
    r.snr_db = e.snr_db;
    r.baselines = !e.no_baselines;
    r.out = e.out;
    r.threads = global.threads;
    const EvaluateResult res = Evaluate(r);
    std::string files;
    for (const auto& f : res.files) files += (files.empty() ? "" : ",") + f;
    std::cout << "evaluate: " << res.describe << "\n" << res.table << "wrote " << res.out.string() << "/{" << files << "}\n";
    if (!res.missing_figures.empty()) {
      std::string missing;
      for (const auto& f : res.missing_figures) missing += (missing.empty() ? "" : ", ") + f;
      std::cout << "evaluate: figures missing (see the warnings above): " << missing << "\n";
    }
  });
}

void RegisterPlotResultsCommand(CLI::App& app, GlobalOptions& global) {
  static std::vector<std::string> inputs;
  static std::string out;
  auto* p = app.add_subcommand("plot-results", "redraw the accuracy and AUC vs masking-ratio plots from evaluation folders");
  p->add_option("--in", inputs, "evaluation folder(s) with results.csv and baselines.csv (one panel per scenario)")->required();
  p->add_option("--out", out,
                "folder for accuracy_vs_rho.png and auc_vs_rho.png (and detection_vs_snr.png, auc_vs_snr.png for SNR rows)")
      ->required();
  p->callback([] {
    std::vector<std::filesystem::path> dirs(inputs.begin(), inputs.end());
    const auto written = WriteEvaluationPlots(dirs, out);
    std::string files;
    for (const auto& f : written) files += (files.empty() ? "" : ",") + f;
    std::cout << "plot-results: wrote " << out << "/{" << files << "}\n";
  });
}

}  // namespace skyear
