// The smallest flight integration of the Sky-Ear runtime: an exported model, an array
// config, a multi-channel recording and its pose log in; one JSON line per event out.
// A real integration feeds AcceptWaveform from its audio driver and appends poses as its
// flight controller reports them (see apps/skyear_onboard.cpp).
#include <iostream>

#include "audio/array.h"
#include "core/options.h"
#include "runtime/audio_source.h"
#include "runtime/exported_model.h"
#include "runtime/pose_log.h"
#include "runtime/search_pipeline.h"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: onboard_example MODEL.pt ARRAY.yaml AUDIO.wav POSES.csv\n";
    return 2;
  }
  try {
    skyear::ExportedModel model = skyear::ExportedModel::Load(argv[1]);
    const auto array = skyear::LoadOptionsFile<skyear::ArrayConfig>(argv[2]);
    const auto audio = skyear::OpenAudioFile(argv[3]);
    const skyear::PoseLog poses = skyear::PoseLog::Load(argv[4]);
    skyear::SearchPipeline pipeline(model, array, poses, skyear::SearchOptions{});
    std::vector<float> chunk;
    int events = 0;
    auto print = [&] {
      for (const auto& e : pipeline.TakeEvents()) std::cout << skyear::SearchEventJson(e) << "\n", ++events;
    };
    while (const int64_t frames = audio->Read(array.sample_rate / 10, &chunk)) {
      pipeline.AcceptWaveform(chunk.data(), frames);
      print();
    }
    pipeline.InputFinished();
    print();
    std::cerr << "onboard_example: " << events << " events\n";
  } catch (const std::exception& e) {
    std::cerr << "onboard_example: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
