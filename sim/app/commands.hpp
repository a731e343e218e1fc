// Subcommands of the `limbwave` command. Each add_* registers one CLI11 subcommand whose callback
// stores its process exit code in `exit_code` (0 ok, 1 trial/job failure, 2 bad input, 3 not built).
#pragma once

#include <CLI/CLI.hpp>

namespace limbwave::app {

void add_validate(CLI::App& app, int& exit_code);
void add_run(CLI::App& app, int& exit_code);
void add_map(CLI::App& app, int& exit_code);
void add_bench(CLI::App& app, int& exit_code);
void add_controllers(CLI::App& app, int& exit_code);

}  // namespace limbwave::app
