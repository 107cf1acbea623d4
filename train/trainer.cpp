// The MAE trainer (see trainer.h). Every random draw is a function of (seed, step): batch
// b of epoch e holds mixer samples e * samples_per_epoch + b * batch .. and its mask noise
// comes from a generator seeded by (seed, global step). A checkpoint at the end of an epoch
// therefore resumes to bit-identical weights.
#include "train/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/options.h"
#include "core/plot.h"
#include "core/rng.h"
#include "datasets/audio_pool.h"
#include "datasets/data_config.h"
#include "datasets/feature_extraction.h"
#include "datasets/torch_dataset.h"
#include "model/mae.h"
#include "skyear/version.h"
#include "train/checkpoint.h"
#include "train/optimizer.h"
#include "train/train_options.h"

namespace skyear {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

struct Setup {
  std::string manifest;
  std::string scenario_name;
  LoadedConfig config;
  ScenarioConfig scenario;
  MaeOptions model;
  TrainOptions train;
  std::string resolved_yaml;
  std::string config_hash;
};

Setup Resolve(const TrainRequest& r) {
  Setup s;
  s.config = LoadConfig(r.config_file, r.overrides);
  ReadOptions(s.config.root["train"], r.config_file.string(), s.train, "train");
  if (r.epochs) s.train.epochs = *r.epochs;
  if (r.seed) s.train.seed = *r.seed;
  if (!r.model_preset.empty()) s.train.model_preset = r.model_preset;
  s.train.Validate();
  const fs::path preset = r.config_file.parent_path() / "model" / (s.train.model_preset + ".yaml");
  std::error_code ec;
  if (!fs::is_regular_file(preset, ec))
    throw ConfigError("--model '" + s.train.model_preset + "': no preset file " + preset.string());
  ReadOptions(LoadYamlFile(preset), preset.string(), s.model);
  ReadOptions(s.config.root["model"], r.config_file.string(), s.model, "model");
  if (r.mask_ratio) s.model.mask_ratio = *r.mask_ratio;
  s.model.Validate();
  s.scenario_name = r.scenario.empty() ? s.train.scenario : r.scenario;
  if (s.scenario_name.empty()) throw ConfigError("--scenario: expected a scenario name (e.g. desert, forest)");
  s.scenario = s.config.LoadScenario(s.scenario_name);
  s.manifest = !r.manifest.empty() ? r.manifest
               : s.train.manifest.empty() ? std::string()
                                          : (r.config_file.parent_path() / s.train.manifest).string();
  if (s.manifest.empty()) throw ConfigError("--manifest: expected the corpus manifest CSV (or train.manifest in the config)");
  YAML::Node root = YAML::Load(s.config.ResolvedYaml(&s.scenario));
  root["model_resolved"] = OptionsToYaml(s.model);
  root["train_resolved"] = OptionsToYaml(s.train);
  root["manifest"] = s.manifest;
  s.resolved_yaml = YamlToString(root);
  // The identity of a run: everything but the epoch budget and the file names.
  YAML::Node id = YAML::Clone(root);
  id["train_resolved"]["epochs"] = 0;
  id.remove("config_file");
  id.remove("overrides");
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(HashString(YamlToString(id))));
  s.config_hash = hex;
  return s;
}

// loss.png: train and validation loss per epoch (log scale) and the learning rate.
void WriteLossPlot(const fs::path& png, const std::vector<EpochRecord>& history, const std::string& describe) {
  if (!PlottingAvailable()) return;
  PlotSeries train{"train loss", {}, {}}, val{"validation loss", {}, {}}, lr{"learning rate", {}, {}, "lines"};
  for (const auto& e : history) {
    train.x.push_back(e.epoch);
    train.y.push_back(e.train_loss);
    val.x.push_back(e.epoch);
    val.y.push_back(e.val_loss);
    lr.x.push_back(e.epoch);
    lr.y.push_back(e.lr);
  }
  Figure f;
  f.title = describe;
  f.height = 700;
  f.panels.push_back({"loss", "epoch", "per-patch MSE (normalised)", true, {train, val}});
  f.panels.push_back({"learning rate (end of epoch)", "epoch", "lr", false, {lr}});
  try {
    WritePlotPng(png, f);
  } catch (const OutputError& e) {
    spdlog::warn("{}", e.what());
  }
}

// Adds <run>/train.log to the default logger for the duration of a run.
class ScopedRunLog {
 public:
  explicit ScopedRunLog(const fs::path& file)
      : sink_(std::make_shared<spdlog::sinks::basic_file_sink_mt>(file.string(), false)) {
    sink_->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] %v");
    spdlog::default_logger()->sinks().push_back(sink_);
  }
  ~ScopedRunLog() {
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }

 private:
  spdlog::sink_ptr sink_;
};

torch::Tensor MaskNoise(uint64_t seed, int64_t step, int64_t batch, int64_t patches) {
  at::Generator gen = at::detail::createCPUGenerator(DeriveSeed(seed, {HashString("mask-noise"), static_cast<uint64_t>(step)}));
  return torch::rand({batch, patches}, gen);
}

double ValidationLoss(Mae& mae, const std::shared_ptr<const TrainingMixer>& mixer,
                      const std::shared_ptr<const LogMel>& frontend, const TrainOptions& t) {
  torch::NoGradGuard no_grad;
  auto loader = MakeBatchLoader(MixerDataset(mixer, frontend, t.validation_samples, 0), t.batch_size, t.workers);
  double sum = 0;
  int64_t n = 0, b = 0;
  for (auto& batch : *loader) {
    const int64_t size = batch.data.size(0);
    const auto noise = MaskNoise(static_cast<uint64_t>(t.seed) ^ 0x5eedULL, -1 - b++, size, mae.sizes().num_patches);
    sum += mae.Loss(batch.data, noise).item<double>() * size;
    n += size;
  }
  return sum / n;
}

}  // namespace

TrainResult Train(const TrainRequest& request) {
  // Training runs the TorchScript methods in the plain interpreter: the optimising graph
  // executor (profiling, differentiable subgraphs) made a ref-preset step ~15% slower here
  // (51 vs 59 samples/s, bench/train_bench with SKYEAR_JIT_OPT=1 vs 0).
  torch::jit::setGraphExecutorOptimize(false);
  const Setup s = Resolve(request);
  const TrainOptions& t = s.train;
  fs::path out = request.out;
  if (out.empty()) {
    char name[128];
    std::snprintf(name, sizeof name, "%s_%s_rho%.2f", s.scenario.name.c_str(), t.model_preset.c_str(), s.model.mask_ratio);
    out = fs::path("checkpoints") / name;
  }
  std::error_code ec;
  const bool has_last = fs::exists(out / "last" / "state.json", ec) || fs::exists(out / "last.old", ec);
  if (has_last && !request.resume)
    throw ConfigError(out.string() + ": holds a checkpoint; pass --resume to continue it or choose a new --out");
  if (request.resume && !has_last) spdlog::info("train: --resume, but {} holds no checkpoint: starting afresh", out.string());

  // Data: the scenario's recordings, split by recording; validation mixes use held-out ones.
  const Corpus corpus = LoadManifest(s.manifest).ForScenario(s.scenario.name);
  const CorpusSplit split = SplitByRecording(corpus.entries, s.config.data.corpus.split);
  const int sr = s.config.data.frontend.stft.sample_rate;
  const auto& co = s.config.data.corpus;
  const auto train_uav = EntriesOfRole(split.train, Role::kUav), train_amb = EntriesOfRole(split.train, Role::kAmbience);
  const auto val_uav = EntriesOfRole(split.validation, Role::kUav), val_amb = EntriesOfRole(split.validation, Role::kAmbience);
  if (val_uav.empty() || val_amb.empty())
    throw InputError(s.manifest + ": scenario " + s.scenario.name +
                     " has too few recordings to hold out validation ones (needs >= 2 recording groups each of UAV and ambience)");
  spdlog::info("train: loading {} UAV + {} ambience training and {} + {} validation recordings", train_uav.size(),
               train_amb.size(), val_uav.size(), val_amb.size());
  const AudioPool uav(train_uav, sr, co, request.threads), amb(train_amb, sr, co, request.threads);
  const AudioPool vuav(val_uav, sr, co, request.threads), vamb(val_amb, sr, co, request.threads);
  MixerOptions mo = s.config.data.mixer;
  mo.seed = static_cast<int64_t>(DeriveSeed(static_cast<uint64_t>(mo.seed), {static_cast<uint64_t>(t.seed)}));
  const int64_t clip = s.config.data.frontend.ClipSamples();
  const double fs_db = s.config.array.full_scale_db_spl;
  auto mixer = std::make_shared<const TrainingMixer>(uav, amb, s.scenario, fs_db, mo, clip);
  MixerOptions vmo = mo;
  vmo.seed = static_cast<int64_t>(DeriveSeed(static_cast<uint64_t>(mo.seed), {HashString("validation")}));
  auto val_mixer = std::make_shared<const TrainingMixer>(vuav, vamb, s.scenario, fs_db, vmo, clip);
  auto frontend = std::make_shared<const LogMel>(s.config.data.frontend);
  const PatchGrid grid = PatchGrid::From(s.config.data.frontend, s.config.data.patch);

  EnsureDirectory(out);
  ScopedRunLog run_log(out / "train.log");
  CheckpointState state;
  // A crash between the two renames of WriteCheckpointDir leaves the previous copy as last.old.
  const fs::path last = fs::exists(out / "last" / "state.json", ec) ? out / "last" : out / "last.old";
  if (request.resume && has_last) {
    state = ReadCheckpointState(last, s.config_hash);
  } else {
    // Input normalisation from training mixes far from the epoch indices.
    const FeatureStore norm = FeaturesFromMixer(*frontend, *mixer, int64_t{1} << 40, t.norm_samples, request.threads);
    state.norm_mean = norm.norm_mean;
    state.norm_std = norm.norm_std;
  }
  state.config_hash = s.config_hash;
  Mae mae(s.model, grid, state.norm_mean, state.norm_std, DeriveSeed(static_cast<uint64_t>(t.seed), {HashString("init")}));

  const auto optimizer_ptr = MakeOptimizer(mae, t);
  torch::optim::AdamW& optimizer = *optimizer_ptr;

  if (request.resume && has_last) {
    mae.LoadStateFrom(LoadModule(last / "model.pt"));
    try {
      torch::serialize::InputArchive archive;
      archive.load_from((last / "optimizer.pt").string());
      optimizer.load(archive);
    } catch (const c10::Error& e) {
      throw InputError((last / "optimizer.pt").string() + ": corrupt optimiser state (" + e.what_without_backtrace() + ")");
    }
    spdlog::info("train: resumed {} at epoch {} (step {})", last.string(), state.epoch, state.step);
  }
  WriteTextFileAtomic(out / "config.yaml", s.resolved_yaml);

  TrainResult result;
  result.out = out;
  char desc[512];
  std::snprintf(desc, sizeof desc, "scenario %s, model %s (rho %.2f, %lld parameters), seed %lld, corpus %s, config %s",
                s.scenario.name.c_str(), t.model_preset.c_str(), s.model.mask_ratio,
                static_cast<long long>(mae.NumParameters()), static_cast<long long>(t.seed), s.manifest.c_str(),
                request.config_file.string().c_str());
  result.describe = desc;
  spdlog::info("train: {}", result.describe);
  const int64_t spe = t.steps_per_epoch();
  std::vector<torch::Tensor> params;
  for (const auto& p : mae.module().parameters(true)) params.push_back(p);
  bool stop = state.epoch >= t.epochs;
  result.already_complete = stop;
  while (!stop) {
    const int epoch = state.epoch;  // 0-based index of the epoch being trained
    const auto start = std::chrono::steady_clock::now();
    auto loader = MakeBatchLoader(MixerDataset(mixer, frontend, spe * t.batch_size, epoch), t.batch_size, t.workers);
    Progress progress("epoch " + std::to_string(epoch + 1) + "/" + std::to_string(t.epochs), spe);
    double loss_sum = 0, lr = 0;
    int64_t b = 0;
    for (auto& batch : *loader) {
      const int64_t step = state.step;
      lr = LearningRateAt(t, step);
      SetLearningRate(optimizer, lr);
      const auto noise = MaskNoise(static_cast<uint64_t>(t.seed), step, batch.data.size(0), mae.sizes().num_patches);
      optimizer.zero_grad();
      const auto loss = mae.Loss(batch.data, noise);
      loss.backward();
      if (t.clip_grad_norm > 0) torch::nn::utils::clip_grad_norm_(params, t.clip_grad_norm);
      optimizer.step();
      const double l = loss.item<double>();
      if (!std::isfinite(l)) throw Error("train: loss became " + std::to_string(l) + " at step " + std::to_string(step));
      loss_sum += l;
      ++state.step;
      progress.Update(++b);
    }
    progress.Finish();
    EpochRecord rec;
    rec.epoch = epoch + 1;
    rec.step = state.step;
    rec.lr = lr;
    rec.train_loss = loss_sum / std::max<int64_t>(1, b);
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rec.samples_per_s = b * t.batch_size / rec.seconds;
    rec.val_loss = ValidationLoss(mae, val_mixer, frontend, t);
    state.history.push_back(rec);
    state.epoch = epoch + 1;
    const bool improved = rec.val_loss < state.best_val_loss;
    if (improved) {
      state.best_val_loss = rec.val_loss;
      state.best_epoch = rec.epoch;
      state.epochs_without_improvement = 0;
    } else {
      ++state.epochs_without_improvement;
    }
    spdlog::info("epoch {}/{}: train_loss {:.4f} val_loss {:.4f} lr {:.3g} {:.1f} samples/s{}", rec.epoch, t.epochs,
                 rec.train_loss, rec.val_loss, rec.lr, rec.samples_per_s, improved ? " (best)" : "");
    if (improved) WriteCheckpointDir(out, "best", mae, nullptr, state);
    WriteCheckpointDir(out, "last", mae, &optimizer, state);
    std::string lines;
    for (const auto& e : state.history) lines += EpochRecordJson(e) + "\n";
    WriteTextFileAtomic(out / "metrics.jsonl", lines);
    WriteLossPlot(out / "loss.png", state.history, result.describe);
    if (t.early_stop_patience > 0 && state.epochs_without_improvement >= t.early_stop_patience) {
      result.early_stopped = true;
      stop = true;
    }
    if (state.epoch >= t.epochs) stop = true;
  }
  result.history = state.history;
  result.best_epoch = state.best_epoch;
  result.best_val_loss = state.best_val_loss;
  return result;
}

}  // namespace skyear
