// The runtime subcommands `detect` and `score`: thin layers over runtime/Sentinel and the
// exported model.

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "apps/cli_checks.h"
#include "apps/commands.h"
#include "audio/audio_file.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/files.h"
#include "core/resources.h"
#include "frontend/log_mel.h"
#include "runtime/exported_model.h"
#include "evaluation/detection_plot.h"
#include "runtime/sentinel.h"

namespace skyear {

namespace {

std::vector<float> Channel(const AudioBuffer& audio, int channel, const std::string& input) {
  if (channel < 0 || channel >= audio.channels)
    throw InputError(input + ": --channel " + std::to_string(channel) + " but the file has " + std::to_string(audio.channels) +
                     " channel(s)");
  return ExtractChannel(audio, channel);
}

struct DetectArgs {
  std::string model, input, plot;
  int channel = 0;
  double hop = 0, refractory = 2.0, chunk = 0.1;
  int confirm_k = 1, confirm_n = 1;
};

}  // namespace

void RegisterRuntimeCommands(CLI::App& app, GlobalOptions& global) {
  static DetectArgs d;
  auto* det = app.add_subcommand("detect", "run the Sentinel over a recording as a stream; one JSON line per trigger");
  det->add_option("--model", d.model, "exported model (skyear export)")->required();
  det->add_option("--input", d.input, "audio file (any rate; resampled to the model's)")->required();
  det->add_option("--channel", d.channel, "channel to listen to (the array's mic 0 by default)")->capture_default_str();
  det->add_option("--hop", d.hop, "seconds between clips (0: the hop the model was calibrated at)")
      ->capture_default_str()
      ->check(NumberIn(0, 3600, false, "s"));
  det->add_option("--refractory", d.refractory, "seconds without a new trigger after one")->capture_default_str();
  det->add_option("--confirm-k", d.confirm_k, "trigger when k of the last n windows exceed D_th")->capture_default_str();
  det->add_option("--confirm-n", d.confirm_n, "n of k-of-n confirmation")->capture_default_str();
  det->add_option("--chunk", d.chunk, "seconds of audio per AcceptWaveform call")->capture_default_str()->check(NumberIn(0.001, 3600, false, "s"));
  det->add_option("--plot", d.plot, "PNG of the score timeline with D_th and the triggers");
  det->callback([] {
    ExportedModel model = ExportedModel::Load(d.model);
    SentinelOptions o;
    o.hop_seconds = d.hop;
    o.refractory_seconds = d.refractory;
    o.confirm_k = d.confirm_k;
    o.confirm_n = d.confirm_n;
    Sentinel sentinel(model, o);
    if (!d.plot.empty()) RefuseOutputOverInput(d.input, d.plot);
    // The file is read in chunks as a live stream would arrive: memory does not grow with it.
    AudioReader reader(d.input);
    const AudioInfo& info = reader.info();
    if (d.channel < 0 || d.channel >= info.channels)
      throw InputError(d.input + ": --channel " + std::to_string(d.channel) + " but the file has " +
                       std::to_string(info.channels) + " channel(s)");
    // A file shorter than one clip gives no window: exit 0 with nothing scored told the user
    // nothing was heard.
    const double clip_s = model.metadata().frontend.ClipSeconds(), file_s = static_cast<double>(info.frames) / info.sample_rate;
    if (file_s + 1e-9 < clip_s)
      throw InputError(d.input + ": " + std::to_string(info.frames) + " frames (" + std::to_string(file_s) +
                       " s) is shorter than one clip of the model (" + std::to_string(clip_s) + " s); nothing to score");
    const int64_t chunk = std::max<int64_t>(1, std::llround(d.chunk * info.sample_rate));
    const double cpu0 = ProcessCpuSeconds();
    std::vector<SentinelTrigger> triggers;
    auto emit = [&](std::vector<SentinelTrigger> ts) {
      for (auto& t : ts) {
        nlohmann::json j = {{"type", "trigger"}, {"t_trig", t.t_trig}, {"d_re", t.d_re}, {"score", t.score}, {"d_th", t.d_th},
                            {"clip_start_s", t.clip_start_s}, {"clip_end_s", t.clip_end_s}};
        std::cout << j.dump() << "\n";
        if (triggers.size() >= 3) t.logmel.clear();  // only the first triggers are plotted
        triggers.push_back(std::move(t));
      }
    };
    // Window scores are kept only for the plot; the rest is summed up as they come.
    std::vector<SentinelWindow> windows, plotted;
    double max_d_re = 0;
    auto decode = [&] {
      windows.clear();
      emit(sentinel.Decode(&windows));
      for (const auto& w : windows) max_d_re = std::max(max_d_re, w.d_re);
      if (!d.plot.empty()) plotted.insert(plotted.end(), windows.begin(), windows.end());
    };
    std::vector<float> interleaved, mono;
    int64_t frames_read = 0;
    while (const int64_t got = reader.Read(chunk, &interleaved)) {
      mono.resize(got);
      for (int64_t i = 0; i < got; ++i) mono[i] = interleaved[i * info.channels + d.channel];
      frames_read += got;
      sentinel.AcceptWaveform(info.sample_rate, mono.data(), got);
      while (sentinel.IsReady()) decode();
    }
    sentinel.InputFinished();
    decode();
    const double cpu = ProcessCpuSeconds() - cpu0, seconds = static_cast<double>(frames_read) / info.sample_rate;
    nlohmann::json s = {{"type", "summary"},
                        {"input", d.input},
                        {"channel", d.channel},
                        {"model", d.model},
                        {"scenario", model.metadata().scenario},
                        {"d_th", sentinel.threshold()},
                        {"adaptive", sentinel.adaptive().Describe()},
                        {"hop_s", sentinel.hop_seconds()},
                        {"refractory_s", d.refractory},
                        {"confirm", std::to_string(d.confirm_k) + "-of-" + std::to_string(d.confirm_n)},
                        {"audio_seconds", seconds},
                        {"windows", sentinel.windows_scored()},
                        {"triggers", triggers.size()},
                        {"max_d_re", max_d_re},
                        {"cpu_seconds", cpu},
                        {"cpu_seconds_per_audio_second", seconds > 0 ? cpu / seconds : 0.0},
                        {"real_time_factor", seconds > 0 ? cpu / seconds : 0.0},
                        {"peak_rss_mib", PeakRssMib()}};
    std::cout << s.dump() << "\n";
    if (!d.plot.empty()) WriteDetectionPlot(d.plot, d.input, model, plotted, sentinel.threshold(), triggers, seconds);
  });

  static std::string score_model, score_input;
  static int score_channel = 0;
  auto* sc = app.add_subcommand("score", "print the D_re of one clip (the first 0.96 s of the input)");
  sc->add_option("--model", score_model, "exported model (skyear export)")->required();
  sc->add_option("--input", score_input, "audio file")->required();
  sc->add_option("--channel", score_channel, "channel")->capture_default_str();
  sc->callback([] {
    ExportedModel model = ExportedModel::Load(score_model);
    const auto& f = model.metadata().frontend;
    const AudioBuffer audio = ReadAudio(score_input);
    const std::vector<float> wave = Resample(Channel(audio, score_channel, score_input), 1, audio.sample_rate, f.stft.sample_rate);
    if (static_cast<int64_t>(wave.size()) < f.ClipSamples())
      throw InputError(score_input + ": " + std::to_string(wave.size()) + " samples at " + std::to_string(f.stft.sample_rate) +
                       " Hz, a clip needs " + std::to_string(f.ClipSamples()));
    const LogMel frontend(f);
    torch::Tensor clip = torch::empty({1, f.mel.n_mels, f.n_frames});
    frontend.ComputeClip(wave.data(), clip.data_ptr<float>());
    const double d_re = model.Score(clip)[0].item<double>();
    std::printf("%.6f\n", d_re);
    if (!model.metadata().adaptive.identity())  // one clip has no stream before it to be measured against
      std::fprintf(stderr, "score: D_re %.6f for the first %.2f s of %s; D_th %.6f applies to the adaptive score (%s), "
                   "which needs a stream: use `skyear detect`\n", d_re, f.ClipSeconds(), score_input.c_str(),
                   model.metadata().threshold, model.metadata().adaptive.Describe().c_str());
    else
      std::fprintf(stderr, "score: D_re %.6f, D_th %.6f (%s) for the first %.2f s of %s\n", d_re, model.metadata().threshold,
                   d_re > model.metadata().threshold ? "above: victim-like" : "below", f.ClipSeconds(), score_input.c_str());
  });
}

}  // namespace skyear
