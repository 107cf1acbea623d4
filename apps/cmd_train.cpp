// The `train` subcommand: a thin layer over skyear::Train.
#include <cstdio>
#include <iostream>

#include "apps/commands.h"
#include "train/trainer.h"

namespace skyear {

namespace {
struct TrainArgs {
  std::string config, manifest, scenario, model, out;
  double mask_ratio = -1;
  int epochs = 0;
  int64_t seed = -1;
  bool resume = false;
};
}  // namespace

void RegisterTrainCommands(CLI::App& app, GlobalOptions& global) {
  static TrainArgs a;
  auto* t = app.add_subcommand("train", "train a per-scenario MAE on online mixes of noise recordings");
  AddConfigOptions(t, &a.config, &global);
  t->get_option("--config")->required();
  t->add_option("--manifest", a.manifest, "corpus manifest CSV (default: train.manifest of the config)");
  t->add_option("--scenario", a.scenario, "scenario (configs/scenarios/<name>.yaml; default: train.scenario)");
  t->add_option("--mask-ratio", a.mask_ratio, "masking ratio rho in [0, 1) (default: the model preset's)");
  t->add_option("--model", a.model, "model preset: tiny | small | ref (configs/model/)");
  t->add_option("--epochs", a.epochs, "epochs (default: train.epochs)")->check(CLI::PositiveNumber);
  t->add_option("--seed", a.seed, "seed for initialisation, masking and mixing (default: train.seed)");
  t->add_option("--out", a.out, "run folder (default: checkpoints/<scenario>_<preset>_rho<rho>)");
  t->add_flag("--resume", a.resume, "continue the run in --out from its last checkpoint");
  t->callback([&global] {
    TrainRequest r;
    r.config_file = a.config;
    r.overrides = global.overrides;
    r.manifest = a.manifest;
    r.scenario = a.scenario;
    r.model_preset = a.model;
    if (a.mask_ratio != -1) r.mask_ratio = a.mask_ratio;
    if (a.epochs > 0) r.epochs = a.epochs;
    if (a.seed != -1) r.seed = a.seed;
    r.out = a.out;
    r.resume = a.resume;
    r.threads = global.threads;
    const TrainResult res = Train(r);
    if (res.already_complete) std::cout << "train: " << res.out.string() << " already completed its epochs\n";
    if (!res.history.empty()) {
      const auto& first = res.history.front();
      const auto& last = res.history.back();
      std::printf("train: %zu epochs (%s); val_loss first %.4f, last %.4f, best %.4f at epoch %d (%.0f%% below the first); "
                  "%.1f samples/s%s -> %s\n",
                  res.history.size(), res.describe.c_str(), first.val_loss, last.val_loss, res.best_val_loss,
                  res.best_epoch, 100.0 * (1.0 - res.best_val_loss / first.val_loss), last.samples_per_s,
                  res.early_stopped ? "; early stop" : "", res.out.string().c_str());
    }
  });
}

}  // namespace skyear
