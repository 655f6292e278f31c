#pragma once
// `tandem admin ...`: what an operator does to the server's storage (`backup FILE`).

#include "CLI/CLI.hpp"
#include "client/cli.h"

namespace tandem::client {

// Adds the `admin` subcommand tree to `app`; the chosen command stores its exit code in `exit_code`.
void AddAdminCommands(CLI::App& app, const GlobalOptions& options, int& exit_code);

}  // namespace tandem::client
