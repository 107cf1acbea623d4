// Flight configs (configs/flights/): a scenario, an array, a victim calling repeatedly at a
// world position, a trajectory (the paper's flyover as hover points every X m, or continuous
// flight), the rotors, the ambience field and a seed, read from YAML with every relative path
// resolved against the flight file's folder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "audio/array.h"
#include "datasets/data_config.h"
#include "datasets/scenario.h"
#include "sim/array_scene.h"

namespace skyear {

// [x, y, z] from a validated 3-element option.
Vec3 Vec3FromTriple(const std::vector<double>& v);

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

}  // namespace skyear
