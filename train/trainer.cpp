// The MAE trainer (see trainer.h). Every random draw is a function of (seed, step): batch
// b of epoch e holds mixer samples e * samples_per_epoch + b * batch .. and its mask noise
// comes from a generator seeded by (seed, global step), one row per sample of the global
// batch. A checkpoint at the end of an epoch therefore resumes to bit-identical weights.
//
// Data-parallel (--distributed), rank r of W trains on rows r * B/W .. (r + 1) * B/W - 1 of
// every global batch, with the same rows of the same mask noise, so a sample gets the same
// clip and mask whichever rank draws it; the per-rank losses are scaled by 1/W before the
// backward pass and the gradients summed over the ranks, which gives the gradient of the
// global batch mean. All ranks then clip and step identically; rank 0 writes the run folder.
#include "train/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <optional>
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
#include "datasets/foreground.h"
#include "train/torch_dataset.h"
#include "model/mae.h"
#include "runtime/score_precision.h"
#include "skyear/version.h"
#include "train/checkpoint.h"
#include "train/distributed.h"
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
  s.train.foreground.Validate(s.config.data.frontend.stft.sample_rate);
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
  if (!r.init_from.empty()) root["init_from"] = fs::absolute(r.init_from).lexically_normal().string();
  s.resolved_yaml = YamlToString(root);
  // The identity of a run: everything but the epoch budget, the file names and the numerics
  // (a resume in other numerics than the checkpoint's is refused by Train with its own message).
  YAML::Node id = YAML::Clone(root);
  id["train_resolved"]["epochs"] = 0;
  id["train_resolved"]["precision"] = "";
  if (id["config"]["train"]["precision"]) id["config"]["train"]["precision"] = "";
  id.remove("config_file");
  id.remove("overrides");
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(HashString(YamlToString(id))));
  s.config_hash = hex;
  return s;
}

// loss.png: train and validation loss per epoch (log scale) and the learning rate.
// Returns false (after a warning) when it could not be drawn; the numbers are in metrics.jsonl.
bool WriteLossPlot(const fs::path& png, const std::vector<EpochRecord>& history, const std::string& describe) {
  if (!PlottingAvailable()) return false;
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
  return WritePlotOrWarn(png, f);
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

// Clips of the mixer at the listed sample indices, in order (MixerDataset's clips for a
// shard of the sample range): data is the encoder's input, target the clean clip. With a
// foreground (train.foreground), clip i's sound is added to the input only; without, the
// two are the same tensor.
class MixerIndexDataset : public torch::data::datasets::Dataset<MixerIndexDataset, torch::data::Example<>> {
 public:
  MixerIndexDataset(std::shared_ptr<const TrainingMixer> mixer, std::shared_ptr<const LogMel> frontend,
                    std::shared_ptr<const SyntheticForeground> foreground, std::vector<uint64_t> indices)
      : mixer_(std::move(mixer)), frontend_(std::move(frontend)), foreground_(std::move(foreground)), indices_(std::move(indices)) {}
  torch::data::Example<> get(size_t i) override {
    const uint64_t index = indices_.at(i);
    auto wave = mixer_->Sample(index);
    const torch::Tensor clean = Features(wave);
    if (!foreground_) return {clean, clean};
    if (foreground_->AddTo(index, wave).empty()) return {clean, clean};
    return {Features(wave), clean};
  }
  torch::optional<size_t> size() const override { return indices_.size(); }

 private:
  torch::Tensor Features(const std::vector<float>& wave) const {
    const auto& f = frontend_->options();
    torch::Tensor x = torch::empty({f.mel.n_mels, f.n_frames}, torch::kFloat32);
    frontend_->ComputeClip(wave.data(), x.data_ptr<float>());
    return x;
  }
  std::shared_ptr<const TrainingMixer> mixer_;
  std::shared_ptr<const LogMel> frontend_;
  std::shared_ptr<const SyntheticForeground> foreground_;
  std::vector<uint64_t> indices_;
};

// Ranks other than 0 log warnings and errors only: one progress report per job.
class ScopedQuietLog {
 public:
  explicit ScopedQuietLog(bool quiet) : previous_(spdlog::default_logger()->level()) {
    if (quiet && previous_ < spdlog::level::warn) spdlog::default_logger()->set_level(spdlog::level::warn);
  }
  ~ScopedQuietLog() { spdlog::default_logger()->set_level(previous_); }

 private:
  spdlog::level::level_enum previous_;
};

// Validation batches are those of a single process (batch_size clips each, the last one
// possibly short); rank r of W scores batches r, r + W, ... and the sums are all-reduced.
double ValidationLoss(Mae& mae, const std::shared_ptr<const TrainingMixer>& mixer,
                      const std::shared_ptr<const LogMel>& frontend,
                      const std::shared_ptr<const SyntheticForeground>& foreground, const TrainOptions& t,
                      Communicator* comm) {
  torch::NoGradGuard no_grad;
  const int rank = comm ? comm->rank() : 0, world = comm ? comm->world_size() : 1;
  const int64_t batch = t.batch_size, count = t.validation_samples, batches = (count + batch - 1) / batch;
  std::vector<uint64_t> indices;
  for (int64_t g = rank; g < batches; g += world)
    for (int64_t i = g * batch; i < std::min((g + 1) * batch, count); ++i) indices.push_back(static_cast<uint64_t>(i));
  double sum = 0;
  int64_t n = 0, k = 0;
  if (!indices.empty()) {
    auto loader = MakeBatchLoader(MixerIndexDataset(mixer, frontend, foreground, std::move(indices)), batch, t.workers);
    for (auto& b : *loader) {
      const int64_t size = b.data.size(0), global_batch = rank + k++ * world;
      const auto noise = MaskNoise(static_cast<uint64_t>(t.seed) ^ 0x5eedULL, -1 - global_batch, size, mae.sizes().num_patches);
      sum += mae.Loss(b.data, b.target, noise).item<double>() * size;
      n += size;
    }
  }
  if (comm) {
    auto sums = torch::tensor(std::vector<double>{sum, static_cast<double>(n)}, torch::dtype(torch::kFloat64));
    comm->AllReduceSum({sums}, "validation loss all-reduce");
    sum = sums[0].item<double>();
    n = static_cast<int64_t>(sums[1].item<double>());
  }
  return sum / n;
}

// The run's processes: this one's rank, the communicator when distributed.
struct Ranks {
  DistributedEnv env;
  std::unique_ptr<Communicator> comm;
  int64_t local_batch = 0;
  bool writer() const { return env.rank == 0; }  // only rank 0 writes the run folder and logs progress
};

Ranks JoinRanks(const TrainRequest& request, const TrainOptions& t) {
  Ranks r;
  if (request.distributed) {
    request.distributed_options.Validate();
    r.env = ReadDistributedEnv();
    if (t.batch_size % r.env.world_size != 0)
      throw ConfigError("train.batch_size: the global batch (" + std::to_string(t.batch_size) +
                        ") must be a multiple of WORLD_SIZE (" + std::to_string(r.env.world_size) + ")");
  } else if (const char* w = std::getenv("WORLD_SIZE"); w && std::string(w) != "1") {
    spdlog::warn("train: WORLD_SIZE={} is set but --distributed is not: this process trains alone", w);
  }
  r.local_batch = t.batch_size / r.env.world_size;
  return r;
}

// The output folder and whether it holds a checkpoint to resume.
struct RunFolder {
  fs::path out;
  bool resuming = false;
  fs::path last;  // the checkpoint to resume (last/, or last.old after a crash between renames)
};

RunFolder OpenRunFolder(const TrainRequest& request, const Setup& s) {
  RunFolder f;
  f.out = request.out;
  if (f.out.empty()) {
    char name[128];
    std::snprintf(name, sizeof name, "%s_%s_rho%.2f", s.scenario.name.c_str(), s.train.model_preset.c_str(), s.model.mask_ratio);
    f.out = fs::path("checkpoints") / name;
  }
  std::error_code ec;
  const bool has_last = fs::exists(f.out / "last" / "state.json", ec) || fs::exists(f.out / "last.old", ec);
  if (has_last && !request.resume)
    throw ConfigError(f.out.string() + ": holds a checkpoint; pass --resume to continue it or choose a new --out");
  if (request.resume && !has_last) spdlog::info("train: --resume, but {} holds no checkpoint: starting afresh", f.out.string());
  f.resuming = request.resume && has_last;
  // A crash between the two renames of WriteCheckpointDir leaves the previous copy as last.old.
  f.last = fs::exists(f.out / "last" / "state.json", ec) ? f.out / "last" : f.out / "last.old";
  return f;
}

// The training and validation mixes of the scenario: its recordings split by recording
// group, validation mixes from the held-out groups.
struct TrainingData {
  std::unique_ptr<AudioPool> uav, amb, val_uav, val_amb;
  std::shared_ptr<const TrainingMixer> mixer, val_mixer;
  std::shared_ptr<const SyntheticForeground> foreground, val_foreground;  // null: train.foreground off
  std::shared_ptr<const LogMel> frontend;
  PatchGrid grid;
};

TrainingData LoadTrainingData(const Setup& s, int threads) {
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
  TrainingData d;
  d.uav = std::make_unique<AudioPool>(train_uav, sr, co, threads);
  d.amb = std::make_unique<AudioPool>(train_amb, sr, co, threads);
  d.val_uav = std::make_unique<AudioPool>(val_uav, sr, co, threads);
  d.val_amb = std::make_unique<AudioPool>(val_amb, sr, co, threads);
  MixerOptions mo = s.config.data.mixer;
  mo.seed = static_cast<int64_t>(DeriveSeed(static_cast<uint64_t>(mo.seed), {static_cast<uint64_t>(s.train.seed)}));
  const int64_t clip = s.config.data.frontend.ClipSamples();
  const double fs_db = s.config.array.full_scale_db_spl;
  d.mixer = std::make_shared<const TrainingMixer>(*d.uav, *d.amb, s.scenario, fs_db, mo, clip);
  MixerOptions vmo = mo;
  vmo.seed = static_cast<int64_t>(DeriveSeed(static_cast<uint64_t>(mo.seed), {HashString("validation")}));
  d.val_mixer = std::make_shared<const TrainingMixer>(*d.val_uav, *d.val_amb, s.scenario, fs_db, vmo, clip);
  if (s.train.foreground.enabled()) {
    d.foreground = std::make_shared<const SyntheticForeground>(s.train.foreground, sr, static_cast<uint64_t>(s.train.seed));
    d.val_foreground = std::make_shared<const SyntheticForeground>(
        s.train.foreground, sr, DeriveSeed(static_cast<uint64_t>(s.train.seed), {HashString("validation")}));
  }
  d.frontend = std::make_shared<const LogMel>(s.config.data.frontend);
  d.grid = PatchGrid::From(s.config.data.frontend, s.config.data.patch);
  return d;
}

// The state a run starts from: a checkpoint to resume, or a fresh state whose input
// normalisation comes from the parent run (--init-from) or from training mixes far from the
// epoch indices. Rank 0 decides; the others receive it.
CheckpointState StartingState(const Setup& s, const RunFolder& folder, const TrainingData& data,
                              const std::optional<TrainedModelInfo>& parent, const Ranks& ranks, int threads) {
  CheckpointState state;
  if (folder.resuming) {
    state = ReadCheckpointState(folder.last, s.config_hash);
  } else if (parent) {
    // The parent's weights were learned against its normalisation: keep it, so the first
    // layer sees the new drone's inputs on the scale it knows (both corpora are levelled to
    // the scenario's dB SPL, so the statistics differ little anyway).
    state.norm_mean = parent->state.norm_mean;
    state.norm_std = parent->state.norm_std;
    state.parent_run = fs::absolute(parent->weights_dir).lexically_normal().string();
    state.parent_config_hash = parent->state.config_hash;
  } else if (ranks.writer()) {
    const FeatureStore norm =
        FeaturesFromMixer(*data.frontend, *data.mixer, int64_t{1} << 40, s.train.norm_samples, threads);
    state.norm_mean = norm.norm_mean;
    state.norm_std = norm.norm_std;
  }
  if (ranks.comm) {
    // Every rank must start from rank 0's checkpoint (a shared --out) and statistics.
    auto head = torch::tensor(std::vector<double>{folder.resuming ? 1.0 : 0.0, static_cast<double>(state.epoch),
                                                  static_cast<double>(state.step), state.norm_mean, state.norm_std},
                              torch::dtype(torch::kFloat64));
    const auto mine = head.clone();
    ranks.comm->Broadcast({head}, "start-up state broadcast");
    if (!torch::equal(head.narrow(0, 0, 3), mine.narrow(0, 0, 3)))
      throw ConfigError("--distributed: rank " + std::to_string(ranks.env.rank) + " sees " +
                        (folder.resuming ? "a checkpoint at epoch " + std::to_string(state.epoch) : std::string("no checkpoint")) +
                        " in " + folder.out.string() + ", rank 0 " +
                        (head[0].item<double>() > 0 ? "one at epoch " + std::to_string(head[1].item<int>()) : "none") +
                        ": --out must be on a filesystem that every rank shares");
    state.norm_mean = head[3].item<double>();
    state.norm_std = head[4].item<double>();
  }
  state.config_hash = s.config_hash;
  return state;
}

// The parent of a fine-tuning run (--init-from), checked against this run's frontend, patch
// grid and architecture: its weights must fit the model being trained.
std::optional<TrainedModelInfo> ReadParentRun(const TrainRequest& request, const Setup& s) {
  if (request.init_from.empty()) return std::nullopt;
  TrainedModelInfo parent = ReadTrainedModelInfo(request.init_from);
  const std::string where = "--init-from " + request.init_from.string();
  const std::string mine = OptionsToString(s.config.data.frontend), theirs = OptionsToString(parent.frontend);
  if (mine != theirs)
    throw ConfigError(where + ": the run was trained with another frontend:\n" + theirs + "this run's (" +
                      s.config.file.string() + ") is:\n" + mine + "fine-tuning needs the same log-Mel input");
  if (parent.patch.size != s.config.data.patch.size)
    throw ConfigError(where + ": patch.size " + std::to_string(parent.patch.size) + ", this run's is " +
                      std::to_string(s.config.data.patch.size) + " (another patch grid)");
  MaeOptions a = parent.model, b = s.model;
  a.mask_ratio = b.mask_ratio;  // the masking ratio and the scoring may change; the architecture may not
  a.top_k_percent = b.top_k_percent;
  a.score_mode = b.score_mode;
  a.score_space = b.score_space;
  a.score_norm = b.score_norm;
  if (a.norm_pix_loss != b.norm_pix_loss)
    throw ConfigError(where + ": the run predicts " + (a.norm_pix_loss ? "per-patch-normalised targets" : "pixel targets") +
                      " (model.norm_pix_loss " + (a.norm_pix_loss ? "true" : "false") + "), this run " +
                      (b.norm_pix_loss ? "per-patch-normalised" : "pixel") + " targets; fine-tune with --set model.norm_pix_loss=" +
                      (a.norm_pix_loss ? "true" : "false"));
  if (OptionsToString(a) != OptionsToString(b))
    throw ConfigError(where + ": model preset " + parent.model_preset + " has another architecture than " +
                      s.train.model_preset + ":\n" + OptionsToString(parent.model) + "this run's:\n" +
                      OptionsToString(s.model) + "use --model " + parent.model_preset);
  spdlog::info("train: fine-tuning from {} (all weights; its input normalisation mean {:.2f} dB, std {:.2f} dB kept)",
               parent.Describe(), parent.state.norm_mean, parent.state.norm_std);
  return parent;
}

// The optimiser's state of a resumed run.
void LoadOptimizerState(torch::optim::AdamW& optimizer, const fs::path& file) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(file.string());
    optimizer.load(archive);
  } catch (const c10::Error& e) {
    throw InputError(file.string() + ": corrupt optimiser state (" + e.what_without_backtrace() + ")");
  }
}

// One epoch of steps over this rank's rows of every global batch. Returns the mean loss
// and the last learning rate; advances state.step.
struct EpochSteps {
  double loss_sum = 0, lr = 0, step_seconds = 0;
  int64_t batches = 0;
};

EpochSteps TrainOneEpoch(Mae& mae, torch::optim::AdamW& optimizer, std::vector<torch::Tensor>& params,
                         const TrainingData& data, const TrainOptions& t, const Ranks& ranks, ScorePrecision precision,
                         CheckpointState& state) {
  const int epoch = state.epoch;  // 0-based index of the epoch being trained
  const int rank = ranks.env.rank, world = ranks.env.world_size;
  const int64_t local_batch = ranks.local_batch, spe = t.steps_per_epoch();
  Communicator* comm = ranks.comm.get();
  // This rank's rows of every global batch of the epoch (all of them on a single process).
  std::vector<uint64_t> indices;
  indices.reserve(static_cast<size_t>(spe * local_batch));
  for (int64_t b = 0; b < spe; ++b)
    for (int64_t j = 0; j < local_batch; ++j)
      indices.push_back(static_cast<uint64_t>((epoch * spe + b) * t.batch_size + rank * local_batch + j));
  auto loader = MakeBatchLoader(MixerIndexDataset(data.mixer, data.frontend, data.foreground, std::move(indices)),
                                  local_batch, t.workers);
  Progress progress("epoch " + std::to_string(epoch + 1) + "/" + std::to_string(t.epochs), spe);
  EpochSteps e;
  for (auto& batch : *loader) {
    const auto step_start = std::chrono::steady_clock::now();
    const int64_t step = state.step;
    e.lr = LearningRateAt(t, step);
    SetLearningRate(optimizer, e.lr);
    const auto noise = MaskNoise(static_cast<uint64_t>(t.seed), step, t.batch_size, mae.sizes().num_patches)
                           .narrow(0, rank * local_batch, local_batch);
    optimizer.zero_grad();
    torch::Tensor loss;
    {
      // Autocast covers the forward pass only; backward runs each op in the dtype it recorded.
      PrecisionScope scope(precision);
      loss = mae.Loss(batch.data, batch.target, noise);
    }
    double l = 0;
    if (comm) {
      // Every rank masks the same number of patches per clip, so the global mean is the
      // mean of the rank means.
      (loss / world).backward();
      std::vector<torch::Tensor> sums;
      for (auto& p : params) {
        if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
        sums.push_back(p.grad());
      }
      const auto global_loss = loss.detach().reshape({1}) / world;
      sums.push_back(global_loss);
      comm->AllReduceSum(sums, "gradient all-reduce at step " + std::to_string(step));
      l = global_loss.item<double>();
    } else {
      loss.backward();
    }
    // Clipping sees the global gradient: every rank holds the same summed one.
    if (t.clip_grad_norm > 0) torch::nn::utils::clip_grad_norm_(params, t.clip_grad_norm);
    optimizer.step();
    if (!comm) l = loss.item<double>();
    if (!std::isfinite(l)) throw Error("train: loss became " + std::to_string(l) + " at step " + std::to_string(step));
    e.loss_sum += l;
    e.step_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start).count();
    ++state.step;
    progress.Update(++e.batches);
  }
  progress.Finish();
  return e;
}

// Records the finished epoch in `state`: history, best epoch, patience. Returns whether the
// validation loss improved.
bool RecordEpoch(CheckpointState& state, const EpochRecord& rec) {
  state.history.push_back(rec);
  state.epoch = rec.epoch;
  if (rec.val_loss < state.best_val_loss) {
    state.best_val_loss = rec.val_loss;
    state.best_epoch = rec.epoch;
    state.epochs_without_improvement = 0;
    return true;
  }
  ++state.epochs_without_improvement;
  return false;
}

// best/ (when improved) and last/ checkpoints, metrics.jsonl and loss.png. Returns whether
// loss.png was drawn; a checkpoint or metrics file that cannot be written throws.
bool WriteEpochOutputs(const fs::path& out, Mae& mae, torch::optim::AdamW& optimizer, const CheckpointState& state,
                       bool improved, const std::string& describe) {
  if (improved) WriteCheckpointDir(out, "best", mae, nullptr, state);
  WriteCheckpointDir(out, "last", mae, &optimizer, state);
  std::string lines;
  for (const auto& e : state.history) lines += EpochRecordJson(e) + "\n";
  WriteTextFileAtomic(out / "metrics.jsonl", lines);
  return WriteLossPlot(out / "loss.png", state.history, describe);
}

}  // namespace

namespace {
// The parts of a resolved run configuration that make the trained model (TrainingDifference).
YAML::Node TrainingView(const YAML::Node& resolved) {
  YAML::Node view;
  for (const char* key : {"frontend", "patch", "corpus", "mixer"})
    if (resolved["config"] && resolved["config"][key]) view["config"][key] = YAML::Clone(resolved["config"][key]);
  for (const char* key : {"array_resolved", "scenario_resolved", "model_resolved", "train_resolved", "init_from"})
    if (resolved[key]) view[key] = YAML::Clone(resolved[key]);
  if (view["train_resolved"]) {
    view["train_resolved"]["epochs"] = 0;
    view["train_resolved"]["precision"] = "";
  }
  return view;
}

std::string FirstDifference(const YAML::Node& a, const YAML::Node& b, const std::string& path) {
  if (!a.IsDefined() || !b.IsDefined()) return a.IsDefined() == b.IsDefined() ? "" : path;
  if (a.IsMap() && b.IsMap()) {
    for (const auto& item : a) {
      const std::string key = item.first.as<std::string>();
      const std::string d = FirstDifference(item.second, b[key], path.empty() ? key : path + "." + key);
      if (!d.empty()) return d;
    }
    for (const auto& item : b) {
      const std::string key = item.first.as<std::string>();
      if (!a[key].IsDefined()) return path.empty() ? key : path + "." + key;
    }
    return "";
  }
  return YamlToString(a) == YamlToString(b) ? "" : path;
}

// The same corpus, however its path was spelled.
bool SameFile(const std::string& a, const std::string& b) {
  if (a == b) return true;
  std::error_code ea, eb;
  const fs::path ca = fs::weakly_canonical(a, ea), cb = fs::weakly_canonical(b, eb);
  return !ea && !eb && ca == cb;
}
}  // namespace

std::string TrainingDifference(const fs::path& run_dir, const TrainRequest& request) {
  const fs::path file = run_dir / "config.yaml";
  YAML::Node trained;
  try {
    trained = YAML::Load(ReadTextFile(file));
  } catch (const std::exception& e) {
    throw InputError(file.string() + ": cannot read the run's configuration (" + e.what() + ")");
  }
  const YAML::Node wanted = YAML::Load(Resolve(request).resolved_yaml);
  const std::string d = FirstDifference(TrainingView(trained), TrainingView(wanted), "");
  if (!d.empty()) return d;
  const std::string m1 = trained["manifest"] ? trained["manifest"].as<std::string>() : "";
  const std::string m2 = wanted["manifest"] ? wanted["manifest"].as<std::string>() : "";
  return SameFile(m1, m2) ? "" : "manifest";
}

TrainResult Train(const TrainRequest& request) {
  // Training runs the TorchScript methods in the plain interpreter: the optimising graph
  // executor (profiling, differentiable subgraphs) made a ref-preset step ~15% slower here
  // (51 vs 59 samples/s, bench/train_bench with SKYEAR_JIT_OPT=1 vs 0).
  torch::jit::setGraphExecutorOptimize(false);
  const Setup s = Resolve(request);
  const TrainOptions& t = s.train;

  // Set-up: ranks, run folder, parent run, data, starting state, model and optimiser.
  Ranks ranks = JoinRanks(request, t);
  const ScopedQuietLog quiet(!ranks.writer());
  if (request.distributed) ranks.comm = std::make_unique<Communicator>(ranks.env, request.distributed_options);
  const RunFolder folder = OpenRunFolder(request, s);
  const std::optional<TrainedModelInfo> parent = folder.resuming ? std::nullopt : ReadParentRun(request, s);
  const TrainingData data = LoadTrainingData(s, request.threads);
  std::optional<ScopedRunLog> run_log;
  if (ranks.writer()) {
    EnsureDirectory(folder.out);
    run_log.emplace(folder.out / "train.log");
  }
  CheckpointState state = StartingState(s, folder, data, parent, ranks, request.threads);
  const PrecisionChoice precision = ChoosePrecision(t.precision, DetectCpuFeatures(), "train.precision");
  if (folder.resuming && state.precision != ToString(precision.precision))
    throw ConfigError("train.precision: " + folder.last.string() + " was trained in " + state.precision + ", this run would go on in " +
                      ToString(precision.precision) + " (" + precision.reason + "); an exact resume needs the same numerics: --set train.precision=" +
                      state.precision);
  state.precision = ToString(precision.precision);
  Mae mae(s.model, data.grid, state.norm_mean, state.norm_std, DeriveSeed(static_cast<uint64_t>(t.seed), {HashString("init")}));
  const auto optimizer_ptr = MakeOptimizer(mae, t);
  torch::optim::AdamW& optimizer = *optimizer_ptr;
  if (folder.resuming) {
    mae.LoadStateFrom(LoadModule(folder.last / "model.pt"));
    LoadOptimizerState(optimizer, folder.last / "optimizer.pt");
    spdlog::info("train: resumed {} at epoch {} (step {})", folder.last.string(), state.epoch, state.step);
  } else if (parent) {
    mae.LoadStateFrom(LoadModule(parent->weights_dir / "model.pt"));
  }
  std::vector<torch::Tensor> params;
  for (const auto& p : mae.module().parameters(true)) params.push_back(p);
  if (ranks.comm) {
    // As DDP: the replicas start from rank 0's parameters and buffers, bit for bit.
    std::vector<torch::Tensor> values = params;
    for (const auto& b : mae.module().buffers(true)) values.push_back(b);
    ranks.comm->Broadcast(values, "initial parameter broadcast");
  }
  if (ranks.writer()) WriteTextFileAtomic(folder.out / "config.yaml", s.resolved_yaml);

  const int world = ranks.env.world_size;
  TrainResult result;
  result.out = folder.out;
  result.rank = ranks.env.rank;
  result.world_size = world;
  char fg[200] = "";
  if (t.foreground.enabled())
    std::snprintf(fg, sizeof fg, ", denoising: synthetic foreground in %.0f%% of clips at %g..%g dB", 100 * t.foreground.probability,
                  t.foreground.snr_min_db, t.foreground.snr_max_db);
  char desc[1100];
  std::snprintf(desc, sizeof desc, "scenario %s, model %s (rho %.2f, %lld parameters)%s, %s steps, seed %lld, corpus %s, config %s%s%s",
                s.scenario.name.c_str(), t.model_preset.c_str(), s.model.mask_ratio,
                static_cast<long long>(mae.NumParameters()), fg, state.precision.c_str(), static_cast<long long>(t.seed), s.manifest.c_str(),
                request.config_file.string().c_str(),
                state.parent_run.empty() ? "" : (", fine-tuned from " + state.parent_run).c_str(),
                ranks.comm ? (", " + std::to_string(world) + " processes x batch " + std::to_string(ranks.local_batch)).c_str()
                           : "");
  result.describe = desc;
  spdlog::info("train: {}", result.describe);
  spdlog::info("train: training steps in {}; weights, gradients and optimiser state in fp32; validation loss in fp32",
               precision.reason);
  if (ranks.comm)
    spdlog::info("train: distributed over {} ranks, global batch {} = {} x {}, timeout {} s, buckets of {} MiB", world,
                 t.batch_size, world, ranks.local_batch, request.distributed_options.timeout_s,
                 request.distributed_options.bucket_mb);

  // Epochs: steps, validation, checkpoint.
  bool stop = state.epoch >= t.epochs;
  result.already_complete = stop;
  while (!stop) {
    const auto start = std::chrono::steady_clock::now();
    const EpochSteps steps = TrainOneEpoch(mae, optimizer, params, data, t, ranks, precision.precision, state);
    EpochRecord rec;
    rec.epoch = state.epoch + 1;
    rec.step = state.step;
    rec.lr = steps.lr;
    rec.train_loss = steps.loss_sum / std::max<int64_t>(1, steps.batches);
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rec.samples_per_s = steps.batches * t.batch_size / rec.seconds;  // the global batch
    rec.step_seconds = steps.step_seconds;
    rec.val_loss = ValidationLoss(mae, data.val_mixer, data.frontend, data.val_foreground, t, ranks.comm.get());
    const bool improved = RecordEpoch(state, rec);
    spdlog::info("epoch {}/{}: train_loss {:.4f} val_loss {:.4f} lr {:.3g} {:.1f} samples/s, steps {:.0f}% of the epoch{}",
                 rec.epoch, t.epochs, rec.train_loss, rec.val_loss, rec.lr, rec.samples_per_s,
                 100 * rec.step_seconds / std::max(1e-9, rec.seconds), improved ? " (best)" : "");
    if (ranks.writer()) result.loss_plot_written = WriteEpochOutputs(folder.out, mae, optimizer, state, improved, result.describe);
    if (t.early_stop_patience > 0 && state.epochs_without_improvement >= t.early_stop_patience) {
      result.early_stopped = true;
      stop = true;
    }
    if (state.epoch >= t.epochs) stop = true;
  }
  // No rank reports success before rank 0 has written the last checkpoint.
  if (ranks.comm) ranks.comm->Barrier("final barrier");
  result.history = state.history;
  result.best_epoch = state.best_epoch;
  result.best_val_loss = state.best_val_loss;
  return result;
}

}  // namespace skyear
