// The `skyear` program: global options, subcommand dispatch, and the only place that turns
// errors into exit codes (0 ok, 1 error in input/config/output, 2 usage).
#include <ATen/Parallel.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <thread>

#include "apps/commands.h"
#include "core/allocator.h"
#include "core/error.h"
#include "core/logging.h"
#include "skyear/version.h"

int main(int argc, char** argv) {
  skyear::TuneAllocatorForTensors();
  CLI::App app{"Sky-Ear: acoustic search and rescue from drones (MAE Sentinel, GCC-PHAT Responder)", "skyear"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("skyear ") + SKYEAR_VERSION);
  skyear::GlobalOptions global;
  app.add_option("--log-level", global.log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  app.add_option("--log-file", global.log_file, "also log to this file");
  app.add_option("--threads", global.threads, "threads for LibTorch intra-op work and data jobs; 0: all cores")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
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
    if (global.threads <= 0) global.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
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
