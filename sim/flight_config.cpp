// Flight configs (see flight_config.h): validation and loading with every named file.
#include "sim/flight_config.h"

#include <cmath>

#include "core/error.h"
#include "core/options.h"
#include "sim/flight_plan.h"

namespace skyear {
namespace fs = std::filesystem;
namespace {

// The message of an error without its "config error: " style prefix, for re-raising it
// with the file that caused it.
std::string Reason(const Error& e) {
  std::string s = e.what();
  for (const char* prefix : {"config error: ", "input error: "}) {
    const std::string p = prefix;
    if (s.compare(0, p.size(), p) == 0) return s.substr(p.size());
  }
  return s;
}

void RequireTriple(const std::vector<double>& v, const std::string& key) {
  if (v.size() != 3)
    throw ConfigError(key + ": expected 3 numbers [x, y, z] in metres, got " + std::to_string(v.size()));
  for (double x : v)
    if (!std::isfinite(x)) throw ConfigError(key + ": expected finite numbers");
}

}  // namespace

Vec3 Vec3FromTriple(const std::vector<double>& v) { return Vec3(v[0], v[1], v[2]); }

void VictimOptions::Validate() const {
  RequireTriple(position_m, "victim.position_m");
  if (!std::isfinite(first_call_s)) throw ConfigError("victim.first_call_s: expected a finite number");
  if (pause_s.size() != 2 || !(pause_s[0] >= 0) || !(pause_s[1] >= pause_s[0]))
    throw ConfigError("victim.pause_s: expected [min, max] seconds with 0 <= min <= max");
  if (clips_per_call < 1)
    throw ConfigError("victim.clips_per_call: expected >= 1, got " + std::to_string(clips_per_call));
  RequirePositive(clip_seconds, "victim.clip_seconds");
}

void TrajectoryOptions::Validate() const {
  RequireOneOf(kind, {"hover-points", "continuous"}, "trajectory.kind");
  RequireOneOf(yaw, {"fixed", "along-track"}, "trajectory.yaw");
  const size_t min_points = kind == "continuous" ? 2 : 1;
  if (waypoints_m.size() < min_points)
    throw ConfigError("trajectory.waypoints_m: expected at least " + std::to_string(min_points) + " waypoints for " +
                      kind + ", got " + std::to_string(waypoints_m.size()));
  for (size_t i = 0; i < waypoints_m.size(); ++i) {
    RequireTriple(waypoints_m[i], "trajectory.waypoints_m[" + std::to_string(i) + "]");
    if (i > 0 && (Vec3FromTriple(waypoints_m[i]) - Vec3FromTriple(waypoints_m[i - 1])).norm() < 1e-6)
      throw ConfigError("trajectory.waypoints_m[" + std::to_string(i) + "]: same position as the waypoint before it");
  }
  RequirePositive(spacing_m, "trajectory.spacing_m");
  RequirePositive(hover_seconds, "trajectory.hover_seconds");
  if (!(transit_speed_mps >= 0))
    throw ConfigError("trajectory.transit_speed_mps: expected >= 0 (0: hovers only), got " + std::to_string(transit_speed_mps));
  RequirePositive(speed_mps, "trajectory.speed_mps");
  for (const auto& [key, value] : {std::pair<const char*, double>{"trajectory.yaw_rad", yaw_rad},
                                   {"trajectory.roll_rad", roll_rad}, {"trajectory.pitch_rad", pitch_rad}})
    if (!std::isfinite(value)) throw ConfigError(std::string(key) + ": expected a finite angle in radians");
  // Bounds on the work a flight file can ask for: spacing_m 1e-6 asked for billions of hover
  // points (4.5 GB and growing), waypoints 1e7 m apart for days of audio.
  constexpr double kMaxCoordinate = 100e3, kMaxPoints = 10000, kMaxAudioSeconds = 3600;
  double route = 0;
  for (size_t i = 0; i < waypoints_m.size(); ++i) {
    for (double c : waypoints_m[i])
      if (std::abs(c) > kMaxCoordinate)
        throw ConfigError("trajectory.waypoints_m[" + std::to_string(i) + "]: expected coordinates within +-100 km, got " +
                          std::to_string(c) + " m");
    if (i > 0) route += (Vec3FromTriple(waypoints_m[i]) - Vec3FromTriple(waypoints_m[i - 1])).norm();
  }
  double seconds = route / speed_mps;
  if (kind == "hover-points") {
    const double points = std::floor(route / spacing_m) + waypoints_m.size();
    if (points > kMaxPoints)
      throw ConfigError("trajectory.spacing_m: " + std::to_string(spacing_m) + " m along a " + std::to_string(route) +
                        " m route makes about " + std::to_string(static_cast<long long>(points)) +
                        " hover points; expected at most 10000 (a larger spacing or a shorter route)");
    seconds = points * hover_seconds + (transit_speed_mps > 0 ? route / transit_speed_mps : 0);
  }
  if (seconds > kMaxAudioSeconds)
    throw ConfigError("trajectory: the flight would record about " + std::to_string(static_cast<long long>(seconds)) +
                      " s of array audio; expected at most 3600 s (split the route into several flights)");
}

void RotorOptions::Validate() const {
  if (positions_m.empty()) throw ConfigError("rotors.positions_m: expected at least one rotor");
  for (size_t i = 0; i < positions_m.size(); ++i) RequireTriple(positions_m[i], "rotors.positions_m[" + std::to_string(i) + "]");
}

void AmbienceFieldOptions::Validate() const {
  if (plane_waves < 1 || plane_waves > 1024)
    throw ConfigError("ambience.plane_waves: expected 1 to 1024, got " + std::to_string(plane_waves));
}

void FlightRenderOptions::Validate() const {
  RequirePositive(pose_rate_hz, "render.pose_rate_hz");
  RequirePositive(observation_seconds, "render.observation_seconds");
  try {
    interpolation.Validate();
  } catch (const ConfigError& e) {
    throw ConfigError("render." + Reason(e));
  }
}

void FlightConfig::Validate() const {
  if (scenario.empty()) throw ConfigError("scenario: expected a scenario name or YAML path");
  if (base_config.empty()) throw ConfigError("base_config: expected the data-pipeline config (e.g. ../default.yaml)");
  victim.Validate();
  trajectory.Validate();
  rotors.Validate();
  ambience.Validate();
  render.Validate();
}

Vec3 FlightConfig::victim_position() const { return Vec3FromTriple(victim.position_m); }

std::vector<Vec3> FlightConfig::rotor_positions() const {
  std::vector<Vec3> out;
  for (const auto& p : rotors.positions_m) out.push_back(Vec3FromTriple(p));
  return out;
}

LoadedFlight LoadFlight(const fs::path& file, const std::vector<std::string>& overrides) {
  LoadedFlight f;
  f.file = file;
  f.overrides = overrides;
  const std::string where = file.string();
  YAML::Node root = LoadYamlFile(file);
  for (const auto& o : overrides) ApplyOverride(root, o);
  ReadOptions(root, where, f.flight);
  try {
    f.flight.Validate();
  } catch (const ConfigError& e) {
    throw ConfigError(where + ": " + Reason(e));
  }
  const fs::path dir = file.parent_path();
  const fs::path base_path = dir / f.flight.base_config;
  std::error_code ec;
  if (!fs::is_regular_file(base_path, ec))
    throw ConfigError(where + ": base_config: no file " + base_path.string());
  f.base = LoadConfig(base_path);
  std::string scenario = f.flight.scenario;
  const fs::path sp(scenario);
  if (sp.extension() == ".yaml" || sp.extension() == ".yml") scenario = (dir / sp).string();
  try {
    f.scenario = f.base.LoadScenario(scenario);
  } catch (const Error& e) {
    throw ConfigError(where + ": scenario: " + Reason(e));
  }
  f.array_file = f.flight.array.empty() ? base_path.parent_path() / f.base.data.array : dir / f.flight.array;
  try {
    f.array = LoadOptionsFile<ArrayConfig>(f.array_file);
  } catch (const InputError&) {
    throw ConfigError(where + ": array: cannot read array file " + f.array_file.string());
  } catch (const ConfigError& e) {
    throw ConfigError(where + ": array: " + f.array_file.string() + ": " + Reason(e));
  }
  for (size_t i = 0; i < f.flight.rotors.positions_m.size(); ++i)
    for (int m = 0; m < f.array.num_mics(); ++m) {
      const Vec3 mic(f.array.mics[m][0], f.array.mics[m][1], f.array.mics[m][2]);
      if ((Vec3FromTriple(f.flight.rotors.positions_m[i]) - mic).norm() < 0.01)
        throw ConfigError(where + ": rotors.positions_m[" + std::to_string(i) + "]: within 1 cm of mic " +
                          std::to_string(m) + " (a 1/d near field needs some distance)");
    }
  try {
    PlanFlight(f.flight.trajectory, f.array.sample_rate);  // sizes that only the array's rate can check
  } catch (const ConfigError& e) {
    throw ConfigError(where + ": " + Reason(e));
  }
  return f;
}

std::string LoadedFlight::ResolvedYaml() const {
  YAML::Node root(YAML::NodeType::Map);
  root["flight_file"] = file.string();
  YAML::Node ov(YAML::NodeType::Sequence);
  for (const auto& o : overrides) ov.push_back(o);
  root["overrides"] = ov;
  root["flight"] = OptionsToYaml(flight);
  root["base_config_file"] = base.file.string();
  root["base_config"] = OptionsToYaml(base.data);
  root["scenario_resolved"] = OptionsToYaml(scenario);
  root["array_file"] = array_file.string();
  root["array_resolved"] = OptionsToYaml(array);
  return YamlToString(root);
}

}  // namespace skyear
