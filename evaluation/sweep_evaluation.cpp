// The sweep's calibration, evaluation and report stages (see sweep_evaluation.h).
#include "evaluation/sweep_evaluation.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/plot.h"
#include "core/process_pool.h"
#include "evaluation/evaluator.h"
#include "train/checkpoint_state.h"

namespace skyear {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

json ReadJson(const fs::path& file) {
  try {
    return json::parse(ReadTextFile(file));
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not valid JSON (" + e.what() + ")");
  }
}

// Wall seconds per stage, summed over the invocations that did work in it.
class Timing {
 public:
  explicit Timing(fs::path file) : file_(std::move(file)) {
    std::error_code ec;
    if (fs::is_regular_file(file_, ec)) data_ = ReadJson(file_);
    if (!data_.contains("stages") || !data_["stages"].is_object()) data_["stages"] = json::object();
  }
  void Add(const std::string& stage, double seconds) {
    data_["stages"][stage] = data_["stages"].value(stage, 0.0) + seconds;
    double total = 0;
    for (const auto& [k, v] : data_["stages"].items()) total += v.get<double>();
    data_["total_seconds"] = total;
    WriteTextFileAtomic(file_, data_.dump(2) + "\n");
  }

 private:
  fs::path file_;
  json data_ = json::object();
};

std::vector<const SweepRun*> RunsOf(const LoadedSweep& sweep, const std::string& scenario) {
  std::vector<const SweepRun*> runs;
  for (const auto& run : sweep.runs)
    if (run.scenario == scenario) runs.push_back(&run);
  return runs;
}

std::string Canonical(const fs::path& p) { return fs::weakly_canonical(fs::absolute(p)).string(); }

// Whether `dir` holds an evaluation of exactly these runs' current calibrations.
bool EvaluationIsCurrent(const fs::path& dir, const std::string& scenario, const std::vector<const SweepRun*>& runs) {
  std::error_code ec;
  const fs::path summary_file = dir / "summary.json";
  if (!fs::is_regular_file(summary_file, ec)) return false;
  const json summary = ReadJson(summary_file);
  if (!summary.contains("scenarios") || !summary["scenarios"].contains(scenario)) return false;
  std::set<std::string> evaluated, expected;
  for (const auto& m : summary["scenarios"][scenario].value("models", json::array()))
    if (m.value("detector", "") == "mae") evaluated.insert(Canonical(m.value("calibration", "")));
  const auto written = fs::last_write_time(summary_file, ec);
  for (const SweepRun* run : runs) {
    const fs::path calib = run->out / "calib.json";
    if (!fs::is_regular_file(calib, ec) || fs::last_write_time(calib, ec) > written) return false;
    expected.insert(Canonical(calib));
  }
  return evaluated == expected;
}

void CalibrateRuns(const LoadedSweep& sweep, const SweepEvaluationRequest& r) {
  std::vector<const SweepRun*> todo;
  std::error_code ec;
  for (const auto& run : sweep.runs) {
    if (!fs::is_regular_file(run.out / "best" / "state.json", ec))
      throw InputError("sweep run " + std::to_string(run.index) + " (" + run.scenario + ", rho " + Fixed(run.mask_ratio, 3) +
                       "): " + run.out.string() + " has no trained model (best/state.json); train it first (skyear sweep "
                       "trains every run before calibrating)");
    if (!fs::is_regular_file(run.out / "calib.json", ec)) todo.push_back(&run);
  }
  const int jobs = std::max(1, std::min<int>(r.jobs, static_cast<int>(todo.size())));
  const int per_job = std::max(1, r.threads / jobs);
  std::printf("sweep: %zu of %zu runs to calibrate, %d at a time with %d threads each\n", todo.size(), sweep.runs.size(), jobs,
              per_job);
  std::fflush(stdout);
  if (todo.empty()) return;
  std::vector<ChildProcess> children;
  for (const SweepRun* run : todo) {
    std::vector<std::string> argv = {r.program, "--threads", std::to_string(per_job), "--log-level", r.log_level, "calibrate",
                                     "--checkpoint", run->out.string(), "--config", sweep.base_config.string(),
                                     "--manifest", r.manifest};
    for (const auto& o : r.overrides) {
      argv.push_back("--set");
      argv.push_back(o);
    }
    children.push_back({"calibration of run " + std::to_string(run->index), r.program, argv, std::nullopt});
  }
  const std::string failed =
      RunSweepChildren(todo, children, jobs, "sweep: calibration", "rerun to calibrate the runs that have no calib.json yet");
  if (!failed.empty())
    throw Error("sweep: calibrations failed: " + failed + "; calibrated runs are kept, rerun to retry (the error is above)");
}

// ---- report ---------------------------------------------------------------------------

struct ModelEntry {
  std::string detector;  // mae | band-energy | dense-ae
  double mask_ratio = NAN;
  std::string scoring;
  double threshold = NAN, fa_per_hour = NAN, victim_free_hours = NAN;
  double fa_rate = NAN;  // share of victim-free audios with a false alarm
  std::optional<double> snr50, snr90;
  std::string snr50_note, snr90_note;
  double snr90_se = NAN;  // dB, from the detection curve's slope at the crossing (delta method)
};

std::string Key(const std::string& detector, double rho) { return detector == "mae" ? "mae@" + Fixed(rho, 3) : detector; }

std::string ScoringName(const json& m) {
  if (m.value("detector", "") != "mae") return m.contains("scoring") ? m["scoring"].value("chosen", m.value("detector", "")) : m.value("detector", "");
  std::string s = m.value("score_mode", "") + "/" + m.value("score_space", "") + "/" + m.value("score_norm", "");
  const std::string shape = m.value("score_mask_shape", "random");
  if (shape != "random") s = shape + "/" + s;
  if (std::abs(m.value("score_mask_ratio", 0.0) - m.value("mask_ratio", 0.0)) > 1e-9)
    s += " (score rho " + Fixed(m.value("score_mask_ratio", 0.0), 2) + ")";
  const json& a = m.value("adaptive", json::object());
  if (a.value("mode", "none") != "none") s += "+" + a.value("mode", "");
  if (a.value("confirm_n", 1) > 1) s += "+" + std::to_string(a.value("confirm_k", 1)) + "of" + std::to_string(a.value("confirm_n", 1));
  return s;
}

// The SNR90's standard error from the binomial error of the detection rate at 0.9 and the
// curve's slope between the two SNRs around the crossing.
double Snr90StandardError(const json& m, double snr90) {
  const json& d = m.value("detection_by_snr", json::array());
  for (size_t i = 0; i + 1 < d.size(); ++i) {
    const double s0 = d[i]["snr_db"], s1 = d[i + 1]["snr_db"], p0 = d[i]["detection_rate"], p1 = d[i + 1]["detection_rate"];
    if (snr90 >= s0 && snr90 <= s1 && p1 > p0) {
      const double n = d[i + 1].value("victim_audios", 0.0);
      if (n <= 0) return NAN;
      return std::sqrt(0.9 * 0.1 / n) / ((p1 - p0) / (s1 - s0));
    }
  }
  return NAN;
}

// The models of `scenario` in an evaluation's summary.json (`file`, for messages).
std::map<std::string, ModelEntry> ReadEntries(const json& summary, const fs::path& file, const std::string& scenario) {
  if (!summary.contains("scenarios") || !summary["scenarios"].contains(scenario))
    throw InputError(file.string() + ": no scenario " + scenario);
  std::map<std::string, ModelEntry> out;
  for (const auto& m : summary["scenarios"][scenario].value("models", json::array())) {
    ModelEntry e;
    e.detector = m.value("detector", "");
    if (e.detector == "mae") e.mask_ratio = m.value("mask_ratio", NAN);
    e.scoring = ScoringName(m);
    e.threshold = m.value("threshold", NAN);
    e.fa_per_hour = m.value("false_alarms_per_hour", NAN);
    e.fa_rate = m.value("false_alarm_rate", NAN);
    e.victim_free_hours = m.value("victim_free_hours", NAN);
    if (m.contains("snr50_db")) {
      if (m["snr50_db"].is_number()) e.snr50 = m["snr50_db"].get<double>();
      else e.snr50_note = m.value("snr50_note", "not reached");
    }
    if (m.contains("snr90_db")) {
      if (m["snr90_db"].is_number()) {
        e.snr90 = m["snr90_db"].get<double>();
        e.snr90_se = Snr90StandardError(m, *e.snr90);
      } else {
        e.snr90_note = m.value("snr90_note", "not reached");
      }
    }
    out[Key(e.detector, e.mask_ratio)] = e;
  }
  return out;
}

std::string SnrCell(const std::optional<double>& v, const std::string& note, double se = NAN) {
  if (!v) return note.empty() ? "-" : note;
  std::string s = Fixed(*v, 1) + " dB";
  if (std::isfinite(se)) s += " (±" + Fixed(se, 1) + ")";
  return s;
}

struct ScenarioReport {
  std::string scenario;
  std::vector<double> heights;
  int count = 0, snr_count = 0;
  json propagation;
};

}  // namespace

SweepEvaluationResult WriteSweepReport(const LoadedSweep& sweep, const fs::path& report_dir) {
  const fs::path out = sweep.options.out;
  const SweepEvaluationOptions& ev = sweep.options.evaluate;
  EnsureDirectory(report_dir);
  std::ostringstream md, csv;
  csv << "scenario,detector,mask_ratio,best_val_loss,scoring,threshold,calibration_auc,false_alarms_per_hour,victim_free_hours,"
         "height_m,detection_rate,auc,snr50_db,snr90_db\n";
  md << "# The masking-ratio sweep: " << sweep.file.string() << "\n\n";
  md << "Base config " << sweep.base_config.string() << ", preset " << sweep.options.model_preset << ", seed "
     << sweep.options.seed << ", " << sweep.runs.size() << " runs. Every model at its own calibrated D_th (its calib.json); "
     << "all models of a scenario and the baselines on the same test audio (evaluation recordings only).\n\n";
  std::error_code ec;
  if (fs::is_regular_file(out / "timing.json", ec)) {
    const json t = ReadJson(out / "timing.json");
    md << "## Wall time\n\n| stage | wall |\n| --- | --- |\n";
    std::vector<std::string> stages;
    for (const char* first : {"train", "calibrate"})
      if (t["stages"].contains(first)) stages.push_back(first);
    for (const auto& [stage, s] : t["stages"].items())
      if (stage != "train" && stage != "calibrate") stages.push_back(stage);
    for (const auto& stage : stages)
      md << "| " << stage << " | " << Fixed(t["stages"][stage].get<double>() / 60, 1) << " min |\n";
    md << "| **total** | **" << Fixed(t.value("total_seconds", 0.0) / 60, 1) << " min** |\n\n";
  }

  std::vector<fs::path> height_dirs, snr_dirs;
  struct SnrPanel {  // what snr90_vs_rho.png draws of one scenario
    std::string scenario;
    std::map<std::string, ModelEntry> entries;
    std::vector<double> snrs;
  };
  std::vector<SnrPanel> snr_panels;
  for (const auto& scenario : sweep.options.scenarios) {
    const fs::path hdir = out / "eval" / (scenario + "_heights"), sdir = out / "eval" / (scenario + "_snr");
    if (!fs::is_regular_file(hdir / "summary.json", ec))
      throw InputError(hdir.string() + ": no summary.json; the sweep's evaluation of " + scenario + " has not run");
    height_dirs.push_back(hdir);
    const bool with_snr = !ev.snr_db.empty() && fs::is_regular_file(sdir / "summary.json", ec);
    if (with_snr) snr_dirs.push_back(sdir);
    const json hsum = ReadJson(hdir / "summary.json");
    const json& hs = hsum["scenarios"][scenario];
    const std::vector<double> heights = hs.value("heights_m", std::vector<double>{});
    const int count = hsum.value("count", 0);
    const auto rows = ReadResultRows(hdir);
    auto hentries = ReadEntries(hsum, hdir / "summary.json", scenario);
    std::map<std::string, ModelEntry> sentries;
    int snr_count = 0;
    json snr_list;
    if (with_snr) {
      const json ssum = ReadJson(sdir / "summary.json");
      sentries = ReadEntries(ssum, sdir / "summary.json", scenario);
      snr_count = ssum.value("count", 0);
      snr_list = ssum["snr_db"];
      snr_panels.push_back({scenario, sentries, ssum.value("snr_db", std::vector<double>{})});
    }
    // detection and AUC by (key, height)
    std::map<std::string, std::map<double, std::pair<double, double>>> by_height;
    for (const auto& r : rows) by_height[Key(r.detector, r.mask_ratio)][r.height_m] = {r.detection_rate, r.auc};

    md << "## " << scenario << "\n\n";
    md << "Propagation " << hs.value("propagation", json::object()).dump() << "; heights";
    for (double h : heights) md << " " << Fixed(h, 0);
    md << " m, " << count << " victim audios per height and " << count << " victim-free";
    if (with_snr) md << "; SNRs " << snr_list.dump() << " dB, " << snr_count << " per SNR";
    md << ". FA/h: false alarms per hour on the height evaluation's victim-free audio; SNR90 (±): its standard error from the "
          "binomial error of the detection rate and the curve's slope at the crossing.\n\n";
    md << "| detector | rho | val loss | scoring | D_th | calib. AUC | FA/h |";
    for (double h : heights) md << " det. " << Fixed(h, 0) << " m |";
    for (double h : heights) md << " AUC " << Fixed(h, 0) << " m |";
    md << " SNR50 | SNR90 |\n|";
    for (size_t i = 0; i < 9 + 2 * heights.size(); ++i) md << " --- |";
    md << "\n";

    // Balanced accuracy over the heights: (mean detection + 1 - share of victim-free audios
    // with a false alarm) / 2, the paper's accuracy; its standard error from the binomial
    // errors of the rates, as if the models' audios were independent (they share the audio, so
    // differences are measured more precisely than this).
    struct Mean {
      double rho, accuracy, se;
    };
    std::vector<Mean> means;
    auto emit = [&](const std::string& key, const std::string& detector, double rho, const std::string& val_loss,
                    const std::string& calib_auc) {
      const ModelEntry& e = hentries.at(key);
      const ModelEntry* s = sentries.count(key) ? &sentries.at(key) : nullptr;
      md << "| " << detector << " | " << (detector == "mae" ? Fixed(rho, 3) : "-") << " | " << val_loss << " | " << e.scoring << " | "
         << Fixed(e.threshold, 3) << " | " << calib_auc << " | " << Fixed(e.fa_per_hour, 1) << " |";
      double sum = 0, var = 0;
      const double n = std::max(1, count), hn = std::max<size_t>(1, heights.size());
      for (double h : heights) {
        const auto& v = by_height[key][h];
        md << " " << Fixed(v.first, 2) << " |";
        sum += v.first;
        var += v.first * (1 - v.first) / n / (hn * hn);
      }
      var += e.fa_rate * (1 - e.fa_rate) / n;
      for (double h : heights) md << " " << Fixed(by_height[key][h].second, 3) << " |";
      md << " " << (s ? SnrCell(s->snr50, s->snr50_note) : "-") << " | " << (s ? SnrCell(s->snr90, s->snr90_note, s->snr90_se) : "-")
         << " |\n";
      if (detector == "mae" && !heights.empty() && std::isfinite(e.fa_rate))
        means.push_back({rho, (sum / hn + 1 - e.fa_rate) / 2, std::sqrt(var) / 2});
      for (double h : heights)
        csv << scenario << "," << detector << "," << (detector == "mae" ? Fixed(rho, 3) : "") << "," << val_loss << ",\"" << e.scoring
            << "\"," << e.threshold << "," << calib_auc << "," << e.fa_per_hour << "," << e.victim_free_hours << "," << h << ","
            << by_height[key][h].first << "," << by_height[key][h].second << ","
            << (s && s->snr50 ? std::to_string(*s->snr50) : "") << "," << (s && s->snr90 ? std::to_string(*s->snr90) : "") << "\n";
    };
    for (const SweepRun* run : RunsOf(sweep, scenario)) {
      const std::string key = Key("mae", run->mask_ratio);
      if (!hentries.count(key))
        throw InputError((hdir / "summary.json").string() + ": no model of rho " + Fixed(run->mask_ratio, 3) +
                         "; evaluate the sweep again (delete the folder)");
      const CheckpointState state = ReadCheckpointState(run->out / "last");
      const json calib = ReadJson(run->out / "calib.json");
      emit(key, "mae", run->mask_ratio, Fixed(state.best_val_loss, 4), Fixed(calib.value("auc", NAN), 3));
    }
    for (const auto& [key, e] : hentries)
      if (e.detector != "mae") emit(key, e.detector, NAN, "-", "-");
    md << "\n";

    // Which rho is best, and whether the paper's 0.10 holds within the test set's sampling error.
    if (!means.empty()) {
      const auto best = std::max_element(means.begin(), means.end(), [](const Mean& a, const Mean& b) { return a.accuracy < b.accuracy; });
      const auto ties = std::count_if(means.begin(), means.end(), [&](const Mean& m) { return m.accuracy == best->accuracy; });
      md << "- Best by balanced accuracy at D_th over the heights (mean detection and the victim-free audios without a false "
            "alarm): **rho " << Fixed(best->rho, 3) << "**"
         << (ties > 1 ? " (the lowest of " + std::to_string(ties) + " tied)" : "") << ", " << Fixed(best->accuracy, 3) << " ± "
         << Fixed(best->se, 3) << " (1 standard error, " << count << " audios per height and victim-free).";
      int within = 0;
      for (const Mean& m : means)
        if (best->accuracy - m.accuracy <= 2 * std::hypot(best->se, m.se)) ++within;
      md << " " << within << " of " << means.size() << " ratios are within twice the difference's standard error of it.";
      const auto paper = std::find_if(means.begin(), means.end(), [](const Mean& m) { return std::abs(m.rho - 0.1) < 1e-9; });
      if (paper != means.end() && paper != best) {
        const double diff = best->accuracy - paper->accuracy, se = std::hypot(best->se, paper->se);
        md << " The paper's rho 0.10: " << Fixed(paper->accuracy, 3) << " ± " << Fixed(paper->se, 3) << "; the difference "
           << Fixed(diff, 3) << " is " << (diff > 2 * se ? "more" : "less") << " than twice its standard error (" << Fixed(se, 3)
           << "), so the test set " << (diff > 2 * se ? "separates them: 0.10 does not hold here" : "does not separate them: 0.10 holds within the sampling error") << ".";
      } else if (paper != means.end()) {
        md << " That is the paper's 0.10.";
      }
      md << "\n";
      if (with_snr) {
        std::optional<std::pair<double, ModelEntry>> best_snr;
        for (const SweepRun* run : RunsOf(sweep, scenario)) {
          const auto it = sentries.find(Key("mae", run->mask_ratio));
          if (it != sentries.end() && it->second.snr90 && (!best_snr || *it->second.snr90 < *best_snr->second.snr90))
            best_snr = {{run->mask_ratio, it->second}};
        }
        if (best_snr) {
          // Range bought with false alarms is not range: each SNR90 with its model's false alarms.
          auto fa = [&](double rho) { return " at " + Fixed(hentries.at(Key("mae", rho)).fa_per_hour, 1) + " false alarms per hour"; };
          md << "- Best by SNR90: **rho " << Fixed(best_snr->first, 3) << "**, " << SnrCell(best_snr->second.snr90, "", best_snr->second.snr90_se)
             << fa(best_snr->first);
          const auto p = sentries.find(Key("mae", 0.1));
          if (p != sentries.end() && std::abs(best_snr->first - 0.1) > 1e-9)
            md << "; rho 0.10: " << SnrCell(p->second.snr90, p->second.snr90_note, p->second.snr90_se) << fa(0.1);
          md << ".\n";
        }
      }
      md << "\n";
    }
  }

  // Figures: the paper's (detection vs rho, a line per height, a panel per scenario, baselines
  // dashed) and AUC vs rho from the height evaluations; the SNR figures in snr/.
  std::vector<std::string> files = WriteEvaluationPlots(height_dirs, report_dir);
  if (!snr_dirs.empty()) {
    for (const auto& f : WriteEvaluationPlots(snr_dirs, report_dir / "snr")) files.push_back("snr/" + f);
    Figure fig;
    fig.title = "SNR50 / SNR90 vs masking ratio (MAE at its D_th; dashed: baselines' SNR90)";
    fig.width = 1000;
    fig.height = 420 * static_cast<int>(snr_panels.size());
    for (const auto& [scenario, entries, snrs] : snr_panels) {
      PlotPanel p{scenario, "masking ratio rho", "victim-span SNR (dB)", false, {}};
      // A crossing that is not reached within the SNRs is drawn 5 dB above the highest one.
      const double above = snrs.empty() ? 20 : *std::max_element(snrs.begin(), snrs.end()) + 5;
      const double below = snrs.empty() ? -20 : *std::min_element(snrs.begin(), snrs.end());
      PlotSeries s50{"MAE SNR50", {}, {}}, s90{"MAE SNR90", {}, {}};
      PlotSeries missing{"SNR90 not reached (drawn at " + Fixed(above, 0) + " dB)", {}, {}, "points pt 6 ps 1.5"};
      PlotSeries lowest{"SNR90 at or below the lowest SNR (drawn at it)", {}, {}, "points pt 8 ps 1.5"};
      double lo = INFINITY, hi = -INFINITY;
      for (const auto& [key, e] : entries) {
        if (e.detector != "mae") continue;
        lo = std::min(lo, e.mask_ratio);
        hi = std::max(hi, e.mask_ratio);
        if (e.snr50) s50.x.push_back(e.mask_ratio), s50.y.push_back(*e.snr50);
        if (e.snr90) s90.x.push_back(e.mask_ratio), s90.y.push_back(*e.snr90);
        else if (e.snr90_note.rfind("at or below", 0) == 0) lowest.x.push_back(e.mask_ratio), lowest.y.push_back(below);
        else missing.x.push_back(e.mask_ratio), missing.y.push_back(above);
      }
      p.y_min = below - 2;
      p.y_max = above + 2;
      for (const PlotSeries* series : {&s50, &s90, &lowest, &missing})
        if (!series->x.empty()) p.series.push_back(*series);
      for (const auto& [key, e] : entries)
        if (e.detector != "mae" && e.snr90 && std::isfinite(lo))
          p.series.push_back({e.detector + " SNR90", {lo, hi > lo ? hi : lo + 0.01}, {*e.snr90, *e.snr90}, "lines dashtype 2"});
      fig.panels.push_back(p);
    }
    if (WritePlotOrWarn(report_dir / "snr90_vs_rho.png", fig)) files.push_back("snr90_vs_rho.png");
    else md << "(snr90_vs_rho.png could not be drawn; see the warning in the log.)\n\n";
  }
  md << "Figures: ";
  for (size_t i = 0; i < files.size(); ++i) md << (i ? ", " : "") << "`" << files[i] << "`";
  md << "; table: `table.csv`.\n";
  WriteTextFileAtomic(report_dir / "table.csv", csv.str());
  WriteTextFileAtomic(report_dir / "report.md", md.str());
  return {report_dir, md.str()};
}

SweepEvaluationResult EvaluateSweep(const LoadedSweep& sweep, const SweepEvaluationRequest& r, double train_seconds) {
  if (r.manifest.empty()) throw ConfigError("sweep: --manifest: expected the corpus manifest CSV");
  const fs::path out = sweep.options.out;
  EnsureDirectory(out);
  Timing timing(out / "timing.json");
  // Stages that only skipped what was done (about a second) are not recorded.
  if (train_seconds > 1) timing.Add("train", train_seconds);

  auto t0 = std::chrono::steady_clock::now();
  CalibrateRuns(sweep, r);
  const double calibrate_s = SecondsSince(t0);
  if (calibrate_s > 1) timing.Add("calibrate", calibrate_s);

  const SweepEvaluationOptions& ev = sweep.options.evaluate;
  for (const auto& scenario : sweep.options.scenarios) {
    const auto runs = RunsOf(sweep, scenario);
    for (const bool snr : {false, true}) {
      if (snr && ev.snr_db.empty()) continue;
      const std::string mode = snr ? "snr" : "heights";
      const fs::path dir = out / "eval" / (scenario + "_" + mode);
      if (EvaluationIsCurrent(dir, scenario, runs)) {
        std::printf("sweep: %s evaluation of %s is current (%s), skipped\n", mode.c_str(), scenario.c_str(), dir.string().c_str());
        continue;
      }
      EvaluateRequest e;
      e.sweep_dir = out;
      e.scenario = scenario;
      e.config_file = sweep.base_config;
      e.overrides = r.overrides;
      e.manifest = r.manifest;
      const int count = snr && ev.snr_count > 0 ? ev.snr_count : ev.count;
      if (count > 0) e.count = count;
      if (snr) e.snr_db = ev.snr_db;
      else e.heights_m = ev.heights;
      e.baselines = ev.baselines;
      e.out = dir;
      e.threads = r.threads;
      spdlog::info("sweep: evaluating the {} models of {} ({}) into {}", runs.size(), scenario, mode, dir.string());
      t0 = std::chrono::steady_clock::now();
      const EvaluateResult res = Evaluate(e);
      timing.Add("evaluate " + scenario + " " + mode, SecondsSince(t0));
      std::cout << "evaluate: " << res.describe << "\n" << res.table;
      std::fflush(stdout);
    }
  }
  return WriteSweepReport(sweep, out / "report");
}

}  // namespace skyear
