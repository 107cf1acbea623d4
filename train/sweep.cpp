// The masking-ratio sweep grid and its summary (see sweep.h).
#include "train/sweep.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/options.h"
#include "train/checkpoint_state.h"

namespace skyear {
namespace fs = std::filesystem;

void SweepOptions::Validate() const {
  if (scenarios.empty()) throw ConfigError("sweep.scenarios: expected at least one scenario");
  if (mask_ratios.empty()) throw ConfigError("sweep.mask_ratios: expected at least one masking ratio");
  for (double r : mask_ratios)
    if (!(r >= 0 && r < 1)) throw ConfigError("sweep.mask_ratios: expected values in [0, 1), got " + std::to_string(r));
  if (epochs < 0) throw ConfigError("sweep.epochs: expected >= 0");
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
// The run's last checkpoint state; empty history when it has none or it is unreadable.
CheckpointState ReadState(const SweepRun& run) {
  try {
    return ReadCheckpointState(run.out / "last");
  } catch (const InputError&) {
    return CheckpointState{};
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

}  // namespace skyear
