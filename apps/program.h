// What the programs `skyear` and `skyear-data` share around their subcommands: the global
// options, their resolution after parsing, and the only place that turns errors into exit
// codes (0 ok, 1 error in input/config/output, 2 usage).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

#include "apps/commands.h"

namespace skyear {

// SIGXFSZ ignored (past a file size limit writes fail with EFBIG, reported like a full disk,
// instead of killing the process); `name --version`; global options that may also follow the
// subcommand: --log-level, --log-file, --threads (described by `threads_help`).
void SetUpProgram(CLI::App& app, GlobalOptions& global, const std::string& threads_help);

// After parsing: logging set up, --threads resolved (0: all cores; more than 4x the cores is
// capped with a warning), then `then(global)` (e.g. LibTorch's thread count).
void ResolveGlobalOptionsAfterParse(CLI::App& app, GlobalOptions& global,
                                    const std::function<void(const GlobalOptions&)>& then = {});

// Parses and runs; returns the exit code. Error messages start with `name: `.
int RunProgram(CLI::App& app, int argc, char** argv, const std::string& name);

}  // namespace skyear
