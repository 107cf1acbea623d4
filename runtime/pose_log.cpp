// Pose log loading and interpolation (see pose_log.h).
#include "runtime/pose_log.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

#include "core/csv.h"
#include "core/error.h"
#include "runtime/doa.h"

namespace skyear {

namespace {

constexpr const char* kColumns[7] = {"t", "x", "y", "z", "roll", "pitch", "yaw"};

// Times this close outside the log count as its ends: timestamps written with a few
// decimals must not fail a coverage check by a rounding error.
constexpr double kSlackSeconds = 1e-6;
// At 5 m/s a pose held this long is at most 1.25 m stale, and only at a flight's ends.
constexpr double kMaxHoldSeconds = 0.25;

std::string Seconds(double t) {
  std::ostringstream s;
  s.precision(10);
  s << t;
  return s.str();
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// The angle equal to `a` modulo 2 pi in (-pi, pi].
double WrapAngle(double a) {
  const double r = std::remainder(a, 2.0 * M_PI);
  return r <= -M_PI ? r + 2.0 * M_PI : r;
}

// One row against the row before it (null for the first).
void CheckPose(const Pose& p, const Pose* previous, const std::string& source, const std::string& row) {
  const double values[7] = {p.t, p.position.x(), p.position.y(), p.position.z(), p.roll, p.pitch, p.yaw};
  for (int c = 0; c < 7; ++c)
    if (!std::isfinite(values[c]))
      throw InputError("pose log " + source + ": " + row + ", column " + std::to_string(c + 1) + " (" + kColumns[c] +
                       "): expected a finite number, got " + Seconds(values[c]));
  if (previous && !(p.t > previous->t))
    throw InputError("pose log " + source + ": " + row + ": t = " + Seconds(p.t) +
                     " s does not come after the previous row's t = " + Seconds(previous->t) +
                     " s (t must increase strictly)");
}

// Checks what both constructors need; `row` names row i in messages.
void CheckPoses(const std::vector<Pose>& poses, const std::string& source,
                const std::function<std::string(size_t)>& row) {
  for (size_t i = 0; i < poses.size(); ++i) CheckPose(poses[i], i > 0 ? &poses[i - 1] : nullptr, source, row(i));
  if (poses.size() < 2)
    throw InputError("pose log " + source + ": expected at least 2 poses to interpolate between, got " +
                     std::to_string(poses.size()));
}

}  // namespace

Eigen::Matrix3d Pose::BodyToWorld() const { return skyear::BodyToWorld(roll, pitch, yaw); }

PoseLog::PoseLog(std::vector<Pose> poses, std::string source) : poses_(std::move(poses)), source_(std::move(source)) {
  unwrapped_angles_.resize(poses_.size());
  for (size_t i = 0; i < poses_.size(); ++i) {
    const Eigen::Vector3d raw(poses_[i].roll, poses_[i].pitch, poses_[i].yaw);
    if (i == 0) {
      unwrapped_angles_[i] = raw;
      continue;
    }
    for (int a = 0; a < 3; ++a)
      unwrapped_angles_[i](a) =
          unwrapped_angles_[i - 1](a) + std::remainder(raw(a) - unwrapped_angles_[i - 1](a), 2.0 * M_PI);
  }
  UpdateHold();
}

void PoseLog::UpdateHold() {
  // The median, not the mean or the largest: one late row must not widen what is held. A
  // sparse log (a few rows minutes apart) holds no more than kMaxHoldSeconds. A streamed log
  // takes the median of its last 64 intervals, so the cost per row stays constant.
  if (poses_.size() < 2) {
    hold_seconds_ = 0;
    return;
  }
  std::vector<double> intervals;
  const size_t first = poses_.size() > 65 ? poses_.size() - 65 : 0;
  for (size_t i = first + 1; i < poses_.size(); ++i) intervals.push_back(poses_[i].t - poses_[i - 1].t);
  std::nth_element(intervals.begin(), intervals.begin() + static_cast<ptrdiff_t>(intervals.size() / 2), intervals.end());
  hold_seconds_ = std::min(2.0 * intervals[intervals.size() / 2], kMaxHoldSeconds);
}

PoseLog PoseLog::Streamed(const std::string& source) { return PoseLog({}, source); }

void PoseLog::Append(const Pose& pose, const std::string& row) {
  CheckPose(pose, poses_.empty() ? nullptr : &poses_.back(), source_, row);
  const Eigen::Vector3d raw(pose.roll, pose.pitch, pose.yaw);
  Eigen::Vector3d unwrapped = raw;
  if (!poses_.empty())
    for (int a = 0; a < 3; ++a)
      unwrapped(a) = unwrapped_angles_.back()(a) + std::remainder(raw(a) - unwrapped_angles_.back()(a), 2.0 * M_PI);
  poses_.push_back(pose);
  unwrapped_angles_.push_back(unwrapped);
  UpdateHold();
}

void PoseLog::DropBefore(double t) {
  const auto after = std::upper_bound(poses_.begin(), poses_.end(), t, [](double v, const Pose& p) { return v < p.t; });
  ptrdiff_t drop = (after - poses_.begin()) - 1;  // keep the row before t
  drop = std::min<ptrdiff_t>(drop, static_cast<ptrdiff_t>(poses_.size()) - 2);
  // Erasing from the front of a vector moves what remains, so rows go in batches: at least 256
  // and at least half the log (a stream that sent its rows far ahead of the audio), which
  // keeps the cost per row constant and the log within twice what the windows need.
  if (drop < std::max<ptrdiff_t>(256, static_cast<ptrdiff_t>(poses_.size()) / 2)) return;
  poses_.erase(poses_.begin(), poses_.begin() + drop);
  unwrapped_angles_.erase(unwrapped_angles_.begin(), unwrapped_angles_.begin() + drop);
}

bool PoseLog::Covers(double t) const {
  if (poses_.size() < 2 || !std::isfinite(t)) return false;
  const double hold = hold_seconds_ + kSlackSeconds;
  if (!(t >= t_first() - hold && t <= t_last() + hold)) return false;
  if (!std::isfinite(max_gap_seconds_) || t <= t_first() || t >= t_last()) return true;
  const auto after = std::upper_bound(poses_.begin(), poses_.end(), t, [](double v, const Pose& p) { return v < p.t; });
  return after->t - (after - 1)->t <= max_gap_seconds_ + kSlackSeconds;
}

PoseLog PoseLog::FromPoses(std::vector<Pose> poses, const std::string& source) {
  CheckPoses(poses, source, [](size_t i) { return "poses[" + std::to_string(i) + "]"; });
  return PoseLog(std::move(poses), source);
}

void CheckPoseHeader(const std::vector<std::string>& cells, const std::string& source, const std::string& where) {
  std::string got;
  for (size_t k = 0; k < cells.size(); ++k) got += (k ? "," : "") + Trim(cells[k]);
  if (got != PoseLog::kHeader)
    throw InputError("pose log " + source + ": " + where + ": expected the header '" + PoseLog::kHeader + "', got '" + got + "'");
}

Pose ParsePoseRow(const std::vector<std::string>& cells, const std::string& source, const std::string& where) {
  if (cells.size() != 7)
    throw InputError("pose log " + source + ": " + where + ": expected 7 values (" + PoseLog::kHeader + "), got " +
                     std::to_string(cells.size()));
  double values[7];
  for (int c = 0; c < 7; ++c) {
    const std::string text = Trim(cells[c]);
    const std::string column = "column " + std::to_string(c + 1) + " (" + kColumns[c] + ")";
    const std::optional<double> v = ParseCsvNumber(text);
    if (!v) throw InputError("pose log " + source + ": " + where + ", " + column + ": expected a number, got '" + text + "'");
    if (!std::isfinite(*v))
      throw InputError("pose log " + source + ": " + where + ", " + column + ": expected a finite number, got '" + text + "'");
    values[c] = *v;
  }
  Pose p;
  p.t = values[0];
  p.position = {values[1], values[2], values[3]};
  p.roll = values[4];
  p.pitch = values[5];
  p.yaw = values[6];
  return p;
}

PoseLog PoseLog::Load(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError("pose log " + source + ": cannot open the file (not a file)");
  const CsvTable table = ReadCsvFile(path);  // its errors name the file and line
  std::vector<Pose> poses;
  std::vector<int> lines;  // file line of each pose, for messages
  bool header_seen = false;
  for (const CsvRecord& record : table.records) {
    if (record.fields.size() == 1 && Trim(record.fields[0]).empty()) continue;  // blanks only
    const std::string where = "line " + std::to_string(record.line);
    if (!header_seen) {
      CheckPoseHeader(record.fields, source, where);
      header_seen = true;
      continue;
    }
    const Pose p = ParsePoseRow(record.fields, source, where);
    poses.push_back(p);
    lines.push_back(record.line);
  }
  if (!header_seen) throw InputError("pose log " + source + ": the file is empty; expected the header '" + std::string(kHeader) + "'");
  CheckPoses(poses, source, [&lines](size_t i) { return "line " + std::to_string(lines[i]); });
  return PoseLog(std::move(poses), source);
}

Pose PoseLog::At(double t) const {
  if (poses_.size() < 2)
    throw InputError("pose log " + source_ + ": no pose at t = " + Seconds(t) + " s: " + std::to_string(poses_.size()) +
                     " row(s) so far, 2 are needed to interpolate");
  if (!Covers(t)) {
    if (std::isfinite(t) && t > t_first() && t < t_last())
      throw InputError("pose log " + source_ + ": no pose at t = " + Seconds(t) + " s: it falls in a gap between rows longer than " +
                       Seconds(max_gap_seconds_) + " s");
    throw InputError("pose log " + source_ + ": no pose at t = " + Seconds(t) + " s: the log covers [" +
                     Seconds(t_first()) + ", " + Seconds(t_last()) + "] s, and an end pose is held for " +
                     Seconds(hold_seconds_) + " s at most");
  }
  const double asked = t;
  t = std::clamp(t, t_first(), t_last());
  // i0 and i1 bracket t; t = t_last falls in the last interval, at its end.
  const auto after = std::upper_bound(poses_.begin(), poses_.end(), t, [](double v, const Pose& p) { return v < p.t; });
  const size_t i1 = std::min<size_t>(std::max<ptrdiff_t>(after - poses_.begin(), 1), poses_.size() - 1), i0 = i1 - 1;
  const double f = (t - poses_[i0].t) / (poses_[i1].t - poses_[i0].t);
  Pose p;
  p.position = poses_[i0].position + f * (poses_[i1].position - poses_[i0].position);
  const Eigen::Vector3d angles = unwrapped_angles_[i0] + f * (unwrapped_angles_[i1] - unwrapped_angles_[i0]);
  p.roll = WrapAngle(angles(0));
  p.pitch = WrapAngle(angles(1));
  p.yaw = WrapAngle(angles(2));
  p.t = asked;  // a held end pose is the pose at the asked time
  return p;
}

double PoseLog::CoversAudio(double duration_s) const {
  if (!std::isfinite(duration_s) || duration_s < 0)
    throw InputError("pose log " + source_ + ": the audio duration must be a finite number >= 0 s, got " +
                     Seconds(duration_s));
  const std::string held =
      " (an end pose is held for " + Seconds(hold_seconds_) + " s at most: two pose intervals, 0.25 s at most)";
  const double hold = hold_seconds_ + kSlackSeconds;
  if (t_first() > hold)
    throw InputError("pose log " + source_ + " starts at " + Seconds(t_first()) + " s but the audio starts at 0 s" + held);
  if (t_last() < duration_s - hold)
    throw InputError("pose log " + source_ + " ends at " + Seconds(t_last()) + " s but the audio lasts " +
                     Seconds(duration_s) + " s" + held);
  return std::max(0.0, t_first()) + std::max(0.0, duration_s - t_last());
}

}  // namespace skyear
