// The `skyear` program: global options and subcommand dispatch (apps/program.h turns errors
// into exit codes: 0 ok, 1 error in input/config/output, 2 usage).
#include <ATen/Parallel.h>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/program.h"
#include "core/allocator.h"

int main(int argc, char** argv) {
  skyear::TuneAllocatorForTensors();
  CLI::App app{"Sky-Ear: acoustic search and rescue from drones (MAE Sentinel, GCC-PHAT Responder)", "skyear"};
  skyear::GlobalOptions global;
  skyear::SetUpProgram(app, global, "threads for LibTorch intra-op work and data jobs; 0: all cores");
  skyear::RegisterDataCommands(app, global);
  skyear::RegisterMixCommand(app, global);
  skyear::RegisterTrainCommands(app, global);
  skyear::RegisterSweepCommand(app, global);
  skyear::RegisterLaunchCommand(app, global);
  skyear::RegisterCalibrateCommands(app, global);
  skyear::RegisterPlotResultsCommand(app, global);
  skyear::RegisterExportCommand(app, global);
  skyear::RegisterRuntimeCommands(app, global);
  skyear::RegisterFlightCommand(app, global);
  skyear::RegisterLocalizeCommands(app, global);
  skyear::ResolveGlobalOptionsAfterParse(app, global, [](const skyear::GlobalOptions& g) { at::set_num_threads(g.threads); });
  return skyear::RunProgram(app, argc, argv, "skyear");
}
