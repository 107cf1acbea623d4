// The `skyear` program: global options, subcommand dispatch, and the only place that turns
// errors into exit codes (0 ok, 1 error in input/config/output, 2 usage).
#include <ATen/Parallel.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>
#include <thread>

#include "apps/cli_checks.h"
#include "apps/commands.h"
#include "core/allocator.h"
#include "core/error.h"
#include "core/logging.h"
#include "skyear/version.h"

int main(int argc, char** argv) {
  // Past a file size limit (ulimit -f) the kernel kills the process mid-write with SIGXFSZ;
  // ignored, the write fails with EFBIG and is reported like a full disk, with no partial
  // file left under its final name.
  std::signal(SIGXFSZ, SIG_IGN);
  skyear::TuneAllocatorForTensors();
  CLI::App app{"Sky-Ear: acoustic search and rescue from drones (MAE Sentinel, GCC-PHAT Responder)", "skyear"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("skyear ") + SKYEAR_VERSION);
  // Global options may also follow the subcommand (`skyear train --threads 1 ...`), as people
  // type them: subcommands created after this pass options they do not know to the app.
  app.fallthrough();
  skyear::GlobalOptions global;
  app.add_option("--log-level", global.log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  app.add_option("--log-file", global.log_file, "also log to this file");
  app.add_option("--threads", global.threads, "threads for LibTorch intra-op work and data jobs; 0: all cores")
      ->check(skyear::NonNegative())->capture_default_str();
  skyear::RegisterDataCommands(app, global);
  skyear::RegisterTrainCommands(app, global);
  skyear::RegisterSweepCommand(app, global);
  skyear::RegisterLaunchCommand(app, global);
  skyear::RegisterCalibrateCommands(app, global);
  skyear::RegisterPlotResultsCommand(app, global);
  skyear::RegisterExportCommand(app, global);
  skyear::RegisterRuntimeCommands(app, global);
  skyear::RegisterFlightCommand(app, global);
  skyear::RegisterLocalizeCommands(app, global);
  app.parse_complete_callback([&global] {
    skyear::SetupLogging(global.log_level, global.log_file);
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    if (global.threads <= 0) global.threads = cores;
    // More threads than 4x the cores only adds contention (and 100000 made every command hang
    // starting them).
    if (global.threads > 4 * cores) {
      spdlog::warn("--threads {}: more than 4x this machine's {} cores; using {}", global.threads, cores, 4 * cores);
      global.threads = 4 * cores;
    }
    at::set_num_threads(global.threads);
  });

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
  } catch (const skyear::Error& e) {
    std::cerr << "skyear: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "skyear: unexpected error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
