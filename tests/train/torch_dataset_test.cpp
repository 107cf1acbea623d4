// Tests for train/torch_dataset: [B, F, T] batches, bit-identical across runs and
// worker counts, from the mixer and from a feature store.
#include "train/torch_dataset.h"

#include <gtest/gtest.h>

#include "datasets/audio_pool.h"
#include "datasets/synth_corpus.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

std::vector<torch::Tensor> Batches(std::shared_ptr<const TrainingMixer> mixer, std::shared_ptr<const LogMel> frontend,
                                   int64_t workers, int64_t epoch) {
  auto loader = MakeBatchLoader(MixerDataset(mixer, frontend, 20, epoch), 8, workers);
  std::vector<torch::Tensor> out;
  for (auto& batch : *loader) out.push_back(batch.data.clone());
  return out;
}

TEST(TorchDatasetTest, MixerBatchesAreIdenticalAcrossRunsAndWorkerCounts) {
  test::TempDir dir;
  SynthCorpusOptions so;
  so.seconds_per_class = 8;
  so.file_seconds = 2;
  WriteSyntheticCorpus(dir.path(), so);
  const Corpus corpus = LoadManifest(dir / "manifest.csv").ForScenario("forest");
  CorpusOptions co;
  const AudioPool uav(corpus.OfRole(Role::kUav), 16000, co), amb(corpus.OfRole(Role::kAmbience), 16000, co);
  ScenarioConfig sc;
  sc.name = "forest";
  MixerOptions mo;
  mo.seed = 4;
  const FrontendOptions fo;
  auto mixer = std::make_shared<const TrainingMixer>(uav, amb, sc, 120.0, mo, fo.ClipSamples());
  auto frontend = std::make_shared<const LogMel>(fo);

  const auto reference = Batches(mixer, frontend, 0, 0);
  ASSERT_EQ(reference.size(), 3u);  // 20 samples in batches of 8: 8, 8, 4
  EXPECT_EQ(reference[0].sizes(), (std::vector<int64_t>{8, 64, 96}));
  EXPECT_EQ(reference[2].size(0), 4);
  for (int64_t workers : {0, 1, 3}) {
    const auto again = Batches(mixer, frontend, workers, 0);
    ASSERT_EQ(again.size(), reference.size());
    for (size_t b = 0; b < again.size(); ++b)
      EXPECT_TRUE(torch::equal(again[b], reference[b])) << "workers " << workers << " batch " << b;
  }
  const auto next_epoch = Batches(mixer, frontend, 2, 1);
  EXPECT_FALSE(torch::equal(next_epoch[0], reference[0])) << "a new epoch draws new samples";
  // Each batch row is the log-Mel of mixer sample e * 20 + i.
  std::vector<float> expected(64 * 96);
  frontend->ComputeClip(mixer->Sample(20 + 9).data(), expected.data());
  EXPECT_TRUE(torch::equal(next_epoch[1][1], torch::from_blob(expected.data(), {64, 96})));
}

TEST(TorchDatasetTest, FeatureStoreBatches) {
  auto store = std::make_shared<FeatureStore>();
  store->frontend.mel.n_mels = 8;
  store->frontend.n_frames = 4;
  store->clips = 5;
  for (int i = 0; i < 5 * 32; ++i) store->logmel.push_back(static_cast<float>(i));
  auto loader = MakeBatchLoader(FeatureStoreDataset(store), 2, 2);
  int64_t seen = 0;
  for (auto& batch : *loader) {
    EXPECT_EQ(batch.data.size(1), 8);
    EXPECT_EQ(batch.data.size(2), 4);
    EXPECT_EQ(batch.data[0][0][0].item<float>(), static_cast<float>(seen * 32));
    seen += batch.data.size(0);
  }
  EXPECT_EQ(seen, 5);
}

}  // namespace
}  // namespace skyear
