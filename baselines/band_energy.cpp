// Band-energy baseline (see band_energy.h).
#include "baselines/band_energy.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void BandEnergyOptions::Validate() const {
  if (!(f_low_hz >= 0 && f_high_hz > f_low_hz))
    throw ConfigError("evaluate.band_energy: expected 0 <= f_low_hz < f_high_hz, got " + std::to_string(f_low_hz) + " and " +
                      std::to_string(f_high_hz));
  RequirePositive(floor_rise_seconds, "evaluate.band_energy.floor_rise_seconds");
  RequirePositive(floor_fall_seconds, "evaluate.band_energy.floor_fall_seconds");
  RequirePositive(floor_init_seconds, "evaluate.band_energy.floor_init_seconds");
}

BandEnergyDetector::BandEnergyDetector(const FrontendOptions& frontend, const BandEnergyOptions& options)
    : frontend_(frontend), options_(options) {
  options_.Validate();
  const auto& mel = frontend.mel;
  const int sr = frontend.stft.sample_rate;
  const double lo = HzToMel(mel.f_min, mel.mel_scale), hi = HzToMel(mel.ResolvedFMax(sr), mel.mel_scale);
  for (int m = 0; m < mel.n_mels; ++m) {
    const double centre = MelToHz(lo + (m + 1) * (hi - lo) / (mel.n_mels + 1), mel.mel_scale);
    if (centre >= options_.f_low_hz && centre <= options_.f_high_hz) bands_.push_back(m);
  }
  if (bands_.empty())
    throw ConfigError("evaluate.band_energy: no mel band has its centre in [" + std::to_string(options_.f_low_hz) + ", " +
                      std::to_string(options_.f_high_hz) + "] Hz");
}

void BandEnergyDetector::EnergyAndFloor(const std::vector<float>& audio, std::vector<double>* energy_db,
                                        std::vector<double>* floor_db) const {
  int64_t frames = 0;
  const std::vector<float> logmel = frontend_.Compute(audio.data(), static_cast<int64_t>(audio.size()), &frames);
  const double power_db = frontend_.options().mel.power == 1.0 ? 20.0 : 10.0;
  energy_db->assign(frames, 0.0);
  for (int64_t t = 0; t < frames; ++t) {
    double sum = 0;
    for (int m : bands_) sum += std::pow(10.0, logmel[static_cast<size_t>(m) * frames + t] / power_db);
    (*energy_db)[t] = 10.0 * std::log10(std::max(sum, 1e-30));
  }
  const double frame_s = static_cast<double>(frontend_.options().stft.hop_length) / frontend_.options().stft.sample_rate;
  const int64_t lead = std::clamp<int64_t>(static_cast<int64_t>(options_.floor_init_seconds / frame_s), 1, std::max<int64_t>(frames, 1));
  floor_db->assign(frames, 0.0);
  if (frames == 0) return;
  std::vector<double> head(energy_db->begin(), energy_db->begin() + lead);
  std::nth_element(head.begin(), head.begin() + head.size() / 2, head.end());
  double floor = head[head.size() / 2];
  const double rise = 1.0 - std::exp(-frame_s / options_.floor_rise_seconds);
  const double fall = 1.0 - std::exp(-frame_s / options_.floor_fall_seconds);
  for (int64_t t = 0; t < frames; ++t) {
    (*floor_db)[t] = floor;  // causal: the floor before this frame
    const double e = (*energy_db)[t];
    floor += (e > floor ? rise : fall) * (e - floor);
  }
}

std::vector<double> BandEnergyDetector::ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) {
  std::vector<double> energy, floor;
  EnergyAndFloor(audio, &energy, &floor);
  const int64_t hop = frontend_.options().stft.hop_length, n_frames = frontend_.options().n_frames;
  const int64_t windows = layout.Count(static_cast<int64_t>(audio.size()));
  std::vector<double> scores(windows, 0.0);
  for (int64_t w = 0; w < windows; ++w) {
    const int64_t first = layout.Start(w) / hop;  // centred frames: frame t is centred at t * hop
    const int64_t last = std::min<int64_t>(first + n_frames, static_cast<int64_t>(energy.size()));
    double sum = 0;
    for (int64_t t = first; t < last; ++t) sum += std::pow(10.0, (energy[t] - floor[t]) / 10.0);
    scores[w] = last > first ? sum / (last - first) : 1.0;
  }
  return scores;
}

}  // namespace skyear
