// spdlog set-up and progress reporting (see logging.h).
#include "core/logging.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>
#include <vector>

#include "core/error.h"

namespace skyear {

void SetupLogging(const std::string& level, const std::string& file) {
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off")
    throw ConfigError("--log-level: expected trace|debug|info|warn|error|critical|off, got '" + level + "'");
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!file.empty()) {
    try {
      sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(file, false));
    } catch (const spdlog::spdlog_ex& e) {
      throw OutputError("--log-file " + file + ": " + e.what());
    }
  }
  auto logger = std::make_shared<spdlog::logger>("skyear", sinks.begin(), sinks.end());
  logger->set_level(lvl);
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%^%l%$] %v");
  logger->flush_on(spdlog::level::info);  // a killed job keeps its log
  spdlog::set_default_logger(logger);
}

Progress::Progress(std::string what, int64_t total)
    : what_(std::move(what)), total_(total), tty_(::isatty(STDERR_FILENO) != 0) {
  start_ = last_ = std::chrono::steady_clock::now();
}

void Progress::Update(int64_t done) {
  done_ = done;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ >= std::chrono::seconds(1)) {
    last_ = now;
    Report(false);
  }
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  done_ = total_;
  Report(true);
}

void Progress::Report(bool final) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? done_ / elapsed : 0.0;
  const double eta = rate > 0 ? (total_ - done_) / rate : 0.0;
  if (tty_ && spdlog::default_logger()->level() <= spdlog::level::info) {
    const int width = 30;
    const int filled = total_ > 0 ? static_cast<int>(width * done_ / total_) : width;
    std::fprintf(stderr, "\r%s [%s%s] %lld/%lld %.1f/s ETA %.0fs%s", what_.c_str(),
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(),
                 static_cast<long long>(done_), static_cast<long long>(total_), rate, eta,
                 final ? "\n" : "   ");
    std::fflush(stderr);
  } else {
    spdlog::info("{}: {}/{} ({:.1f}/s, elapsed {:.1f}s, ETA {:.0f}s)", what_, done_, total_, rate,
                 elapsed, eta);
  }
}

}  // namespace skyear
