// LibTorch datasets (see torch_dataset.h).
#include "train/torch_dataset.h"

#include "core/error.h"

namespace skyear {

MixerDataset::MixerDataset(std::shared_ptr<const TrainingMixer> mixer, std::shared_ptr<const LogMel> frontend,
                           int64_t samples_per_epoch, int64_t epoch)
    : mixer_(std::move(mixer)), frontend_(std::move(frontend)), samples_per_epoch_(samples_per_epoch), epoch_(epoch) {
  if (samples_per_epoch_ <= 0) throw ConfigError("samples per epoch: expected > 0, got " + std::to_string(samples_per_epoch_));
  if (mixer_->segment_samples() != frontend_->options().ClipSamples())
    throw Error("MixerDataset: mixer segments of " + std::to_string(mixer_->segment_samples()) +
                " samples, the frontend expects clips of " + std::to_string(frontend_->options().ClipSamples()));
}

torch::data::TensorExample MixerDataset::get(size_t index) {
  const auto wave = mixer_->Sample(static_cast<uint64_t>(epoch_ * samples_per_epoch_ + static_cast<int64_t>(index)));
  const auto& f = frontend_->options();
  torch::Tensor x = torch::empty({f.mel.n_mels, f.n_frames}, torch::kFloat32);
  frontend_->ComputeClip(wave.data(), x.data_ptr<float>());
  return torch::data::TensorExample(x);
}

FeatureStoreDataset::FeatureStoreDataset(std::shared_ptr<const FeatureStore> store) : store_(std::move(store)) {}

torch::data::TensorExample FeatureStoreDataset::get(size_t index) {
  if (static_cast<int64_t>(index) >= store_->clips)
    throw Error("FeatureStoreDataset: index " + std::to_string(index) + " out of range (" + std::to_string(store_->clips) + " clips)");
  const auto& f = store_->frontend;
  torch::Tensor x = torch::empty({f.mel.n_mels, f.n_frames}, torch::kFloat32);
  std::memcpy(x.data_ptr<float>(), store_->logmel.data() + index * store_->clip_values(), sizeof(float) * store_->clip_values());
  return torch::data::TensorExample(x);
}

}  // namespace skyear
