#pragma once
// `tandem exec`: start an execution of the stored mosaic's plan, watch it, show it (tasks, planned windows
// next to what happened, metrics, a Gantt chart of what happened), list and cancel executions, and run a
// virtual-clock execution with scripted workers.

#include "CLI/CLI.hpp"
#include "client/cli.h"

namespace tandem::client {

void AddExecCommands(CLI::App& app, const GlobalOptions& options, int& exit_code);

}  // namespace tandem::client
