// Threshold calibration (see calibrator.h).
#include "calibrate/calibrator.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "calibrate/error_statistics.h"
#include "calibrate/mae_detector.h"
#include "calibrate/score_file.h"
#include "calibrate/scoring_cost.h"
#include "calibrate/metrics.h"
#include "calibrate/set_metrics.h"
#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/options.h"
#include "core/plot.h"
#include "core/rng.h"
#include "datasets/audio_pool.h"
#include "skyear/version.h"
#include "train/checkpoint.h"

namespace skyear {
namespace fs = std::filesystem;
using json = nlohmann::json;

void CalibrateOptions::Validate() const {
  threshold.Validate();
  if (victims_per_height < 1)
    throw ConfigError("calibrate.victims_per_height: expected >= 1, got " + std::to_string(victims_per_height));
  if (victim_free < 1) throw ConfigError("calibrate.victim_free: expected >= 1, got " + std::to_string(victim_free));
  RequirePositive(hop_seconds, "calibrate.hop_seconds");
  if (!(victim_fraction > 0 && victim_fraction < 1))
    throw ConfigError("calibrate.victim_fraction: expected 0 < f < 1, got " + std::to_string(victim_fraction));
  if (!(background_fraction > 0 && background_fraction < 1))
    throw ConfigError("calibrate.background_fraction: expected 0 < f < 1, got " + std::to_string(background_fraction));
  if (!(window_overlap > 0 && window_overlap <= 1))
    throw ConfigError("calibrate.window_overlap: expected 0 < x <= 1, got " + std::to_string(window_overlap));
  if (!(pauc_max_fpr > 0 && pauc_max_fpr <= 1))
    throw ConfigError("calibrate.pauc_max_fpr: expected 0 < x <= 1, got " + std::to_string(pauc_max_fpr));
  RequireOneOf(choose_by, {"operating-point", "auc"}, "calibrate.choose_by");
  if (score_modes.empty()) throw ConfigError("calibrate.score_modes: expected at least one of complementary, fixed");
  for (const auto& m : score_modes) RequireOneOf(m, {"complementary", "fixed"}, "calibrate.score_modes");
  if (score_spaces.empty()) throw ConfigError("calibrate.score_spaces: expected at least one of normalized, input");
  for (const auto& m : score_spaces) RequireOneOf(m, {"normalized", "input"}, "calibrate.score_spaces");
  if (score_norms.empty()) throw ConfigError("calibrate.score_norms: expected at least one of raw, zscore, mahalanobis");
  for (const auto& m : score_norms)
    RequireOneOf(m, {"raw", "zscore", "mahalanobis", "band-zscore", "band-mahalanobis", "mel-zscore", "mel-mahalanobis"},
                 "calibrate.score_norms");
  if (score_mask_shapes.empty()) throw ConfigError("calibrate.score_mask_shapes: expected at least one of random, time, frequency");
  for (const auto& m : score_mask_shapes) RequireOneOf(m, {"random", "time", "frequency"}, "calibrate.score_mask_shapes");
  for (double r : score_mask_ratios)
    if (!(r >= 0 && r < 1)) throw ConfigError("calibrate.score_mask_ratios: expected values in [0, 1), got " + std::to_string(r));
  for (double v : snr_db)
    if (!std::isfinite(v)) throw ConfigError("calibrate.snr_db: expected finite SNRs in dB");
  if (statistics_audios < 1)
    throw ConfigError("calibrate.statistics_audios: expected >= 1, got " + std::to_string(statistics_audios));
  if (adaptive_modes.empty()) throw ConfigError("calibrate.adaptive_modes: expected at least one of none, median, cfar");
  for (const auto& m : adaptive_modes) RequireOneOf(m, {"none", "median", "cfar"}, "calibrate.adaptive_modes");
  cfar.Validate("calibrate.cfar");
  if (confirm.empty()) throw ConfigError("calibrate.confirm: expected at least one k/n (1/1: each window on its own)");
  for (const auto& a : AdaptiveCandidates()) a.Validate("calibrate");
  if (batch_size < 1) throw ConfigError("calibrate.batch_size: expected >= 1");
  if (!(cost_tolerance >= 0 && cost_tolerance < 1)) throw ConfigError("calibrate.cost_tolerance: expected a value in [0, 1)");
  if (precision != "auto" && precision != "fp32" && precision != "bf16")
    throw ConfigError("calibrate.precision: '" + precision + "', expected auto, fp32 or bf16");
}

std::vector<AdaptiveScoreOptions> CalibrateOptions::AdaptiveCandidates() const {
  std::vector<AdaptiveScoreOptions> out;
  for (const auto& mode : adaptive_modes)
    for (const auto& c : confirm) {
      AdaptiveScoreOptions a;
      a.mode = mode;
      a.cfar = cfar;
      ParseConfirm(c, "calibrate.confirm", &a.confirm_k, &a.confirm_n);
      out.push_back(a);
    }
  return out;
}

int CalibrateOptions::LeadInWindows() const {
  int windows = 0;
  for (const auto& a : AdaptiveCandidates()) windows = std::max(windows, a.warmup_windows());
  return windows;
}

HarnessConfig LoadHarnessConfig(const fs::path& file, const std::vector<std::string>& overrides) {
  HarnessConfig h;
  h.config = LoadConfig(file, overrides);
  ReadOptions(h.config.root["calibrate"], file.string(), h.calibrate, "calibrate");
  h.calibrate.Validate();
  return h;
}

void CheckModelMatchesConfig(const TrainedModelInfo& model, const LoadedConfig& config) {
  const std::string mine = OptionsToString(model.frontend), theirs = OptionsToString(config.data.frontend);
  if (mine != theirs)
    throw ConfigError(config.file.string() + ": frontend differs from the one " + model.weights_dir.string() +
                      " was trained with:\n" + mine + "expected by the model, config has:\n" + theirs);
  if (model.patch.size != config.data.patch.size)
    throw ConfigError(config.file.string() + ": patch.size " + std::to_string(config.data.patch.size) + ", the model uses " +
                      std::to_string(model.patch.size));
}

std::set<std::string> TrainingFiles(const TrainedModelInfo& model) {
  std::error_code ec;
  if (!fs::is_regular_file(model.manifest, ec))
    throw InputError(model.run_dir.string() + "/config.yaml: training manifest '" + model.manifest +
                     "' not found; it is needed to keep the model's training files out of calibration and evaluation");
  const Corpus corpus = LoadManifest(model.manifest).ForScenario(model.scenario.name);
  std::set<std::string> files = CanonicalFiles(SplitByRecording(corpus.entries, model.corpus.split).train);
  // A fine-tuned model has also heard its parent's training recordings (and theirs).
  if (!model.state.parent_run.empty()) {
    if (!fs::exists(model.state.parent_run, ec))
      throw InputError(model.weights_dir.string() + ": parent run '" + model.state.parent_run +
                       "' (--init-from) not found; it is needed to keep the recordings it trained on out of calibration "
                       "and evaluation");
    const auto parent = TrainingFiles(ReadTrainedModelInfo(model.state.parent_run));
    files.insert(parent.begin(), parent.end());
  }
  return files;
}

namespace {

std::string Fixed(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string HeightKey(double h) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", h);
  return buf;
}

// Victim-free statistics of the log error maps of `detector` in both score spaces
// (StatisticsAudio says where the audio comes from).
std::map<std::string, ErrorStatistics> FitStatistics(const StatisticsAudio& audio, MaeDetector& detector,
                                                      const WindowLayout& layout, const CalibrateOptions& o) {
  std::vector<std::vector<double>> maps[2], bands[2], mels[2];
  const int Fp = detector.mae().grid().freq_patches, Tp = detector.mae().grid().time_patches;
  // The mel profiles come from the same score passes; they are kept only when a candidate uses them.
  const bool mel = std::any_of(o.score_norms.begin(), o.score_norms.end(), [](const std::string& n) { return n.rfind("mel-", 0) == 0; });
  Progress progress("calibrate: victim-free statistics", o.statistics_audios);
  for (int i = 0; i < o.statistics_audios; ++i) {
    const TestAudio t = audio.Make(o.seed, i);
    const MaeDetector::WindowVectors v = detector.MapsAndProfiles(t.mix, layout, mel);
    for (int s = 0; s < 2; ++s)
      for (const auto& m : v.maps[s]) {
        bands[s].push_back(LogErrors(BandMeans(m, Fp, Tp)));
        maps[s].push_back(LogErrors(m));
      }
    if (mel)
      for (int s = 0; s < 2; ++s)
        for (const auto& m : v.mels[s]) mels[s].push_back(LogErrors(m));
    progress.Update(i + 1);
  }
  progress.Finish();
  std::map<std::string, ErrorStatistics> out;
  out["normalized"] = FitErrorStatistics(maps[0]);
  out["input"] = FitErrorStatistics(maps[1]);
  out["normalized/band"] = FitErrorStatistics(bands[0]);
  out["input/band"] = FitErrorStatistics(bands[1]);
  if (mel) {
    out["normalized/mel"] = FitErrorStatistics(mels[0]);
    out["input/mel"] = FitErrorStatistics(mels[1]);
  }
  spdlog::info("calibrate: statistics of {} victim-free windows; Ledoit-Wolf shrinkage {:.3f} (normalized), {:.3f} (input)",
               maps[0].size(), out["normalized"].shrinkage, out["input"].shrinkage);
  return out;
}

// Returns false (after a warning) when the plot could not be drawn.
bool WriteCalibrationPlot(const fs::path& png, const std::vector<ScoredAudio>& audios, const WindowLayout& layout,
                          double threshold, double overlap, const std::string& title) {
  if (!PlottingAvailable()) {
    spdlog::warn("calibrate: {} not drawn (gnuplot is not on the PATH)", png.string());
    return false;
  }
  std::vector<double> scores;
  std::vector<int> labels;
  WindowLabels(audios, layout, overlap, &scores, &labels);
  const RocCurve roc = ComputeRoc(scores, labels);
  PlotPanel roc_panel{"window-level ROC", "false-positive rate", "true-positive rate", false, {}};
  roc_panel.series.push_back({"ROC", roc.fpr, roc.tpr, "lines"});
  roc_panel.series.push_back({"chance", {0, 1}, {0, 1}, "lines dashtype 2"});
  PlotPanel score_panel{"audio scores (sorted)", "rank", "D_re", true, {}};
  PlotSeries pos{"with victim", {}, {}, "points"}, neg{"victim-free", {}, {}, "points"};
  std::vector<double> p, n;
  for (const auto& a : audios) (a.has_victim ? p : n).push_back(AudioScore(a, layout));
  std::sort(p.begin(), p.end());
  std::sort(n.begin(), n.end());
  for (size_t i = 0; i < p.size(); ++i) pos.x.push_back(static_cast<double>(i) / std::max<size_t>(1, p.size() - 1)), pos.y.push_back(p[i]);
  for (size_t i = 0; i < n.size(); ++i) neg.x.push_back(static_cast<double>(i) / std::max<size_t>(1, n.size() - 1)), neg.y.push_back(n[i]);
  score_panel.series = {pos, neg, {"D_th", {0, 1}, {threshold, threshold}, "lines dashtype 2"}};
  score_panel.xlabel = "rank (fraction)";
  return WritePlotOrWarn(png, Figure{title, 900, 900, 1, {roc_panel, score_panel}});
}

}  // namespace

StatisticsAudio::StatisticsAudio(const TrainedModelInfo& model, const TestAudioOptions& protocol, int threads)
    : split_(SplitByRecording(LoadManifest(model.manifest).ForScenario(model.scenario.name).entries, model.corpus.split)),
      uav_(EntriesOfRole(split_.train, Role::kUav), model.frontend.stft.sample_rate, model.corpus, threads),
      amb_(EntriesOfRole(split_.train, Role::kAmbience), model.frontend.stft.sample_rate, model.corpus, threads),
      none_({}, model.frontend.stft.sample_rate, model.corpus, threads),
      generator_(uav_, amb_, none_, model.scenario, model.full_scale_db_spl, protocol) {}

TestAudio StatisticsAudio::Make(int64_t seed, int index) const {
  return generator_.Make(DeriveSeed(static_cast<uint64_t>(seed), {HashString("statistics"), static_cast<uint64_t>(index)}),
                         0.0, false);
}

constexpr const char* kCalibrationFormat = "skyear-calibration-2";

CalibrationResult Calibrate(const CalibrateRequest& request) {
  const TrainedModelInfo model = ReadTrainedModelInfo(request.checkpoint);
  if (!request.scenario.empty() && request.scenario != model.scenario.name)
    throw ConfigError("--scenario " + request.scenario + ": " + model.weights_dir.string() + " is a model of scenario " +
                      model.scenario.name);
  HarnessConfig h = LoadHarnessConfig(request.config_file, request.overrides);
  if (request.policy) h.calibrate.threshold.policy = *request.policy;
  if (request.target_far_per_hour) h.calibrate.threshold.target_far_per_hour = *request.target_far_per_hour;
  if (request.tail) h.calibrate.threshold.tail = *request.tail;
  h.calibrate.Validate();
  const CalibrateOptions& o = h.calibrate;
  CheckModelMatchesConfig(model, h.config);
  if (request.manifest.empty()) throw ConfigError("--manifest: expected the corpus manifest CSV");

  // Data: the calibration shares of the held-out background and of the victim recordings.
  const Corpus corpus = LoadManifest(request.manifest).ForScenario(model.scenario.name);
  const std::set<std::string> training = TrainingFiles(model);
  const BackgroundShares shares = SplitHeldOutBackground(corpus, training, o.background_fraction, o.seed,
                                                         model.corpus.split.group_regex, request.manifest);
  const auto& uav = shares.calibration.uav;
  const auto& amb = shares.calibration.ambience;
  const auto all_victims = corpus.OfRole(Role::kVictim);
  const auto victims = CalibrationVictims(all_victims, o.victim_fraction, o.seed, model.corpus.split.group_regex);
  if (victims.size() < 2)
    throw InputError(request.manifest + ": the calibration share of the victim recordings holds " +
                     std::to_string(victims.size()) + " of " + std::to_string(all_victims.size()) +
                     " recordings; test audio needs clips from at least 2 (add victim recordings or raise calibrate.victim_fraction)");
  const int sr = model.frontend.stft.sample_rate;
  spdlog::info("calibrate: {} UAV, {} ambience recordings (the calibration share of the held-out background; {} UAV and {} "
               "ambience left for evaluation), {} victim recordings",
               uav.size(), amb.size(), shares.evaluation.uav.size(), shares.evaluation.ambience.size(), victims.size());
  const AudioPool uav_pool(uav, sr, model.corpus, request.threads), amb_pool(amb, sr, model.corpus, request.threads);
  const AudioPool victim_pool(victims, sr, model.corpus, request.threads);
  const bool snr_mode = !o.snr_db.empty();
  AudioSetSpec spec{"calibration", static_cast<uint64_t>(o.seed), snr_mode ? std::vector<double>{} : model.scenario.heights_m,
                    o.victims_per_height, o.victim_free, o.snr_db, o.LeadInWindows()};
  spec.Validate();
  const WindowLayout layout{sr, model.frontend.ClipSamples(), std::max<int64_t>(1, std::llround(o.hop_seconds * sr))};
  const TestAudioGenerator generator(uav_pool, amb_pool, victim_pool, model.scenario, model.full_scale_db_spl,
                                     h.config.data.test_audio, LeadInSamples(spec.lead_in_windows, layout));
  // One detector per score masking ratio x mode, each giving every score space x norm from
  // the same passes; the normalised norms need victim-free statistics of its error maps.
  std::vector<std::unique_ptr<MaeDetector>> detectors;
  std::vector<WindowDetector*> pointers;
  struct Candidate {
    std::string shape;
    double ratio;
    std::string mode;
    MaeScoring scoring;
    size_t detector;
  };
  std::vector<Candidate> candidates;  // one per detector output, in order
  const bool ratio_candidates = !o.score_mask_ratios.empty();
  const std::vector<double> ratios = ratio_candidates ? o.score_mask_ratios : std::vector<double>{model.model.mask_ratio};
  const bool shape_candidates = o.score_mask_shapes != std::vector<std::string>{"random"};
  auto candidate_name = [&](const Candidate& c) {
    return (shape_candidates ? c.shape + "/" : std::string()) + (ratio_candidates ? "rho" + Fixed(c.ratio, 2) + "/" : std::string()) +
           c.mode + "/" + c.scoring.name();
  };
  const PrecisionChoice precision = ChoosePrecision(o.precision, DetectCpuFeatures());
  spdlog::info("calibrate: score passes in {}", precision.reason);
  std::map<size_t, std::map<std::string, ErrorStatistics>> statistics;  // detector -> space -> statistics
  std::unique_ptr<StatisticsAudio> stats_audio;  // the training recordings, loaded when a norm needs them
  for (const auto& shape : o.score_mask_shapes)
    for (double ratio : ratios)
      for (const auto& mode : o.score_modes) {
        // raw: the norms are the scorings below, whatever the model config names
        auto mae = LoadTrainedMae(model, ScoreChoice{mode, "", "raw", ratio, shape});
        const MaeSizes& z = mae->sizes();
        const bool all_visible = z.len_keep == z.num_patches;
        // rho 0: every mode is the same single pass of all patches
        if (all_visible && mode != o.score_modes.front()) continue;
        const bool every_patch = all_visible || mode == "complementary";
        std::vector<MaeScoring> scorings;
        for (const auto& space : o.score_spaces)
          for (const auto& norm : o.score_norms)
            if (norm == "raw" || every_patch) scorings.push_back({space, norm});
        const size_t index = detectors.size();
        detectors.push_back(std::make_unique<MaeDetector>(std::move(mae), model.frontend, o.batch_size, scorings));
        MaeDetector& d = *detectors.back();
        d.set_precision(precision.precision);
        if (std::any_of(scorings.begin(), scorings.end(), [](const MaeScoring& s) { return s.norm != "raw"; })) {
          if (!stats_audio) stats_audio = std::make_unique<StatisticsAudio>(model, h.config.data.test_audio, request.threads);
          statistics[index] = FitStatistics(*stats_audio, d, layout, o);
          for (const auto& [space, st] : statistics[index]) d.SetStatistics(space, st);
        }
        pointers.push_back(&d);
        for (const auto& s : scorings) candidates.push_back({shape, ratio, mode, s, index});
      }
  spdlog::info("calibrate: {} test audios ({}) x {} scoring(s) ({} score mask shape(s) x {} ratio(s) x {} mode(s)), hop {} s",
               spec.total(), snr_mode ? "victims at span SNRs" : "victims at the scenario heights", candidates.size(),
               o.score_mask_shapes.size(), ratios.size(), o.score_modes.size(), o.hop_seconds);
  const auto sets = ScoreAudioSet(generator, spec, pointers, layout);

  // Every candidate with every adaptive mode, compared by o.choose_by (and its cost).
  json candidate_auc = json::object(), candidate_operating_point = json::object(), candidate_cost = json::object();
  const std::vector<AdaptiveScoreOptions> adaptive_candidates = o.AdaptiveCandidates();
  std::vector<std::pair<std::string, CandidateMeasure>> measured;  // for the console's ranking
  std::vector<CandidateMeasure> measures;
  std::vector<double> costs;
  std::vector<std::pair<size_t, size_t>> which;  // (scoring, adaptive candidate) of each measure
  for (size_t d = 0; d < sets.size(); ++d) {
    Mae& mae = detectors[candidates[d].detector]->mae();
    const double cost = ScoreGflopPerWindow(mae.options(), mae.sizes());
    for (size_t a = 0; a < adaptive_candidates.size(); ++a) {
      const CandidateMeasure c = MeasureCandidate(WithAdaptiveScores(sets[d], adaptive_candidates[a]), layout, o.window_overlap, o.threshold);
      const std::string name = candidate_name(candidates[d]) + adaptive_candidates[a].Suffix();
      candidate_auc[name] = c.auc;
      candidate_operating_point[name] = OperatingPointJson(c);
      candidate_cost[name] = cost;
      measured.emplace_back(name, c);
      measures.push_back(c);
      costs.push_back(cost);
      which.emplace_back(d, a);
    }
  }
  const size_t chosen = ChooseCandidate(measures, costs, o.choose_by, o.cost_tolerance);
  const size_t best = which[chosen].first;
  const AdaptiveScoreOptions adaptive = adaptive_candidates[which[chosen].second];
  const double chosen_cost = costs[chosen];
  const std::vector<ScoredAudio> set = WithAdaptiveScores(sets[best], adaptive);
  const std::string mode = candidates[best].mode, space = candidates[best].scoring.space, norm = candidates[best].scoring.norm;
  const double score_ratio = candidates[best].ratio;
  const std::string score_shape = candidates[best].shape;
  const ThresholdChoice choice = ChooseThreshold(set, layout, o.threshold);
  const SetMetrics m = MeasureSet(set, layout, choice.threshold, o.window_overlap, o.pauc_max_fpr);
  // Per height, or per SNR in SNR mode (every victim-free audio with each).
  const std::map<double, HeightMetrics> by_group =
      snr_mode ? MeasureBySnr(set, AudioSetItems(spec), spec.snr_db, layout, choice.threshold, o.window_overlap, o.pauc_max_fpr)
               : m.by_height;
  const fs::path out = request.out.empty() ? model.run_dir / "calib.json" : request.out;
  const fs::path scores_file = out.parent_path() / (out.stem().string() + "_scores.h5");
  const fs::path png = out.parent_path() / (out.stem().string() + ".png");
  if (!out.parent_path().empty()) EnsureDirectory(out.parent_path());

  json j;
  j["format"] = kCalibrationFormat;
  j["toolkit_version"] = SKYEAR_VERSION;
  j["checkpoint"] = fs::absolute(model.weights_dir).lexically_normal().string();
  j["config_hash"] = model.state.config_hash;
  j["scenario"] = model.scenario.name;
  j["model_preset"] = model.model_preset;
  j["mask_ratio"] = model.model.mask_ratio;
  j["score_mask_ratio"] = score_ratio;
  j["score_mask_shape"] = score_shape;
  j["top_k_percent"] = model.model.top_k_percent;
  j["score_mode"] = mode;
  j["score_space"] = space;
  j["score_norm"] = norm;
  j["precision"] = ToString(precision.precision);
  j["precision_reason"] = precision.reason;
  j["choose_by"] = o.choose_by;
  j["cost_tolerance"] = o.cost_tolerance;
  j["score_gflop_per_window"] = chosen_cost;
  j["scoring_cost_gflop"] = candidate_cost;  // GFLOP per window of every candidate's score passes
  j["scoring_auc"] = candidate_auc;  // window AUC of every ([rho/]mode/space/norm[+adaptive]) candidate
  j["scoring_operating_point"] = candidate_operating_point;  // and its threshold, detection, balanced accuracy
  j["adaptive"] = AdaptiveToJson(adaptive);
  j["adaptive_candidates"] = json::array();
  for (const auto& a : adaptive_candidates) j["adaptive_candidates"].push_back(AdaptiveToJson(a));
  if (norm != "raw") {
    const ErrorStatistics& st = statistics.at(candidates[best].detector).at(candidates[best].scoring.statistics_key());
    j["score_statistics"] = st.ToJson();
    j["score_statistics"]["audios"] = o.statistics_audios;
    j["score_statistics"]["seeds"] = StatisticsAudio::kSeedRule;
  }
  j["threshold"] = choice.threshold;
  j["policy"] = choice.policy;
  j["policy_detail"] = choice.detail;
  j["policy_options"] = {{"target_far_per_hour", o.threshold.target_far_per_hour}, {"gamma_quantile", o.threshold.gamma_quantile},
                         {"tail", o.threshold.tail}, {"tail_fraction", o.threshold.tail_fraction}};
  j["auc"] = m.auc;
  j["pauc"] = m.pauc;
  j["pauc_max_fpr"] = o.pauc_max_fpr;
  j["audio_auc"] = m.audio_auc;
  j["tpr"] = m.counts.detection_rate();
  j["fpr"] = m.counts.false_alarm_rate();
  j["balanced_accuracy"] = m.counts.balanced_accuracy();
  j["false_alarms_per_hour"] = m.counts.false_alarms_per_hour();
  const std::string by = snr_mode ? "snr_db" : "height";
  j["detection_rate_by_" + by] = json::object();
  j["mean_snr_db_by_" + by] = json::object();
  j["window_auc_by_" + by] = json::object();
  for (const auto& [key, hm] : by_group) {
    j["detection_rate_by_" + by][HeightKey(key)] = hm.counts.detection_rate();
    j["mean_snr_db_by_" + by][HeightKey(key)] = hm.mean_snr_db;
    j["window_auc_by_" + by][HeightKey(key)] = hm.auc;
  }
  j["counts"] = {{"victim_audios", m.counts.victim_audios},
                 {"detected", m.counts.detected},
                 {"victim_free_audios", m.counts.victim_free_audios},
                 {"false_alarm_audios", m.counts.false_alarm_audios},
                 {"false_alarm_events", m.counts.false_alarm_events},
                 {"victim_free_seconds", m.counts.victim_free_seconds},
                 {"positive_windows", m.positive_windows},
                 {"negative_windows", m.negative_windows}};
  j["set"] = {{"purpose", spec.purpose},        {"seed", o.seed},
              {"heights_m", spec.heights_m},     {"snr_db", spec.snr_db},
              {"lead_in_windows", spec.lead_in_windows},
              {"victims_per_height", spec.victims_per_height},
              {"victim_free", spec.victim_free}, {"hop_seconds", o.hop_seconds},
              {"window_overlap", o.window_overlap}, {"victim_fraction", o.victim_fraction},
              {"background_fraction", o.background_fraction},
              {"clip_seconds", layout.ClipSeconds()}};
  json seeds = json::array();
  for (uint64_t s : AudioSetSeeds(spec)) seeds.push_back(s);
  j["seeds"] = seeds;
  j["corpus"] = {{"manifest", fs::absolute(request.manifest).lexically_normal().string()},
                 {"training_manifest", model.manifest},
                 {"uav_recordings", uav.size()},
                 {"ambience_recordings", amb.size()},
                 {"evaluation_uav_recordings", shares.evaluation.uav.size()},
                 {"evaluation_ambience_recordings", shares.evaluation.ambience.size()},
                 {"victim_recordings", victims.size()},
                 {"training_files_excluded", training.size()}};
  json vfiles = json::array();
  for (const auto& f : CanonicalFiles(victims)) vfiles.push_back(f);
  j["calibration_victim_files"] = vfiles;
  json bfiles = json::array();
  for (const auto& f : CanonicalFiles(uav)) bfiles.push_back(f);
  for (const auto& f : CanonicalFiles(amb)) bfiles.push_back(f);
  j["calibration_background_files"] = bfiles;
  j["propagation"] = {{"law", model.scenario.propagation.law},
                      {"alpha", model.scenario.propagation.alpha},
                      {"reference_distance_m", model.scenario.propagation.reference_distance_m}};
  j["levels_db_spl"] = {{"uav", model.scenario.levels.uav_db_spl},
                        {"ambience", model.scenario.levels.ambience_db_spl},
                        {"victim", model.scenario.levels.victim_db_spl}};
  j["config_file"] = request.config_file.string();
  j["overrides"] = request.overrides;
  j["scores_file"] = scores_file.filename().string();

  std::ostringstream prov;
  prov << "calibration of " << model.Describe() << "; corpus " << request.manifest << "; config "
       << request.config_file.string() << "; seed " << o.seed << "; score passes in " << ToString(precision.precision) << "; ";
  if (snr_mode) prov << "victims scaled to span SNRs (no propagation law)";
  else prov << model.scenario.propagation.law << " law, alpha " << model.scenario.propagation.alpha;
  if (spec.lead_in_windows > 0) prov << "; every audio after a lead-in of " << spec.lead_in_windows << " windows of its background";
  WriteScoreFile(scores_file, set, layout, o.window_overlap, prov.str());
  const bool plotted = WriteCalibrationPlot(png, set, layout, choice.threshold, o.window_overlap,
                       model.scenario.name + ", rho " + Fixed(model.model.mask_ratio, 3) + " (scored at " + Fixed(score_ratio, 2) +
                           "), " + mode + " masks, " + space + " space, " + norm + " norm" +
                           adaptive.Suffix() + ", D_th " + Fixed(choice.threshold));
  j["plot_file"] = plotted ? json(png.filename().string()) : json(nullptr);  // null: not drawn (warned)
  WriteTextFileAtomic(out, j.dump(2) + "\n");

  CalibrationResult result;
  result.record = ReadCalibration(out);
  std::ostringstream s;
  s << prov.str() << "\n"
    << "scoring " << mode << " " << score_shape << " masks at rho " << Fixed(score_ratio, 2) << ", " << space << " space, " << norm
    << " norm, adaptive " << adaptive.Describe() << ", score passes " << Fixed(chosen_cost, 3) << " GFLOP per window in "
    << ToString(precision.precision) << " (chosen by " << o.choose_by
    << (o.cost_tolerance > 0 ? ", the cheapest within " + Fixed(o.cost_tolerance, 3) + " of the best," : std::string())
    << " from " << candidate_auc.size()
    << " candidates, all in calib.json's scoring_auc and scoring_operating_point; balanced accuracy / window AUC:";
  // Ranked by choose_by (the first is the chosen one unless a cheaper one within cost_tolerance was).
  std::stable_sort(measured.begin(), measured.end(),
                   [&](const auto& a, const auto& b) { return BetterCandidate(a.second, b.second, o.choose_by); });
  for (size_t i = 0; i < std::min<size_t>(6, measured.size()); ++i)
    s << " " << measured[i].first << " " << Fixed(measured[i].second.balanced_accuracy(), 3) << "/"
      << Fixed(measured[i].second.auc);
  s << "), policy " << choice.policy << ": " << choice.detail << "\n"
    << "D_th " << Fixed(choice.threshold) << "  AUC " << Fixed(m.auc) << "  pAUC(" << o.pauc_max_fpr << ") " << Fixed(m.pauc)
    << "  detection " << Fixed(m.counts.detection_rate(), 3) << "  false alarms " << Fixed(m.counts.false_alarm_rate(), 3)
    << " per audio, " << Fixed(m.counts.false_alarms_per_hour(), 2) << " per hour\n";
  for (const auto& [key, hm] : by_group)
    s << "  " << (snr_mode ? "SNR " + HeightKey(key) + " dB" : "h " + HeightKey(key) + " m") << ": detection "
      << Fixed(hm.counts.detection_rate(), 3) << ", mean SNR " << Fixed(hm.mean_snr_db, 1) << " dB, window AUC "
      << Fixed(hm.auc) << "\n";
  s << "wrote " << out.string() << ", " << scores_file.string();
  if (plotted) s << ", " << png.string();
  else s << " (" << png.filename().string() << " is missing: see the warning above)";
  result.summary = s.str();
  return result;
}

CalibrationRecord ReadCalibration(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw InputError(file.string() + ": no calibration file (run `skyear calibrate` first, or pass --calibration)");
  json j;
  try {
    j = json::parse(ReadTextFile(file));
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not JSON (" + e.what() + ")");
  }
  CalibrationRecord r;
  r.file = file;
  std::string key;
  try {
    key = "format";
    if (j.at(key) == "skyear-calibration-1")
      throw InputError(file.string() + ": format skyear-calibration-1 predates the split of the held-out background "
                       "between calibration and evaluation; recalibrate the model with `skyear calibrate`");
    if (j.at(key) != kCalibrationFormat)
      throw InputError(file.string() + ": format " + j.at(key).dump() + ", expected " + kCalibrationFormat);
    key = "checkpoint", r.checkpoint = j.at(key).get<std::string>();
    key = "config_hash", r.config_hash = j.at(key);
    key = "scenario", r.scenario = j.at(key);
    key = "score_mode", r.score_mode = j.at(key);
    key = "score_space", r.score_space = j.at(key);
    r.score_norm = j.value("score_norm", "raw");
    if (r.score_norm != "raw") {
      key = "score_statistics";
      r.statistics = ErrorStatistics::FromJson(j.at(key), file.string());
    }
    // Older records predate the adaptive scores: the score as is, and only that candidate.
    key = "adaptive";
    if (j.contains(key)) r.adaptive = AdaptiveFromJson(j.at(key), file.string());
    key = "adaptive_candidates";
    r.adaptive_candidates = {AdaptiveScoreOptions{}};
    if (j.contains(key)) {
      r.adaptive_candidates.clear();
      for (const auto& a : j.at(key)) r.adaptive_candidates.push_back(AdaptiveFromJson(a, file.string() + ": adaptive_candidates"));
    }
    // Records before the key chose by window AUC.
    key = "choose_by", r.choose_by = j.value(key, std::string("auc"));
    if (r.choose_by != "auc" && r.choose_by != "operating-point")
      throw InputError(file.string() + ": choose_by '" + r.choose_by + "', expected operating-point or auc");
    key = "policy", r.policy = j.at(key);
    key = "mask_ratio", r.mask_ratio = j.at(key);
    key = "score_mask_ratio", r.score_mask_ratio = j.value(key, r.mask_ratio);
    key = "score_mask_shape", r.score_mask_shape = j.value(key, std::string("random"));
    key = "precision", r.precision = ParseScorePrecision(j.value(key, std::string("fp32")), file.string());
    if (r.score_mask_shape != "random" && r.score_mask_shape != "time" && r.score_mask_shape != "frequency")
      throw InputError(file.string() + ": score_mask_shape '" + r.score_mask_shape + "', expected random, time or frequency");
    key = "threshold", r.threshold = j.at(key);
    key = "pauc_max_fpr", r.pauc_max_fpr = j.at(key);
    key = "policy_options", r.threshold_options.target_far_per_hour = j.at(key).at("target_far_per_hour");
    r.threshold_options.gamma_quantile = j.at(key).at("gamma_quantile");
    r.threshold_options.tail = j.at(key).value("tail", std::string("empirical"));  // before the tail option: empirical
    r.threshold_options.tail_fraction = j.at(key).value("tail_fraction", 0.05);
    r.threshold_options.policy = r.policy;
    key = "set";
    const json& s = j.at(key);
    r.set.purpose = s.at("purpose");
    r.set.seed = s.at("seed").get<int64_t>();
    r.set.heights_m = s.at("heights_m").get<std::vector<double>>();
    r.set.snr_db = s.value("snr_db", std::vector<double>{});
    r.set.lead_in_windows = s.value("lead_in_windows", 0);
    r.set.victims_per_height = s.at("victims_per_height");
    r.set.victim_free = s.at("victim_free");
    r.hop_seconds = s.at("hop_seconds");
    r.window_overlap = s.at("window_overlap");
    key = "corpus", r.manifest = j.at(key).at("manifest");
    key = "calibration_victim_files";
    for (const auto& f : j.at(key)) r.victim_files.insert(f.get<std::string>());
    key = "calibration_background_files";
    for (const auto& f : j.at(key)) r.background_files.insert(f.get<std::string>());
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": key '" + key + "' missing or malformed (" + e.what() + ")");
  }
  if (!std::isfinite(r.threshold)) throw InputError(file.string() + ": threshold is not a finite number");
  int needed = 0;
  for (const auto& a : r.adaptive_candidates) needed = std::max(needed, a.warmup_windows());
  if (r.set.lead_in_windows < std::max(needed, r.adaptive.warmup_windows()))
    throw InputError(file.string() + ": set.lead_in_windows " + std::to_string(r.set.lead_in_windows) +
                     " is shorter than the adaptive scores' warm-up of " + std::to_string(std::max(needed, r.adaptive.warmup_windows())) +
                     " windows");
  return r;
}

}  // namespace skyear
