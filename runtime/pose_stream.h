// Poses that arrive while the flight goes on: CSV lines (PoseLog::kHeader first, then one
// row per pose, as the flight controller's logger writes them) read from a FIFO, a pipe or
// /dev/fd/N as they come, and appended to a streamed PoseLog. The policy for a live stream:
//   - the caller waits up to a timeout for the poses to reach the audio it is about to feed
//     (WaitUntilCovered), so a stream that lags a little costs latency, not positions;
//   - a row that cannot be used (not 7 finite numbers, or a t not after the last row's: a
//     stream going back in time) is skipped with a warning naming its line, and counted;
//     a bad header is an InputError (it is the wrong stream);
//   - a stream that stops or ends leaves the log as it is: windows past its last pose get
//     no pose (SearchPipeline reports them as no_pose events, never a guessed position).
#pragma once

#include <string>

#include "runtime/pose_log.h"

namespace skyear {

class PoseStream {
 public:
  // Opens `path` for reading (a FIFO: waits until its writer opens it). Throws InputError
  // naming it when it cannot be opened.
  explicit PoseStream(const std::string& path);
  ~PoseStream();
  PoseStream(const PoseStream&) = delete;
  PoseStream& operator=(const PoseStream&) = delete;

  // Appends the rows that have arrived to `log`, waiting up to timeout_s (wall clock) for
  // rows until log->Covers(t), the stream ends, or a row past t shows t is in a gap.
  // Returns log->Covers(t).
  bool WaitUntilCovered(PoseLog* log, double t, double timeout_s);
  // Appends whatever has arrived, without waiting.
  void ReadAvailable(PoseLog* log);

  bool ended() const { return ended_; }
  int64_t rows() const { return rows_; }            // appended
  int64_t rejected_rows() const { return rejected_; }
  const std::string& path() const { return path_; }

 private:
  // Reads once, waiting up to timeout_s for data; parses the complete lines.
  void ReadOnce(PoseLog* log, double timeout_s);
  void ParseLine(std::string line, PoseLog* log);

  std::string path_;
  int fd_ = -1;
  std::string pending_;  // bytes after the last complete line
  bool header_seen_ = false, ended_ = false;
  int64_t line_ = 0, rows_ = 0, rejected_ = 0;
};

}  // namespace skyear
