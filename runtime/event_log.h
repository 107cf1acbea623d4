// The onboard chain's events as JSON lines, written as they happen. Unlike the toolkit's
// result files (temporary file, then rename), a flight log must survive the flight ending
// badly: each line goes to the kernel in one write(2) the moment it is known, so a crash or
// `kill -9` at any moment leaves every earlier event, each line whole; Sync() (every
// sync_seconds of stream time, and at the end) asks the disk to keep them through a power cut.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace skyear {

class EventLog {
 public:
  // Creates or truncates `path`. Throws OutputError naming it when it cannot.
  explicit EventLog(const std::filesystem::path& path);
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  // `line` (one JSON object, no newline) and a newline, in one write. Throws OutputError
  // naming the file (disk full, file size limit).
  void Write(const std::string& line);
  // fdatasync: what was written is on the disk. Throws OutputError.
  void Sync();
  int64_t lines() const { return lines_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  int64_t lines_ = 0;
  uint64_t bytes_ = 0;  // file length after the last whole line
};

}  // namespace skyear
