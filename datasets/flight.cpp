// Flight simulation (see flight.h).
#include "datasets/flight.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "audio/audio_file.h"
#include "audio/level.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/options.h"
#include "core/rng.h"
#include "datasets/audio_pool.h"
#include "datasets/test_audio.h"
#include "skyear/version.h"

namespace skyear {
namespace fs = std::filesystem;
namespace {

using nlohmann::json;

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

Vec3 ToVec3(const std::vector<double>& v) { return Vec3(v[0], v[1], v[2]); }
json ToJson(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

// Options structs as JSON, through the same Visit() that reads and prints them.
class JsonOptionWriter {
 public:
  template <class T>
  void operator()(const char* key, const T& value) {
    if constexpr (HasVisit<T>::value) {
      JsonOptionWriter sub;
      const_cast<T&>(value).Visit(sub);
      node_[key] = sub.node_;
    } else {
      node_[key] = value;
    }
  }
  json node() const { return node_; }

 private:
  json node_ = json::object();
};

template <class T>
json OptionsToJson(const T& options) {
  JsonOptionWriter w;
  const_cast<T&>(options).Visit(w);
  return w.node();
}

// A dB value or null when there is nothing to measure.
json DbOrNull(double db) { return db <= -299.0 || db >= 299.0 ? json(nullptr) : json(db); }

}  // namespace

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
    if (i > 0 && (ToVec3(waypoints_m[i]) - ToVec3(waypoints_m[i - 1])).norm() < 1e-6)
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

Vec3 FlightConfig::victim_position() const { return ToVec3(victim.position_m); }

std::vector<Vec3> FlightConfig::rotor_positions() const {
  std::vector<Vec3> out;
  for (const auto& p : rotors.positions_m) out.push_back(ToVec3(p));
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
      if ((ToVec3(f.flight.rotors.positions_m[i]) - mic).norm() < 0.01)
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

FlightPlan PlanFlight(const TrajectoryOptions& options, int sample_rate) {
  options.Validate();
  std::vector<Vec3> waypoints;
  for (const auto& w : options.waypoints_m) waypoints.push_back(ToVec3(w));
  const int legs = static_cast<int>(waypoints.size()) - 1;
  const Attitude fixed{options.roll_rad, options.pitch_rad, options.yaw_rad};
  auto attitude_of_leg = [&](int leg) {
    Attitude a = fixed;
    if (options.yaw == "along-track" && legs > 0) {
      const Vec3 d = waypoints[leg + 1] - waypoints[leg];
      a.yaw = std::atan2(d.y(), d.x());
    }
    return a;
  };
  FlightPlan plan{Trajectory::Stationary(sample_rate, 1, waypoints[0]), {}, 0.0};
  for (int i = 0; i < legs; ++i) plan.path_length_m += (waypoints[i + 1] - waypoints[i]).norm();

  std::vector<TrajectorySegment> segments;
  int64_t cursor = 0;
  auto add = [&](const Vec3& from, const Vec3& to, const Attitude& a, int64_t samples) {
    if (samples <= 0) return;
    segments.push_back({cursor, cursor + samples, from, to, a});
    cursor += samples;
  };
  if (options.kind == "hover-points") {
    const int64_t hover_samples = std::llround(options.hover_seconds * sample_rate);
    if (hover_samples < 1)
      throw ConfigError("trajectory.hover_seconds: " + std::to_string(options.hover_seconds) + " s is under one sample");
    struct Point {
      Vec3 position;
      int leg;
    };
    std::vector<Point> points;
    for (int i = 0; i < legs; ++i) {
      const Vec3 d = waypoints[i + 1] - waypoints[i];
      const double length = d.norm();
      // Every spacing_m from the leg's start; the leg's end opens the next leg (or closes the route).
      const int64_t count = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(length / options.spacing_m - 1e-9)));
      const Vec3 unit = d / length;  // exact for axis-aligned legs, so hover points land on round coordinates
      for (int64_t k = 0; k < count; ++k) points.push_back({waypoints[i] + unit * (k * options.spacing_m), i});
    }
    points.push_back({waypoints.back(), std::max(0, legs - 1)});
    for (size_t j = 0; j < points.size(); ++j) {
      if (j > 0 && options.transit_speed_mps > 0) {
        const double distance = (points[j].position - points[j - 1].position).norm();
        add(points[j - 1].position, points[j].position, attitude_of_leg(points[j - 1].leg),
            std::llround(distance / options.transit_speed_mps * sample_rate));
      }
      HoverPoint h;
      h.index = static_cast<int>(j);
      h.leg = points[j].leg;
      h.position = points[j].position;
      h.begin_sample = cursor;
      add(points[j].position, points[j].position, attitude_of_leg(points[j].leg), hover_samples);
      h.end_sample = cursor;
      plan.hovers.push_back(h);
    }
  } else {
    for (int i = 0; i < legs; ++i)
      add(waypoints[i], waypoints[i + 1], attitude_of_leg(i),
          std::llround((waypoints[i + 1] - waypoints[i]).norm() / options.speed_mps * sample_rate));
    if (segments.empty()) throw ConfigError("trajectory: the route is shorter than one sample at speed_mps");
  }
  plan.trajectory = Trajectory(sample_rate, std::move(segments));
  return plan;
}

std::vector<ArrayPose> FlightPlan::PoseTrack(double rate_hz) const {
  const int sr = trajectory.sample_rate();
  const int64_t last = static_cast<int64_t>(std::ceil(trajectory.duration_s() * rate_hz - 1e-9));
  std::vector<ArrayPose> poses;
  poses.reserve(static_cast<size_t>(last + 1));
  for (int64_t k = 0; k <= last; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    ArrayPose p = trajectory.At(t * sr);
    p.t_s = t;
    poses.push_back(p);
  }
  return poses;
}

std::vector<VictimCall> ScheduleVictimCalls(const VictimOptions& options, double until_s, int sample_rate,
                                            uint64_t seed) {
  options.Validate();
  Rng rng(seed);
  const int64_t call_samples = std::llround(options.call_seconds() * sample_rate);
  std::vector<VictimCall> calls;
  double t = options.first_call_s;
  while (t < until_s) {
    VictimCall c;
    c.index = static_cast<int>(calls.size());
    const int64_t start = std::llround(t * sample_rate);
    c.start_s = static_cast<double>(start) / sample_rate;
    c.end_s = static_cast<double>(start + call_samples) / sample_rate;
    calls.push_back(c);
    t = c.end_s + rng.Uniform(options.pause_s[0], options.pause_s[1]);
  }
  return calls;
}

namespace {

// Everything rendered, in memory: the M-channel mix (noise only until the victim is added
// when components are kept separately), the victim component (only with components), and
// mic 0's components for the truth.
struct RenderedFlight {
  AudioBuffer mix;
  AudioBuffer victim;  // empty unless components are written
  std::vector<float> victim_mic0, noise_mic0;
  std::vector<VictimCall> calls;
  std::vector<std::vector<std::string>> call_files;
  double rotor_level_db_spl = 0.0;
  double ambience_wave_level_db_spl = 0.0;
  double uav_active_db_spl = 0.0, uav_rms_db_spl = 0.0;
  double ambience_active_db_spl = 0.0, ambience_rms_db_spl = 0.0;
  std::vector<Vec3> ambience_directions;
  json seeds;
  json recordings;
};

std::vector<float> Channel0(const AudioBuffer& b) { return ExtractChannel(b, 0); }

RenderedFlight RenderFlight(const LoadedFlight& lf, const Corpus& corpus, const FlightPlan& plan, uint64_t seed,
                            bool separate_victim, int threads) {
  const FlightConfig& fc = lf.flight;
  const ArrayConfig& array = lf.array;
  const ScenarioConfig& scenario = lf.scenario;
  const int fs = array.sample_rate;
  const int src_rate = lf.base.data.frontend.stft.sample_rate;
  const double full_scale = array.full_scale_db_spl;
  const int64_t frames = plan.trajectory.total_samples();
  const int M = array.num_mics();
  const auto& active = lf.base.data.corpus.active_level;

  const Corpus scoped = corpus.ForScenario(scenario.name);
  spdlog::info("simulate-flight: loading corpus {} for scenario {} at {} Hz", corpus.origin, scenario.name, src_rate);
  const AudioPool uav(scoped.OfRole(Role::kUav), src_rate, lf.base.data.corpus, threads);
  const AudioPool ambience(scoped.OfRole(Role::kAmbience), src_rate, lf.base.data.corpus, threads);
  const AudioPool victims(scoped.OfRole(Role::kVictim), src_rate, lf.base.data.corpus, threads);
  if (uav.empty() || ambience.empty())
    throw InputError(corpus.origin + ": no usable UAV or ambience recordings for scenario " + scenario.name);
  if (victims.size() < 2)
    throw InputError(corpus.origin + ": a victim call needs clips from 2 different victim recordings, the corpus has " +
                     std::to_string(victims.size()));

  RenderedFlight r;
  r.recordings = {{"uav", uav.size()},
                  {"ambience", ambience.size()},
                  {"victim", victims.size()},
                  {"uav_seconds", uav.total_seconds()},
                  {"ambience_seconds", ambience.total_seconds()},
                  {"victim_seconds", victims.total_seconds()}};
  const FractionalDelayInterpolator interpolator(fc.render.interpolation);
  const int H = fc.render.interpolation.half_width;
  const std::vector<int> mics = AllMics(array), mic0 = {0};
  const std::vector<Vec3> rotors = fc.rotor_positions();

  // Rotor and plane-wave signals must cover every delay across the airframe.
  double aperture_m = 0.0;
  for (const auto& m : array.mics) {
    const Vec3 mic(m[0], m[1], m[2]);
    aperture_m = std::max(aperture_m, mic.norm());
    for (const auto& rotor : rotors) aperture_m = std::max(aperture_m, (rotor - mic).norm());
  }
  const int64_t margin = static_cast<int64_t>(std::ceil(aperture_m / array.speed_of_sound * fs)) + H + 2;
  auto noise_source = [&](const AudioPool& pool, uint64_t source_seed, double level_db_spl) {
    Rng rng(source_seed);
    const int64_t wanted = frames + 2 * margin;
    const int64_t at_source_rate = static_cast<int64_t>(std::ceil(static_cast<double>(wanted) * src_rate / fs)) + 1;
    SourceSignal s;
    s.samples = Resample(pool.DrawSegment(rng, at_source_rate, level_db_spl, full_scale), 1, src_rate, fs);
    s.origin = margin;
    return s;
  };

  const int waves = fc.ambience.plane_waves;
  const int64_t calls_estimate = static_cast<int64_t>(
      plan.trajectory.duration_s() / (fc.victim.call_seconds() + fc.victim.pause_s[0]) + 2);
  Progress progress("simulate-flight", waves + static_cast<int64_t>(rotors.size()) + calls_estimate + 1);
  int64_t done = 0;
  r.mix = AudioBuffer{fs, M, std::vector<float>(static_cast<size_t>(frames) * M, 0.0f)};

  // Ambience first, so that mic 0 can be measured alone before the rotors are added.
  const uint64_t directions_seed = DeriveSeed(seed, {HashString("flight-ambience-directions")});
  r.ambience_directions = RandomDirections(directions_seed, waves);
  r.ambience_wave_level_db_spl = scenario.levels.ambience_db_spl - 10.0 * std::log10(static_cast<double>(waves));
  r.seeds["ambience_directions"] = directions_seed;
  r.seeds["ambience"] = json::array();
  for (int w = 0; w < waves; ++w) {
    const uint64_t s = DeriveSeed(seed, {HashString("flight-ambience"), static_cast<uint64_t>(w)});
    r.seeds["ambience"].push_back(s);
    AddBodyPlaneWave(array, r.ambience_directions[w], noise_source(ambience, s, r.ambience_wave_level_db_spl),
                     interpolator, mics, &r.mix, threads);
    progress.Update(++done);
  }
  {
    const std::vector<float> amb0 = Channel0(r.mix);
    r.ambience_active_db_spl = DbfsToDbSpl(ActiveLevelDbfs(amb0.data(), amb0.size(), fs, active), full_scale);
    r.ambience_rms_db_spl = DbfsToDbSpl(RmsDbfs(amb0.data(), amb0.size()), full_scale);
  }

  r.rotor_level_db_spl = RotorLevelAt1mDbSpl(array, rotors, scenario.levels.uav_db_spl);
  r.seeds["rotors"] = json::array();
  {
    AudioBuffer uav0{fs, 1, std::vector<float>(frames, 0.0f)};
    for (size_t k = 0; k < rotors.size(); ++k) {
      const uint64_t s = DeriveSeed(seed, {HashString("flight-rotor"), static_cast<uint64_t>(k)});
      r.seeds["rotors"].push_back(s);
      const SourceSignal signal = noise_source(uav, s, r.rotor_level_db_spl);
      AddBodyPointSource(array, rotors[k], signal, interpolator, mics, &r.mix, threads);
      AddBodyPointSource(array, rotors[k], signal, interpolator, mic0, &uav0, threads);
      progress.Update(++done);
    }
    r.uav_active_db_spl = DbfsToDbSpl(ActiveLevelDbfs(uav0.samples.data(), frames, fs, active), full_scale);
    r.uav_rms_db_spl = DbfsToDbSpl(RmsDbfs(uav0.samples.data(), frames), full_scale);
  }
  r.noise_mic0 = Channel0(r.mix);

  // The victim's emission track: every call that can be heard during the recording.
  const Vec3 source = fc.victim_position();
  const double longest_delay_s = (plan.trajectory.MaxDistanceTo(source) + aperture_m) / array.speed_of_sound;
  const double track_start_s = std::min(-longest_delay_s, fc.victim.first_call_s);
  const uint64_t calls_seed = DeriveSeed(seed, {HashString("flight-victim-calls")});
  r.seeds["victim_calls"] = calls_seed;
  r.calls = ScheduleVictimCalls(fc.victim, plan.trajectory.duration_s(), fs, calls_seed);
  SourceSignal track;
  track.origin = static_cast<int64_t>(std::ceil(-track_start_s * fs)) + H + 2;
  track.samples.assign(static_cast<size_t>(track.origin + frames + H + 2), 0.0f);
  TestAudioOptions protocol = lf.base.data.test_audio;  // the single-channel protocol's clip picking
  protocol.duration_seconds = fc.victim.call_seconds();
  protocol.victim_clips = fc.victim.clips_per_call;
  protocol.victim_clip_seconds = fc.victim.clip_seconds;
  protocol.level_jitter_db = 0.0;
  const TestAudioGenerator calls(uav, ambience, victims, scenario, full_scale, protocol);
  r.seeds["victim_call_clips"] = json::array();
  for (const VictimCall& call : r.calls) {
    const uint64_t s = DeriveSeed(seed, {HashString("flight-victim-call"), static_cast<uint64_t>(call.index)});
    r.seeds["victim_call_clips"].push_back(s);
    // At the reference distance the protocol's attenuation is 1: the call at the victim level.
    const TestAudio t = calls.Make(s, scenario.propagation.reference_distance_m, true);
    r.call_files.push_back(t.victim_files);
    const std::vector<float> at_array_rate = Resample(t.victim, 1, src_rate, fs);
    const int64_t at = track.origin + std::llround(call.start_s * fs);
    for (size_t i = 0; i < at_array_rate.size(); ++i) {
      const int64_t k = at + static_cast<int64_t>(i);
      if (k >= 0 && k < static_cast<int64_t>(track.samples.size())) track.samples[k] += at_array_rate[i];
    }
    progress.Update(std::min(++done, waves + static_cast<int64_t>(rotors.size()) + calls_estimate));
  }
  if (separate_victim) {
    r.victim = AudioBuffer{fs, M, std::vector<float>(static_cast<size_t>(frames) * M, 0.0f)};
    AddWorldPointSource(plan.trajectory, array, source, scenario.propagation, track, interpolator, mics, &r.victim, threads);
  } else {
    AddWorldPointSource(plan.trajectory, array, source, scenario.propagation, track, interpolator, mics, &r.mix, threads);
  }
  AudioBuffer victim0{fs, 1, std::vector<float>(frames, 0.0f)};
  AddWorldPointSource(plan.trajectory, array, source, scenario.propagation, track, interpolator, mic0, &victim0, threads);
  r.victim_mic0 = std::move(victim0.samples);
  progress.Finish();
  return r;
}

struct Energy {
  double victim = 0.0, noise = 0.0;
  int64_t samples = 0;
  void Add(float v, float n) {
    victim += static_cast<double>(v) * v;
    noise += static_cast<double>(n) * n;
    ++samples;
  }
  double SnrDb() const {
    if (samples == 0 || victim <= 0) return -300.0;
    if (noise <= 0) return 300.0;
    return 10.0 * std::log10(victim / noise);
  }
};

// Ground truth from mic 0's components: when each call reaches mic 0 and at what SNR, and
// per observation (hover point, or window of continuous flight) position, distance and SNR.
json TruthOfCalls(const LoadedFlight& lf, const FlightPlan& plan, const RenderedFlight& r, json* observations,
                  double* best_call_snr) {
  const ArrayConfig& array = lf.array;
  const int fs = array.sample_rate;
  const Vec3 source = lf.flight.victim_position();
  const Vec3 mic0_body(array.mics[0][0], array.mics[0][1], array.mics[0][2]);
  const auto& segments = plan.trajectory.segments();
  const int64_t frames = plan.trajectory.total_samples();

  struct Window {
    int64_t begin, end;
    int hover;
  };
  std::vector<Window> windows;
  if (!plan.hovers.empty()) {
    for (const auto& h : plan.hovers) windows.push_back({h.begin_sample, h.end_sample, h.index});
  } else {
    const int64_t len = std::max<int64_t>(1, std::llround(lf.flight.render.observation_seconds * fs));
    for (int64_t b = 0; b < frames; b += len) windows.push_back({b, std::min(frames, b + len), -1});
  }
  std::vector<Energy> active(windows.size()), whole(windows.size());
  std::vector<int64_t> first(r.calls.size(), -1), last(r.calls.size(), -1);
  std::vector<double> starts;
  for (const auto& c : r.calls) starts.push_back(c.start_s);
  std::vector<Eigen::Matrix3d> rotation;
  for (const auto& s : segments) rotation.push_back(BodyToWorldRotation(s.attitude));
  size_t seg = 0, win = 0;
  for (int64_t n = 0; n < frames; ++n) {
    while (n >= segments[seg].end_sample && seg + 1 < segments.size()) ++seg;
    const Vec3 mic0 = plan.trajectory.PositionAt(static_cast<double>(n)) + rotation[seg] * mic0_body;
    const double emitted = static_cast<double>(n) / fs - (source - mic0).norm() / array.speed_of_sound;
    const auto it = std::upper_bound(starts.begin(), starts.end(), emitted);
    int call = -1;
    if (it != starts.begin()) {
      const size_t k = static_cast<size_t>(it - starts.begin()) - 1;
      if (emitted < r.calls[k].end_s) call = static_cast<int>(k);
    }
    if (call >= 0) {
      if (first[call] < 0) first[call] = n;
      last[call] = n;
    }
    while (win < windows.size() && n >= windows[win].end) ++win;
    if (win < windows.size() && n >= windows[win].begin) {
      whole[win].Add(r.victim_mic0[n], r.noise_mic0[n]);
      if (call >= 0) active[win].Add(r.victim_mic0[n], r.noise_mic0[n]);
    }
  }

  json calls = json::array();
  for (size_t k = 0; k < r.calls.size(); ++k) {
    const VictimCall& c = r.calls[k];
    json j = {{"index", c.index}, {"emission_start_s", c.start_s}, {"emission_end_s", c.end_s}, {"files", r.call_files[k]}};
    if (first[k] >= 0) {
      const int64_t mid = (first[k] + last[k]) / 2;
      const ArrayPose p = plan.trajectory.At(static_cast<double>(mid));
      const double snr = SpanSnrDb(r.victim_mic0, r.noise_mic0, first[k], last[k] + 1);
      *best_call_snr = std::max(*best_call_snr, snr);
      j["heard"] = true;
      j["arrival_start_s"] = static_cast<double>(first[k]) / fs;
      j["arrival_end_s"] = static_cast<double>(last[k] + 1) / fs;
      j["uav_position_m"] = ToJson(p.position);
      j["distance_m"] = (p.position - source).norm();
      j["snr_db_mic0"] = DbOrNull(snr);
    } else {
      j["heard"] = false;  // reaches the array after the recording ends
    }
    calls.push_back(j);
  }

  *observations = json::array();
  for (size_t w = 0; w < windows.size(); ++w) {
    const double mid = 0.5 * static_cast<double>(windows[w].begin + windows[w].end);
    const Vec3 p = plan.trajectory.PositionAt(windows[w].hover >= 0 ? static_cast<double>(windows[w].begin) : mid);
    json j = {{"index", w},
              {"start_s", static_cast<double>(windows[w].begin) / fs},
              {"end_s", static_cast<double>(windows[w].end) / fs},
              {"uav_position_m", ToJson(p)},
              {"distance_m", (p - source).norm()},
              {"victim_active_s", static_cast<double>(active[w].samples) / fs},
              {"snr_db_mic0", DbOrNull(active[w].SnrDb())},
              {"snr_db_mic0_window", DbOrNull(whole[w].SnrDb())}};
    if (windows[w].hover >= 0) {
      j["hover_index"] = windows[w].hover;
      j["leg"] = plan.hovers[windows[w].hover].leg;
    }
    observations->push_back(j);
  }
  return calls;
}

std::string PosesCsv(const FlightPlan& plan, double rate_hz) {
  std::string out = "t,x,y,z,roll,pitch,yaw\n";
  char row[256];
  for (const ArrayPose& p : plan.PoseTrack(rate_hz)) {
    std::snprintf(row, sizeof row, "%.6f,%.6f,%.6f,%.6f,%.9g,%.9g,%.9g\n", p.t_s, p.position.x(), p.position.y(),
                  p.position.z(), p.attitude.roll, p.attitude.pitch, p.attitude.yaw);
    out += row;
  }
  return out;
}

}  // namespace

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

  json observations;
  double best_call_snr = -300.0;
  const json calls = TruthOfCalls(lf, plan, r, &observations, &best_call_snr);
  const ScenarioConfig& scenario = lf.scenario;
  const double duration = plan.trajectory.duration_s();
  json truth;
  truth["toolkit_version"] = SKYEAR_VERSION;
  truth["flight_config"] = lf.file.string();
  truth["overrides"] = lf.overrides;
  truth["flight"] = OptionsToJson(fc);
  truth["base_config"] = lf.base.file.string();
  truth["scenario"] = OptionsToJson(scenario);
  truth["array_file"] = lf.array_file.string();
  truth["array"] = OptionsToJson(array);
  truth["seed"] = seed;
  truth["seeds"] = r.seeds;
  truth["corpus"] = {{"manifest", corpus.origin}, {"recordings", r.recordings},
                     {"source_sample_rate", lf.base.data.frontend.stft.sample_rate}};
  truth["propagation"] = {{"law", scenario.propagation.law},
                          {"alpha", scenario.propagation.alpha},
                          {"reference_distance_m", scenario.propagation.reference_distance_m},
                          {"describe", scenario.propagation.Describe()}};
  truth["interpolation"] = {{"options", OptionsToJson(fc.render.interpolation)},
                            {"describe", fc.render.interpolation.Describe()}};
  truth["audio"] = {{"file", "array.wav"},        {"sample_rate", array.sample_rate}, {"channels", array.num_mics()},
                    {"frames", frames},           {"duration_s", duration},         {"encoding", "float32"},
                    {"components", request.write_components ? json::array({"victim.wav", "noise.wav"}) : json::array()}};
  truth["poses"] = {{"file", "poses.csv"},
                    {"rate_hz", fc.render.pose_rate_hz},
                    {"columns", "t,x,y,z,roll,pitch,yaw"},
                    {"frame", "world x, y, z in m (z up); roll, pitch, yaw in rad, body to world R = Rz(yaw) Ry(pitch) Rx(roll)"}};
  truth["trajectory"] = {{"kind", fc.trajectory.kind},
                         {"path_length_m", plan.path_length_m},
                         {"hover_points", plan.hovers.size()},
                         {"segments", plan.trajectory.segments().size()}};
  json ambience_dirs = json::array();
  for (const auto& d : r.ambience_directions) ambience_dirs.push_back(ToJson(d));
  truth["levels_db_spl"] = {
      {"target", {{"uav_at_mic0", scenario.levels.uav_db_spl}, {"ambience_at_mic0", scenario.levels.ambience_db_spl},
                  {"victim_at_reference", scenario.levels.victim_db_spl}}},
      {"rotor_at_1m", r.rotor_level_db_spl},
      {"ambience_per_plane_wave", r.ambience_wave_level_db_spl},
      {"measured_mic0", {{"uav_active", r.uav_active_db_spl}, {"uav_rms", r.uav_rms_db_spl},
                         {"ambience_active", r.ambience_active_db_spl}, {"ambience_rms", r.ambience_rms_db_spl}}},
      {"full_scale_db_spl", array.full_scale_db_spl}};
  truth["ambience_directions_body"] = ambience_dirs;
  truth["victim"] = {{"position_m", fc.victim.position_m}, {"calls", calls}};
  truth["observations"] = observations;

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
