// The masking-ratio sweep (`skyear sweep`): a grid of scenarios x masking ratios, each run
// an ordinary training run in its own folder. Runs are numbered scenario-major, so a
// cluster job array covers the grid with `--index $SLURM_ARRAY_TASK_ID`; completed runs are
// skipped and interrupted ones resumed.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/process_pool.h"

namespace skyear {

// What `skyear sweep` does after training (the `evaluate:` section of the sweep file): each
// scenario's models evaluated at its heights (the paper's figure) and at victim-span SNRs
// (SNR50 / SNR90 against rho), on the same test audio for every model.
struct SweepEvaluationOptions {
  std::vector<double> heights;  // []: each scenario's heights
  std::vector<double> snr_db = {-15, -10, -5, 0, 5, 10, 15};  // []: no SNR evaluation
  int count = 0;      // victim audios per height, and victim-free audios; 0: the base config's evaluate.count
  int snr_count = 0;  // the same per SNR; 0: as count
  bool baselines = true;

  template <class V>
  void Visit(V& v) {
    v("heights", heights);
    v("snr_db", snr_db);
    v("count", count);
    v("snr_count", snr_count);
    v("baselines", baselines);
  }
  void Validate() const;
};

struct SweepOptions {
  std::string config = "default.yaml";  // base config, relative to the sweep file
  std::string model_preset = "small";
  std::vector<std::string> scenarios = {"desert", "forest"};
  std::vector<double> mask_ratios;
  int epochs = 0;        // 0: the base config's train.epochs
  int64_t seed = 0;
  std::string out = "checkpoints/sweep";  // relative to the working directory
  SweepEvaluationOptions evaluate;

  template <class V>
  void Visit(V& v) {
    v("config", config);
    v("model_preset", model_preset);
    v("scenarios", scenarios);
    v("mask_ratios", mask_ratios);
    v("epochs", epochs);
    v("seed", seed);
    v("out", out);
    v("evaluate", evaluate);
  }
  void Validate() const;
};

struct SweepRun {
  int index = 0;
  std::string scenario;
  double mask_ratio = 0;
  std::filesystem::path out;
};

struct LoadedSweep {
  std::filesystem::path file;
  SweepOptions options;
  std::filesystem::path base_config;  // resolved
  std::vector<SweepRun> runs;
};

LoadedSweep LoadSweep(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// The run's final epoch count from its checkpoint, or 0 if it has none.
int CompletedEpochs(const SweepRun& run);

// Summary over the grid: summary.csv (scenario,mask_ratio,epochs,best_epoch,best_val_loss,
// final_val_loss,out) in the sweep folder, and the same as a text table (returned).
std::string WriteSweepSummary(const LoadedSweep& sweep);

// The epoch count every run trains to: the sweep's `epochs`, else the base config's
// train.epochs (after `overrides`).
int SweepTargetEpochs(const LoadedSweep& sweep, const std::vector<std::string>& overrides);

struct SweepRunRequest {
  std::string manifest;                // corpus manifest CSV
  std::vector<std::string> overrides;  // --set of the base config
  int threads = 0;
};

// Trains run `run` of the grid to `target_epochs` in this process, resuming it, unless it
// is complete already; a complete run trained with another configuration than this sweep's
// (TrainingDifference: a changed default, --set or corpus) is an InputError naming it and the
// first option that differs, not a skip. Prints one line of outcome.
void TrainSweepRun(const LoadedSweep& sweep, const SweepRun& run, const SweepRunRequest& request, int target_epochs);

// One child process per run of `runs` (children[i] for runs[i]), `jobs` at a time through the
// process pool, failures collected while the others go on. Throws Error "<what> interrupted by
// <signal>; <rerun>" when a signal stopped the pool; returns the failed runs as
// "I (how), ..." (empty when every child succeeded).
std::string RunSweepChildren(const std::vector<const SweepRun*>& runs, const std::vector<ChildProcess>& children, int jobs,
                             const std::string& what, const std::string& rerun);

struct SweepChildCommand {
  std::string program;
  std::vector<std::string> argv;
};
// Trains every incomplete run as a child process, `jobs` at a time (request.threads split
// between them), through the process pool (core/process_pool.h). `command_for(run, threads)`
// gives the child's program and argv (for `skyear`: the program itself with `sweep --index I`).
// Failed runs are collected; the others go on. Throws Error naming the failed runs (completed
// ones are kept), and, before starting any, InputError as TrainSweepRun for a complete run
// trained with another configuration.
void TrainSweepInParallel(const LoadedSweep& sweep, const SweepRunRequest& request, int target_epochs, int jobs,
                          const std::function<SweepChildCommand(const SweepRun& run, int threads)>& command_for);

}  // namespace skyear
