// LibTorch datasets of log-Mel clips [F, T]: from the online mixer (deterministic per
// sample index, so batches are identical for any worker count) or from an HDF5 feature
// store (read into memory at construction), and a loader that stacks them into [B, F, T].
// Include only from translation units that already use torch.
#pragma once

#include <torch/torch.h>

#include <memory>

#include "datasets/feature_store.h"
#include "datasets/mixer.h"
#include "frontend/log_mel.h"

namespace skyear {

// Sample i of epoch e is mixer sample e * samples_per_epoch + i.
class MixerDataset : public torch::data::datasets::Dataset<MixerDataset, torch::data::TensorExample> {
 public:
  MixerDataset(std::shared_ptr<const TrainingMixer> mixer, std::shared_ptr<const LogMel> frontend,
               int64_t samples_per_epoch, int64_t epoch = 0);
  torch::data::TensorExample get(size_t index) override;
  torch::optional<size_t> size() const override { return static_cast<size_t>(samples_per_epoch_); }

 private:
  std::shared_ptr<const TrainingMixer> mixer_;
  std::shared_ptr<const LogMel> frontend_;
  int64_t samples_per_epoch_;
  int64_t epoch_;
};

class FeatureStoreDataset : public torch::data::datasets::Dataset<FeatureStoreDataset, torch::data::TensorExample> {
 public:
  explicit FeatureStoreDataset(std::shared_ptr<const FeatureStore> store);
  torch::data::TensorExample get(size_t index) override;
  torch::optional<size_t> size() const override { return static_cast<size_t>(store_->clips); }

 private:
  std::shared_ptr<const FeatureStore> store_;
};

// A sequential loader of [B, F, T] float32 batches (of the dataset's example type: data
// alone, or data and target) with `workers` threads (0: in the calling thread). Order is
// enforced, so the batches do not depend on the worker count.
template <class Dataset>
auto MakeBatchLoader(Dataset dataset, int64_t batch_size, int64_t workers) {
  return torch::data::make_data_loader<torch::data::samplers::SequentialSampler>(
      std::move(dataset).map(torch::data::transforms::Stack<typename Dataset::ExampleType>()),
      torch::data::DataLoaderOptions().batch_size(batch_size).workers(workers).enforce_ordering(true));
}

}  // namespace skyear
