// Flight simulation (`skyear simulate-flight`): a flight config (configs/flights/) names a
// scenario, an array, a victim calling repeatedly at a world position, a trajectory (the
// paper's flyover as hover points every X m, or continuous flight), the rotors and a seed.
// From a corpus it renders what the M-channel array hears along the trajectory: the victim
// by the array scene simulator (datasets/array_scene.h), the UAV's ego-noise from
// body-fixed rotors, the ambience as a diffuse field of plane waves. It writes array.wav,
// poses.csv and truth.json (and, optionally, victim-only and noise-only WAVs) atomically.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "audio/array.h"
#include "datasets/array_scene.h"
#include "datasets/corpus.h"
#include "datasets/data_config.h"
#include "datasets/scenario.h"

namespace skyear {

// The victim: calls made of `clips_per_call` active clips of `clip_seconds` from different
// victim recordings (picked as the paper's test-audio protocol picks them), separated by
// pauses drawn uniformly from pause_s = [min, max], at the scenario's victim level at the
// propagation reference distance. Call times are emission times at the victim.
struct VictimOptions {
  std::vector<double> position_m = {0.0, 0.0, 0.0};  // world frame
  double first_call_s = 0.0;  // emission time of the first call's start (may be negative)
  std::vector<double> pause_s = {0.5, 1.5};
  int clips_per_call = 2;
  double clip_seconds = 1.0;

  template <class V>
  void Visit(V& v) {
    v("position_m", position_m);
    v("first_call_s", first_call_s);
    v("pause_s", pause_s);
    v("clips_per_call", clips_per_call);
    v("clip_seconds", clip_seconds);
  }
  void Validate() const;
  double call_seconds() const { return clips_per_call * clip_seconds; }
};

// The route: a polyline of waypoints (world frame, metres).
//   hover-points: hover points every spacing_m along each leg (each waypoint is one), the
//     array holding still for hover_seconds at each. transit_speed_mps = 0 records the
//     hovers only, back to back, as the paper's separate observations (the position jumps
//     between hover recordings); > 0 also records the straight transit between points.
//   continuous: flight along the polyline at speed_mps without stopping.
// Attitude: roll and pitch constant; yaw constant (yaw: fixed) or the heading of the
// current leg (yaw: along-track; it turns instantly at a waypoint).
struct TrajectoryOptions {
  std::string kind = "hover-points";  // hover-points | continuous
  std::vector<std::vector<double>> waypoints_m;
  double spacing_m = 10.0;
  double hover_seconds = 2.0;
  double transit_speed_mps = 0.0;
  double speed_mps = 5.0;
  std::string yaw = "fixed";  // fixed | along-track
  double yaw_rad = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;

  template <class V>
  void Visit(V& v) {
    v("kind", kind);
    v("waypoints_m", waypoints_m);
    v("spacing_m", spacing_m);
    v("hover_seconds", hover_seconds);
    v("transit_speed_mps", transit_speed_mps);
    v("speed_mps", speed_mps);
    v("yaw", yaw);
    v("yaw_rad", yaw_rad);
    v("roll_rad", roll_rad);
    v("pitch_rad", pitch_rad);
  }
  void Validate() const;
};

// Rotor point sources in the body frame (x forward, y left, z up), each fed its own UAV
// recording segment, scaled so that their sum at mic 0 is the scenario's UAV level.
struct RotorOptions {
  std::vector<std::vector<double>> positions_m = {{0.2, 0.2, 0.05}, {0.2, -0.2, 0.05}, {-0.2, 0.2, 0.05}, {-0.2, -0.2, 0.05}};

  template <class V>
  void Visit(V& v) {
    v("positions_m", positions_m);
  }
  void Validate() const;
};

// The ambience as a diffuse field: plane_waves far plane waves from directions uniform on
// the sphere, each an independent ambience segment, their sum at mic 0 at the scenario's
// ambience level. Directions are fixed in the body frame (an isotropic field's statistics
// do not depend on the attitude) and the array's translation is ignored (no Doppler on the
// ambience), so each wave reaches each mic with a constant delay.
struct AmbienceFieldOptions {
  int plane_waves = 16;

  template <class V>
  void Visit(V& v) {
    v("plane_waves", plane_waves);
  }
  void Validate() const;
};

struct FlightRenderOptions {
  double pose_rate_hz = 50.0;
  double observation_seconds = 1.0;  // continuous flight: truth per window of this length
  InterpolationOptions interpolation;

  template <class V>
  void Visit(V& v) {
    v("pose_rate_hz", pose_rate_hz);
    v("observation_seconds", observation_seconds);
    v("interpolation", interpolation);
  }
  void Validate() const;
};

struct FlightConfig {
  std::string base_config = "../default.yaml";  // data-pipeline config: corpus preparation, test-audio protocol
  std::string scenario = "desert";  // a name (the base config's scenarios_dir) or a YAML path
  std::string array;                // array YAML; empty: the base config's array
  uint64_t seed = 0;
  VictimOptions victim;
  TrajectoryOptions trajectory;
  RotorOptions rotors;
  AmbienceFieldOptions ambience;
  FlightRenderOptions render;

  template <class V>
  void Visit(V& v) {
    v("base_config", base_config);
    v("scenario", scenario);
    v("array", array);
    v("seed", seed);
    v("victim", victim);
    v("trajectory", trajectory);
    v("rotors", rotors);
    v("ambience", ambience);
    v("render", render);
  }
  void Validate() const;
  Vec3 victim_position() const;
  std::vector<Vec3> rotor_positions() const;
};

// A loaded flight: the file, its options after overrides, and what it names. Relative
// paths (base_config, array, a scenario YAML) resolve against the flight file's folder.
struct LoadedFlight {
  std::filesystem::path file;
  std::vector<std::string> overrides;
  FlightConfig flight;
  LoadedConfig base;
  ScenarioConfig scenario;
  std::filesystem::path array_file;
  ArrayConfig array;

  std::string ResolvedYaml() const;  // flight, base config, scenario and array, as YAML
};

// Throws ConfigError naming the file and the key for anything invalid (including the
// files it names), InputError when a named file cannot be read.
LoadedFlight LoadFlight(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

struct HoverPoint {
  int index = 0;
  int leg = 0;  // waypoint i to i + 1
  Vec3 position = Vec3::Zero();
  int64_t begin_sample = 0;
  int64_t end_sample = 0;
};

// The flight in samples: the one place where hover, transit and total sample counts are
// derived from the options.
struct FlightPlan {
  Trajectory trajectory;
  std::vector<HoverPoint> hovers;  // empty for continuous flight
  double path_length_m = 0.0;

  // Poses every 1 / rate_hz s from t = 0 to the first row at or after the end of the audio.
  std::vector<ArrayPose> PoseTrack(double rate_hz) const;
};

FlightPlan PlanFlight(const TrajectoryOptions& options, int sample_rate);

struct VictimCall {
  int index = 0;
  double start_s = 0.0;  // emission times
  double end_s = 0.0;
};

// Calls from first_call_s until the first one starting at or after until_s; pause lengths
// drawn from `seed`. Start times are rounded to the sample grid of `sample_rate`.
std::vector<VictimCall> ScheduleVictimCalls(const VictimOptions& options, double until_s, int sample_rate,
                                            uint64_t seed);

struct FlightRequest {
  std::filesystem::path out_dir;
  std::optional<uint64_t> seed;  // overrides the flight's seed
  bool write_components = false;  // also victim.wav (victim only) and noise.wav (UAV + ambience)
  int threads = 1;
};

struct FlightSummary {
  uint64_t seed = 0;
  int64_t frames = 0;
  int channels = 0;
  int sample_rate = 0;
  double duration_s = 0.0;
  int hover_points = 0;
  int victim_calls = 0;
  double max_call_snr_db = -300.0;  // best victim call at mic 0
  double uav_db_spl_mic0 = 0.0;     // measured active levels at mic 0
  double ambience_db_spl_mic0 = 0.0;
  std::string describe;  // one line of provenance
};

// Loads the scenario's recordings from `corpus`, renders the flight and writes the output
// folder. Inputs are all read and checked before anything is written.
FlightSummary SimulateFlight(const LoadedFlight& flight, const Corpus& corpus, const FlightRequest& request);

}  // namespace skyear
