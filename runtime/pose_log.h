// The UAV's trajectory during a recording: a CSV of timed poses (header
// `t,x,y,z,roll,pitch,yaw`; seconds on the audio's clock, world-frame metres, radians as
// BodyToWorld in runtime/doa.h takes them), read once and interpolated at any time in its
// span, so each Responder observation gets the position and attitude at its window centre.
// A log with a gap in coverage, a NaN or an unsorted row is refused by file and line:
// silently extrapolating a pose would put the rays, and the victim, in the wrong place. The
// one exception is the ends: a log that starts or stops within two of its own pose intervals
// (at most 0.25 s) of the audio (a 50 Hz logger's last row 20 ms before the last sample) has
// its end pose held there, and CoversAudio says for how long so the caller can log it.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace skyear {

struct Pose {
  double t = 0.0;                                      // seconds since the audio's first sample
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world frame, metres
  double roll = 0.0, pitch = 0.0, yaw = 0.0;           // radians, ZYX as BodyToWorld takes them

  // world = BodyToWorld() * body (runtime/doa.h's convention).
  Eigen::Matrix3d BodyToWorld() const;
};

class PoseLog {
 public:
  // The exact header line Load() expects.
  static constexpr const char* kHeader = "t,x,y,z,roll,pitch,yaw";

  // Throws InputError naming the file (and the line, and for a bad value the column) when
  // it cannot be read, the header differs from kHeader, a row has other than 7 values, a
  // value is not a finite number, t does not increase strictly, or fewer than 2 rows remain.
  // Empty lines are skipped; a trailing CR (a CRLF file) is accepted.
  static PoseLog Load(const std::filesystem::path& path);
  // The same validation for poses built in memory (a simulator's); `source` names them in
  // messages, rows are named by index.
  static PoseLog FromPoses(std::vector<Pose> poses, const std::string& source = "poses");

  // Linear interpolation in position and in each angle. Angles are unwrapped along the log
  // (each step taken the short way round), so a yaw going from 179 to -179 degrees passes
  // through 180, not through 0; this assumes the attitude turns by less than pi between two
  // rows. Angles come back wrapped to (-pi, pi]. Within hold_seconds() before the first or
  // after the last row the end pose is held (its t set to the asked time). Throws InputError
  // naming the time and the span for t further outside, or not finite.
  Pose At(double t) const;

  // How far past either end a pose is held: two median pose intervals, at most 0.25 s (and a
  // microsecond more, for timestamps written with few decimals). A longer stretch is a gap.
  double hold_seconds() const { return hold_seconds_; }

  // Throws InputError "pose log <file> ends at X s but the audio lasts Y s" (or, for a log
  // starting after 0, "... starts at X s but the audio starts at 0 s") unless the log
  // covers [0, duration_s] within hold_seconds(). Returns the seconds of audio, at both
  // ends together, that get a held end pose (0 when the log covers all of it).
  double CoversAudio(double duration_s) const;

  double t_first() const { return poses_.front().t; }
  double t_last() const { return poses_.back().t; }
  size_t size() const { return poses_.size(); }
  // The rows as given (angles not unwrapped).
  const std::vector<Pose>& poses() const { return poses_; }
  const std::string& source() const { return source_; }

 private:
  PoseLog(std::vector<Pose> poses, std::string source);

  std::vector<Pose> poses_;
  std::vector<Eigen::Vector3d> unwrapped_angles_;  // roll, pitch, yaw per row, continuous
  std::string source_;
  double hold_seconds_ = 0;
};

}  // namespace skyear
