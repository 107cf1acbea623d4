// Feature jobs (`skyear features`): log-Mel clips of one audio file, or of mixer samples
// from a corpus, with normalisation statistics, ready for the HDF5 store.
#pragma once

#include <cstdint>
#include <filesystem>

#include "datasets/feature_store.h"
#include "datasets/mixer.h"
#include "frontend/log_mel.h"

namespace skyear {

// Clips of ClipSamples() every `hop_seconds` (0: one clip length) of one file, resampled
// to the frontend rate; channel -1 averages the channels. No level calibration: features
// of a recording as the microphone delivered it.
FeatureStore FeaturesFromAudioFile(const LogMel& frontend, const std::filesystem::path& input, int channel,
                                   double hop_seconds);

// Mixer samples [first_index, first_index + count), computed with `threads` threads.
FeatureStore FeaturesFromMixer(const LogMel& frontend, const TrainingMixer& mixer, int64_t first_index,
                               int64_t count, int threads);

}  // namespace skyear
