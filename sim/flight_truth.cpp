// Ground truth of a rendered flight (see flight_truth.h).
#include "sim/flight_truth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "audio/level.h"
#include "core/options.h"
#include "skyear/version.h"

namespace skyear {
namespace {
using nlohmann::json;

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
      j["uav_position_m"] = Vec3ToJson(p.position);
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
              {"uav_position_m", Vec3ToJson(p)},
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

}  // namespace

json Vec3ToJson(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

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

json FlightTruthJson(const LoadedFlight& lf, const FlightPlan& plan, const RenderedFlight& r, const Corpus& corpus,
                     uint64_t seed, bool write_components, double* best_call_snr) {
  const FlightConfig& fc = lf.flight;
  const ArrayConfig& array = lf.array;
  const int64_t frames = plan.trajectory.total_samples();
  json observations;
  const json calls = TruthOfCalls(lf, plan, r, &observations, best_call_snr);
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
                    {"components", write_components ? json::array({"victim.wav", "noise.wav"}) : json::array()}};
  truth["poses"] = {{"file", "poses.csv"},
                    {"rate_hz", fc.render.pose_rate_hz},
                    {"columns", "t,x,y,z,roll,pitch,yaw"},
                    {"frame", "world x, y, z in m (z up); roll, pitch, yaw in rad, body to world R = Rz(yaw) Ry(pitch) Rx(roll)"}};
  truth["trajectory"] = {{"kind", fc.trajectory.kind},
                         {"path_length_m", plan.path_length_m},
                         {"hover_points", plan.hovers.size()},
                         {"segments", plan.trajectory.segments().size()}};
  json ambience_dirs = json::array();
  for (const auto& d : r.ambience_directions) ambience_dirs.push_back(Vec3ToJson(d));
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
  return truth;
}

}  // namespace skyear
