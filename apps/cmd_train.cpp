// The `train`, `sweep` and `launch` subcommands: thin layers over skyear::Train, the sweep
// grid and the local launcher.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>

#include "apps/cli_checks.h"
#include "apps/commands.h"
#include "core/error.h"
#include "core/files.h"
#include "core/options.h"
#include "core/resources.h"
#include "datasets/data_config.h"
#include "evaluation/sweep_evaluation.h"
#include "train/launch.h"
#include "train/sweep.h"
#include "train/train_options.h"
#include "train/trainer.h"

namespace skyear {

namespace {
struct TrainArgs {
  std::string config, manifest, scenario, model, out;
  double mask_ratio = 0;
  int epochs = 0;
  int64_t seed = 0;
  bool resume = false;
  std::string init_from;
  bool distributed = false;
  DistributedOptions dist;
  CLI::Option *mask_ratio_opt = nullptr, *epochs_opt = nullptr, *seed_opt = nullptr;  // given or not
};
}  // namespace

void RegisterTrainCommands(CLI::App& app, GlobalOptions& global) {
  static TrainArgs a;
  auto* t = app.add_subcommand("train", "train a per-scenario MAE on online mixes of noise recordings");
  AddConfigOptions(t, &a.config, &global);
  t->get_option("--config")->required();
  t->add_option("--manifest", a.manifest, "corpus manifest CSV (default: train.manifest of the config)");
  t->add_option("--scenario", a.scenario, "scenario (configs/scenarios/<name>.yaml; default: train.scenario)");
  a.mask_ratio_opt = t->add_option("--mask-ratio", a.mask_ratio, "masking ratio rho in [0, 1) (default: the model preset's)");
  t->add_option("--model", a.model, "model preset: tiny | small | ref (configs/model/)");
  a.epochs_opt = t->add_option("--epochs", a.epochs, "epochs (default: train.epochs)")->check(Positive("", 1e6));
  a.seed_opt = t->add_option("--seed", a.seed, "seed for initialisation, masking and mixing (default: train.seed)");
  t->add_option("--out", a.out, "run folder (default: checkpoints/<scenario>_<preset>_rho<rho>)");
  t->add_flag("--resume", a.resume, "continue the run in --out from its last checkpoint");
  t->add_option("--init-from", a.init_from,
                "fine-tune: start from this trained run's weights (RUN_DIR, its best/, or a last/) and keep its input "
                "normalisation; the frontend, patch grid and architecture must match; recorded in the checkpoint")
      ->check(CLI::ExistingDirectory);
  t->add_flag("--distributed", a.distributed,
              "data-parallel over c10d/Gloo: join the job in the torchrun (MASTER_ADDR, MASTER_PORT, RANK, "
              "WORLD_SIZE) or Slurm (SLURM_PROCID, SLURM_NTASKS, SLURM_NODELIST) environment; train.batch_size "
              "is the global batch; rank 0 writes --out (shared by all ranks for --resume)");
  t->add_option("--dist-timeout", a.dist.timeout_s, "seconds a rank waits for the others (rendezvous, each collective)")
      ->capture_default_str();
  t->add_option("--dist-bucket-mb", a.dist.bucket_mb, "gradient all-reduce bucket size (MiB)")->capture_default_str();
  t->callback([&global] {
    TrainRequest r;
    r.config_file = a.config;
    r.overrides = global.overrides;
    r.manifest = a.manifest;
    r.scenario = a.scenario;
    r.model_preset = a.model;
    if (a.mask_ratio_opt->count()) r.mask_ratio = a.mask_ratio;
    if (a.epochs_opt->count()) r.epochs = a.epochs;
    if (a.seed_opt->count()) r.seed = a.seed;
    r.out = a.out;
    r.resume = a.resume;
    r.init_from = a.init_from;
    r.threads = global.threads;
    r.distributed = a.distributed;
    r.distributed_options = a.dist;
    const TrainResult res = Train(r);
    if (res.rank != 0) return;  // rank 0 reports for the job
    if (res.already_complete) std::cout << "train: " << res.out.string() << " already completed its epochs\n";
    if (!res.history.empty()) {
      const auto& first = res.history.front();
      const auto& last = res.history.back();
      std::printf("train: %zu epochs (%s); val_loss first %.4f, last %.4f, best %.4f at epoch %d (%.0f%% below the first); "
                  "%.1f samples/s; peak RSS %.0f MiB%s -> %s\n",
                  res.history.size(), res.describe.c_str(), first.val_loss, last.val_loss, res.best_val_loss,
                  res.best_epoch, 100.0 * (1.0 - res.best_val_loss / first.val_loss), last.samples_per_s,
                  PeakRssMib(), res.early_stopped ? "; early stop" : "", res.out.string().c_str());
      if (!res.loss_plot_written) std::cout << "train: loss.png is missing or out of date (see the warning above)\n";
    }
  });
}

}  // namespace skyear

// ---- sweep ---------------------------------------------------------------------------

namespace skyear {
namespace fs = std::filesystem;

namespace {
struct SweepArgs {
  std::string config, manifest;
  bool list = false, train_only = false, report_only = false;
  int index = -1;
  int jobs = 1;
};

}  // namespace

void RegisterSweepCommand(CLI::App& app, GlobalOptions& global) {
  static SweepArgs a;
  auto* s = app.add_subcommand(
      "sweep",
      "the masking-ratio sweep: trains every run of the grid, calibrates each and evaluates every scenario's models at its "
      "heights and at the sweep file's SNRs, then writes <out>/report (figures, table, the best rho); resumable: done "
      "stages are skipped");
  AddConfigOptions(s, &a.config, &global);
  s->get_option("--config")->required()->description("sweep YAML (e.g. configs/sweep.yaml)");
  s->get_option("--set")->description("override a value of the base config, for every stage: section.key=value");
  s->add_option("--manifest", a.manifest, "corpus manifest CSV")->check(CLI::ExistingFile);
  s->add_flag("--list", a.list, "print one line per run and exit");
  s->add_option("--index", a.index, "train only run I (for a scheduler's job array); no calibration or evaluation")
      ->check(NonNegative());
  s->add_flag("--train-only", a.train_only, "train the grid, then stop (no calibration, evaluation or report)");
  s->add_flag("--report-only", a.report_only, "only redraw <out>/report from the finished evaluations");
  s->add_option("--jobs", a.jobs, "trainings and calibrations at once locally (threads are split between them)")->check(Positive("", 1024))
      ->capture_default_str();
  s->callback([&global] {
    const LoadedSweep sweep = LoadSweep(a.config);
    if (a.list) {
      for (const auto& run : sweep.runs)
        std::printf("%3d %-8s %.3f %s (%d epochs done)\n", run.index, run.scenario.c_str(), run.mask_ratio,
                    run.out.string().c_str(), CompletedEpochs(run));
      std::printf("%zu runs (%zu scenarios x %zu masking ratios), model %s, seed %lld, base config %s\n", sweep.runs.size(),
                  sweep.options.scenarios.size(), sweep.options.mask_ratios.size(), sweep.options.model_preset.c_str(),
                  static_cast<long long>(sweep.options.seed), sweep.base_config.string().c_str());
      return;
    }
    if (a.report_only) {
      std::cout << WriteSweepReport(sweep, fs::path(sweep.options.out) / "report").report;
      return;
    }
    if (a.manifest.empty()) throw CLI::RequiredError("--manifest");
    const int target = SweepTargetEpochs(sweep, global.overrides);
    if (a.index >= 0) {
      if (a.index >= static_cast<int>(sweep.runs.size()))
        throw ConfigError("--index " + std::to_string(a.index) + ": the grid has runs 0.." +
                          std::to_string(sweep.runs.size() - 1));
      TrainSweepRun(sweep, sweep.runs[a.index], {a.manifest, global.overrides, global.threads}, target);
      return;
    }
    const auto train_start = std::chrono::steady_clock::now();
    TrainSweepInParallel(sweep, {a.manifest, global.overrides, global.threads}, target, a.jobs, [&](const SweepRun& run, int threads) {
      std::vector<std::string> argv = {"/proc/self/exe", "--threads", std::to_string(threads), "--log-level",
                                       global.log_level, "sweep", "--config", a.config, "--manifest", a.manifest,
                                       "--index", std::to_string(run.index)};
      for (const auto& o : global.overrides) {
        argv.push_back("--set");
        argv.push_back(o);
      }
      return SweepChildCommand{"/proc/self/exe", argv};
    });
    const double train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - train_start).count();
    std::cout << WriteSweepSummary(sweep) << "sweep: summary in " << (fs::path(sweep.options.out) / "summary.csv").string()
              << "\n";
    if (a.train_only) return;
    SweepEvaluationRequest e;
    e.manifest = a.manifest;
    e.overrides = global.overrides;
    e.jobs = a.jobs;
    e.threads = global.threads;
    e.log_level = global.log_level;
    const SweepEvaluationResult res = EvaluateSweep(sweep, e, train_seconds);
    std::cout << res.report << "sweep: report in " << res.report_dir.string() << "\n";
  });
}

}  // namespace skyear

// ---- launch --------------------------------------------------------------------------

namespace skyear {

namespace {
struct LaunchArgs {
  LaunchOptions options;
  std::vector<std::string> command;
};
}  // namespace

void RegisterLaunchCommand(CLI::App& app, GlobalOptions& global) {
  static LaunchArgs a;
  auto* l = app.add_subcommand(
      "launch",
      "start N local ranks of a skyear command with the torchrun environment: skyear launch --nproc 2 -- train "
      "... --distributed");
  l->add_option("--nproc", a.options.nproc, "processes (ranks) to start")->check(Positive("", 1024))->capture_default_str();
  l->add_option("--master-addr", a.options.master_addr, "MASTER_ADDR given to the ranks")->capture_default_str();
  l->add_option("--master-port", a.options.master_port, "MASTER_PORT given to the ranks; 0: a free port")
      ->capture_default_str();
  l->add_option("--grace", a.options.grace_s, "seconds between SIGTERM and SIGKILL when stopping ranks")
      ->capture_default_str();
  l->add_option("command", a.command,
                "the skyear arguments of each rank, after --; unless they set --threads, each rank gets --threads "
                "(global --threads) / nproc")
      ->required();
  l->callback([&global] {
    std::vector<std::string> args = a.command;
    // As torchrun sets OMP_NUM_THREADS=1: N ranks share the cores instead of each taking all.
    if (std::find(args.begin(), args.end(), "--threads") == args.end()) {
      const int per_rank = std::max(1, global.threads / a.options.nproc);
      args.insert(args.begin(), {"--threads", std::to_string(per_rank)});
    }
    Launch(a.options, "/proc/self/exe", args);
  });
}

}  // namespace skyear
