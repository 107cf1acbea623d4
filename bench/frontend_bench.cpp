// Benchmarks of the log-Mel frontend: one 0.96 s clip (15360 samples at 16 kHz) to a
// [64 x 96] log-Mel on one thread, for both mel scales. Compared with torchaudio by
// bench/compare_frontend.py, which runs this binary and the Python peer in the same run.
#include <benchmark/benchmark.h>

#include <vector>

#include "core/rng.h"
#include "frontend/log_mel.h"

namespace {

std::vector<float> NoiseClip(const skyear::FrontendOptions& o) {
  skyear::Rng rng(1);
  std::vector<float> x(o.ClipSamples());
  for (auto& v : x) v = static_cast<float>(0.1 * rng.Normal());
  return x;
}

void BM_LogMelClip(benchmark::State& state, const char* scale, const char* norm) {
  skyear::FrontendOptions o;
  o.mel.mel_scale = scale;
  o.mel.norm = norm;
  const skyear::LogMel frontend(o);
  const auto x = NoiseClip(o);
  std::vector<float> out(static_cast<size_t>(o.mel.n_mels) * o.n_frames);
  for (auto _ : state) {
    frontend.ComputeClip(x.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["clips_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_LogMelClip, htk, "htk", "none")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_LogMelClip, slaney, "slaney", "slaney")->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
