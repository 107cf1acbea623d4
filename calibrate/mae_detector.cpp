// MAE window scoring (see mae_detector.h).
#include "calibrate/mae_detector.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace skyear {

Mae::ScoreStatistics ToScoreStatistics(const ErrorStatistics& s) {
  auto f = [](const std::vector<double>& v) {
    return torch::tensor(v, torch::dtype(torch::kDouble)).to(torch::kFloat32);
  };
  return {f(s.center), f(s.scale), f(s.precision).reshape({s.dims, s.dims})};
}

MaeDetector::MaeDetector(std::unique_ptr<Mae> mae, const FrontendOptions& frontend, int batch_size,
                         std::vector<MaeScoring> scorings)
    : mae_(std::move(mae)), frontend_(frontend), batch_size_(batch_size), scorings_(std::move(scorings)) {
  if (batch_size_ < 1) throw ConfigError("calibrate.batch_size: expected >= 1");
  if (scorings_.empty()) scorings_ = {{mae_->options().score_space, mae_->options().score_norm}};
  const MaeSizes& z = mae_->sizes();
  const bool every_patch = z.len_keep == z.num_patches || mae_->options().score_mode == "complementary";
  for (const auto& s : scorings_) {
    if (s.space != "normalized" && s.space != "input")
      throw ConfigError("score space '" + s.space + "': expected normalized or input");
    if (s.norm != "raw" && s.norm != "zscore" && s.norm != "mahalanobis" && s.norm != "band-zscore" &&
        s.norm != "band-mahalanobis" && s.norm != "mel-zscore" && s.norm != "mel-mahalanobis")
      throw ConfigError("score norm '" + s.norm +
                        "': expected raw, zscore, mahalanobis, band-zscore, band-mahalanobis, mel-zscore or mel-mahalanobis");
    if (s.norm != "raw" && !every_patch)
      throw ConfigError("score norm " + s.norm + ": needs every patch scored (complementary masks or rho 0)");
  }
}

std::vector<std::string> MaeDetector::outputs() const {
  std::vector<std::string> out;
  for (const auto& s : scorings_) out.push_back(s.name());
  return out;
}

std::vector<double> BandMeans(const std::vector<double>& map, int freq_patches, int time_patches) {
  if (static_cast<int>(map.size()) != freq_patches * time_patches)
    throw Error("BandMeans: a map of " + std::to_string(map.size()) + " patches, expected " +
                std::to_string(freq_patches * time_patches));
  std::vector<double> out(freq_patches, 0.0);
  for (int f = 0; f < freq_patches; ++f) {
    for (int t = 0; t < time_patches; ++t) out[f] += map[f * time_patches + t];
    out[f] /= time_patches;
  }
  return out;
}

void MaeDetector::SetStatistics(const std::string& key, const ErrorStatistics& stats) {
  auto ends_with = [&](const std::string& tail) {
    return key.size() > tail.size() && key.compare(key.size() - tail.size(), tail.size(), tail) == 0;
  };
  const bool band = ends_with("/band"), mel = ends_with("/mel");
  const int dims = band ? mae_->grid().freq_patches : mel ? mae_->sizes().mel_bins : mae_->sizes().num_patches;
  if (stats.dims != dims)
    throw InputError("score statistics (" + key + ") of " + std::to_string(stats.dims) + " dimensions, the model has " +
                     std::to_string(dims) + (band ? " frequency rows" : mel ? " mel bins" : " patches"));
  statistics_[key] = ToScoreStatistics(stats);
}

torch::Tensor MaeDetector::Clips(const std::vector<float>& audio, const WindowLayout& layout, int64_t first, int64_t count) {
  const int F = frontend_.options().mel.n_mels, T = frontend_.options().n_frames;
  torch::Tensor batch = torch::empty({count, F, T});
  float* data = batch.data_ptr<float>();
  for (int64_t i = 0; i < count; ++i) frontend_.ComputeClip(audio.data() + layout.Start(first + i), data + i * F * T);
  return batch;
}

std::vector<double> MaeDetector::ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) {
  return ScoreWindowOutputs(audio, layout).front();
}

std::vector<std::vector<double>> MaeDetector::ScoreWindowOutputs(const std::vector<float>& audio, const WindowLayout& layout) {
  if (layout.clip_samples != frontend_.options().ClipSamples())
    throw ConfigError("window layout: clip of " + std::to_string(layout.clip_samples) + " samples, the frontend needs " +
                      std::to_string(frontend_.options().ClipSamples()));
  for (const auto& s : scorings_)
    if (s.norm != "raw" && !statistics_.count(s.statistics_key()))
      throw Error("MaeDetector: scoring " + s.name() + " needs the victim-free statistics " + s.statistics_key());
  const int64_t windows = layout.Count(static_cast<int64_t>(audio.size()));
  const int K = mae_->sizes().top_k;
  std::vector<std::vector<double>> scores(scorings_.size());
  auto append = [&](size_t k, const torch::Tensor& t, int64_t count) {
    const torch::Tensor d = t.to(torch::kDouble).contiguous();
    scores[k].insert(scores[k].end(), d.data_ptr<double>(), d.data_ptr<double>() + count);
  };
  const bool any_mel = std::any_of(scorings_.begin(), scorings_.end(), [](const MaeScoring& s) { return s.mel(); });
  const bool any_patch = std::any_of(scorings_.begin(), scorings_.end(), [](const MaeScoring& s) { return !s.mel(); });
  for (int64_t first = 0; first < windows; first += batch_size_) {
    const int64_t count = std::min<int64_t>(batch_size_, windows - first);
    const torch::Tensor clips = Clips(audio, layout, first, count);
    // The patch maps and the mel profiles come from one set of score passes when both are asked for.
    std::pair<torch::Tensor, torch::Tensor> maps, mels;
    {
      PrecisionScope scope(precision_);
      if (any_patch && any_mel) {
        Mae::AllMaps all = mae_->MapsAndMels(clips);
        maps = std::move(all.patch);
        mels = std::move(all.mel);
      } else if (any_patch) {
        maps = mae_->SpaceMaps(clips);
      } else {
        mels = mae_->MelMaps(clips);
      }
    }
    for (size_t k = 0; k < scorings_.size(); ++k) {
      const MaeScoring& s = scorings_[k];
      const torch::Tensor& map = s.space == "input" ? maps.second : maps.first;
      if (s.mel()) {
        const auto n = mae_->MelScores(s.space == "input" ? mels.second : mels.first, statistics_.at(s.statistics_key()));
        append(k, s.norm == "mel-zscore" ? n.first : n.second, count);
      } else if (s.norm == "raw") {
        append(k, std::get<0>(torch::topk(map, K, 1)).mean(1), count);
      } else if (s.band()) {
        const auto n = mae_->BandScores(map, statistics_.at(s.statistics_key()));
        append(k, s.norm == "band-zscore" ? n.first : n.second, count);
      } else {
        const auto n = mae_->NormalizedScores(map, statistics_.at(s.statistics_key()));
        append(k, s.norm == "zscore" ? n.first : n.second, count);
      }
    }
  }
  return scores;
}

std::vector<std::vector<std::vector<double>>> MaeDetector::ErrorMaps(const std::vector<float>& audio,
                                                                     const WindowLayout& layout) {
  return PerWindowVectors(audio, layout, true, false).maps;
}

std::vector<std::vector<std::vector<double>>> MaeDetector::MelProfiles(const std::vector<float>& audio,
                                                                       const WindowLayout& layout) {
  return PerWindowVectors(audio, layout, false, true).mels;
}

MaeDetector::WindowVectors MaeDetector::MapsAndProfiles(const std::vector<float>& audio, const WindowLayout& layout,
                                                        bool with_mels) {
  return PerWindowVectors(audio, layout, true, with_mels);
}

MaeDetector::WindowVectors MaeDetector::PerWindowVectors(const std::vector<float>& audio, const WindowLayout& layout, bool patch,
                                                         bool mel) {
  const int64_t windows = layout.Count(static_cast<int64_t>(audio.size()));
  WindowVectors out;
  if (patch) out.maps.resize(2);
  if (mel) out.mels.resize(2);
  auto append = [](std::vector<std::vector<std::vector<double>>>& to, const std::pair<torch::Tensor, torch::Tensor>& both,
                   int64_t n) {
    for (int space = 0; space < 2; ++space) {
      const torch::Tensor d = (space == 0 ? both.first : both.second).to(torch::kDouble).contiguous();
      const int64_t dims = d.size(1);
      const double* p = d.data_ptr<double>();
      for (int64_t i = 0; i < n; ++i) to[space].emplace_back(p + i * dims, p + (i + 1) * dims);
    }
  };
  for (int64_t first = 0; first < windows; first += batch_size_) {
    const int64_t count = std::min<int64_t>(batch_size_, windows - first);
    const torch::Tensor clips = Clips(audio, layout, first, count);
    PrecisionScope scope(precision_);
    if (patch && mel) {
      const Mae::AllMaps all = mae_->MapsAndMels(clips);
      append(out.maps, all.patch, count);
      append(out.mels, all.mel, count);
    } else if (patch) {
      append(out.maps, mae_->SpaceMaps(clips), count);
    } else {
      append(out.mels, mae_->MelMaps(clips), count);
    }
  }
  return out;
}

}  // namespace skyear
