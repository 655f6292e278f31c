#pragma once
// `tandem hmi`: a minimal terminal HMI for a person doing a worker's tasks of a running execution (real
// clock), over the same ConnectWorker stream a robot driver uses.

#include "CLI/CLI.hpp"
#include "client/cli.h"

namespace tandem::client {

void AddHmiCommand(CLI::App& app, const GlobalOptions& options, int& exit_code);

}  // namespace tandem::client
