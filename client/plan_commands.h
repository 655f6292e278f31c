#pragma once
// `tandem plan process`: plan the process (a model file or the stored mosaic) and show each worker's
// flexible timeline as a table and a Gantt chart (terminal, or SVG with --svg). `tandem plan action`:
// plan one robot pick-and-place against the stored scene and show its movements. `tandem plan estimate`:
// the stored mosaic's robot durations estimated by planning, its progress as it runs, then each task's.

#include "CLI/CLI.hpp"
#include "client/cli.h"

namespace tandem::client {

void AddPlanCommands(CLI::App& app, const GlobalOptions& options, int& exit_code);

}  // namespace tandem::client
