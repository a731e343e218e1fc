// Loads controller plugins (shared libraries implementing limbwave/controller_abi.h) by name or
// path, checks their ABI version, and creates controller instances.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "limbwave/controller_abi.h"
#include "limbwave/scenario.hpp"

namespace limbwave::sim {

/// A plugin that cannot be found, opened, or used; the message says what and where it looked.
struct PluginError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Folders searched for a controller given by name, in order: $LIMBWAVE_PLUGIN_PATH (':'-separated),
/// <exe>/../plugins (build tree), <exe>/../lib/limbwave/plugins (install), and the build and install
/// folders compiled in.
std::vector<std::string> plugin_search_dirs();
/// Names of the controllers found in the search folders (files limbwave-<name>.so).
std::vector<std::string> available_controllers();

/// A loaded plugin library; stays loaded for the life of the process (cached by path).
class ControllerPlugin {
 public:
  /// `name_or_path`: a name (gcm-h3 → limbwave-gcm-h3.so in the search folders) or a path to a .so.
  static std::shared_ptr<const ControllerPlugin> load(const std::string& name_or_path);
  const lw_controller_api& api() const { return *api_; }
  const std::string& path() const { return path_; }
  std::string name() const { return api_->name ? api_->name : "?"; }
  /// LW_CONTROLLER_ABI_VERSION the plugin was built with.
  uint32_t abi_version() const { return api_->abi_version; }
  /// LW_FLAG_* of the plugin (0 for a version-1 plugin).
  uint32_t flags() const { return flags_; }

 private:
  const lw_controller_api* api_ = nullptr;
  uint32_t flags_ = 0;
  std::string path_;
  void* handle_ = nullptr;
};

/// One controller instance (RAII over create/destroy).
class ControllerInstance {
 public:
  /// Throws PluginError with the plugin's own message if create() fails, and before create() when
  /// the plugin cannot command this limb (an ABI older than 4 and other than 3 segments; a rigid
  /// wrist without a hand).
  ControllerInstance(std::shared_ptr<const ControllerPlugin> plugin, const Scenario& scene, const std::string& config);
  ~ControllerInstance();
  ControllerInstance(const ControllerInstance&) = delete;
  ControllerInstance& operator=(const ControllerInstance&) = delete;
  /// LW_OK or the plugin's negative status; `error` gets last_error() on failure.
  int32_t step(const lw_observation& obs, lw_command& cmd, std::string& error);
  const ControllerPlugin& plugin() const { return *plugin_; }

 private:
  std::shared_ptr<const ControllerPlugin> plugin_;
  void* self_ = nullptr;
};

}  // namespace limbwave::sim
