// `limbwave controllers`: the controller plugins a name can load, where they are, what they are.
#include <iostream>

#include "commands.hpp"
#include "limbwave/sim/plugin_host.hpp"

namespace limbwave::app {

namespace {

int list_controllers(bool paths) {
  const std::vector<std::string> names = sim::available_controllers();
  if (names.empty()) {
    std::cerr << "limbwave controllers: no limbwave-NAME.so in any of the search folders:";
    for (const std::string& d : sim::plugin_search_dirs()) std::cerr << " " << d;
    std::cerr << " (set LIMBWAVE_PLUGIN_PATH)\n";
    return 1;
  }
  int broken = 0;
  for (const std::string& n : names) {
    try {
      const auto p = sim::ControllerPlugin::load(n);
      const lw_controller_api& api = p->api();
      // The ABI's dof says which joints the controller drives (3: all of the limb's, any number; 2:
      // all but the wrist, which the host locks), not a count of the limb's joints.
      std::cout << n << "  (" << (api.dof == 2 ? "the host locks the wrist" : "drives every joint")
                << ((p->flags() & LW_FLAG_PHYSICS_FUTURE) ? ", knows the future" : "")
                << ((p->flags() & LW_FLAG_PHYSICS_ROLLOUT) ? ", plays its plans in the physics" : "") << ")  "
                << (api.description ? api.description : "") << "\n";
      if (paths) std::cout << "    " << p->path() << "\n";
    } catch (const sim::PluginError& e) {
      ++broken;
      std::cout << n << "  (unusable)  " << e.what() << "\n";
    }
  }
  if (paths) {
    std::cout << "search folders, in order:";
    for (const std::string& d : sim::plugin_search_dirs()) std::cout << " " << d;
    std::cout << "\n";
  }
  if (broken) std::cout << broken << " plugin(s) found but unusable (see above)\n";
  return 0;
}

}  // namespace

void add_controllers(CLI::App& app, int& exit_code) {
  auto* sub = app.add_subcommand("controllers", "List the controller plugins that --controller NAME can load");
  auto paths = std::make_shared<bool>(false);
  sub->add_flag("--paths", *paths, "Also print each plugin's file and the folders searched");
  sub->footer(
      "A controller NAME is the file limbwave-NAME.so in $LIMBWAVE_PLUGIN_PATH (':'-separated), then next to the "
      "command (build tree and install), then the build and install folders it was built for.\n"
      "Exit status 0 (a plugin that is found but cannot be used is listed as unusable, with the reason); 1 when none is found.");
  sub->callback([paths, &exit_code] { exit_code = list_controllers(*paths); });
}

}  // namespace limbwave::app
