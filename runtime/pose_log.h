// The UAV's trajectory during a recording: a CSV of timed poses (header
// `t,x,y,z,roll,pitch,yaw`; seconds on the audio's clock, world-frame metres, radians as
// BodyToWorld in runtime/doa.h takes them), read once and interpolated at any time in its
// span, so each Responder observation gets the position and attitude at its window centre.
// A log with a gap in coverage, a NaN or an unsorted row is refused by file and line:
// silently extrapolating a pose would put the rays, and the victim, in the wrong place. The
// one exception is the ends: a log that starts or stops within two of its own pose intervals
// (at most 0.25 s) of the audio (a 50 Hz logger's last row 20 ms before the last sample) has
// its end pose held there, and CoversAudio says for how long so the caller can log it.
// A streamed log (Streamed, Append) grows as poses arrive during a live flight.
#pragma once

#include <Eigen/Core>
#include <cmath>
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
  // An empty log that poses arrive in as the flight goes (skyear-onboard's --pose-stream):
  // Append() each row, DropBefore() what no window can need any more.
  static PoseLog Streamed(const std::string& source);

  // Adds a row after the last one. Throws InputError naming `row` (e.g. "line 12") for a
  // value that is not finite or a t that does not come after the last row's (a stream going
  // back in time); the log is unchanged then.
  void Append(const Pose& pose, const std::string& row);
  // Forgets the rows before t (in batches of at least 256 rows and half the log), keeping the
  // last row before it so that t stays covered, and at least 2 rows. Memory then stays flat
  // over a streamed flight.
  void DropBefore(double t);
  // Whether At(t) has a pose (within hold_seconds() of the rows; false with fewer than 2,
  // and false inside a gap between rows longer than max_gap_seconds()).
  bool Covers(double t) const;
  // Rows further apart than this are a gap, not an interval to interpolate across: a pose
  // there would be a guess. Infinite for a log file (Load checks it covers the audio); a
  // streamed log sets it (skyear-onboard --pose-max-gap).
  void set_max_gap_seconds(double seconds) { max_gap_seconds_ = seconds; }
  double max_gap_seconds() const { return max_gap_seconds_; }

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

  // The first and last rows' times (NaN while the log has no row).
  double t_first() const { return poses_.empty() ? std::nan("") : poses_.front().t; }
  double t_last() const { return poses_.empty() ? std::nan("") : poses_.back().t; }
  size_t size() const { return poses_.size(); }
  // The rows as given (angles not unwrapped).
  const std::vector<Pose>& poses() const { return poses_; }
  const std::string& source() const { return source_; }

 private:
  PoseLog(std::vector<Pose> poses, std::string source);
  void UpdateHold();

  std::vector<Pose> poses_;
  std::vector<Eigen::Vector3d> unwrapped_angles_;  // roll, pitch, yaw per row, continuous
  std::string source_;
  double hold_seconds_ = 0;
  double max_gap_seconds_ = HUGE_VAL;
};

// One CSV line of a pose log, for readers of streamed logs: the header must be
// PoseLog::kHeader; a row must hold 7 finite numbers. InputErrors name `source` and `where`
// ("line 12") and, for a bad value, its column.
void CheckPoseHeader(const std::vector<std::string>& cells, const std::string& source, const std::string& where);
Pose ParsePoseRow(const std::vector<std::string>& cells, const std::string& source, const std::string& where);

}  // namespace skyear
