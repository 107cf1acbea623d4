// The detection experiment (see evaluator.h).
#include "evaluation/evaluator.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <iostream>
#include <sstream>

#include "baselines/band_energy.h"
#include "baselines/dense_autoencoder.h"
#include "calibrate/audio_set.h"
#include "calibrate/calibrator.h"
#include "calibrate/error_statistics.h"
#include "calibrate/mae_detector.h"
#include "calibrate/metrics.h"
#include "calibrate/score_file.h"
#include "calibrate/set_metrics.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/files.h"
#include "core/options.h"
#include "core/plot.h"
#include "core/rng.h"
#include "datasets/audio_pool.h"
#include "datasets/mixer.h"
#include "evaluation/evaluate_options.h"
#include "evaluation/snr_curve.h"
#include "skyear/version.h"
#include "train/checkpoint.h"

namespace skyear {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

struct Model {
  TrainedModelInfo info;
  CalibrationRecord calib;
};

// One line of results.csv / baselines.csv: a detector at one height (snr_db NaN) or, in
// SNR mode, at one victim-span SNR (height_m NaN).
struct Row {
  std::string detector;  // "mae" or a baseline name
  std::string scenario;
  double mask_ratio = 0;
  double height_m = 0;
  double snr_db = NAN;
  double threshold = 0;
  HeightMetrics metrics;
};

constexpr const char* kSnrModeNote = "victim scaled to span SNR; no propagation law";

std::string Num(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// %g, or an empty field for NaN (the CSVs' "not this kind of row").
std::string Field(double v) {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string List(const std::vector<double>& v, const char* unit) {
  std::string out;
  for (double x : v) out += (out.empty() ? "" : " ") + Field(x);
  return out + " " + unit;
}

json CrossingJson(const SnrCrossing& c) { return c.snr_db ? json(*c.snr_db) : json(nullptr); }

std::vector<fs::path> RunFolders(const fs::path& sweep_dir) {
  std::error_code ec;
  if (!fs::is_directory(sweep_dir, ec)) throw InputError("--sweep " + sweep_dir.string() + ": not a folder");
  std::vector<fs::path> runs;
  for (const auto& e : fs::directory_iterator(sweep_dir))
    if (e.is_directory() && fs::is_regular_file(e.path() / "config.yaml") && fs::is_regular_file(e.path() / "best" / "state.json"))
      runs.push_back(e.path());
  std::sort(runs.begin(), runs.end());
  if (runs.empty()) throw InputError("--sweep " + sweep_dir.string() + ": no trained runs (folders with config.yaml and best/)");
  return runs;
}

Model LoadModel(TrainedModelInfo info, const fs::path& run, const fs::path& calibration, const EvaluateRequest& r) {
  Model m;
  m.info = std::move(info);
  const fs::path calib = !calibration.empty() ? calibration : m.info.run_dir / "calib.json";
  std::error_code ec;
  if (!fs::is_regular_file(calib, ec)) {
    if (!calibration.empty()) throw InputError("--calibration " + calibration.string() + ": no such file");
    spdlog::info("evaluate: {} has no calib.json; calibrating it on its training corpus {}", run.string(), m.info.manifest);
    CalibrateRequest c;
    c.checkpoint = run;
    c.config_file = r.config_file;
    c.overrides = r.overrides;
    c.manifest = m.info.manifest;
    c.threads = r.threads;
    std::cout << Calibrate(c).summary << "\n";
  }
  m.calib = ReadCalibration(calib);
  if (m.calib.scenario != m.info.scenario.name)
    throw InputError(calib.string() + ": calibration of scenario " + m.calib.scenario + ", but " + m.info.weights_dir.string() +
                     " is a model of scenario " + m.info.scenario.name);
  if (m.calib.config_hash != m.info.state.config_hash)
    throw InputError(calib.string() + ": calibration of another model (config hash " + m.calib.config_hash + ", " +
                     m.info.weights_dir.string() + " has " + m.info.state.config_hash + ")");
  return m;
}

void WriteRows(const fs::path& file, const std::vector<Row>& rows, bool baselines) {
  std::ostringstream csv;
  csv << (baselines ? "detector," : "") << "scenario," << (baselines ? "" : "mask_ratio,")
      << "height_m,snr_db,detection_rate,false_alarm_rate,balanced_accuracy,auc,pauc\n";
  for (const auto& r : rows) {
    if ((r.detector == "mae") == baselines) continue;
    if (baselines) csv << r.detector << ",";
    csv << r.scenario << ",";
    if (!baselines) csv << Num(r.mask_ratio, 3) << ",";
    csv << Field(r.height_m) << "," << Field(r.snr_db) << "," << Num(r.metrics.counts.detection_rate()) << "," << Num(r.metrics.counts.false_alarm_rate())
        << "," << Num(r.metrics.counts.balanced_accuracy()) << "," << Num(r.metrics.auc) << "," << Num(r.metrics.pauc) << "\n";
  }
  WriteTextFileAtomic(file, csv.str());
}

// Whether a figure was drawn, had nothing to show, or could not be drawn (warned).
enum class Plotted { kWritten, kNothingToShow, kFailed };

// One panel per scenario: detection rate or AUC vs masking ratio, a line per height (or per
// SNR for SNR rows); baselines dashed (their mean over heights or SNRs).

Plotted WritePlot(const fs::path& png, const std::vector<ResultRow>& rows, const std::string& what, const std::string& ylabel,
                  bool auc) {
  auto value = [auc](const ResultRow& r) { return auc ? r.auc : r.detection_rate; };
  // scenario -> (0 height | 1 SNR, value) -> series
  std::map<std::string, std::map<std::pair<int, double>, PlotSeries>> lines;
  std::map<std::string, std::pair<double, double>> range;
  bool any_snr = false, any_height = false;
  for (const auto& r : rows)
    if (r.detector == "mae") {
      const bool snr = !std::isnan(r.snr_db);
      (snr ? any_snr : any_height) = true;
      auto& s = lines[r.scenario][{snr ? 1 : 0, snr ? r.snr_db : r.height_m}];
      s.name = snr ? "SNR = " + Field(r.snr_db) + " dB" : "h = " + Num(r.height_m, 0) + " m";
      s.x.push_back(r.mask_ratio);
      s.y.push_back(value(r));
      auto& rg = range.emplace(r.scenario, std::make_pair(r.mask_ratio, r.mask_ratio)).first->second;
      rg.first = std::min(rg.first, r.mask_ratio);
      rg.second = std::max(rg.second, r.mask_ratio);
    }
  const std::string over = any_snr && any_height ? "heights and SNRs" : any_snr ? "SNRs" : "heights";
  Figure fig;
  fig.title = what + " vs masking ratio (MAE at its calibrated D_th); dashed: baselines, mean over " + over;
  fig.height = 420 * std::max<size_t>(1, lines.size());
  for (auto& [scenario, by_level] : lines) {
    PlotPanel p{scenario, "masking ratio rho", ylabel, false, {}};
    p.y_min = auc ? 0.4 : -0.02;
    p.y_max = 1.02;
    for (auto& [level, s] : by_level) p.series.push_back(s);
    std::map<std::string, std::pair<double, int>> base;
    for (const auto& r : rows)
      if (r.detector != "mae" && r.scenario == scenario) {
        base[r.detector].first += value(r);
        base[r.detector].second += 1;
      }
    const auto rg = range[scenario];
    for (const auto& [name, acc] : base) {
      const double v = acc.first / acc.second;
      p.series.push_back({name, {rg.first, rg.second == rg.first ? rg.first + 0.01 : rg.second}, {v, v}, "lines dashtype 2"});
    }
    fig.panels.push_back(p);
  }
  return WritePlotOrWarn(png, fig) ? Plotted::kWritten : Plotted::kFailed;
}

// SNR mode: one panel per scenario, detection rate (or window AUC) vs victim-span SNR, a
// line per detector (each model by its masking ratio; baselines dashed); the detection
// figure marks the 50% and 90% levels.
Plotted WriteSnrPlot(const fs::path& png, const std::vector<ResultRow>& rows, bool auc) {
  std::map<std::string, std::map<std::pair<int, std::string>, PlotSeries>> lines;  // scenario -> (baseline?, name)
  std::map<std::string, std::pair<double, double>> range;
  for (const auto& r : rows) {
    if (std::isnan(r.snr_db)) continue;
    const bool mae = r.detector == "mae";
    const std::string name = mae ? "MAE rho = " + Field(r.mask_ratio) : r.detector;
    auto& s = lines[r.scenario][{mae ? 0 : 1, name}];
    s.name = name;
    if (!mae) s.style = "linespoints dashtype 2";
    s.x.push_back(r.snr_db);
    s.y.push_back(auc ? r.auc : r.detection_rate);
    auto& rg = range.emplace(r.scenario, std::make_pair(r.snr_db, r.snr_db)).first->second;
    rg.first = std::min(rg.first, r.snr_db);
    rg.second = std::max(rg.second, r.snr_db);
  }
  if (lines.empty()) return Plotted::kNothingToShow;
  Figure fig;
  fig.title = auc ? "Window-level ROC AUC vs victim-span SNR (victim scaled to span SNR; no propagation law)"
                  : "Detection rate vs victim-span SNR at the calibrated D_th (victim scaled to span SNR; no propagation law)";
  fig.height = 420 * std::max<size_t>(1, lines.size());
  for (auto& [scenario, by_detector] : lines) {
    PlotPanel p{scenario, "victim-span SNR (dB)", auc ? "AUC" : "detection rate", false, {}};
    p.y_min = auc ? 0.4 : -0.02;
    p.y_max = 1.02;
    for (auto& [key, s] : by_detector) {
      std::vector<size_t> order(s.x.size());
      for (size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(), [&s](size_t a, size_t b) { return s.x[a] < s.x[b]; });
      PlotSeries sorted{s.name, {}, {}, s.style};
      for (size_t i : order) {
        sorted.x.push_back(s.x[i]);
        sorted.y.push_back(s.y[i]);
      }
      p.series.push_back(sorted);
    }
    if (!auc) {
      const auto rg = range[scenario];
      const double x1 = rg.second == rg.first ? rg.first + 1 : rg.second;
      p.series.push_back({"50% detection", {rg.first, x1}, {0.5, 0.5}, "lines dashtype 3 lc rgb '#888888'"});
      p.series.push_back({"90% detection", {rg.first, x1}, {0.9, 0.9}, "lines dashtype 4 lc rgb '#444444'"});
    }
    fig.panels.push_back(p);
  }
  return WritePlotOrWarn(png, fig) ? Plotted::kWritten : Plotted::kFailed;
}

// Draws the evaluation figures into `out`; the names of those drawn go to `files`, of those
// that could not be drawn to `missing`.
void WriteEvaluationFigures(const fs::path& out, const std::vector<ResultRow>& rows, std::vector<std::string>* files,
                            std::vector<std::string>* missing) {
  const std::vector<std::pair<std::string, std::function<Plotted(const fs::path&)>>> figures = {
      {"accuracy_vs_rho.png", [&](const fs::path& p) { return WritePlot(p, rows, "Detection accuracy", "detection rate", false); }},
      {"auc_vs_rho.png", [&](const fs::path& p) { return WritePlot(p, rows, "Window-level ROC AUC", "AUC", true); }},
      {"detection_vs_snr.png", [&](const fs::path& p) { return WriteSnrPlot(p, rows, false); }},
      {"auc_vs_snr.png", [&](const fs::path& p) { return WriteSnrPlot(p, rows, true); }},
  };
  if (!PlottingAvailable()) {
    spdlog::warn("evaluate: no figures drawn in {} (gnuplot is not on the PATH)", out.string());
    for (const auto& f : figures) missing->push_back(f.first);
    return;
  }
  for (const auto& [name, draw] : figures) {
    const Plotted p = draw(out / name);
    if (p == Plotted::kWritten) files->push_back(name);
    if (p == Plotted::kFailed) missing->push_back(name);
  }
}


}  // namespace

EvaluateResult Evaluate(const EvaluateRequest& request) {
  if (request.checkpoint.empty() == request.sweep_dir.empty())
    throw ConfigError("evaluate: give exactly one of --checkpoint DIR and --sweep DIR");
  if (!request.calibration.empty() && request.checkpoint.empty())
    throw ConfigError("--calibration: only with --checkpoint (sweep runs use their own calib.json)");
  if (request.manifest.empty()) throw ConfigError("--manifest: expected the evaluation corpus manifest CSV");
  const HarnessConfig h = LoadHarnessConfig(request.config_file, request.overrides);
  EvaluateOptions eval = ReadEvaluateOptions(h.config);
  if (request.count) eval.count = *request.count;
  if (request.victim_free) eval.victim_free = *request.victim_free;
  const int victim_free_count = eval.victim_free > 0 ? eval.victim_free : eval.count;
  eval.Validate(h.config.data.frontend.n_frames);
  for (double hm : request.heights_m)
    if (!(hm > 0)) throw ConfigError("--heights: expected heights > 0 m, got " + std::to_string(hm));
  if (!request.heights_m.empty() && !request.snr_db.empty())
    throw ConfigError("--snr-db and --heights are mutually exclusive: --snr-db scales the victim to each span SNR "
                      "instead of attenuating it for a height; give one of them");
  std::vector<double> snrs = request.snr_db;
  std::sort(snrs.begin(), snrs.end());
  for (size_t i = 0; i < snrs.size(); ++i) {
    if (!std::isfinite(snrs[i])) throw ConfigError("--snr-db: expected finite SNRs in dB");
    if (i > 0 && snrs[i] == snrs[i - 1]) throw ConfigError("--snr-db: " + Field(snrs[i]) + " dB given twice");
  }
  const bool snr_mode = !snrs.empty();
  if (request.out.empty()) throw ConfigError("--out: expected an output folder");

  std::vector<fs::path> runs = request.checkpoint.empty() ? RunFolders(request.sweep_dir) : std::vector<fs::path>{request.checkpoint};
  std::map<std::string, std::vector<Model>> by_scenario;
  for (const auto& run : runs) {
    const TrainedModelInfo info = ReadTrainedModelInfo(run);
    if (!request.scenario.empty() && info.scenario.name != request.scenario) continue;
    if (!request.sweep_dir.empty() && !info.complete()) {
      spdlog::warn("evaluate: {} has trained {} of {} epochs; left out", run.string(), info.completed_epochs, info.planned_epochs);
      continue;
    }
    Model m = LoadModel(info, run, request.calibration, request);
    CheckModelMatchesConfig(m.info, h.config);
    by_scenario[m.info.scenario.name].push_back(std::move(m));
  }
  if (by_scenario.empty())
    throw InputError("evaluate: no completed model" + (request.scenario.empty() ? "" : " of scenario " + request.scenario) +
                     " to evaluate");
  EnsureDirectory(request.out);
  EnsureDirectory(request.out / "scores");  // every detector's window scores (WriteScoreFile)

  std::vector<Row> rows;
  std::vector<std::string> score_files;  // scores/<scenario>_<detector>.h5, one per detector and scenario
  std::ostringstream audio_csv;
  audio_csv << "scenario,seed,height_m,has_victim,victim_start_s,victim_end_s,snr_db,victim_files\n";
  json summary;
  summary["toolkit_version"] = SKYEAR_VERSION;
  summary["config_file"] = request.config_file.string();
  summary["overrides"] = request.overrides;
  summary["manifest"] = fs::absolute(request.manifest).lexically_normal().string();
  summary["count"] = eval.count;
  summary["victim_free"] = victim_free_count;
  summary["seed"] = eval.seed;
  summary["mode"] = snr_mode ? "snr" : "height";
  if (snr_mode) {
    summary["snr_db"] = snrs;
    summary["mode_note"] = kSnrModeNote;
  }
  std::string heights_used;  // for the description: each scenario's heights
  summary["scenarios"] = json::object();

  for (auto& [scenario_name, models] : by_scenario) {
    std::sort(models.begin(), models.end(), [](const Model& a, const Model& b) { return a.info.model.mask_ratio < b.info.model.mask_ratio; });
    const Model& first = models.front();
    const ScenarioConfig& scenario = first.info.scenario;
    const FrontendOptions& frontend = first.info.frontend;
    const CorpusOptions& copts = first.info.corpus;
    const int sr = frontend.stft.sample_rate;
    std::set<std::string> training, calib_victims, calib_background;
    for (const auto& m : models) {
      if (OptionsToString(m.info.scenario) != OptionsToString(scenario))
        throw InputError(m.info.run_dir.string() + ": scenario " + scenario_name + " settings differ from " +
                         first.info.run_dir.string() + "'s; evaluate them separately");
      const auto t = TrainingFiles(m.info);
      training.insert(t.begin(), t.end());
      calib_victims.insert(m.calib.victim_files.begin(), m.calib.victim_files.end());
      calib_background.insert(m.calib.background_files.begin(), m.calib.background_files.end());
    }

    // Evaluation audio: the held-out background and victims that calibration did not use.
    const Corpus corpus = LoadManifest(request.manifest).ForScenario(scenario_name);
    const UnseenPools bg = UnseenRecordings(corpus, training, calib_background, calib_victims, request.manifest);
    const auto& victims = bg.victims;
    if (victims.size() < 2)
      throw InputError(request.manifest + ": " + std::to_string(victims.size()) +
                       " victim recordings are left once calibration's are excluded; evaluation needs at least 2");
    spdlog::info("evaluate {}: {} UAV, {} ambience, {} victim recordings (training and calibration recordings excluded)", scenario_name,
                 bg.uav.size(), bg.ambience.size(), victims.size());
    const AudioPool uav(bg.uav, sr, copts, request.threads), amb(bg.ambience, sr, copts, request.threads);
    const AudioPool victim_pool(victims, sr, copts, request.threads);
    // Every audio follows the lead-in that calibration's adaptive candidates needed.
    const CalibrationRecord& cref = first.calib;
    const WindowLayout layout{sr, frontend.ClipSamples(), std::max<int64_t>(1, std::llround(cref.hop_seconds * sr))};
    for (const auto& m : models)
      if (m.calib.set.lead_in_windows != cref.set.lead_in_windows)
        throw InputError(m.calib.file.string() + ": calibrated after a lead-in of " + std::to_string(m.calib.set.lead_in_windows) +
                         " windows, " + cref.file.string() + " after " + std::to_string(cref.set.lead_in_windows) +
                         "; recalibrate with the same calibrate.adaptive_modes, calibrate.cfar and calibrate.confirm");
    const TestAudioGenerator generator(uav, amb, victim_pool, scenario, first.info.full_scale_db_spl, h.config.data.test_audio,
                                       LeadInSamples(cref.set.lead_in_windows, layout));
    std::map<std::string, std::string> canonical;
    for (const auto& v : victims) canonical[v.file] = CanonicalFile(v);

    // Detectors: each model at its calibrated score mode, then the baselines.
    std::vector<std::unique_ptr<WindowDetector>> detectors;
    std::vector<double> thresholds;
    std::vector<AdaptiveScoreOptions> adaptives;  // per detector: the adaptive score its threshold was set on
    std::vector<ScorePrecision> mae_precisions;   // per model: what its score passes run in
    for (const auto& m : models) {
      if (std::llround(m.calib.hop_seconds * sr) != layout.hop_samples)
        throw InputError(m.calib.file.string() + ": calibrated with hop " + Num(m.calib.hop_seconds, 3) + " s, " +
                         cref.file.string() + " with " + Num(cref.hop_seconds, 3) + " s; recalibrate with one hop");
      auto mae = std::make_unique<MaeDetector>(
          LoadTrainedMae(m.info, m.calib.scoring()), frontend,
          h.calibrate.batch_size, std::vector<MaeScoring>{{m.calib.score_space, m.calib.score_norm}});
      if (m.calib.score_norm != "raw")
        mae->SetStatistics(MaeScoring{m.calib.score_space, m.calib.score_norm}.statistics_key(), m.calib.statistics);
      // As the runtime on this CPU would score it.
      const PrecisionChoice precision = ChooseRuntimePrecision(m.calib.precision, DetectCpuFeatures());
      if (precision.fallback) spdlog::warn("evaluate: {}: score passes in {}", m.calib.file.string(), precision.reason);
      else spdlog::info("evaluate: {}: score passes in {}", m.calib.file.string(), precision.reason);
      mae->set_precision(precision.precision);
      mae_precisions.push_back(precision.precision);
      detectors.push_back(std::move(mae));
      thresholds.push_back(m.calib.threshold);
      adaptives.push_back(m.calib.adaptive);
    }
    std::vector<std::string> baseline_names = request.baselines ? eval.baselines : std::vector<std::string>{};
    std::vector<WindowDetector*> baseline_ptrs;
    json baseline_scoring = json::object();  // per baseline: candidate window AUCs on calibration audio, the chosen one
    // The scenario's training recordings, loaded once for the dense AE: it trains on mixes of
    // them, as the MAE did, and its normalised scores' statistics come from them.
    std::unique_ptr<StatisticsAudio> training_audio;
    std::unique_ptr<TrainingMixer> train_mixer;
    for (const auto& name : baseline_names) {
      if (name == "band-energy") {
        detectors.push_back(std::make_unique<BandEnergyDetector>(frontend, eval.band_energy));
      } else {
        if (!train_mixer) {
          training_audio = std::make_unique<StatisticsAudio>(first.info, h.config.data.test_audio, request.threads);
          MixerOptions mo = h.config.data.mixer;
          mo.seed = static_cast<int64_t>(DeriveSeed(static_cast<uint64_t>(mo.seed), {HashString("dense-ae")}));
          train_mixer = std::make_unique<TrainingMixer>(training_audio->uav_pool(), training_audio->ambience_pool(), scenario,
                                                        first.info.full_scale_db_spl, mo, frontend.ClipSamples());
        }
        detectors.push_back(std::make_unique<DenseAutoencoderDetector>(frontend, eval.dense_ae, *train_mixer, request.threads));
      }
      baseline_ptrs.push_back(detectors.back().get());
    }

    // Baseline thresholds: the first model's calibration set, rebuilt from its record, the same policy.
    if (!baseline_ptrs.empty()) {
      const std::string& calib_manifest = cref.manifest;
      const Corpus cc = LoadManifest(calib_manifest).ForScenario(scenario_name);
      const auto cuav = EntriesIn(cc.OfRole(Role::kUav), cref.background_files);
      const auto camb = EntriesIn(cc.OfRole(Role::kAmbience), cref.background_files);
      const auto cvict = EntriesIn(cc.OfRole(Role::kVictim), cref.victim_files);
      if (cuav.empty() || camb.empty() || cvict.size() < 2)
        throw InputError(calib_manifest + ": the recordings " + cref.file.string() + " lists are no longer in the corpus");
      const AudioPool cu(cuav, sr, copts, request.threads), ca(camb, sr, copts, request.threads);
      const AudioPool cv(cvict, sr, copts, request.threads);
      const TestAudioGenerator cgen(cu, ca, cv, scenario, first.info.full_scale_db_spl, h.config.data.test_audio,
                                    LeadInSamples(cref.set.lead_in_windows, layout));
      // The dense AE is offered the MAE's normalised scorings, against statistics of victim-free
      // audio of its (and the MAE's) training recordings at the calibrator's statistics seeds.
      for (WindowDetector* b : baseline_ptrs)
        if (auto* dae = dynamic_cast<DenseAutoencoderDetector*>(b)) {
          std::vector<std::vector<double>> vectors;
          for (int i = 0; i < h.calibrate.statistics_audios; ++i)
            for (auto& v : dae->ErrorVectors(training_audio->Make(static_cast<int64_t>(cref.set.seed), i).mix, layout))
              vectors.push_back(LogErrors(v));
          dae->SetStatistics(FitErrorStatistics(vectors), first.info.model.top_k_percent);
        }
      spdlog::info("evaluate {}: calibrating {} baseline(s) on {}'s calibration set", scenario_name, baseline_ptrs.size(),
                   cref.file.string());
      const auto csets = ScoreAudioSet(cgen, cref.set, baseline_ptrs, layout);
      size_t next_set = 0;
      for (WindowDetector* b : baseline_ptrs) {
        const size_t outputs = b->outputs().size();
        // The MAE's adaptive candidates with each of the baseline's scorings.
        size_t best = next_set;
        CandidateMeasure best_measure;
        bool have_best = false;
        AdaptiveScoreOptions best_adaptive;
        std::vector<ScoredAudio> best_set;
        json candidates = json::object(), operating_points = json::object();
        for (size_t k = next_set; k < next_set + outputs; ++k)
          for (const auto& adaptive : cref.adaptive_candidates) {
            std::vector<ScoredAudio> adapted = WithAdaptiveScores(csets[k], adaptive);
            const CandidateMeasure c = MeasureCandidate(adapted, layout, cref.window_overlap, cref.threshold_options);
            const std::string name = b->outputs()[k - next_set] + adaptive.Suffix();
            candidates[name] = c.auc;
            operating_points[name] = OperatingPointJson(c);
            if (!have_best || BetterCandidate(c, best_measure, cref.choose_by)) {
              have_best = true, best_measure = c, best = k, best_adaptive = adaptive, best_set = std::move(adapted);
            }
          }
        const std::string chosen = b->outputs()[best - next_set];
        baseline_scoring[b->name()] = {{"scoring_auc", candidates}, {"scoring_operating_point", operating_points},
                                       {"choose_by", cref.choose_by}, {"chosen", chosen + best_adaptive.Suffix()},
                                       {"adaptive", AdaptiveToJson(best_adaptive)}};
        if (auto* dae = dynamic_cast<DenseAutoencoderDetector*>(b)) {
          const size_t slash = chosen.find('/');
          dae->ChooseScoring(slash == std::string::npos ? "raw" : chosen.substr(slash + 1));
        }
        {  // the calibration scores its threshold was set on, as calibrate keeps the MAE's
          const std::string file = "scores/" + scenario_name + "_" + b->name() + "_calibration.h5";
          WriteScoreFile(request.out / file, best_set, layout, cref.window_overlap,
                         "calibration of baseline " + b->name() + " (" + chosen + best_adaptive.Suffix() + ", scenario " +
                             scenario_name + ") on the calibration set of " + cref.file.string() + "; policy " + cref.policy);
          baseline_scoring[b->name()]["calibration_scores_file"] = file;
          score_files.push_back(file);
        }
        thresholds.push_back(best_measure.threshold);
        adaptives.push_back(best_adaptive);
        next_set += outputs;
      }
    }

    AudioSetSpec spec{"evaluation", static_cast<uint64_t>(eval.seed),
                      snr_mode ? std::vector<double>{} : request.heights_m.empty() ? scenario.heights_m : request.heights_m,
                      eval.count, victim_free_count, snrs, cref.set.lead_in_windows};
    if (!snr_mode) heights_used += (heights_used.empty() ? "" : ", ") + scenario_name + " " + List(spec.heights_m, "m");
    const std::vector<AudioSetItem> items = AudioSetItems(spec);
    std::vector<WindowDetector*> all;
    for (auto& d : detectors) all.push_back(d.get());
    spdlog::info("evaluate {}: {} test audios x {} detectors", scenario_name, spec.total(), all.size());
    auto sets = ScoreAudioSet(generator, spec, all, layout);
    for (size_t d = 0; d < sets.size(); ++d) sets[d] = WithAdaptiveScores(sets[d], adaptives.at(d));

    json sj;
    sj["models"] = json::array();
    for (size_t d = 0; d < sets.size(); ++d) {
      const bool is_mae = d < models.size();
      const SetMetrics m = MeasureSet(sets[d], layout, thresholds[d], cref.window_overlap, cref.pauc_max_fpr);
      const std::string detector = is_mae ? "mae" : all[d]->name();
      const double rho = is_mae ? models[d].info.model.mask_ratio : 0.0;
      json mj = {{"detector", detector}, {"threshold", thresholds[d]}, {"auc", m.auc}, {"pauc", m.pauc},
                 {"detection_rate", m.counts.detection_rate()}, {"false_alarm_rate", m.counts.false_alarm_rate()},
                 {"false_alarms_per_hour", m.counts.false_alarms_per_hour()}, {"balanced_accuracy", m.counts.balanced_accuracy()},
                 {"false_alarm_events", m.counts.false_alarm_events},
                 {"victim_free_hours", m.counts.victim_free_seconds / 3600.0},
                 {"adaptive", AdaptiveToJson(adaptives[d])}};
      if (snr_mode) {
        const auto by_snr = MeasureBySnr(sets[d], items, snrs, layout, thresholds[d], cref.window_overlap, cref.pauc_max_fpr);
        std::vector<std::pair<double, double>> curve;
        json detection = json::array(), aucs = json::array();
        for (const auto& [snr, hm] : by_snr) {
          rows.push_back(Row{detector, scenario_name, rho, NAN, snr, thresholds[d], hm});
          curve.emplace_back(snr, hm.counts.detection_rate());
          detection.push_back({{"snr_db", snr}, {"detection_rate", hm.counts.detection_rate()}, {"detected", hm.counts.detected},
                               {"victim_audios", hm.counts.victim_audios}, {"mean_measured_snr_db", hm.mean_snr_db}});
          aucs.push_back({{"snr_db", snr}, {"auc", hm.auc}, {"pauc", hm.pauc}});
        }
        for (const auto& [key, level] : {std::make_pair("snr50", 0.5), std::make_pair("snr90", 0.9)}) {
          const SnrCrossing c = SnrAtDetectionRate(curve, level);
          mj[std::string(key) + "_db"] = CrossingJson(c);
          if (!c.snr_db) mj[std::string(key) + "_note"] = c.note;
        }
        mj["detection_by_snr"] = detection;
        mj["auc_by_snr"] = aucs;
      } else {
        for (const auto& [hgt, hm] : m.by_height) rows.push_back(Row{detector, scenario_name, rho, hgt, NAN, thresholds[d], hm});
      }
      {  // every window's score, so other thresholds can be tried on this audio without scoring it again
        std::string tag = detector;
        if (is_mae) {
          const fs::path run = models[d].info.run_dir.lexically_normal();
          tag = "mae_" + (run.filename().empty() ? run.parent_path().filename() : run.filename()).string();
        }
        const std::string file = "scores/" + scenario_name + "_" + tag + ".h5";
        WriteScoreFile(request.out / file, sets[d], layout, cref.window_overlap,
                       "evaluation of " + (is_mae ? models[d].info.weights_dir.string() : detector) + " (scenario " +
                           scenario_name + ", threshold " + Num(thresholds[d], 6) + "); corpus " + request.manifest +
                           "; config " + request.config_file.string() + "; seed " + std::to_string(eval.seed) +
                           (snr_mode ? "; victims scaled to span SNRs (no propagation law)" : "; victims at heights"));
        mj["scores_file"] = file;
        score_files.push_back(file);
      }
      if (is_mae) {
        mj["checkpoint"] = models[d].info.weights_dir.string();
        mj["mask_ratio"] = models[d].info.model.mask_ratio;
        mj["score_mask_ratio"] = models[d].calib.score_mask_ratio;
        mj["score_mask_shape"] = models[d].calib.score_mask_shape;
        mj["score_mode"] = models[d].calib.score_mode;
        mj["score_space"] = models[d].calib.score_space;
        mj["score_norm"] = models[d].calib.score_norm;
        mj["precision"] = ToString(mae_precisions[d]);  // of the score passes here (runtime/score_precision.h)
        mj["calibration"] = models[d].calib.file.string();
        mj["config_hash"] = models[d].info.state.config_hash;
      } else if (baseline_scoring.contains(detector)) {
        mj["scoring"] = baseline_scoring[detector];  // candidate window AUCs on the calibration set
      }
      sj["models"].push_back(mj);
    }
    for (const auto& a : sets.front()) {
      std::string files;
      for (const auto& f : a.victim_files) files += (files.empty() ? "" : ";") + canonical.at(f);
      audio_csv << scenario_name << "," << a.seed << "," << (snr_mode && a.has_victim ? "" : Field(a.height_m)) << ","
                << (a.has_victim ? 1 : 0) << ","
                << Num(a.victim_start_s, 4) << "," << Num(a.victim_end_s, 4) << "," << Num(a.snr_db, 2) << ",\"" << files << "\"\n";
    }
    sj["mode"] = snr_mode ? "snr" : "height";
    if (snr_mode)
      sj["snr_db"] = snrs;
    else
      sj["heights_m"] = spec.heights_m;
    sj["policy"] = cref.policy;
    sj["lead_in_windows"] = cref.set.lead_in_windows;  // background windows before every audio (adaptive scores)
    if (snr_mode)  // the victim is scaled to each SNR: the scenario's law plays no part
      sj["propagation"] = {{"law", "none"}, {"note", kSnrModeNote}, {"scenario_law", scenario.propagation.law},
                           {"scenario_alpha", scenario.propagation.alpha}};
    else
      sj["propagation"] = {{"law", scenario.propagation.law}, {"alpha", scenario.propagation.alpha}};
    sj["recordings"] = {{"uav", bg.uav.size()}, {"ambience", bg.ambience.size()}, {"victims", victims.size()},
                        {"training_files_excluded", training.size()}, {"calibration_victims_excluded", calib_victims.size()},
                        {"calibration_background_excluded", calib_background.size()}};
    json background_files = json::array();
    for (const auto& f : CanonicalFiles(bg.uav)) background_files.push_back(f);
    for (const auto& f : CanonicalFiles(bg.ambience)) background_files.push_back(f);
    sj["background_files"] = background_files;  // canonical paths, to check isolation from calibration
    summary["scenarios"][scenario_name] = sj;
  }

  WriteRows(request.out / "results.csv", rows, false);
  WriteRows(request.out / "baselines.csv", rows, true);
  WriteTextFileAtomic(request.out / "evaluation_audio.csv", audio_csv.str());
  WriteTextFileAtomic(request.out / "summary.json", summary.dump(2) + "\n");
  EvaluateResult result;
  result.out = request.out;
  result.files = {"results.csv", "baselines.csv", "evaluation_audio.csv", "summary.json"};
  result.files.insert(result.files.end(), score_files.begin(), score_files.end());
  {
    std::vector<ResultRow> plotted;
    for (const auto& r : rows)
      plotted.push_back({r.detector, r.scenario, r.mask_ratio, r.height_m, r.metrics.counts.detection_rate(), r.metrics.auc, r.snr_db});
    WriteEvaluationFigures(request.out, plotted, &result.files, &result.missing_figures);
  }

  std::ostringstream t;
  char line[256];
  std::snprintf(line, sizeof line, "%-12s %-7s %6s %6s %9s %9s %9s %7s %7s %9s\n", "detector", "scenario", "rho",
                snr_mode ? "snr_dB" : "h_m", "detect", "false_al", "bal_acc", "auc", "pauc", "D_th");
  t << line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%-12s %-7s %6s %6g %9.3f %9.3f %9.3f %7.4f %7.4f %9.4f\n", r.detector.c_str(),
                  r.scenario.c_str(), r.detector == "mae" ? Num(r.mask_ratio, 3).c_str() : "-", snr_mode ? r.snr_db : r.height_m,
                  r.metrics.counts.detection_rate(), r.metrics.counts.false_alarm_rate(), r.metrics.counts.balanced_accuracy(),
                  r.metrics.auc, r.metrics.pauc, r.threshold);
    t << line;
  }
  if (snr_mode) {  // the SNR at 50% and 90% detection, per detector
    auto crossing = [](const json& mj, const char* key) {
      const json& v = mj[std::string(key) + "_db"];
      return v.is_null() ? mj[std::string(key) + "_note"].get<std::string>() : Num(v.get<double>(), 2) + " dB";
    };
    std::snprintf(line, sizeof line, "\n%-12s %-7s %6s %10s  %-24s %-24s %s\n", "detector", "scenario", "rho", "FA/hour", "SNR50",
                  "SNR90", "scoring");
    t << line;
    for (const auto& [scenario_name, sj] : summary["scenarios"].items())
      for (const auto& mj : sj["models"]) {
        const bool mae = mj["detector"] == "mae";
        // The scoring calibration chose, with its adaptive score.
        const std::string scoring =
            (mae ? mj["score_space"].get<std::string>() + "/" + mj["score_norm"].get<std::string>()
                 : mj.contains("scoring") ? mj["scoring"]["chosen"].get<std::string>() : mj["detector"].get<std::string>()) +
            (mae ? AdaptiveFromJson(mj["adaptive"], "summary").Suffix() : std::string());
        std::snprintf(line, sizeof line, "%-12s %-7s %6s %10.2f  %-24s %-24s %s\n", mj["detector"].get<std::string>().c_str(),
                      scenario_name.c_str(), mae ? Num(mj["mask_ratio"].get<double>(), 3).c_str() : "-",
                      mj["false_alarms_per_hour"].get<double>(), crossing(mj, "snr50").c_str(), crossing(mj, "snr90").c_str(),
                      scoring.c_str());
        t << line;
      }
  }
  result.table = t.str();
  std::ostringstream d;
  size_t models = 0;
  for (const auto& [name, ms] : by_scenario) models += ms.size();
  const char* per = snr_mode ? "SNR" : "height";
  d << models << " model(s); mode: "
    << (snr_mode ? "victim-span SNR " + List(snrs, "dB") + " (" + kSnrModeNote + ")" : "heights (" + heights_used + ")")
    << "; evaluation corpus " << request.manifest << "; " << eval.count << " victim audios per " << per << " and " << victim_free_count
    << " victim-free; seed " << eval.seed << "; config " << request.config_file.string()
    << "; thresholds from each model's calib.json (policy " << by_scenario.begin()->second.front().calib.policy
    << ", tail " << by_scenario.begin()->second.front().calib.threshold_options.tail
    << "; the baselines calibrated on its calibration set by its rule; each detector's scoring and adaptive score in "
       "summary.json)"
    << (snr_mode ? "" : "; propagation law per scenario in summary.json");
  result.describe = d.str();
  return result;
}

std::vector<ResultRow> ReadResultRows(const fs::path& dir) {
  std::vector<ResultRow> rows;
  for (const char* name : {"results.csv", "baselines.csv"}) {
    const fs::path file = dir / name;
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) throw InputError(file.string() + ": cannot open the file (not a file)");
    const CsvTable table = ReadCsvFile(file);
    if (table.records.empty()) throw InputError(file.string() + ": empty, expected a header line");
    const auto& header = table.records.front().fields;
    const bool baselines = std::string(name) == "baselines.csv";
    const std::vector<std::string> tail = {"detection_rate", "false_alarm_rate", "balanced_accuracy", "auc", "pauc"};
    std::vector<std::string> expected = baselines ? std::vector<std::string>{"detector", "scenario", "height_m"}
                                                  : std::vector<std::string>{"scenario", "mask_ratio", "height_m"};
    std::vector<std::string> before_snr = expected;  // folders written before the snr_db column
    before_snr.insert(before_snr.end(), tail.begin(), tail.end());
    expected.push_back("snr_db");
    expected.insert(expected.end(), tail.begin(), tail.end());
    const bool has_snr = header == expected;
    if (!has_snr && header != before_snr) {
      std::string got;
      for (size_t k = 0; k < header.size(); ++k) got += (k ? "," : "") + header[k];
      throw InputError(table.Where(table.records.front()) + ": unexpected header '" + got + "'");
    }
    const size_t columns = has_snr ? expected.size() : before_snr.size();
    const size_t k = has_snr ? 4 : 3;  // detection_rate
    const std::vector<std::string>& names = has_snr ? expected : before_snr;
    for (size_t n = 1; n < table.records.size(); ++n) {
      const CsvRecord& rec = table.records[n];
      const auto& c = rec.fields;
      if (c.size() != columns)
        throw InputError(table.Where(rec) + ": " + std::to_string(c.size()) + " columns, expected " + std::to_string(columns));
      // An empty cell is NaN (the unused one of height_m and snr_db); anything else must be a number.
      auto number = [&](size_t col, bool may_be_empty) {
        if (may_be_empty && c[col].empty()) return static_cast<double>(NAN);
        const auto v = ParseCsvNumber(c[col]);
        if (!v) throw InputError(table.Where(rec) + ", column " + names[col] + ": expected a number, got '" + c[col] + "'");
        return *v;
      };
      ResultRow r;
      r.detector = baselines ? c[0] : "mae";
      r.scenario = baselines ? c[1] : c[0];
      r.mask_ratio = baselines ? 0.0 : number(1, false);
      r.height_m = number(2, true);
      if (has_snr) r.snr_db = number(3, true);
      if (std::isnan(r.height_m) == std::isnan(r.snr_db))
        throw InputError(table.Where(rec) + ": expected either height_m or snr_db, not " +
                         (std::isnan(r.height_m) ? "neither" : "both"));
      r.detection_rate = number(k, false);
      r.auc = number(k + 3, false);
      rows.push_back(r);
    }
  }
  return rows;
}

std::vector<std::string> WriteEvaluationPlots(const std::vector<fs::path>& result_dirs, const fs::path& out) {
  std::vector<ResultRow> rows;
  for (const auto& d : result_dirs) {
    const auto r = ReadResultRows(d);
    rows.insert(rows.end(), r.begin(), r.end());
  }
  EnsureDirectory(out);
  std::vector<std::string> files, missing;
  WriteEvaluationFigures(out, rows, &files, &missing);
  if (!missing.empty())
    throw OutputError(out.string() + ": could not draw " + std::to_string(missing.size()) + " figure(s), first " + missing.front() +
                      " (see the warnings)");
  return files;
}

}  // namespace skyear
