// JSON-lines event log written as events happen (see event_log.h).
#include "runtime/event_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/error.h"

namespace skyear {

EventLog::EventLog(const std::filesystem::path& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw OutputError(path.string() + ": cannot create the events file (" + std::strerror(errno) + ")");
}

EventLog::~EventLog() {
  if (fd_ >= 0) ::close(fd_);
}

void EventLog::Write(const std::string& line) {
  const std::string text = line + "\n";
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      // A line cut by a full disk is taken back, so the file still holds only whole lines.
      if (done > 0 && ::ftruncate(fd_, static_cast<off_t>(bytes_)) == 0) ::lseek(fd_, static_cast<off_t>(bytes_), SEEK_SET);
      throw OutputError(path_.string() + ": cannot write an event (" + std::string(n < 0 ? std::strerror(errno) : "no space") +
                        "; disk full or file size limit?)");
    }
    done += static_cast<size_t>(n);
  }
  bytes_ += text.size();
  ++lines_;
}

void EventLog::Sync() {
  if (::fdatasync(fd_) != 0) throw OutputError(path_.string() + ": cannot sync the events file (" + std::strerror(errno) + ")");
}

}  // namespace skyear
