// The simulate-flight subcommand: renders a flight config (configs/flights/) from a corpus
// into array.wav + poses.csv + truth.json; a thin layer over sim/flight.h.
#include <cstdio>
#include <iostream>

#include "apps/commands.h"
#include "core/error.h"
#include "datasets/corpus.h"
#include "sim/flight.h"

namespace skyear {
namespace {

struct FlightArgs {
  std::string config, manifest, out;
  uint64_t seed = 0;
  bool seed_given = false;
  bool write_components = false;
};

void RunSimulateFlight(const FlightArgs& a, const GlobalOptions& g) {
  const LoadedFlight flight = LoadFlight(a.config, g.overrides);
  const Corpus corpus = LoadManifest(a.manifest);
  FlightRequest request;
  request.out_dir = a.out;
  if (a.seed_given) request.seed = a.seed;
  request.write_components = a.write_components;
  request.threads = g.threads;
  const FlightSummary s = SimulateFlight(flight, corpus, request);
  std::printf("simulate-flight: wrote %d ch x %.2f s at %d Hz (%d hover points, %d victim calls, best call SNR at mic 0 "
              "%.1f dB; mic-0 UAV %.1f, ambience %.1f dB SPL) to %s; %s\n",
              s.channels, s.duration_s, s.sample_rate, s.hover_points, s.victim_calls, s.max_call_snr_db,
              s.uav_db_spl_mic0, s.ambience_db_spl_mic0, a.out.c_str(), s.describe.c_str());
}

}  // namespace

void RegisterFlightCommand(CLI::App& app, GlobalOptions& global) {
  static FlightArgs args;
  auto* f = app.add_subcommand("simulate-flight", "render a UAV flight over a calling victim: M-channel array.wav, poses.csv, truth.json");
  f->footer(
      "Simulates what the UAV's microphone array hears along a flight (by default the paper's flyover: hover points "
      "every 10 m from (-500,-4,h) along y to 5 m, then along x to 200 m). The victim calls repeatedly at its world "
      "position (active clips of the corpus' victim recordings, picked as the test-audio protocol picks them, with random "
      "pauses) and reaches each mic with the exact, time-varying delay |s - r_m(t)|/c (so Doppler appears) and the "
      "scenario's propagation law; the UAV's ego-noise comes from rotor point sources fixed in the body frame (1/d near "
      "field), the ambience from a diffuse field of plane waves; mic 0 hears the scenario's UAV and ambience levels. "
      "--config is the flight YAML (configs/flights/desert.yaml, forest.yaml); it names its base config, scenario, "
      "array, victim, trajectory, rotors and seed (docs/flight.md). Writes into --out: array.wav (float32, the array's "
      "rate), poses.csv (t,x,y,z,roll,pitch,yaw), truth.json (victim calls and per-observation distance and mic-0 SNR, "
      "resolved config, seeds, corpus) and resolved_config.yaml; --write-components adds victim.wav and noise.wav.");
  AddConfigOptions(f, &args.config, &global);
  f->get_option("--config")->required()->description("flight YAML (e.g. configs/flights/desert.yaml)");
  f->add_option("--manifest", args.manifest, "corpus manifest (file,role,scenario,source,licence)")
      ->required()->check(CLI::ExistingFile);
  f->add_option("--out", args.out, "output folder")->required();
  auto* seed = f->add_option("--seed", args.seed, "random seed (default: the flight config's seed)");
  f->add_flag("--write-components", args.write_components, "also write victim.wav (victim only) and noise.wav (UAV + ambience)");
  f->callback([seed, &global] {
    args.seed_given = seed->count() > 0;
    RunSimulateFlight(args, global);
  });
}

}  // namespace skyear
