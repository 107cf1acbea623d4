// Flight simulation (see flight.h).
#include "sim/flight.h"

#include <spdlog/spdlog.h>

#include <cstdio>

#include "audio/audio_file.h"
#include "core/error.h"
#include "core/files.h"
#include "sim/flight_render.h"
#include "sim/flight_truth.h"

namespace skyear {

FlightSummary SimulateFlight(const LoadedFlight& lf, const Corpus& corpus, const FlightRequest& request) {
  if (request.out_dir.empty()) throw ConfigError("--out: expected an output folder");
  const FlightConfig& fc = lf.flight;
  const ArrayConfig& array = lf.array;
  const uint64_t seed = request.seed.value_or(fc.seed);
  const FlightPlan plan = PlanFlight(fc.trajectory, array.sample_rate);
  const int64_t frames = plan.trajectory.total_samples();
  spdlog::info("simulate-flight: {} route of {:.1f} m, {} hover points, {:.2f} s at {} Hz x {} mics ({:.0f} MB per M-channel buffer)",
               fc.trajectory.kind, plan.path_length_m, plan.hovers.size(), plan.trajectory.duration_s(),
               array.sample_rate, array.num_mics(), frames * array.num_mics() * 4.0 / 1e6);
  RenderedFlight r = RenderFlight(lf, corpus, plan, seed, request.write_components, request.threads);

  double best_call_snr = -300.0;
  const nlohmann::json truth = FlightTruthJson(lf, plan, r, corpus, seed, request.write_components, &best_call_snr);
  const ScenarioConfig& scenario = lf.scenario;
  const double duration = plan.trajectory.duration_s();

  // Everything is rendered and checked: only now does the output folder appear.
  EnsureDirectory(request.out_dir);
  if (request.write_components) {
    WriteAudio(request.out_dir / "noise.wav", r.mix);
    WriteAudio(request.out_dir / "victim.wav", r.victim);
    for (size_t i = 0; i < r.mix.samples.size(); ++i) r.mix.samples[i] += r.victim.samples[i];
    r.victim = AudioBuffer{};
  }
  WriteAudio(request.out_dir / "array.wav", r.mix);
  WriteTextFileAtomic(request.out_dir / "poses.csv", PosesCsv(plan, fc.render.pose_rate_hz));
  WriteTextFileAtomic(request.out_dir / "resolved_config.yaml", lf.ResolvedYaml());
  WriteTextFileAtomic(request.out_dir / "truth.json", truth.dump(2) + "\n");  // last: marks a complete folder

  FlightSummary s;
  s.seed = seed;
  s.frames = frames;
  s.channels = array.num_mics();
  s.sample_rate = array.sample_rate;
  s.duration_s = duration;
  s.hover_points = static_cast<int>(plan.hovers.size());
  s.victim_calls = static_cast<int>(r.calls.size());
  s.max_call_snr_db = best_call_snr;
  s.uav_db_spl_mic0 = r.uav_active_db_spl;
  s.ambience_db_spl_mic0 = r.ambience_active_db_spl;
  char line[1024];
  std::snprintf(line, sizeof line, "config %s, seed %llu, scenario %s, %s, corpus %s, %s",
                lf.file.string().c_str(), static_cast<unsigned long long>(seed), scenario.name.c_str(),
                scenario.propagation.Describe().c_str(), corpus.origin.c_str(), fc.render.interpolation.Describe().c_str());
  s.describe = line;
  return s;
}

}  // namespace skyear
