// Flight evaluation (see flight_evaluation.h).
#include "evaluation/flight_evaluation.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "core/plot.h"

#include <spdlog/spdlog.h>
#include "skyear/version.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

struct WindowEvent {
  double start_s, end_s, d_re;
};
struct TriggerEvent {
  double t_trig, d_re, d_th, clip_start_s, clip_end_s;
};
struct DoaEvent {
  double t_trig, centre_s, quality;
  Eigen::Vector3d origin, direction;
  bool usable;
  bool refused;  // usable, but refused before the localiser (a sky-side ray)
};
struct PositionEvent {
  double t;
  Eigen::Vector3d position;
  int rays_used;
};

struct Events {
  std::vector<WindowEvent> windows;
  std::vector<TriggerEvent> triggers;
  std::vector<DoaEvent> doas;
  std::vector<PositionEvent> positions;
  json summary = json::object();  // the run's summary line, if any
};

// A unit vector from `j`, or an InputError naming `where`: a zero or non-finite direction
// normalised to NaN and was counted as a usable 90 degree ray.
Eigen::Vector3d UnitVec(const json& j, const std::string& where, const char* key);

Eigen::Vector3d Vec(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

Eigen::Vector3d UnitVec(const json& j, const std::string& where, const char* key) {
  const Eigen::Vector3d v = Vec(j);
  if (!v.allFinite() || v.norm() < 1e-9)
    throw InputError(where + ": key '" + key + "': expected a non-zero finite direction, got " + j.dump());
  return v.normalized();
}

// Events logged twice (a log appended to itself, two runs concatenated) doubled every count:
// an event identical to an earlier one, field for field, is refused.
void RefuseRepeats(std::map<std::string, int>* seen, const json& event, int line, const std::string& file) {
  const auto [it, fresh] = seen->emplace(event.dump(), line);
  if (!fresh)
    throw InputError(file + ":" + std::to_string(line) + ": repeats the " + event.value("type", std::string("?")) +
                     " event of line " + std::to_string(it->second) + "; expected each event once (was the log appended to itself?)");
}

Events ReadEvents(const fs::path& file) {
  std::istringstream in(ReadTextFile(file));
  Events ev;
  std::string line;
  int n = 0;
  std::map<std::string, int> seen;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const std::string where = file.string() + ":" + std::to_string(n);
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      throw InputError(where + ": not a JSON object (" + e.what() + ")");
    }
    std::string key = "type";
    try {
      const std::string type = j.at(key);
      if (type != "summary") RefuseRepeats(&seen, j, n, file.string());
      if (type == "window") {
        key = "clip_start_s";
        ev.windows.push_back({j.at("clip_start_s"), j.at("clip_end_s"), j.at("d_re")});
      } else if (type == "trigger") {
        key = "t_trig";
        ev.triggers.push_back({j.at("t_trig"), j.at("d_re"), j.at("d_th"), j.at("clip_start_s"), j.at("clip_end_s")});
      } else if (type == "doa") {
        key = "world_direction";
        const double start = j.at("window_start_s"), end = j.at("window_end_s");
        ev.doas.push_back({j.at("t_trig"), 0.5 * (start + end), j.at("quality"), Vec(j.at("origin")),
                           UnitVec(j.at("world_direction"), where, "world_direction"), j.at("usable"),
                           j.contains("refused")});
      } else if (type == "position") {
        key = "x";
        ev.positions.push_back({j.at("t"), Eigen::Vector3d(j.at("x").get<double>(), j.at("y").get<double>(), j.at("z").get<double>()),
                                j.at("rays_used")});
      } else if (type == "summary") {
        ev.summary = j;
      } else if (type != "no_fix") {
        throw InputError(where + ": unknown event type '" + type + "'");
      }
    } catch (const json::exception& e) {
      throw InputError(where + ": key '" + key + "' missing or malformed (" + e.what() + ")");
    }
  }
  // `skyear localize` triangulates another system's directions: no Sentinel, so no windows.
  const bool directions_only = ev.summary.is_object() && ev.summary.value("command", "") == "localize";
  if (ev.windows.empty() && !directions_only)
    throw InputError(file.string() + ": no window events; expected the events file of `skyear run` (or `skyear localize`, "
                     "whose summary says so)");
  return ev;
}

struct TruthObservation {
  int index;
  double start_s, end_s, distance_m, snr_db;  // snr NaN when the victim was silent
  Eigen::Vector3d uav;
};
struct Truth {
  Eigen::Vector3d victim;
  std::vector<TruthObservation> observations;
  std::vector<std::pair<double, double>> arrivals;  // victim call arrival spans at the array
  std::string scenario, law;
  double alpha = 0;
  uint64_t seed = 0;
  std::string flight_config;
  double audio_seconds = kNan;  // the recording the truth describes (NaN: older truth files)
  std::string audio_file;
};

Truth ReadTruth(const fs::path& file) {
  json j;
  try {
    j = json::parse(ReadTextFile(file));
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not JSON (" + e.what() + ")");
  }
  Truth t;
  std::string key;
  try {
    key = "victim.position_m", t.victim = Vec(j.at("victim").at("position_m"));
    key = "victim.calls";
    for (const auto& c : j.at("victim").at("calls"))
      if (c.value("heard", false)) t.arrivals.emplace_back(c.at("arrival_start_s"), c.at("arrival_end_s"));
    key = "observations";
    for (const auto& o : j.at("observations")) {
      const json& snr = o.at("snr_db_mic0");
      t.observations.push_back({o.at("index"), o.at("start_s"), o.at("end_s"), o.at("distance_m"),
                                snr.is_null() ? kNan : snr.get<double>(), Vec(o.at("uav_position_m"))});
    }
    key = "scenario.name", t.scenario = j.at("scenario").at("name");
    key = "propagation", t.law = j.at("propagation").at("law"), t.alpha = j.at("propagation").at("alpha");
    key = "seed", t.seed = j.at("seed");
    key = "flight_config", t.flight_config = j.at("flight_config");
    key = "audio";
    if (j.contains(key)) {
      t.audio_seconds = j.at(key).at("duration_s");
      t.audio_file = j.at(key).value("file", "");
    }
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": key '" + key + "' missing or malformed (" + e.what() + ")");
  }
  if (t.observations.empty()) throw InputError(file.string() + ": observations: expected at least one");
  return t;
}

double DoaErrorDeg(const DoaEvent& d, const Eigen::Vector3d& victim) {
  const Eigen::Vector3d truth = (victim - d.origin).normalized();
  return std::acos(std::clamp(d.direction.dot(truth), -1.0, 1.0)) * 180.0 / M_PI;
}

double Median(std::vector<double> v) {
  if (v.empty()) return kNan;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

json NumOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string Cell(double v, const char* fmt = "%.4f") {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

// Returns false (after a warning) when the figure could not be drawn: the numbers stand without it.
bool WriteFlyoverPlot(const fs::path& png, const Truth& truth, const Events& ev, const std::vector<double>& obs_max_dre,
                      const std::vector<double>& obs_error, double threshold, const std::string& title) {
  // Route, triggers and rays (top view) around where the Responder observed.
  double lo = truth.victim.x() - 50, hi = truth.victim.x() + 50;
  for (const auto& d : ev.doas) lo = std::min(lo, d.origin.x() - 10), hi = std::max(hi, d.origin.x() + 10);
  PlotSeries route{"UAV route", {}, {}, "lines lw 2"}, rays{"rays (DoA)", {}, {}, "lines lc rgb '#888888'"};
  PlotSeries observed{"Responder observation", {}, {}, "points pt 6 ps 1.0"};
  PlotSeries trig{"trigger", {}, {}, "points pt 7 ps 1.2"}, victim{"victim", {truth.victim.x()}, {truth.victim.y()}, "points pt 3 ps 2.5"};
  // A trigger's D_re where the UAV was: triggers during a recorded transit fall between the
  // hover points the max-D_re curve is drawn at.
  PlotSeries trig_dre{"trigger D_re", {}, {}, "points pt 7 ps 1.0"};
  for (const auto& o : truth.observations)
    if (o.uav.x() >= lo && o.uav.x() <= hi) route.x.push_back(o.uav.x()), route.y.push_back(o.uav.y());
  for (const auto& d : ev.doas) {
    observed.x.push_back(d.origin.x()), observed.y.push_back(d.origin.y());
    for (const auto& t : ev.triggers)
      if (t.t_trig == d.t_trig) {
        trig.x.push_back(d.origin.x()), trig.y.push_back(d.origin.y());
        trig_dre.x.push_back(d.origin.x()), trig_dre.y.push_back(t.d_re);
      }
    if (!d.usable) continue;
    // From the observer to its closest approach to the true victim, projected on the ground.
    const double reach = std::max(1.0, (truth.victim - d.origin).dot(d.direction));
    const Eigen::Vector3d end = d.origin + 1.2 * reach * d.direction;
    for (double v : {d.origin.x(), end.x(), kNan}) rays.x.push_back(v);
    for (double v : {d.origin.y(), end.y(), kNan}) rays.y.push_back(v);
  }
  std::vector<PlotSeries> top = {route, rays, observed, trig, victim};
  if (!ev.positions.empty()) {
    const auto& p = ev.positions.back().position;
    top.push_back({"final estimate", {p.x()}, {p.y()}, "points pt 2 ps 2.5"});
  }
  PlotPanel map("Route, Responder observations, triggers and usable rays (top view)", "x (m)", "y (m)", false, top);

  PlotSeries snr{"victim SNR at mic 0 (dB)", {}, {}, "linespoints pt 7 ps 0.5"};
  PlotSeries dre{"max D_re", {}, {}, "linespoints pt 7 ps 0.5"};
  PlotSeries err{"localisation error (m)", {}, {}, "linespoints pt 7 ps 0.6"};
  double x_min = 1e300, x_max = -1e300;
  for (size_t i = 0; i < truth.observations.size(); ++i) {
    const double x = truth.observations[i].uav.x();
    x_min = std::min(x_min, x), x_max = std::max(x_max, x);
    if (std::isfinite(truth.observations[i].snr_db)) snr.x.push_back(x), snr.y.push_back(truth.observations[i].snr_db);
    if (std::isfinite(obs_max_dre[i])) dre.x.push_back(x), dre.y.push_back(obs_max_dre[i]);
    if (std::isfinite(obs_error[i])) err.x.push_back(x), err.y.push_back(std::max(obs_error[i], 1e-2));
  }
  PlotPanel snr_panel("Received SNR along the route", "UAV x (m)", "SNR (dB)", false, {snr});
  std::vector<PlotSeries> dre_series = {dre, {"D_th", {x_min, x_max}, {threshold, threshold}, "lines dashtype 2"}};
  // skyear localize's events (another system's directions) have no Sentinel windows.
  if (dre.x.empty()) dre_series = {{"no Sentinel scores", {x_min, x_max}, {0, 0}, "lines"}};
  if (!trig_dre.x.empty()) dre_series.push_back(trig_dre);
  PlotPanel dre_panel("Sentinel score along the route (max D_re per hover point)", "UAV x (m)", "D_re", false, dre_series);
  const bool any_fix = !err.x.empty();
  if (!any_fix) err = {"no position fix", {x_min, x_max}, {-1, -1}, "lines"};  // keeps gnuplot's ranges defined
  PlotPanel err_panel("Localisation error along the route", "UAV x (m)", "error (m)", any_fix, {err});
  if (!any_fix) err_panel.y_min = 0, err_panel.y_max = 1;
  return WritePlotOrWarn(png, Figure{title, 1000, 1300, 1, {map, snr_panel, dre_panel, err_panel}});
}

}  // namespace

// Events scored against the truth of another flight gave numbers for nothing: the run's audio
// must be the truth's (length, and the file name when both say it), and no window may lie
// outside it.
void CheckBelongTogether(const Events& ev, const Truth& truth, const fs::path& events_file, const fs::path& truth_file) {
  if (!std::isfinite(truth.audio_seconds)) return;
  const std::string pair = events_file.string() + " and " + truth_file.string();
  if (ev.summary.contains("audio_seconds") && ev.summary["audio_seconds"].is_number()) {
    const double run = ev.summary["audio_seconds"].get<double>();
    if (std::abs(run - truth.audio_seconds) > 1e-3 * std::max(1.0, truth.audio_seconds))
      throw InputError(pair + ": do not belong together: the run read " + std::to_string(run) + " s of audio, the truth describes " +
                       std::to_string(truth.audio_seconds) + " s");
  }
  if (!truth.audio_file.empty() && ev.summary.contains("input") && ev.summary["input"].is_string()) {
    const std::string input = fs::path(ev.summary["input"].get<std::string>()).filename().string();
    if (input != truth.audio_file)
      spdlog::warn("{}: the run read '{}', the truth describes '{}' (renamed, or another flight?)", pair, input, truth.audio_file);
  }
  for (const auto& w : ev.windows)
    if (w.end_s > truth.audio_seconds + 1e-6)
      throw InputError(pair + ": do not belong together: a window ends at " + std::to_string(w.end_s) + " s, after the " +
                       std::to_string(truth.audio_seconds) + " s the truth describes");
}

FlightEvaluation EvaluateFlight(const fs::path& events_file, const fs::path& truth_file, const fs::path& out_dir) {
  const Events ev = ReadEvents(events_file);
  const Truth truth = ReadTruth(truth_file);
  CheckBelongTogether(ev, truth, events_file, truth_file);
  const double threshold = ev.triggers.empty() ? ev.summary.value("d_th", kNan) : ev.triggers.front().d_th;

  // A trigger is true when its clip overlaps the arrival of a victim call at the array.
  int true_triggers = 0;
  for (const auto& t : ev.triggers) {
    bool hit = false;
    for (const auto& [a, b] : truth.arrivals) hit = hit || (t.clip_start_s < b && t.clip_end_s > a);
    true_triggers += hit ? 1 : 0;
  }
  std::vector<double> doa_errors, usable_errors, used_errors;
  int refused = 0;
  for (const auto& d : ev.doas) {
    doa_errors.push_back(DoaErrorDeg(d, truth.victim));
    if (d.usable) usable_errors.push_back(doa_errors.back());
    if (d.usable && !d.refused) used_errors.push_back(doa_errors.back());
    refused += d.usable && d.refused;
  }

  // Per observation: events whose clip or window centre falls inside it.
  std::ostringstream csv;
  csv << "observation,start_s,end_s,uav_x,uav_y,uav_z,distance_m,snr_db,max_d_re,triggered,doas,doa_error_deg,"
         "position_error_m\n";
  std::vector<double> obs_max_dre, obs_error;
  for (const auto& o : truth.observations) {
    auto inside = [&](double t) { return t >= o.start_s && t < o.end_s; };
    double max_dre = kNan;
    for (const auto& w : ev.windows)
      if (inside(0.5 * (w.start_s + w.end_s))) max_dre = std::isfinite(max_dre) ? std::max(max_dre, w.d_re) : w.d_re;
    bool triggered = false;
    for (const auto& t : ev.triggers) triggered = triggered || inside(0.5 * (t.clip_start_s + t.clip_end_s));
    std::vector<double> errs;
    for (size_t k = 0; k < ev.doas.size(); ++k)
      if (inside(ev.doas[k].centre_s)) errs.push_back(doa_errors[k]);
    double position_error = kNan;
    for (const auto& p : ev.positions)
      if (p.t <= o.end_s) position_error = (p.position - truth.victim).norm();
    obs_max_dre.push_back(max_dre);
    obs_error.push_back(position_error);
    csv << o.index << "," << Cell(o.start_s) << "," << Cell(o.end_s) << "," << Cell(o.uav.x(), "%.3f") << ","
        << Cell(o.uav.y(), "%.3f") << "," << Cell(o.uav.z(), "%.3f") << "," << Cell(o.distance_m, "%.3f") << ","
        << Cell(o.snr_db, "%.2f") << "," << Cell(max_dre) << "," << (triggered ? 1 : 0) << "," << errs.size() << ","
        << Cell(Median(errs), "%.3f") << "," << Cell(position_error, "%.3f") << "\n";
  }

  const double final_error = ev.positions.empty() ? kNan : (ev.positions.back().position - truth.victim).norm();
  json s;
  s["toolkit_version"] = SKYEAR_VERSION;
  s["events"] = fs::absolute(events_file).lexically_normal().string();
  s["truth"] = fs::absolute(truth_file).lexically_normal().string();
  s["flight_config"] = truth.flight_config;
  s["scenario"] = truth.scenario;
  s["propagation"] = {{"law", truth.law}, {"alpha", truth.alpha}};
  s["seed"] = truth.seed;
  s["model"] = ev.summary.value("model", "");
  s["d_th"] = NumOrNull(threshold);
  s["observations"] = truth.observations.size();
  s["victim_calls_heard"] = truth.arrivals.size();
  s["windows"] = ev.windows.size();
  s["triggers"] = ev.triggers.size();
  s["true_triggers"] = true_triggers;
  s["false_triggers"] = static_cast<int>(ev.triggers.size()) - true_triggers;
  s["doas"] = ev.doas.size();
  s["usable_doas"] = usable_errors.size();
  s["median_doa_error_deg"] = NumOrNull(Median(doa_errors));
  s["median_usable_doa_error_deg"] = NumOrNull(Median(usable_errors));
  // Usable rays the pipeline refused before the localiser (sky-side), and the error of the rest.
  s["refused_doas"] = refused;
  s["median_used_doa_error_deg"] = NumOrNull(Median(used_errors));
  s["positions"] = ev.positions.size();
  s["final_error_m"] = NumOrNull(final_error);
  if (!ev.positions.empty()) {
    const auto& p = ev.positions.back();
    s["final_position"] = {{"x", p.position.x()}, {"y", p.position.y()}, {"z", p.position.z()}, {"rays_used", p.rays_used}};
  }
  s["victim_position"] = {truth.victim.x(), truth.victim.y(), truth.victim.z()};
  if (ev.summary.contains("cpu_s_per_flight_s")) s["cpu_s_per_flight_s"] = ev.summary["cpu_s_per_flight_s"];

  EnsureDirectory(out_dir);
  WriteTextFileAtomic(out_dir / "observations.csv", csv.str());
  WriteTextFileAtomic(out_dir / "summary.json", s.dump(2) + "\n");
  std::ostringstream title;
  title << truth.scenario << " flyover (" << truth.law << " law, alpha " << truth.alpha << ", seed " << truth.seed
        << "): final error " << (std::isfinite(final_error) ? Cell(final_error, "%.2f") + " m" : std::string("no fix"));
  const bool plotted = PlottingAvailable()
                           ? WriteFlyoverPlot(out_dir / "flyover.png", truth, ev, obs_max_dre, obs_error, threshold, title.str())
                           : (spdlog::warn("evaluate-flight: flyover.png not drawn (gnuplot is not on the PATH)"), false);

  FlightEvaluation r;
  r.out = out_dir;
  std::ostringstream t;
  t << "evaluate-flight: " << events_file.string() << " against " << truth_file.string() << " (" << truth.scenario << ", "
    << truth.law << " law, alpha " << truth.alpha << ", seed " << truth.seed << ")\n"
    << "  " << truth.observations.size() << " observations, " << truth.arrivals.size() << " victim calls heard; "
    << ev.triggers.size() << " triggers (" << true_triggers << " during a call), " << ev.doas.size() << " DoAs ("
    << usable_errors.size() << " usable, " << refused << " of them refused as sky-side), median DoA error "
    << Cell(Median(doa_errors), "%.2f") << " deg (usable " << Cell(Median(usable_errors), "%.2f") << ", used "
    << Cell(Median(used_errors), "%.2f") << "), " << ev.positions.size() << " position fixes\n"
    << "  final localisation error "
    << (std::isfinite(final_error) ? Cell(final_error, "%.2f") + " m" : std::string("none (no fix)")) << " -> "
    << out_dir.string() << (plotted ? "/{observations.csv,summary.json,flyover.png}\n"
                                    : "/{observations.csv,summary.json} (flyover.png is missing: see the warning above)\n");
  r.summary = t.str();
  return r;
}

}  // namespace skyear
