// Sentinel cost per 0.96 s clip on one thread, frontend included: log-Mel of the clip by the
// C++ frontend, then the exported model's D_re (all score passes). The model is the file in
// $SKYEAR_BENCH_MODEL (an export of the `small` preset for the figure).
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "core/rng.h"
#include "runtime/exported_model.h"
#include "runtime/sentinel.h"

namespace skyear {
namespace {

ExportedModel& Model() {
  static ExportedModel* model = [] {
    const char* path = std::getenv("SKYEAR_BENCH_MODEL");
    if (!path) throw std::runtime_error("set SKYEAR_BENCH_MODEL to an exported model (skyear export)");
    return new ExportedModel(ExportedModel::Load(path));
  }();
  return *model;
}

void BM_SentinelClip(benchmark::State& state) {
  at::set_num_threads(1);
  ExportedModel& model = Model();
  const LogMel frontend(model.metadata().frontend);
  const int64_t clip = model.metadata().frontend.ClipSamples();
  Rng rng(1);
  std::vector<float> wave(clip);
  for (auto& v : wave) v = static_cast<float>(0.05 * (rng.Uniform() - 0.5));
  torch::Tensor x = torch::empty({1, model.metadata().frontend.mel.n_mels, model.metadata().frontend.n_frames});
  for (auto _ : state) {
    frontend.ComputeClip(wave.data(), x.data_ptr<float>());
    benchmark::DoNotOptimize(model.Score(x)[0].item<float>());
  }
  state.SetLabel(model.metadata().scenario + " rho " + std::to_string(model.metadata().mask_ratio) + " " +
                 model.metadata().score_mode);
}
BENCHMARK(BM_SentinelClip)->Unit(benchmark::kMillisecond);

// The streaming path as `skyear detect` runs it: 10 s of audio in 0.1 s chunks, per clip.
void BM_SentinelStream(benchmark::State& state) {
  at::set_num_threads(1);
  ExportedModel& model = Model();
  const int rate = model.metadata().frontend.stft.sample_rate;
  Rng rng(2);
  std::vector<float> wave(static_cast<size_t>(10 * rate));
  for (auto& v : wave) v = static_cast<float>(0.05 * (rng.Uniform() - 0.5));
  int64_t clips = 0;
  for (auto _ : state) {
    Sentinel s(model, SentinelOptions{});
    for (size_t i = 0; i < wave.size(); i += rate / 10) {
      s.AcceptWaveform(rate, wave.data() + i, std::min<int64_t>(rate / 10, wave.size() - i));
      s.Decode();
    }
    clips += s.windows_scored();
  }
  state.counters["clips_per_s"] = benchmark::Counter(static_cast<double>(clips), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SentinelStream)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace skyear

// main(): bench/tuned_allocator_main.cpp.
