// Training throughput of the MAE, end to end: online mixing of dev recordings, log-Mel,
// data-loader workers, forward, backward, clipping and the AdamW step, batch 64, for the
// `ref` preset (DESIGN.md) at rho 0.1 and 0.75. Threads: --threads style via SKYEAR_THREADS
// (default 2). bench/compare_training.py runs this and the Python peer side by side.
//   SKYEAR_BENCH_MANIFEST (default ../shared/data/dev/manifest.csv beside the checkout)
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/torch.h>

#include <cstdlib>
#include <memory>

#include "core/options.h"
#include "datasets/audio_pool.h"
#include "datasets/data_config.h"
#include "train/torch_dataset.h"
#include "model/mae.h"
#include "train/optimizer.h"

namespace {
using namespace skyear;

struct Data {
  LoadedConfig config;
  ScenarioConfig scenario;
  std::unique_ptr<AudioPool> uav, amb;
  std::shared_ptr<const TrainingMixer> mixer;
  std::shared_ptr<const LogMel> frontend;
};

Data& SharedData() {
  static Data d = [] {
    Data d;
    d.config = LoadConfig(std::string(SKYEAR_SOURCE_DIR) + "/configs/default.yaml");
    d.scenario = d.config.LoadScenario("desert");
    const char* env = std::getenv("SKYEAR_BENCH_MANIFEST");
    const std::string manifest = env ? env : std::string(SKYEAR_SOURCE_DIR) + "/../shared/data/dev/manifest.csv";
    const Corpus c = LoadManifest(manifest).ForScenario("desert");
    d.uav = std::make_unique<AudioPool>(c.OfRole(Role::kUav), 16000, d.config.data.corpus);
    d.amb = std::make_unique<AudioPool>(c.OfRole(Role::kAmbience), 16000, d.config.data.corpus);
    d.mixer = std::make_shared<const TrainingMixer>(*d.uav, *d.amb, d.scenario, 120.0, d.config.data.mixer,
                                                    d.config.data.frontend.ClipSamples());
    d.frontend = std::make_shared<const LogMel>(d.config.data.frontend);
    return d;
  }();
  return d;
}

void BM_TrainStepRef(benchmark::State& state) {
  const char* threads = std::getenv("SKYEAR_THREADS");
  at::set_num_threads(threads ? std::atoi(threads) : 2);
  // As the trainer: the plain interpreter (SKYEAR_JIT_OPT=1 measures the optimising executor).
  const char* jit_opt = std::getenv("SKYEAR_JIT_OPT");
  torch::jit::setGraphExecutorOptimize(jit_opt && std::atoi(jit_opt) != 0);
  Data& d = SharedData();
  MaeOptions o = LoadOptionsFile<MaeOptions>(std::string(SKYEAR_SOURCE_DIR) + "/configs/model/ref.yaml");
  o.mask_ratio = state.range(0) / 100.0;
  Mae mae(o, PatchGrid::From(d.config.data.frontend, d.config.data.patch), -30.0, 10.0, 1);
  TrainOptions t;  // the trainer's AdamW (betas 0.9/0.95, weight decay 0.05 on matrices)
  auto optimizer = MakeOptimizer(mae, t);
  torch::optim::AdamW& opt = *optimizer;
  std::vector<torch::Tensor> params;
  for (const auto& p : mae.module().parameters(true)) params.push_back(p);
  const int64_t batch = 64;
  const char* workers = std::getenv("SKYEAR_BENCH_WORKERS");
  auto loader = MakeBatchLoader(MixerDataset(d.mixer, d.frontend, batch * 100000), batch, workers ? std::atoi(workers) : 2);
  auto it = loader->begin();
  int64_t samples = 0;
  for (auto _ : state) {
    auto& b = *it;
    const auto loss = mae.Loss(b.data, torch::rand({batch, mae.sizes().num_patches}));
    opt.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(params, 1.0);
    opt.step();
    samples += batch;
    ++it;
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_TrainStepRef)->Arg(10)->Arg(75)->Unit(benchmark::kMillisecond)->MinTime(8.0)->UseRealTime();

}  // namespace

// main(): bench/tuned_allocator_main.cpp.
