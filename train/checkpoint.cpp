// Checkpoint folders with LibTorch: atomic writes and model loading (see checkpoint.h).
#include "train/checkpoint.h"

#include <nlohmann/json.hpp>

#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "skyear/version.h"

namespace skyear {
namespace fs = std::filesystem;
using json = nlohmann::json;

void WriteCheckpointDir(const fs::path& dir, const std::string& name, Mae& mae, torch::optim::Optimizer* optimizer,
                        const CheckpointState& state) {
  const fs::path target = dir / name, tmp = dir / (name + ".tmp"), old = dir / (name + ".old");
  std::error_code ec;
  fs::remove_all(tmp, ec);
  EnsureDirectory(tmp);
  // A failed write (full disk, file size limit) must leave the previous checkpoint as it was
  // and no <name>.tmp/ behind; LibTorch reports it as c10::Error, which no caller expects.
  struct RemoveUnlessDone {
    const fs::path& dir;
    bool done = false;
    ~RemoveUnlessDone() {
      std::error_code e;
      if (!done) fs::remove_all(dir, e);
    }
  } cleanup{tmp};
  // LibTorch writing to a file that fails throws again from its writer's destructor (a
  // terminate, past a file size limit): archives are built in memory and written here.
  auto write = [&target](const fs::path& file, const std::string& bytes) {
    WriteBytes(file, bytes.data(), bytes.size(), target.string(), "the checkpoint");
  };
  try {
    std::ostringstream model;
    mae.module().save(model);
    write(tmp / "model.pt", model.str());
    if (optimizer) {
      torch::serialize::OutputArchive archive;
      optimizer->save(archive);
      std::ostringstream opt;
      archive.save_to(opt);
      write(tmp / "optimizer.pt", opt.str());
    }
  } catch (const c10::Error& e) {
    throw OutputError(target.string() + ": cannot serialise the checkpoint: " + e.what_without_backtrace());
  }
  json j;
  j["format"] = kCheckpointFormat;
  j["toolkit_version"] = SKYEAR_VERSION;
  j["config_hash"] = state.config_hash;
  j["epoch"] = state.epoch;
  j["step"] = state.step;
  j["best_epoch"] = state.best_epoch;
  j["best_val_loss"] = state.best_val_loss;
  j["epochs_without_improvement"] = state.epochs_without_improvement;
  j["norm_mean"] = state.norm_mean;
  j["norm_std"] = state.norm_std;
  if (!state.parent_run.empty()) {
    j["parent_run"] = state.parent_run;
    j["parent_config_hash"] = state.parent_config_hash;
  }
  j["precision"] = state.precision;
  j["history"] = json::array();
  for (const auto& e : state.history) j["history"].push_back(json::parse(EpochRecordJson(e)));
  WriteTextFileAtomic(tmp / "state.json", j.dump(2) + "\n");
  fs::remove_all(old, ec);
  if (fs::exists(target)) fs::rename(target, old);
  fs::rename(tmp, target);
  cleanup.done = true;
  fs::remove_all(old, ec);
}

torch::jit::Module LoadModule(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file.string() + ": missing model archive");
  try {
    return torch::jit::load(file.string());
  } catch (const c10::Error& e) {
    throw InputError(file.string() + ": not a readable TorchScript archive (" + std::string(e.what_without_backtrace()) + ")");
  }
}
std::unique_ptr<Mae> LoadTrainedMae(const TrainedModelInfo& info, const ScoreChoice& choice) {
  MaeOptions options = info.model;
  if (choice.mask_ratio >= 0) options.mask_ratio = choice.mask_ratio;
  if (!choice.mode.empty()) options.score_mode = choice.mode;
  if (!choice.space.empty()) options.score_space = choice.space;
  if (!choice.norm.empty()) options.score_norm = choice.norm;
  if (!choice.mask_shape.empty()) options.score_mask_shape = choice.mask_shape;
  const PatchGrid grid = PatchGrid::From(info.frontend, info.patch);
  auto mae = std::make_unique<Mae>(options, grid, info.state.norm_mean, info.state.norm_std, /*init_seed=*/0);
  mae->LoadStateFrom(LoadModule(info.weights_dir / "model.pt"));
  return mae;
}

}  // namespace skyear
