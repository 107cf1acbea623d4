// The `skyear-data` program: the data subcommands that need no model (synth-corpus, corpus,
// features), registered from the same definitions as in `skyear` (apps/cmd_data.cpp), in a
// program that links no LibTorch, so they do not pay its ~0.8 s dynamic loading.
#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/program.h"

int main(int argc, char** argv) {
  CLI::App app{"Sky-Ear data tools without LibTorch: synth-corpus, corpus, features (as in `skyear`)", "skyear-data"};
  skyear::GlobalOptions global;
  skyear::SetUpProgram(app, global, "threads for data jobs; 0: all cores");
  skyear::RegisterDataCommands(app, global);
  skyear::ResolveGlobalOptionsAfterParse(app, global);
  return skyear::RunProgram(app, argc, argv, "skyear-data");
}
