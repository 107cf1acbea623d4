// The `skyear` program's subcommands (and `skyear-data`'s: RegisterDataCommands). Each
// Register* adds subcommands to the app; each subcommand is a thin layer over a library call.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace skyear {

struct GlobalOptions {
  std::string log_level = "info";
  std::string log_file;
  int threads = 0;  // 0: all cores
  std::vector<std::string> overrides;  // --set section.key=value
};

// Adds the options every config-reading subcommand takes: --config and --set.
void AddConfigOptions(CLI::App* cmd, std::string* config, GlobalOptions* global);

// synth-corpus, corpus, features (torch-free: also in skyear-data)
void RegisterDataCommands(CLI::App& app, GlobalOptions& global);
// mix
void RegisterMixCommand(CLI::App& app, GlobalOptions& global);
// train, sweep, launch
void RegisterTrainCommands(CLI::App& app, GlobalOptions& global);
void RegisterSweepCommand(CLI::App& app, GlobalOptions& global);
void RegisterLaunchCommand(CLI::App& app, GlobalOptions& global);
// calibrate, evaluate, plot-results
void RegisterCalibrateCommands(CLI::App& app, GlobalOptions& global);
void RegisterPlotResultsCommand(CLI::App& app, GlobalOptions& global);
// export
void RegisterExportCommand(CLI::App& app, GlobalOptions& global);
// detect, score
void RegisterRuntimeCommands(CLI::App& app, GlobalOptions& global);
// run, localize, evaluate-flight
void RegisterLocalizeCommands(CLI::App& app, GlobalOptions& global);
// simulate-flight
void RegisterFlightCommand(CLI::App& app, GlobalOptions& global);

}  // namespace skyear
