// Options of the detection experiment (the `evaluate:` section of a config): how many test
// audios, their seed, and the baselines evaluated beside the MAE with their own options.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "baselines/band_energy.h"
#include "baselines/dense_autoencoder.h"
#include "datasets/data_config.h"

namespace skyear {

struct EvaluateOptions {
  int count = 100;  // test audios with a victim per height, and victim-free audios
  // Victim-free audios, if not `count`: false-alarm rates near 1 per hour need hours of
  // victim-free audio, far more than the victim audios a detection rate needs.
  int victim_free = 0;
  int64_t seed = 0;
  std::vector<std::string> baselines = {"band-energy", "dense-ae"};
  BandEnergyOptions band_energy;
  DenseAutoencoderOptions dense_ae;

  template <class V>
  void Visit(V& v) {
    v("count", count);
    v("victim_free", victim_free);
    v("seed", seed);
    v("baselines", baselines);
    v("band_energy", band_energy);
    v("dense_ae", dense_ae);
  }
  // n_frames: the frontend's clip length, which bounds the dense AE's context.
  void Validate(int n_frames) const;
};

// The `evaluate:` section of a loaded config, read and validated.
EvaluateOptions ReadEvaluateOptions(const LoadedConfig& config);

}  // namespace skyear
