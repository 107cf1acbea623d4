// Fuzzes audio decoding (any container libsndfile opens) and resampling to the toolkit's
// 16 kHz, as every command that reads a recording does.
#include "audio/audio_file.h"
#include "audio/resample.h"
#include "core/error.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  skyear::fuzz::QuietEnvironment();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto path = skyear::fuzz::WriteInput("input.audio", data, size);
    const skyear::AudioInfo info = skyear::ProbeAudio(path);
    const skyear::AudioBuffer a = skyear::ReadAudio(path);
    if (a.sample_rate != info.sample_rate || a.channels != info.channels) __builtin_trap();
    const std::vector<float> mono = skyear::DownmixToMono(a);
    (void)skyear::Resample(mono, 1, a.sample_rate, 16000);
    skyear::AudioReader reader(path);
    std::vector<float> chunk;
    while (reader.Read(4096, &chunk) > 0) {
    }
  } catch (const skyear::Error&) {
  }
  return 0;
}
