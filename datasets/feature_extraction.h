// Feature jobs (`skyear features`): log-Mel clips of one audio file, streamed into the HDF5
// store, or of mixer samples from a corpus, with normalisation statistics.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "audio/audio_file.h"
#include "audio/resample.h"
#include "datasets/feature_store.h"
#include "datasets/mixer.h"
#include "frontend/log_mel.h"

namespace skyear {

// The clips of one audio file at the frontend rate, read block by block: decoded
// `block_frames` frames at a time (AudioReader), mixed down (channel -1: the mean of the
// channels) or one channel picked, resampled as a stream (StreamResampler) and cut into clips
// of ClipSamples() every `hop_seconds` (0: one clip length). The clips are those of decoding
// the whole file, resampling it in one go (Resample: round(frames * out / in) samples, the
// tail zero-padded where libsoxr delivers short) and cutting that, whatever `block_frames`
// is; what is held at once is bounded by a clip plus a block, not by the file's length.
class AudioClipStream {
 public:
  static constexpr int64_t kDefaultBlockFrames = 1 << 16;
  AudioClipStream(const FrontendOptions& frontend, const std::filesystem::path& input, int channel, double hop_seconds,
                  int64_t block_frames = kDefaultBlockFrames);
  ~AudioClipStream();
  AudioClipStream(const AudioClipStream&) = delete;
  AudioClipStream& operator=(const AudioClipStream&) = delete;

  // Up to `max_clips` more clips, ClipSamples() samples each, appended to `clips`; returns how
  // many; 0 once the file is done. Throws InputError naming the file (AudioReader's checks;
  // a channel the file does not have).
  int64_t Next(int64_t max_clips, std::vector<float>* clips);

  const AudioInfo& info() const { return reader_.info(); }
  int64_t clip_samples() const { return clip_; }
  int64_t frames_read() const { return frames_read_; }   // input frames decoded so far
  // The most frontend-rate samples held at once so far (the stream's own memory, besides one
  // decoded block of block_frames x channels).
  int64_t max_samples_held() const { return max_held_; }

 private:
  bool Fill();  // decodes, mixes and resamples one more block; false at the end of the file
  void Drop();  // forgets the samples before the next clip's start
  std::filesystem::path input_;
  AudioReader reader_;
  int channel_;
  int64_t block_frames_, clip_, hop_;
  int out_rate_;
  std::unique_ptr<StreamResampler> resampler_;
  std::vector<float> block_, mono_, wave_;  // wave_[0] is sample base_ of the resampled stream
  int64_t base_ = 0, next_ = 0;             // next_: the next clip's first sample
  int64_t final_ = 0;                       // samples known final: clips ending there may go
  int64_t frames_read_ = 0, max_held_ = 0;
  bool ended_ = false;
};

// What streaming one file into a store did.
struct AudioFeatureSummary {
  int64_t clips = 0;
  double norm_mean = 0.0, norm_std = 1.0;
  double input_seconds = 0.0;
  int64_t max_samples_held = 0;  // AudioClipStream::max_samples_held()
};

// Log-Mel of every clip of `input` (AudioClipStream) streamed into a feature store at `output`
// (FeatureStoreWriter): clip_index is the clip number, the normalisation statistics are summed
// in clip order, `threads` compute the log-Mel of a batch of clips at a time. Memory stays
// bounded whatever the file's length. No level calibration: features of a recording as the
// microphone delivered it. Throws InputError naming the file (also when it is shorter than one
// clip) and OutputError naming `output`; nothing is left under `output` then.
AudioFeatureSummary WriteFeaturesFromAudioFile(const LogMel& frontend, const std::filesystem::path& input, int channel,
                                               double hop_seconds, const std::filesystem::path& output,
                                               const std::string& provenance_json, int threads,
                                               int64_t block_frames = AudioClipStream::kDefaultBlockFrames);

// Mixer samples [first_index, first_index + count), computed with `threads` threads.
FeatureStore FeaturesFromMixer(const LogMel& frontend, const TrainingMixer& mixer, int64_t first_index,
                               int64_t count, int threads);

}  // namespace skyear
