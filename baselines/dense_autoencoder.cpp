// DCASE-style dense autoencoder baseline (see dense_autoencoder.h).
#include "baselines/dense_autoencoder.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <cmath>
#include <numeric>
#include <optional>

#include "core/error.h"
#include "core/logging.h"
#include "core/parallel.h"
#include "core/rng.h"
#include "datasets/feature_store.h"

namespace skyear {

void DenseAutoencoderOptions::Validate(int n_frames) const {
  if (context_frames < 1 || context_frames > n_frames)
    throw ConfigError("evaluate.dense_ae.context_frames: expected 1.." + std::to_string(n_frames) + ", got " +
                      std::to_string(context_frames));
  if (hidden < 1 || hidden_layers < 1 || bottleneck < 1)
    throw ConfigError("evaluate.dense_ae: hidden, hidden_layers and bottleneck must be >= 1");
  if (epochs < 1 || training_mixes < 1 || batch_size < 2)
    throw ConfigError("evaluate.dense_ae: epochs and training_mixes must be >= 1, batch_size >= 2");
  if (!(learning_rate > 0)) throw ConfigError("evaluate.dense_ae.learning_rate: expected > 0");
}

struct DenseAutoencoderDetector::Net {
  torch::nn::Sequential seq;
};

namespace {

torch::nn::Sequential MakeNet(int input, const DenseAutoencoderOptions& o) {
  torch::nn::Sequential s;
  auto block = [&](int in, int out) {
    s->push_back(torch::nn::Linear(in, out));
    s->push_back(torch::nn::BatchNorm1d(out));
    s->push_back(torch::nn::ReLU());
  };
  int width = input;
  for (int i = 0; i < o.hidden_layers; ++i, width = o.hidden) block(width, o.hidden);
  block(width, o.bottleneck);
  width = o.bottleneck;
  for (int i = 0; i < o.hidden_layers; ++i, width = o.hidden) block(width, o.hidden);
  s->push_back(torch::nn::Linear(width, input));
  return s;
}

// [clips, F, T] log-Mel -> [clips * (T - ctx + 1), ctx * F] stacked frame vectors.
torch::Tensor StackFrames(const torch::Tensor& clips, int ctx) {
  const int64_t T = clips.size(2);
  const torch::Tensor frames = clips.transpose(1, 2);  // [clips, T, F]
  std::vector<torch::Tensor> parts;
  for (int c = 0; c < ctx; ++c) parts.push_back(frames.slice(1, c, T - ctx + 1 + c));
  return torch::cat(parts, 2).reshape({-1, ctx * clips.size(1)});
}

}  // namespace

DenseAutoencoderDetector::DenseAutoencoderDetector(const FrontendOptions& frontend, const DenseAutoencoderOptions& options,
                                                   const TrainingMixer& mixer, int threads)
    : frontend_(frontend), options_(options), net_(std::make_unique<Net>()) {
  options_.Validate(frontend.n_frames);
  options_.foreground.Validate(frontend.stft.sample_rate, "evaluate.dense_ae.foreground");
  const int F = frontend.mel.n_mels, T = frontend.n_frames;
  torch::Tensor clips = torch::empty({options_.training_mixes, F, T});
  float* data = clips.data_ptr<float>();
  std::optional<SyntheticForeground> foreground;
  torch::Tensor inputs = clips;  // the clean clips unless a foreground is added
  if (options_.foreground.enabled()) {
    foreground.emplace(options_.foreground, frontend.stft.sample_rate, static_cast<uint64_t>(options_.seed));
    inputs = torch::empty_like(clips);
  }
  float* input_data = inputs.data_ptr<float>();
  ParallelFor(options_.training_mixes, threads, [&](int64_t i) {
    std::vector<float> wave = mixer.Sample(static_cast<uint64_t>(i));
    frontend_.ComputeClip(wave.data(), data + i * F * T);
    if (foreground) {
      foreground->AddTo(static_cast<uint64_t>(i), wave);
      frontend_.ComputeClip(wave.data(), input_data + i * F * T);
    }
  });
  mean_ = clips.mean().item<double>();
  std_ = std::max(clips.std().item<double>(), 1e-6);
  const torch::Tensor x = StackFrames((clips - mean_) / std_, options_.context_frames);
  const torch::Tensor x_in = foreground ? StackFrames((inputs - mean_) / std_, options_.context_frames) : x;
  torch::manual_seed(static_cast<uint64_t>(options_.seed));
  net_->seq = MakeNet(static_cast<int>(x.size(1)), options_);
  torch::optim::Adam optimizer(net_->seq->parameters(), torch::optim::AdamOptions(options_.learning_rate));
  const int64_t n = x.size(0), steps_per_epoch = n / options_.batch_size;
  Rng rng(DeriveSeed(static_cast<uint64_t>(options_.seed), {HashString("dense-ae-shuffle")}));
  std::vector<int64_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  net_->seq->train();
  Progress progress("dense-ae baseline training", options_.epochs * steps_per_epoch);
  for (int e = 0; e < options_.epochs; ++e) {
    for (int64_t i = n - 1; i > 0; --i) std::swap(order[i], order[rng.Below(static_cast<uint64_t>(i + 1))]);
    const torch::Tensor perm = torch::from_blob(order.data(), {n}, torch::kLong);
    double epoch_loss = 0;
    for (int64_t b = 0; b < steps_per_epoch; ++b) {
      const torch::Tensor rows = perm.slice(0, b * options_.batch_size, (b + 1) * options_.batch_size);
      optimizer.zero_grad();
      const torch::Tensor loss = torch::mse_loss(net_->seq->forward(x_in.index_select(0, rows)), x.index_select(0, rows));
      loss.backward();
      optimizer.step();
      epoch_loss += loss.item<double>();
      progress.Update(e * steps_per_epoch + b + 1);
    }
    final_loss_ = epoch_loss / std::max<int64_t>(steps_per_epoch, 1);
  }
  progress.Finish();
  net_->seq->eval();
  spdlog::info("dense-ae baseline: {} vectors of {} values, {} epochs, final training MSE {:.4f}{}", n, x.size(1),
               options_.epochs, final_loss_,
               foreground ? fmt::format(" (denoising: synthetic foreground in {:.0f}% of mixes at {:g}..{:g} dB)",
                                        100 * options_.foreground.probability, options_.foreground.snr_min_db,
                                        options_.foreground.snr_max_db)
                          : std::string());
}

DenseAutoencoderDetector::~DenseAutoencoderDetector() = default;

void DenseAutoencoderDetector::Errors(const std::vector<float>& audio, const WindowLayout& layout,
                                      std::vector<double>* scores, std::vector<std::vector<double>>* vectors) {
  torch::NoGradGuard no_grad;
  const int F = frontend_.options().mel.n_mels, T = frontend_.options().n_frames, C = options_.context_frames;
  const int64_t windows = layout.Count(static_cast<int64_t>(audio.size()));
  if (windows == 0) return;
  torch::Tensor clips = torch::empty({windows, F, T});
  for (int64_t w = 0; w < windows; ++w) frontend_.ComputeClip(audio.data() + layout.Start(w), clips.data_ptr<float>() + w * F * T);
  const torch::Tensor x = StackFrames((clips - mean_) / std_, C);
  const torch::Tensor sq = (net_->seq->forward(x) - x).pow(2);  // [windows * vectors, C * F]
  if (scores) {
    const torch::Tensor err = sq.mean(1).reshape({windows, -1}).mean(1).to(torch::kDouble).contiguous();
    scores->assign(err.data_ptr<double>(), err.data_ptr<double>() + windows);
  }
  if (vectors) {
    // A stacked vector is C frames of F bands, frame-major.
    const torch::Tensor bands = sq.reshape({windows, -1, C, F}).mean({1, 2}).to(torch::kDouble).contiguous();
    const double* p = bands.data_ptr<double>();
    vectors->clear();
    for (int64_t w = 0; w < windows; ++w) vectors->emplace_back(p + w * F, p + (w + 1) * F);
  }
}

std::vector<double> DenseAutoencoderDetector::ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) {
  if (scoring_ == "raw") {
    std::vector<double> scores;
    Errors(audio, layout, &scores, nullptr);
    return scores;
  }
  std::vector<std::vector<double>> vectors;
  Errors(audio, layout, nullptr, &vectors);
  std::vector<double> out;
  for (const auto& v : vectors)
    out.push_back(scoring_ == "zscore" ? ZScoreTopK(LogErrors(v), statistics_, top_k_)
                                       : MahalanobisPerDim(LogErrors(v), statistics_));
  return out;
}

void DenseAutoencoderDetector::ChooseScoring(const std::string& norm) {
  if (norm != "raw" && norm != "zscore" && norm != "mahalanobis")
    throw ConfigError("dense-ae scoring '" + norm + "': expected raw, zscore or mahalanobis");
  if (norm != "raw" && statistics_.empty()) throw Error("dense-ae scoring " + norm + " needs victim-free statistics");
  scoring_ = norm;
  choosing_ = false;
}

std::vector<std::vector<double>> DenseAutoencoderDetector::ErrorVectors(const std::vector<float>& audio,
                                                                       const WindowLayout& layout) {
  std::vector<std::vector<double>> vectors;
  Errors(audio, layout, nullptr, &vectors);
  return vectors;
}

void DenseAutoencoderDetector::SetStatistics(const ErrorStatistics& stats, double top_k_percent) {
  if (stats.dims != frontend_.options().mel.n_mels)
    throw InputError("dense-ae statistics of " + std::to_string(stats.dims) + " bands, the frontend has " +
                     std::to_string(frontend_.options().mel.n_mels));
  statistics_ = stats;
  top_k_ = std::max(1, static_cast<int>(std::lround(stats.dims * top_k_percent / 100.0)));
  choosing_ = true;
}

std::vector<std::string> DenseAutoencoderDetector::outputs() const {
  if (!choosing_) return {name()};
  return {name(), name() + "/zscore", name() + "/mahalanobis"};
}

std::vector<std::vector<double>> DenseAutoencoderDetector::ScoreWindowOutputs(const std::vector<float>& audio,
                                                                             const WindowLayout& layout) {
  if (!choosing_) return {ScoreWindows(audio, layout)};
  std::vector<double> raw;
  std::vector<std::vector<double>> vectors;
  Errors(audio, layout, &raw, &vectors);
  std::vector<std::vector<double>> out = {raw, {}, {}};
  for (const auto& v : vectors) {
    const std::vector<double> x = LogErrors(v);
    out[1].push_back(ZScoreTopK(x, statistics_, top_k_));
    out[2].push_back(MahalanobisPerDim(x, statistics_));
  }
  return out;
}

}  // namespace skyear
