// Subcommands that are not built yet say so and fail (exit 3); they never fake a success.
#include <iostream>

#include "commands.hpp"

namespace limbwave::app {

static void not_yet(CLI::App& app, const char* name, const char* what, int& exit_code) {
  CLI::App* sub = app.add_subcommand(name, std::string(what) + " (not implemented yet)");
  sub->allow_extras();
  sub->callback([name, &exit_code] {
    std::cerr << "limbwave " << name << ": not implemented yet in this version\n";
    exit_code = 3;
  });
}

void add_bench(CLI::App& app, int& exit_code) { not_yet(app, "bench", "a catch-rate campaign", exit_code); }

}  // namespace limbwave::app
