// skyear-onboard: the program that flies. It links only the runtime (SkyEar::runtime: the
// exported model, Sentinel, Responder, localiser and their audio and pose inputs), none of
// training, calibration, HDF5 or Gloo. Audio comes from a file, raw PCM on standard input, or
// an ALSA capture device; poses from a log file or a stream of CSV lines (a FIFO) read as
// they arrive; every event is written to the events file the moment it is known (JSON
// lines, runtime/event_log.h). `skyear run` is the same chain for offline files and writes
// the same events.
#include <ATen/Parallel.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "audio/array.h"
#include "core/allocator.h"
#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/options.h"
#include "core/resources.h"
#include "runtime/audio_source.h"
#include "runtime/event_log.h"
#include "runtime/exported_model.h"
#include "runtime/pose_log.h"
#include "runtime/pose_stream.h"
#include "runtime/search_pipeline.h"
#include "skyear/version.h"

namespace skyear {
namespace {

struct OnboardArgs {
  std::string model, array, config, events;
  std::vector<std::string> overrides;
  std::string input, alsa, format = "s16le";
  bool stdin_audio = false;
  int rate = 0, channels = 0;  // 0: the array's
  std::string poses, pose_stream;
  double pose_timeout = 1.0, pose_max_gap = 1.0;
  double chunk = 0.1, sync_seconds = 1.0, status_seconds = 60.0;
  std::string log_level = "info", log_file;
  int threads = 1;
};

// The search options: a file whose root holds them (configs/onboard.yaml), or a toolkit
// config whose search: section does.
SearchOptions LoadSearchOptions(const OnboardArgs& a) {
  SearchOptions options;
  if (a.config.empty()) {
    if (!a.overrides.empty()) throw ConfigError("--set needs --config (the overrides apply to the search options in it)");
    options.Validate();
    return options;
  }
  YAML::Node root = LoadYamlFile(a.config);
  const bool section = root.IsMap() && root["search"];
  for (const auto& o : a.overrides) ApplyOverride(root, section ? "search." + o : o);
  ReadOptions(section ? root["search"] : root, a.config, options, section ? "search" : "");
  options.Validate();
  return options;
}

int Run(const OnboardArgs& a) {
  const SearchOptions options = LoadSearchOptions(a);
  const ArrayConfig array = LoadOptionsFile<ArrayConfig>(a.array);
  ExportedModel model = ExportedModel::Load(a.model);

  std::unique_ptr<AudioSource> source;
  const int rate = a.rate > 0 ? a.rate : array.sample_rate, channels = a.channels > 0 ? a.channels : array.num_mics();
  if (!a.input.empty()) source = OpenAudioFile(a.input);
  else if (a.stdin_audio) source = OpenRawPcm(0, "stdin", rate, channels, ParsePcmFormat(a.format, "--format"));
  else source = OpenAlsaCapture(a.alsa, rate, channels);
  if (source->channels() != array.num_mics())
    throw InputError(source->Describe() + ": " + std::to_string(source->channels()) + " channel(s), but the array " + a.array +
                     " has " + std::to_string(array.num_mics()) + " microphones");
  if (source->sample_rate() != array.sample_rate)
    throw InputError(source->Describe() + ": sample rate " + std::to_string(source->sample_rate()) + " Hz, but the array " +
                     a.array + " runs at " + std::to_string(array.sample_rate) + " Hz");

  std::optional<PoseLog> poses;
  std::unique_ptr<PoseStream> stream;
  if (!a.poses.empty()) {
    poses.emplace(PoseLog::Load(a.poses));
  } else {
    poses.emplace(PoseLog::Streamed(a.pose_stream));
    poses->set_max_gap_seconds(a.pose_max_gap);
    spdlog::info("onboard: waiting for the pose stream {} to be opened", a.pose_stream);
    stream = std::make_unique<PoseStream>(a.pose_stream);
  }

  // The events file is created (truncated) at once: never over one of the inputs.
  for (const std::string& in : {a.model, a.array, a.config, a.input, a.poses, a.pose_stream})
    if (!in.empty()) RefuseOutputOverInput(in, a.events);
  SearchPipeline pipeline(model, array, *poses, options);
  EventLog events(a.events);
  spdlog::info("onboard: {} -> {}; model {} (scenario {}, D_th {:.4f}, exported by skyear {}, format {}); array {} ({} mics at "
               "{} Hz); poses {}; search options {}",
               source->Describe(), a.events, a.model, model.metadata().scenario, pipeline.threshold(),
               model.metadata().toolkit_version, model.metadata().format_version, a.array, array.num_mics(),
               array.sample_rate, stream ? "streamed from " + a.pose_stream : "from " + a.poses,
               a.config.empty() ? "built-in defaults" : a.config);

  SearchEventCounts counts;
  auto drain = [&] {
    for (const auto& e : pipeline.TakeEvents()) {
      const std::string line = SearchEventJson(e);
      events.Write(line);
      counts.Add(e, line);
      if (e.type == SearchEvent::Type::kTrigger || e.type == SearchEvent::Type::kPosition) spdlog::info("onboard: {}", line);
    }
  };

  const int64_t chunk = std::max<int64_t>(1, std::llround(a.chunk * array.sample_rate));
  const double cpu0 = ProcessCpuSeconds();
  const auto wall0 = std::chrono::steady_clock::now();
  std::vector<float> interleaved;
  int64_t frames = 0;
  double next_sync_s = a.sync_seconds, next_status_s = a.status_seconds, lag_s = 0;
  bool waiting_for_poses = true;  // false after a timeout, until the poses catch up again
  int pose_timeouts = 0;
  while (const int64_t got = source->Read(chunk, &interleaved)) {
    const double t_end = static_cast<double>(frames + got) / array.sample_rate;
    if (stream) {
      if (waiting_for_poses) {
        const auto w0 = std::chrono::steady_clock::now();
        if (!stream->WaitUntilCovered(&*poses, t_end, a.pose_timeout)) {
          waiting_for_poses = false;
          ++pose_timeouts;
          const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
          const std::string why = !(poses->t_last() < t_end) ? "a gap between its rows longer than --pose-max-gap there"
                                  : stream->ended()          ? "the stream has ended"
                                                             : "no row for it after " + std::to_string(waited) + " s";
          spdlog::warn("onboard: no pose at {:.3f} s of audio (the pose stream {} has rows up to {:.3f} s): {}; going on "
                       "without waiting, windows without a pose become no_pose events, until it covers the audio again",
                       t_end, a.pose_stream, poses->t_last(), why);
        }
        lag_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      } else {
        stream->ReadAvailable(&*poses);
        if (poses->Covers(t_end)) {
          waiting_for_poses = true;
          spdlog::info("onboard: the pose stream caught up at {:.3f} s", t_end);
        }
      }
    }
    pipeline.AcceptWaveform(interleaved.data(), got);
    drain();
    frames += got;
    // No window reaches further back than the ring buffer: older poses are not needed.
    if (stream) poses->DropBefore(t_end - options.ring_seconds - 1.0);
    if (a.sync_seconds > 0 && t_end >= next_sync_s) {
      events.Sync();
      next_sync_s = t_end + a.sync_seconds;
    }
    if (t_end >= next_status_s) {
      const double cpu = ProcessCpuSeconds() - cpu0;
      spdlog::info("onboard: {:.0f} s of audio, {} events ({} triggers, {} DoAs, {} fixes), {:.4f} CPU s per flight s, "
                   "peak RSS {:.0f} MiB",
                   t_end, events.lines(), counts.triggers, counts.doas, counts.positions, cpu / t_end, PeakRssMib());
      next_status_s += a.status_seconds;
    }
  }
  pipeline.InputFinished();
  drain();

  const double seconds = static_cast<double>(frames) / array.sample_rate, cpu = ProcessCpuSeconds() - cpu0;
  const SearchCompute& c = pipeline.compute();
  nlohmann::json s = {{"type", "summary"},
                      {"program", std::string("skyear-onboard ") + SKYEAR_VERSION},
                      {"input", source->Describe()},
                      {"poses", stream ? "stream " + a.pose_stream : a.poses},
                      {"array", a.array},
                      {"model", a.model},
                      {"scenario", model.metadata().scenario},
                      {"d_th", pipeline.threshold()},
                      {"config", a.config.empty() ? "built-in defaults" : a.config},
                      {"options", OptionsToString(options)},
                      {"audio_seconds", seconds},
                      {"triggers", counts.triggers},
                      {"doas", counts.doas},
                      {"usable_doas", counts.usable_doas},
                      {"positions", counts.positions},
                      {"no_pose_windows", counts.no_pose},
                      {"non_finite_samples", pipeline.non_finite_samples()},
                      {"truncated_bytes", source->truncated_bytes()},
                      {"lost_frames", source->lost_frames()},
                      {"pose_rows", stream ? stream->rows() : static_cast<int64_t>(poses->size())},
                      {"pose_rows_rejected", stream ? stream->rejected_rows() : 0},
                      {"pose_timeouts", pose_timeouts},
                      {"pose_wait_s", lag_s},
                      {"cpu_s_per_flight_s",
                       {{"sentinel", seconds > 0 ? c.sentinel_cpu_s / seconds : 0.0},
                        {"process", seconds > 0 ? cpu / seconds : 0.0}}},
                      {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count()},
                      {"peak_rss_mib", PeakRssMib()}};
  if (!counts.last_position.empty()) s["final_position"] = nlohmann::json::parse(counts.last_position);
  events.Write(s.dump());
  events.Sync();
  std::cout << s.dump() << "\n";
  return 0;
}

}  // namespace
}  // namespace skyear

int main(int argc, char** argv) {
  std::signal(SIGXFSZ, SIG_IGN);  // a file size limit fails the write (reported) instead of killing the flight
  skyear::TuneAllocatorForTensors();
  skyear::OnboardArgs a;
  CLI::App app{"skyear-onboard: the Sky-Ear flight program (Sentinel on mic 0, Responder on its triggers, localiser); "
               "events as JSON lines written as they happen",
               "skyear-onboard"};
  app.set_version_flag("--version", std::string("skyear-onboard ") + SKYEAR_VERSION);
  app.add_option("--model", a.model, "exported model (skyear export)")->required()->check(CLI::ExistingFile);
  app.add_option("--array", a.array, "array config (configs/arrays/*.yaml): mic positions, rate")->required()->check(CLI::ExistingFile);
  app.add_option("--config", a.config, "search options (configs/onboard.yaml; or a toolkit config's search: section)")
      ->check(CLI::ExistingFile);
  app.add_option("--set", a.overrides, "override a search option: responder.weighting=phat (repeatable)");
  auto* audio = app.add_option_group("audio", "where the audio comes from (exactly one)");
  audio->add_option("--input", a.input, "a recording at the array's rate and channel count")->check(CLI::ExistingFile);
  audio->add_flag("--stdin", a.stdin_audio, "raw interleaved PCM on standard input (--format, --rate, --channels)");
  audio->add_option("--alsa", a.alsa, "an ALSA capture device (default, hw:1,0, ...)");
  audio->require_option(1);
  app.add_option("--format", a.format, "--stdin sample format: s16le or f32le")->capture_default_str();
  app.add_option("--rate", a.rate, "--stdin / --alsa sample rate in Hz (0: the array's)")->capture_default_str();
  app.add_option("--channels", a.channels, "--stdin / --alsa channels (0: the array's microphones)")->capture_default_str();
  auto* pose = app.add_option_group("poses", "where the poses come from (exactly one)");
  pose->add_option("--poses", a.poses, "pose log CSV t,x,y,z,roll,pitch,yaw")->check(CLI::ExistingFile);
  pose->add_option("--pose-stream", a.pose_stream,
                   "a FIFO, pipe or /dev/fd/N carrying the same CSV as the flight goes, read as rows arrive");
  pose->require_option(1);
  app.add_option("--pose-timeout", a.pose_timeout,
                 "seconds to wait for the pose stream to reach the audio before going on without (then: no_pose events)")
      ->capture_default_str()->check(CLI::Range(0.0, 3600.0));
  app.add_option("--pose-max-gap", a.pose_max_gap, "streamed rows further apart than this are a gap: no pose inside it")
      ->capture_default_str()->check(CLI::Range(0.001, 3600.0));
  app.add_option("--events", a.events, "events file (JSON lines: window, trigger, doa, position, no_fix, no_pose, summary)")
      ->required();
  app.add_option("--chunk", a.chunk, "seconds of audio per read")->capture_default_str()->check(CLI::Range(0.001, 10.0));
  app.add_option("--sync-seconds", a.sync_seconds, "fdatasync the events file every this many seconds of audio (0: only at the end)")
      ->capture_default_str()->check(CLI::Range(0.0, 3600.0));
  app.add_option("--status-seconds", a.status_seconds, "log a status line every this many seconds of audio")
      ->capture_default_str()->check(CLI::Range(1.0, 1e6));
  app.add_option("--threads", a.threads, "LibTorch threads (the flight computer's budget)")->capture_default_str()->check(CLI::Range(1, 256));
  app.add_option("--log-level", a.log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  app.add_option("--log-file", a.log_file, "also log to this file");
  try {
    app.parse(argc, argv);
    skyear::SetupLogging(a.log_level, a.log_file);
    at::set_num_threads(a.threads);
    return skyear::Run(a);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const skyear::Error& e) {
    std::cerr << "skyear-onboard: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "skyear-onboard: unexpected error: " << e.what() << "\n";
    return 1;
  }
}
