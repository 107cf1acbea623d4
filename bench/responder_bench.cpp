// Benchmarks of one Responder observation on one thread: GCC-PHAT of the M = 7 mics of
// circular7 over a 0.5 s window at 48 kHz, then the least-squares DoA. Also the two parts
// alone, the interpolation settings, the ray intersection of 80 observations, and one whole
// Responder::Observe from a RingBuffer (window read, noise estimate, GCC, DoA, world frame)
// for each weighting over the 0.5 s window (goal: <= 2 ms) and over the default 1 s
// window (the triggering clip), and the background noise estimate's cost per block.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "audio/array.h"
#include "core/options.h"
#include "core/rng.h"
#include "runtime/doa.h"
#include "runtime/gcc_phat.h"
#include "runtime/localizer.h"
#include "runtime/responder.h"
#include "runtime/ring_buffer.h"

namespace {

constexpr int kWindow = 24000;  // 0.5 s at 48 kHz

skyear::ArrayConfig Circular7() {
  skyear::ArrayConfig a;
  a.mics.push_back({0.0, 0.0, 0.02});
  for (int i = 0; i < 6; ++i) a.mics.push_back({0.1 * std::cos(i * M_PI / 3), 0.1 * std::sin(i * M_PI / 3), 0.0});
  return a;
}

// A source ahead and below, integer-sample delays, white noise at 0 dB per mic.
std::vector<std::vector<float>> Observation(const skyear::ArrayConfig& array) {
  skyear::Rng rng(1);
  std::vector<float> source(kWindow + 64);
  for (auto& v : source) v = static_cast<float>(rng.Normal());
  const double ux = 0.6, uz = -0.8;
  std::vector<std::vector<float>> x(array.mics.size(), std::vector<float>(kWindow));
  for (size_t m = 0; m < x.size(); ++m) {
    const double delay = -(array.mics[m][0] * ux + array.mics[m][2] * uz) / array.speed_of_sound * array.sample_rate;
    const int shift = static_cast<int>(std::lround(delay));
    for (int i = 0; i < kWindow; ++i) x[m][i] = source[32 + i - shift] + static_cast<float>(rng.Normal());
  }
  return x;
}

void BM_Observation(benchmark::State& state, int upsample) {
  const skyear::ArrayConfig array = Circular7();
  skyear::GccPhatOptions options;
  options.upsample = upsample;
  skyear::GccPhat gcc(array, kWindow, options);
  const auto x = Observation(array);
  std::vector<const float*> channels;
  for (const auto& c : x) channels.push_back(c.data());
  std::vector<skyear::TdoaEstimate> tdoas;
  std::vector<double> seconds(array.mics.size());
  for (auto _ : state) {
    gcc.Compute(channels, tdoas);
    for (size_t m = 0; m < tdoas.size(); ++m) seconds[m] = tdoas[m].tdoa_s;
    const skyear::DoaEstimate doa = skyear::EstimateDoa(array, seconds);
    benchmark::DoNotOptimize(doa.u.data());
  }
  state.counters["observations_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["fft_size"] = gcc.fft_size();
}

void BM_DoaOnly(benchmark::State& state) {
  const skyear::ArrayConfig array = Circular7();
  std::vector<double> seconds = {0, -1e-4, -5e-5, 5e-5, 1e-4, 5e-5, -5e-5};
  for (auto _ : state) {
    const skyear::DoaEstimate doa = skyear::EstimateDoa(array, seconds);
    benchmark::DoNotOptimize(doa.u.data());
  }
}

void BM_IntersectRays(benchmark::State& state) {
  skyear::Rng rng(2);
  std::vector<skyear::Ray> rays(state.range(0));
  for (auto& ray : rays) {
    ray.origin = {rng.Uniform(-60, 60), rng.Uniform(-60, 60), 15.0};
    ray.direction = (Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()) - ray.origin).normalized();
  }
  for (auto _ : state) {
    const skyear::LocalizationResult r = skyear::IntersectRays(rays);
    benchmark::DoNotOptimize(r.position.data());
  }
}

// 3 s of a source ahead and below (integer-sample delays) over white noise at 0 dB per
// mic, in a ring buffer.
void WriteSourceInNoise(const skyear::ArrayConfig& array, int64_t total, skyear::RingBuffer& ring) {
  skyear::Rng rng(3);
  std::vector<float> source(total + 64);
  for (auto& v : source) v = static_cast<float>(rng.Normal());
  std::vector<float> frames(static_cast<size_t>(total) * array.mics.size());
  for (size_t m = 0; m < array.mics.size(); ++m) {
    const double delay = -(array.mics[m][0] * 0.6 + array.mics[m][2] * -0.8) / array.speed_of_sound * array.sample_rate;
    const int shift = static_cast<int>(std::lround(delay));
    for (int64_t i = 0; i < total; ++i)
      frames[i * array.mics.size() + m] = source[32 + i - shift] + static_cast<float>(rng.Normal());
  }
  ring.WriteInterleaved(frames.data(), total);
}

// One Observe of a window of window_s seconds ending at 2.4 s. Noise-aware weighting takes
// its noise estimate from background noted before the loop (the default source), or from
// the stretch before the window ("before-window", transformed on every call).
void BM_ResponderObserve(benchmark::State& state, const char* weighting, const char* snr_weight, double window_s,
                         const char* noise_source) {
  const skyear::ArrayConfig array = Circular7();
  skyear::ResponderOptions options;
  options.weighting = weighting;
  options.snr_weight = snr_weight;
  options.retro_seconds = window_s;
  options.post_seconds = 0.0;
  options.noise_source = noise_source;
  skyear::Responder responder(array, options);
  const int64_t total = 3 * 48000, trigger = responder.TriggerSample(2.4);
  skyear::RingBuffer ring(array.num_mics(), total);
  WriteSourceInNoise(array, total, ring);
  responder.NoteBackground(ring, 0, trigger - responder.window_samples());
  skyear::Pose pose;
  pose.position = {10, 20, 15};
  pose.yaw = 0.5;
  for (auto _ : state) {
    const skyear::Observation obs = responder.Observe(ring, trigger, pose);
    benchmark::DoNotOptimize(obs.world_direction.data());
  }
  state.counters["window_s"] = responder.window_samples() / 48000.0;
}

// NoteBackground of one new block (the default 1 s window): the noise estimate's running
// cost, about once per second of cleared audio.
void BM_NoteBackgroundBlock(benchmark::State& state) {
  const skyear::ArrayConfig array = Circular7();
  skyear::Responder responder(array);
  const int64_t total = 3 * 48000, block = responder.window_samples();
  skyear::RingBuffer ring(array.num_mics(), total);
  WriteSourceInNoise(array, total, ring);
  for (auto _ : state) {
    state.PauseTiming();
    responder.ResetBackground();
    state.ResumeTiming();
    responder.NoteBackground(ring, total - block, total);
  }
}

BENCHMARK_CAPTURE(BM_Observation, gcc_phat_7mics_0p5s_upsample4, 4)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Observation, gcc_phat_7mics_0p5s_upsample1, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Observation, gcc_phat_7mics_0p5s_upsample16, 16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DoaOnly)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IntersectRays)->Arg(80)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ResponderObserve, phat_0p5s, "phat", "none", 0.5, "background")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ResponderObserve, noise_aware_0p5s, "noise-aware", "none", 0.5, "background")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ResponderObserve, noise_aware_before_window_0p5s, "noise-aware", "none", 0.5, "before-window")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ResponderObserve, noise_aware_wiener_0p5s, "noise-aware", "wiener", 0.5, "background")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ResponderObserve, noise_aware_ml_0p5s, "noise-aware", "ml", 0.5, "background")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ResponderObserve, phat_1s_default_window, "phat", "none", 1.0, "background")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ResponderObserve, noise_aware_1s_default, "noise-aware", "none", 1.0, "background")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NoteBackgroundBlock)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
