// A flight in samples: the route planned from the trajectory options (hover points or
// continuous flight), the pose track written beside the audio, and the victim's call schedule.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/array_scene.h"
#include "sim/flight_config.h"

namespace skyear {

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

}  // namespace skyear
