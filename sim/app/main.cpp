// The limbwave command: run (one trial), bench (a campaign), map (GCM pictures), validate, controllers.
#include <CLI/CLI.hpp>
#include <iostream>
#include <new>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"limbwave — a limb that hits or catches moving balls with generalized cognitive maps\n"
               "(a wave in the limb's handspace), in a Bullet world."};
  app.set_version_flag("--version", std::string("limbwave ") + LIMBWAVE_VERSION);
  app.require_subcommand(1);
  int exit_code = 0;
  limbwave::app::add_validate(app, exit_code);
  limbwave::app::add_run(app, exit_code);
  limbwave::app::add_map(app, exit_code);
  limbwave::app::add_bench(app, exit_code);
  limbwave::app::add_controllers(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;  // usage errors are bad input
  } catch (const std::bad_alloc&) {
    // The loaders and the planner refuse what they know to be too big; this is for the rest,
    // which would otherwise abort with "terminate called" and no word of what ran out.
    std::cerr << "limbwave: out of memory (the input asks for more than this machine has; "
                 "a smaller planner.r, planner.K or scene?)\n";
    return 1;
  }
  return exit_code;
}
