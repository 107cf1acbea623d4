// Route planning and the victim's call schedule (see flight_plan.h).
#include "sim/flight_plan.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {

FlightPlan PlanFlight(const TrajectoryOptions& options, int sample_rate) {
  options.Validate();
  std::vector<Vec3> waypoints;
  for (const auto& w : options.waypoints_m) waypoints.push_back(Vec3FromTriple(w));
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

}  // namespace skyear
