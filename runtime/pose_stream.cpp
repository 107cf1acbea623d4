// Streamed pose log reader (see pose_stream.h).
#include "runtime/pose_stream.h"

#include <fcntl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "core/csv.h"
#include "core/error.h"

namespace skyear {

PoseStream::PoseStream(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw InputError("pose stream " + path + ": cannot open it (" + std::strerror(errno) + ")");
  // Opened (a FIFO's writer is there): from now on reads must not block the audio.
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
}

PoseStream::~PoseStream() {
  if (fd_ >= 0) ::close(fd_);
}

void PoseStream::ParseLine(std::string line, PoseLog* log) {
  ++line_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.find_first_not_of(" \t") == std::string::npos) return;
  const std::string where = "line " + std::to_string(line_);
  const CsvTable table = ParseCsv(line, "pose stream " + path_);
  const std::vector<std::string> cells = table.records.empty() ? std::vector<std::string>{} : table.records[0].fields;
  if (!header_seen_) {
    CheckPoseHeader(cells, path_, where);  // the wrong stream: an error
    header_seen_ = true;
    return;
  }
  try {
    log->Append(ParsePoseRow(cells, path_, where), where);
    ++rows_;
  } catch (const InputError& e) {
    // One bad row must not end the flight; the rows around it still place the drone.
    if (rejected_++ < 10) spdlog::warn("{} (row skipped{})", e.what(), rejected_ == 10 ? "; further skips are only counted" : "");
  }
}

void PoseStream::ReadOnce(PoseLog* log, double timeout_s) {
  if (ended_) return;
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>(std::max(0.0, timeout_s) * 1000.0);
  const int ready = ::poll(&p, 1, ms);
  if (ready < 0) {
    if (errno == EINTR) return;
    throw InputError("pose stream " + path_ + ": cannot wait for rows (" + std::strerror(errno) + ")");
  }
  if (ready == 0) return;
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(fd_, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      throw InputError("pose stream " + path_ + ": cannot read it (" + std::strerror(errno) + ")");
    }
    if (n == 0) {
      ended_ = true;
      break;
    }
    pending_.append(buffer, static_cast<size_t>(n));
  }
  size_t start = 0;
  for (size_t nl; (nl = pending_.find('\n', start)) != std::string::npos; start = nl + 1)
    ParseLine(pending_.substr(start, nl - start), log);
  pending_.erase(0, start);
  if (ended_ && !pending_.empty()) {
    ParseLine(pending_, log);  // a last row without its newline still counts
    pending_.clear();
  }
  if (ended_) spdlog::info("pose stream {}: ended after {} rows ({} skipped)", path_, rows_, rejected_);
}

void PoseStream::ReadAvailable(PoseLog* log) { ReadOnce(log, 0.0); }

bool PoseStream::WaitUntilCovered(PoseLog* log, double t, double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(std::max(0.0, timeout_s));
  ReadAvailable(log);
  // Rows come in time order: once one is past t, no later row can cover it (t is in a gap).
  while (!log->Covers(t) && !ended_ && !(log->t_last() >= t)) {
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (left <= 0) break;
    ReadOnce(log, left);
  }
  return log->Covers(t);
}

}  // namespace skyear
