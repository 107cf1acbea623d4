// MAE window scoring (see mae_detector.h).
#include "calibrate/mae_detector.h"

#include <torch/torch.h>

#include <algorithm>

#include "core/error.h"

namespace skyear {

MaeDetector::MaeDetector(std::unique_ptr<Mae> mae, const FrontendOptions& frontend, int batch_size,
                         std::vector<std::string> spaces)
    : mae_(std::move(mae)), frontend_(frontend), batch_size_(batch_size), spaces_(std::move(spaces)) {
  if (batch_size_ < 1) throw ConfigError("calibrate.batch_size: expected >= 1");
  if (spaces_.empty()) spaces_ = {mae_->options().score_space};
  for (const auto& s : spaces_)
    if (s != "normalized" && s != "input") throw ConfigError("score space '" + s + "': expected normalized or input");
}

std::vector<double> MaeDetector::ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) {
  return ScoreWindowOutputs(audio, layout).front();
}

std::vector<std::vector<double>> MaeDetector::ScoreWindowOutputs(const std::vector<float>& audio, const WindowLayout& layout) {
  if (layout.clip_samples != frontend_.options().ClipSamples())
    throw ConfigError("window layout: clip of " + std::to_string(layout.clip_samples) + " samples, the frontend needs " +
                      std::to_string(frontend_.options().ClipSamples()));
  const int64_t windows = layout.Count(static_cast<int64_t>(audio.size()));
  const int F = frontend_.options().mel.n_mels, T = frontend_.options().n_frames;
  std::vector<std::vector<double>> scores(spaces_.size());
  for (int64_t first = 0; first < windows; first += batch_size_) {
    const int64_t count = std::min<int64_t>(batch_size_, windows - first);
    torch::Tensor batch = torch::empty({count, F, T});
    float* data = batch.data_ptr<float>();
    for (int64_t i = 0; i < count; ++i) frontend_.ComputeClip(audio.data() + layout.Start(first + i), data + i * F * T);
    const auto both = mae_->SpaceScores(batch);
    for (size_t k = 0; k < spaces_.size(); ++k) {
      const torch::Tensor d = (spaces_[k] == "input" ? both.second : both.first).to(torch::kDouble).contiguous();
      scores[k].insert(scores[k].end(), d.data_ptr<double>(), d.data_ptr<double>() + count);
    }
  }
  return scores;
}

}  // namespace skyear
