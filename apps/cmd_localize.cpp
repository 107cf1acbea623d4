// The localisation subcommands: `run` (Sentinel -> Responder -> localiser over a
// multi-channel recording and its pose log), `localize` (another system's directions of
// arrival through the same localiser) and `evaluate-flight` (events against a simulated
// flight's truth). Thin layers over runtime/search_pipeline, evaluation/direction_localization
// and evaluation/flight_evaluation.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "apps/cli_checks.h"
#include "apps/commands.h"
#include "audio/audio_file.h"
#include "evaluation/direction_localization.h"
#include "evaluation/flight_evaluation.h"
#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/options.h"
#include "core/resources.h"
#include "datasets/data_config.h"
#include "runtime/exported_model.h"
#include "runtime/pose_log.h"
#include "runtime/search_pipeline.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

// The search: section of --config (with --set applied), or the built-in defaults; not yet validated.
SearchOptions LoadSearchOptions(const std::string& config_file, const GlobalOptions& g) {
  SearchOptions options;
  if (!config_file.empty()) {
    const LoadedConfig config = LoadConfig(config_file, g.overrides);
    ReadOptions(config.root["search"], config_file, options, "search");
  } else if (!g.overrides.empty()) {
    throw ConfigError("--set needs --config (the overrides apply to its search: section)");
  }
  return options;
}

// The last position event's point and ellipsoid on stdout (nothing without one).
void PrintFinalPosition(const char* command, const std::string& last_position) {
  if (last_position.empty()) return;
  const auto p = nlohmann::json::parse(last_position);
  std::printf("%s: final position (%.2f, %.2f, %.2f) m from %d rays, 95%% ellipsoid semi-axes %.2f / %.2f / %.2f m\n", command,
              p["x"].get<double>(), p["y"].get<double>(), p["z"].get<double>(), p["rays_used"].get<int>(),
              p["ellipsoid95_semi_axes_m"][0].get<double>(), p["ellipsoid95_semi_axes_m"][1].get<double>(),
              p["ellipsoid95_semi_axes_m"][2].get<double>());
}

struct RunArgs {
  std::string model, array, input, poses, out, config;
  double chunk = 0.1;
  bool no_always_on = false;
};

void RunSearch(const RunArgs& a, const GlobalOptions& g) {
  SearchOptions options = LoadSearchOptions(a.config, g);
  options.always_on_responder = !a.no_always_on;
  options.Validate();
  const ArrayConfig array = LoadOptionsFile<ArrayConfig>(a.array);
  array.Validate();
  ExportedModel model = ExportedModel::Load(a.model);
  const PoseLog poses = PoseLog::Load(a.poses);

  for (const std::string& in : {a.input, a.model, a.poses, a.array}) RefuseOutputOverInput(in, a.out);
  AudioReader reader(a.input);
  const AudioInfo& info = reader.info();
  if (info.channels != array.num_mics())
    throw InputError(a.input + ": " + std::to_string(info.channels) + " channel(s), but the array " + a.array + " has " +
                     std::to_string(array.num_mics()) + " microphones");
  if (info.sample_rate != array.sample_rate)
    throw InputError(a.input + ": sample rate " + std::to_string(info.sample_rate) + " Hz, but the array " + a.array +
                     " runs at " + std::to_string(array.sample_rate) + " Hz");
  const double duration = static_cast<double>(info.frames) / info.sample_rate;
  const double held = poses.CoversAudio(duration);
  if (held > 0)
    spdlog::info("run: the pose log {} covers [{:.3f}, {:.3f}] s of {:.3f} s of audio; its end poses are held for the "
                 "{:.3f} s it leaves out (the most it may leave out at each end: {:.3f} s, two pose intervals)",
                 a.poses, poses.t_first(), poses.t_last(), duration, held, poses.hold_seconds());

  SearchPipeline pipeline(model, array, poses, options);
  // Events go to a temporary file renamed at the end: a failed run leaves no half file.
  if (!fs::path(a.out).parent_path().empty()) EnsureDirectory(fs::path(a.out).parent_path());
  AtomicFile file(a.out);
  std::ofstream out(file.temp_path());
  if (!out) throw OutputError(a.out + ": cannot write " + file.temp_path().string());
  SearchEventCounts counts;
  auto drain = [&] {
    for (const auto& e : pipeline.TakeEvents()) {
      const std::string line = SearchEventJson(e);
      out << line << "\n";
      counts.Add(e, line);
      if (e.type != SearchEvent::Type::kWindow) spdlog::debug("run: {}", line);
    }
  };
  const int64_t chunk = std::max<int64_t>(1, std::llround(a.chunk * info.sample_rate));
  std::vector<float> interleaved;
  Progress progress("run", info.frames);
  int64_t done = 0;
  while (const int64_t got = reader.Read(chunk, &interleaved)) {
    pipeline.AcceptWaveform(interleaved.data(), got);
    drain();
    done += got;
    progress.Update(done);
  }
  pipeline.InputFinished();
  drain();
  progress.Finish();

  const SearchCompute& c = pipeline.compute();
  const double sentinel_per_s = c.sentinel_cpu_s / duration;
  const double gated_per_s = (c.sentinel_cpu_s + c.responder_cpu_s + c.background_cpu_s + c.localizer_cpu_s) / duration;
  const double always_on_per_s = c.always_on_responder_cpu_s / duration;
  nlohmann::json s = {{"type", "summary"},
                      {"input", a.input},
                      {"poses", a.poses},
                      {"array", a.array},
                      {"model", a.model},
                      {"scenario", model.metadata().scenario},
                      {"d_th", pipeline.threshold()},
                      {"sentinel_hop_s", pipeline.sentinel_hop_seconds()},
                      {"config", a.config.empty() ? "built-in defaults" : a.config},
                      {"options", OptionsToString(options)},
                      {"audio_seconds", duration},
                      {"triggers", counts.triggers},
                      {"doas", counts.doas},
                      {"usable_doas", counts.usable_doas},
                      {"positions", counts.positions},
                      {"cpu_s_per_flight_s",
                       {{"sentinel", sentinel_per_s},
                        {"responder_observations", c.responder_cpu_s / duration},
                        {"responder_background_noise", c.background_cpu_s / duration},
                        {"localizer", c.localizer_cpu_s / duration},
                        {"gated_total", gated_per_s},
                        {"always_on_responder", always_on_per_s},
                        {"always_on_observations", c.always_on_observations}}},
                      {"peak_rss_mib", PeakRssMib()}};
  if (!counts.last_position.empty()) s["final_position"] = nlohmann::json::parse(counts.last_position);
  out << s.dump() << "\n";
  out.close();
  if (!out) throw OutputError(a.out + ": write failed");
  file.Commit();
  std::printf("run: %s (%.1f s, %d mics at %d Hz, model %s, scenario %s, D_th %.4f, %s): %d triggers, %d DoAs (%d usable), "
              "%d position fixes -> %s\n",
              a.input.c_str(), duration, array.num_mics(), array.sample_rate, a.model.c_str(),
              model.metadata().scenario.c_str(), pipeline.threshold(), a.config.empty() ? "default options" : a.config.c_str(),
              counts.triggers, counts.doas, counts.usable_doas, counts.positions, a.out.c_str());
  PrintFinalPosition("run", counts.last_position);
  std::printf("run: CPU seconds per flight second (1 thread): Sentinel only %.4f; with the Responder (observations and "
              "background noise estimate) and the localiser "
              "%.4f; an always-on full-array Responder (every %.2f s hop, %d observations) %.4f\n",
              sentinel_per_s, gated_per_s, pipeline.sentinel_hop_seconds(), c.always_on_observations, always_on_per_s);
}

struct LocalizeArgs {
  std::string directions, poses, out, config, audio;
};

void LocalizeExternal(const LocalizeArgs& a, const GlobalOptions& g) {
  SearchOptions options = LoadSearchOptions(a.config, g);
  options.Validate();
  const PoseLog poses = PoseLog::Load(a.poses);
  const std::vector<ExternalDirection> directions = ReadDirections(a.directions);
  double duration = std::nan("");
  if (!a.audio.empty()) {
    const AudioInfo info = AudioReader(a.audio).info();
    duration = static_cast<double>(info.frames) / info.sample_rate;
  }
  for (const std::string& in : {a.directions, a.poses, a.audio, a.config})
    if (!in.empty()) RefuseOutputOverInput(in, a.out);
  const DirectionLocalization result = LocalizeDirections(directions, a.directions, poses, options);

  if (!fs::path(a.out).parent_path().empty()) EnsureDirectory(fs::path(a.out).parent_path());
  AtomicFile file(a.out);
  std::ofstream out(file.temp_path());
  if (!out) throw OutputError(a.out + ": cannot write " + file.temp_path().string());
  SearchEventCounts counts;
  for (const auto& e : result.events) {
    const std::string line = SearchEventJson(e);
    out << line << "\n";
    counts.Add(e, line);
  }
  nlohmann::json s = {{"type", "summary"},
                      {"command", "localize"},
                      {"directions", a.directions},
                      {"poses", a.poses},
                      {"config", a.config.empty() ? "built-in defaults" : a.config},
                      {"options", OptionsToString(options)},
                      {"triggers", 0},
                      {"doas", counts.doas},
                      {"usable_doas", counts.usable_doas},
                      {"refused_doas", result.refused},
                      {"positions", counts.positions},
                      {"localizer_cpu_s", result.localizer_cpu_s}};
  if (!a.audio.empty()) {
    s["input"] = a.audio;
    s["audio_seconds"] = duration;
    s["cpu_s_per_flight_s"] = {{"localizer", result.localizer_cpu_s / duration}};
  }
  if (!counts.last_position.empty()) s["final_position"] = nlohmann::json::parse(counts.last_position);
  out << s.dump() << "\n";
  out.close();
  if (!out) throw OutputError(a.out + ": write failed");
  file.Commit();
  std::printf("localize: %s (%d directions, %d usable, %d refused sky-side), poses %s, %s: %d position fixes -> %s\n",
              a.directions.c_str(), counts.doas, counts.usable_doas, result.refused, a.poses.c_str(),
              a.config.empty() ? "default options" : a.config.c_str(), counts.positions, a.out.c_str());
  PrintFinalPosition("localize", counts.last_position);
}

struct EvaluateFlightArgs {
  std::string events, truth, out;
};

}  // namespace

void RegisterLocalizeCommands(CLI::App& app, GlobalOptions& global) {
  static RunArgs r;
  auto* run = app.add_subcommand(
      "run",
      "the onboard chain over a multi-channel recording: the Sentinel on mic 0; the Responder's DoA on every window "
      "scored above D_th and, once a trigger has woken it, on every window from search.awake_seconds before it (as far "
      "as the ring buffer holds) to search.awake_seconds after it; the continuous localisation over all rays; one JSON "
      "object per line (window, trigger, doa, position, no_fix, summary) to --out");
  run->add_option("--model", r.model, "exported model (skyear export)")->required()->check(CLI::ExistingFile);
  run->add_option("--array", r.array, "array config (configs/arrays/*.yaml): mic positions, rate")->required()->check(CLI::ExistingFile);
  run->add_option("--input", r.input, "M-channel recording at the array's rate (e.g. simulate-flight's array.wav)")
      ->required()
      ->check(CLI::ExistingFile);
  run->add_option("--poses", r.poses, "pose log CSV t,x,y,z,roll,pitch,yaw covering the recording")->required()->check(CLI::ExistingFile);
  run->add_option("--out", r.out, "events file (JSON lines)")->required();
  run->add_option("--config", r.config, "config whose search: section sets Sentinel, Responder and localiser options")
      ->check(CLI::ExistingFile);
  run->add_option("--set", global.overrides, "override a config value: search.responder.weighting=phat (repeatable)");
  run->add_option("--chunk", r.chunk, "seconds of audio per AcceptWaveform call")->capture_default_str()->check(NumberIn(0.001, 3600, false, "s"));
  run->add_flag("--no-always-on", r.no_always_on, "skip measuring an always-on Responder (the compute comparison)");
  run->callback([&global] { RunSearch(r, global); });

  static LocalizeArgs l;
  auto* loc = app.add_subcommand(
      "localize",
      "another system's directions of arrival through the toolkit's localiser: each CSV row (t, a unit direction in the "
      "array frame, optional weight) becomes a ray with the pose at t as the Responder's observations do, with the same "
      "sky-side test, hypotheses of consistent rays and localiser (search.consensus, search.localizer) as run; doa, "
      "position, no_fix and summary events as run writes them, for evaluate-flight");
  loc->add_option("--directions", l.directions,
                  "CSV with the header t,x,y,z or t,x,y,z,weight: seconds on the recording's clock, a unit direction from "
                  "the array towards the source in the frame of the array config's mic positions (the body frame: x "
                  "forward, y left, z up), the ray's weight (default 1; 0: reported, not used)")
      ->required()
      ->check(CLI::ExistingFile);
  loc->add_option("--poses", l.poses, "pose log CSV t,x,y,z,roll,pitch,yaw covering the directions' times")->required()->check(CLI::ExistingFile);
  loc->add_option("--out", l.out, "events file (JSON lines)")->required();
  loc->add_option("--config", l.config, "config whose search.consensus and search.localizer sections set the localiser")
      ->check(CLI::ExistingFile);
  loc->add_option("--set", global.overrides, "override a config value: search.consensus.enabled=false (repeatable)");
  loc->add_option("--audio", l.audio,
                  "the recording the directions come from (read for its length only): recorded in the summary, so that "
                  "evaluate-flight checks that events and truth belong together, and the localiser's CPU per flight second")
      ->check(CLI::ExistingFile);
  loc->callback([&global] { LocalizeExternal(l, global); });

  static EvaluateFlightArgs e;
  auto* ev = app.add_subcommand("evaluate-flight",
                                "score a run's events against a simulated flight's truth: per-observation CSV, summary.json "
                                "and the flyover figure (route, triggers and rays; SNR and D_re along x; error along x)");
  ev->add_option("--events", e.events, "events of skyear run (or skyear localize)")->required()->check(CLI::ExistingFile);
  ev->add_option("--truth", e.truth, "truth.json of skyear simulate-flight")->required()->check(CLI::ExistingFile);
  ev->add_option("--out", e.out, "output folder")->required();
  ev->callback([] {
    const FlightEvaluation result = EvaluateFlight(e.events, e.truth, e.out);
    std::cout << result.summary;
  });
}

}  // namespace skyear
