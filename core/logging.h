// spdlog set-up shared by the `skyear` program and the tests, and a progress reporter
// for long jobs (steps, rate, ETA): a bar on a terminal, plain log lines otherwise.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace skyear {

// level: trace|debug|info|warn|error|off. file: optional log file (appended), empty for none.
void SetupLogging(const std::string& level, const std::string& file);

class Progress {
 public:
  Progress(std::string what, int64_t total);
  // Records that `done` of `total` steps are finished; reports at most every ~1 s.
  void Update(int64_t done);
  void Finish();

 private:
  void Report(bool final);
  std::string what_;
  int64_t total_;
  int64_t done_ = 0;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace skyear
