// The masking-ratio sweep grid and its summary (see sweep.h).
#include "train/sweep.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <iostream>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/options.h"
#include "core/process_pool.h"
#include "datasets/data_config.h"
#include "train/train_options.h"
#include "train/trainer.h"
#include "train/checkpoint_state.h"

namespace skyear {
namespace fs = std::filesystem;

void SweepEvaluationOptions::Validate() const {
  for (double h : heights)
    if (!(h > 0)) throw ConfigError("sweep.evaluate.heights: expected heights > 0 m, got " + std::to_string(h));
  for (double s : snr_db)
    if (!std::isfinite(s)) throw ConfigError("sweep.evaluate.snr_db: expected finite SNRs in dB");
  if (count < 0) throw ConfigError("sweep.evaluate.count: expected >= 0 (0: the base config's evaluate.count), got " + std::to_string(count));
  if (snr_count < 0) throw ConfigError("sweep.evaluate.snr_count: expected >= 0 (0: as count), got " + std::to_string(snr_count));
}

void SweepOptions::Validate() const {
  if (scenarios.empty()) throw ConfigError("sweep.scenarios: expected at least one scenario");
  if (mask_ratios.empty()) throw ConfigError("sweep.mask_ratios: expected at least one masking ratio");
  for (double r : mask_ratios)
    if (!(r >= 0 && r < 1)) throw ConfigError("sweep.mask_ratios: expected values in [0, 1), got " + std::to_string(r));
  if (epochs < 0) throw ConfigError("sweep.epochs: expected >= 0");
  evaluate.Validate();
}

LoadedSweep LoadSweep(const fs::path& file, const std::vector<std::string>& overrides) {
  LoadedSweep s;
  s.file = file;
  s.options = LoadOptionsFile<SweepOptions>(file, overrides);
  s.base_config = file.parent_path() / s.options.config;
  int index = 0;
  for (const auto& scenario : s.options.scenarios)
    for (double rho : s.options.mask_ratios) {
      char name[96];
      std::snprintf(name, sizeof name, "%s_rho%.3f", scenario.c_str(), rho);
      s.runs.push_back({index++, scenario, rho, fs::path(s.options.out) / name});
    }
  return s;
}

namespace {
// The run's last checkpoint state; empty history when the run has not written one yet. A
// state that exists but cannot be read is an error naming the run: reading it as "0 epochs
// done" restarted the run from scratch over its checkpoints.
CheckpointState ReadState(const SweepRun& run) {
  const fs::path state = run.out / "last" / "state.json";
  std::error_code ec;
  if (!fs::exists(run.out / "last", ec) || (!fs::exists(state, ec) && fs::is_empty(run.out / "last", ec)))
    return CheckpointState{};
  try {
    return ReadCheckpointState(run.out / "last");
  } catch (const InputError& e) {
    throw InputError("sweep run " + std::to_string(run.index) + " (" + run.scenario + ", rho " + std::to_string(run.mask_ratio) +
                     ", " + run.out.string() + "): its checkpoint state cannot be read, so it cannot be resumed or skipped; "
                     "move the folder away to retrain it (" + e.what() + ")");
  }
}
}  // namespace

int CompletedEpochs(const SweepRun& run) { return ReadState(run).epoch; }

std::string WriteSweepSummary(const LoadedSweep& sweep) {
  std::ostringstream csv, table;
  csv << "scenario,mask_ratio,epochs,best_epoch,best_val_loss,final_val_loss,out\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-8s %6s %6s %6s %13s %14s\n", "scenario", "rho", "epochs", "best", "best_val_loss",
                "final_val_loss");
  table << line;
  for (const auto& run : sweep.runs) {
    const CheckpointState state = ReadState(run);
    if (state.history.empty()) {
      csv << run.scenario << ',' << run.mask_ratio << ",0,,,," << run.out.string() << '\n';
      std::snprintf(line, sizeof line, "%-8s %6.3f %6s\n", run.scenario.c_str(), run.mask_ratio, "-");
      table << line;
      continue;
    }
    const int epochs = state.epoch, best = state.best_epoch;
    const double best_loss = state.best_val_loss, final_loss = state.history.back().val_loss;
    std::snprintf(line, sizeof line, "%s,%.3f,%d,%d,%.6f,%.6f,", run.scenario.c_str(), run.mask_ratio, epochs, best,
                  best_loss, final_loss);
    csv << line << run.out.string() << '\n';
    std::snprintf(line, sizeof line, "%-8s %6.3f %6d %6d %13.4f %14.4f\n", run.scenario.c_str(), run.mask_ratio, epochs,
                  best, best_loss, final_loss);
    table << line;
  }
  WriteTextFileAtomic(fs::path(sweep.options.out) / "summary.csv", csv.str());
  return table.str();
}

int SweepTargetEpochs(const LoadedSweep& sweep, const std::vector<std::string>& overrides) {
  if (sweep.options.epochs > 0) return sweep.options.epochs;
  const LoadedConfig base = LoadConfig(sweep.base_config, overrides);
  TrainOptions t;
  ReadOptions(base.root["train"], sweep.base_config.string(), t, "train");
  return t.epochs;
}

namespace {
TrainRequest SweepTrainRequest(const LoadedSweep& sweep, const SweepRun& run, const SweepRunRequest& request, int target) {
  TrainRequest r;
  r.config_file = sweep.base_config;
  r.overrides = request.overrides;
  r.manifest = request.manifest;
  r.scenario = run.scenario;
  r.model_preset = sweep.options.model_preset;
  r.mask_ratio = run.mask_ratio;
  r.epochs = target;
  r.seed = sweep.options.seed;
  r.out = run.out;
  r.resume = true;
  r.threads = request.threads;
  return r;
}

// A complete run is about to be skipped: make sure it is the run this sweep would train (an
// unfinished one is resumed by Train, which checks the identity itself).
void CheckCompletedRun(const LoadedSweep& sweep, const SweepRun& run, const SweepRunRequest& request, int target) {
  const std::string differs = TrainingDifference(run.out, SweepTrainRequest(sweep, run, request, target));
  if (!differs.empty())
    throw InputError("sweep run " + std::to_string(run.index) + " (" + run.scenario + ", rho " +
                     std::to_string(run.mask_ratio) + ", " + run.out.string() +
                     "): complete, but trained with another configuration (" + differs +
                     " differs from this sweep's: a default, --set, --manifest or the preset changed), so it would "
                     "be calibrated and evaluated as a run it is not. Move the folder away to retrain it, or give "
                     "the options it was trained with (its config.yaml)");
}
}  // namespace

void TrainSweepRun(const LoadedSweep& sweep, const SweepRun& run, const SweepRunRequest& request, int target) {
  const int done = CompletedEpochs(run);
  if (done >= target) {
    CheckCompletedRun(sweep, run, request, target);
    std::printf("sweep: run %d (%s, rho %.3f) complete (%d epochs), skipped\n", run.index, run.scenario.c_str(),
                run.mask_ratio, done);
    return;
  }
  const TrainResult res = Train(SweepTrainRequest(sweep, run, request, target));
  std::printf("sweep: run %d (%s, rho %.3f): best val_loss %.4f at epoch %d -> %s\n", run.index, run.scenario.c_str(),
              run.mask_ratio, res.best_val_loss, res.best_epoch, res.out.string().c_str());
}

std::string RunSweepChildren(const std::vector<const SweepRun*>& runs, const std::vector<ChildProcess>& children, int jobs,
                             const std::string& what, const std::string& rerun) {
  ProcessPoolOptions pool;
  pool.max_running = jobs;
  pool.stop_on_failure = false;
  const ProcessPoolResult result = RunProcessPool(children, pool);
  if (result.interrupted_by) throw Error(what + " interrupted by " + ::strsignal(result.interrupted_by) + "; " + rerun);
  std::string failed;
  for (size_t i = 0; i < runs.size(); ++i)
    if (!result.outcomes[i].ok)
      failed += (failed.empty() ? "" : ", ") + std::to_string(runs[i]->index) + " (" + result.outcomes[i].how + ")";
  return failed;
}

void TrainSweepInParallel(const LoadedSweep& sweep, const SweepRunRequest& request, int target, int jobs,
                          const std::function<SweepChildCommand(const SweepRun& run, int threads)>& command_for) {
  if (jobs < 1) throw ConfigError("--jobs: expected >= 1, got " + std::to_string(jobs));
  std::vector<const SweepRun*> todo;
  for (const auto& run : sweep.runs) {
    if (CompletedEpochs(run) < target)
      todo.push_back(&run);
    else
      CheckCompletedRun(sweep, run, request, target);
  }
  const int per_job = std::max(1, request.threads / jobs);
  std::printf("sweep: %zu of %zu runs to do, %d at a time with %d threads each\n", todo.size(), sweep.runs.size(), jobs,
              per_job);
  std::fflush(stdout);
  std::vector<ChildProcess> children;
  for (const SweepRun* run : todo) {
    EnsureDirectory(run->out);
    const SweepChildCommand c = command_for(*run, per_job);
    children.push_back({"run " + std::to_string(run->index), c.program, c.argv, std::nullopt});
  }
  const std::string failed = RunSweepChildren(todo, children, jobs, "sweep",
                                              "the signal was forwarded to the running runs; rerun to resume them");
  if (!failed.empty()) {
    std::cout << WriteSweepSummary(sweep);
    throw Error("sweep: runs failed: " + failed + " (see <run>/train.log); completed runs are kept, rerun to retry");
  }
}

}  // namespace skyear
