// Shared program set-up (see program.h).
#include "apps/program.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <csignal>
#include <iostream>
#include <thread>

#include "apps/cli_checks.h"
#include "core/error.h"
#include "core/logging.h"
#include "skyear/version.h"

namespace skyear {

void SetUpProgram(CLI::App& app, GlobalOptions& global, const std::string& threads_help) {
  // Past a file size limit (ulimit -f) the kernel kills the process mid-write with SIGXFSZ;
  // ignored, the write fails with EFBIG and is reported like a full disk, with no partial
  // file left under its final name.
  std::signal(SIGXFSZ, SIG_IGN);
  app.require_subcommand(1);
  app.set_version_flag("--version", app.get_name() + " " + SKYEAR_VERSION);
  // Global options may also follow the subcommand (`skyear train --threads 1 ...`), as people
  // type them: subcommands created after this pass options they do not know to the app.
  app.fallthrough();
  app.add_option("--log-level", global.log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  app.add_option("--log-file", global.log_file, "also log to this file");
  app.add_option("--threads", global.threads, threads_help)->check(NonNegative())->capture_default_str();
}

void ResolveGlobalOptionsAfterParse(CLI::App& app, GlobalOptions& global,
                                    const std::function<void(const GlobalOptions&)>& then) {
  app.parse_complete_callback([&global, then] {
    SetupLogging(global.log_level, global.log_file);
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    if (global.threads <= 0) global.threads = cores;
    // More threads than 4x the cores only adds contention (and 100000 made every command hang
    // starting them).
    if (global.threads > 4 * cores) {
      spdlog::warn("--threads {}: more than 4x this machine's {} cores; using {}", global.threads, cores, 4 * cores);
      global.threads = 4 * cores;
    }
    if (then) then(global);
  });
}

int RunProgram(CLI::App& app, int argc, char** argv, const std::string& name) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const Error& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << name << ": unexpected error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace skyear
