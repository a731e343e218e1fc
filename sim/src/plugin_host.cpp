#include "limbwave/sim/plugin_host.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>

#include "limbwave/scenario_json.hpp"

namespace fs = std::filesystem;

namespace {
// The oldest controller ABI this host loads: version 2 only appended lw_controller_api::flags.
constexpr uint32_t kOldestAbi = 1;
}  // namespace

namespace limbwave::sim {

std::vector<std::string> plugin_search_dirs() {
  std::vector<std::string> dirs;
  auto add = [&dirs](const std::string& d) {
    if (d.empty()) return;
    std::error_code ec;
    const std::string c = fs::weakly_canonical(d, ec).string();
    const std::string v = ec ? d : c;
    if (std::find(dirs.begin(), dirs.end(), v) == dirs.end()) dirs.push_back(v);
  };
  if (const char* env = std::getenv("LIMBWAVE_PLUGIN_PATH")) {
    std::string s = env;
    size_t a = 0;
    while (a <= s.size()) {
      const size_t b = s.find(':', a);
      add(s.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) break;
      a = b + 1;
    }
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    add((exe.parent_path() / ".." / "plugins").string());
    add((exe.parent_path() / ".." / "lib" / "limbwave" / "plugins").string());
  }
  add(LIMBWAVE_PLUGIN_BUILD_DIR);
  add(LIMBWAVE_PLUGIN_INSTALL_DIR);
  return dirs;
}

std::vector<std::string> available_controllers() {
  std::vector<std::string> names;
  for (const std::string& d : plugin_search_dirs()) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const std::string f = e.path().filename().string();
      if (f.rfind("limbwave-", 0) == 0 && e.path().extension() == ".so") {
        const std::string n = f.substr(9, f.size() - 12);
        if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
      }
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::shared_ptr<const ControllerPlugin> ControllerPlugin::load(const std::string& name_or_path) {
  static std::mutex mu;
  static std::map<std::string, std::shared_ptr<ControllerPlugin>> cache;
  std::string path;
  const bool is_path = name_or_path.find('/') != std::string::npos || fs::path(name_or_path).extension() == ".so";
  if (is_path) {
    if (!fs::exists(name_or_path)) throw PluginError("controller plugin '" + name_or_path + "' does not exist");
    path = fs::absolute(name_or_path).string();
  } else {
    std::string looked;
    for (const std::string& d : plugin_search_dirs()) {
      const fs::path p = fs::path(d) / ("limbwave-" + name_or_path + ".so");
      looked += "\n  " + p.string();
      if (fs::exists(p)) {
        path = p.string();
        break;
      }
    }
    if (path.empty()) {
      std::string have;
      for (const std::string& n : available_controllers()) have += (have.empty() ? "" : ", ") + n;
      throw PluginError("controller '" + name_or_path + "' not found; looked for:" + looked +
                        "\n(available: " + (have.empty() ? "none" : have) +
                        "; set LIMBWAVE_PLUGIN_PATH or pass a path to a .so)");
    }
  }
  std::lock_guard<std::mutex> lock(mu);
  if (auto it = cache.find(path); it != cache.end()) return it->second;
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) throw PluginError("cannot load controller plugin '" + path + "': " + dlerror());
  auto entry = reinterpret_cast<lw_controller_entry_fn>(dlsym(h, LW_CONTROLLER_ENTRY));
  if (!entry) {
    dlclose(h);
    throw PluginError("'" + path + "' is not a limbwave controller: it does not export " LW_CONTROLLER_ENTRY "()");
  }
  const lw_controller_api* api = entry();
  if (!api) {
    dlclose(h);
    throw PluginError("'" + path + "': " LW_CONTROLLER_ENTRY "() returned NULL");
  }
  if (api->abi_version < kOldestAbi || api->abi_version > LW_CONTROLLER_ABI_VERSION) {
    const std::string msg = "controller plugin '" + path + "' was built for controller ABI version " +
                            std::to_string(api->abi_version) + ", but this limbwave speaks versions " +
                            std::to_string(kOldestAbi) + " to " + std::to_string(LW_CONTROLLER_ABI_VERSION) +
                            ": rebuild it against this limbwave's controller_abi.h";
    dlclose(h);
    throw PluginError(msg);
  }
  if (!api->create || !api->step || !api->destroy || !api->last_error || (api->dof != 2 && api->dof != 3)) {
    dlclose(h);
    throw PluginError("controller plugin '" + path + "' has an incomplete API table (null function or dof not 2/3)");
  }
  auto p = std::shared_ptr<ControllerPlugin>(new ControllerPlugin());
  p->api_ = api;
  p->flags_ = api->abi_version >= 2 ? api->flags : 0u;  // a version-1 table ends before `flags`
  p->path_ = path;
  p->handle_ = h;  // never closed: instances and their code may outlive any one trial
  cache[path] = p;
  return p;
}

ControllerInstance::ControllerInstance(std::shared_ptr<const ControllerPlugin> plugin, const Scenario& scene,
                                       const std::string& config)
    : plugin_(std::move(plugin)) {
  const int n = scene.limb.segments;
  if (plugin_->abi_version() < 4 && n != 3)
    throw PluginError("controller '" + plugin_->name() + "' speaks controller ABI version " +
                      std::to_string(plugin_->abi_version()) + ", which commands 3-segment limbs only; this limb has " +
                      std::to_string(n) + " segments (rebuild the plugin against controller_abi.h version " +
                      std::to_string(LW_CONTROLLER_ABI_VERSION) + ")");
  if (plugin_->api().dof == 2 && n < 3)
    throw PluginError("controller '" + plugin_->name() + "' locks the wrist (dof 2), but this limb has no hand (" +
                      std::to_string(n) + " segments)");
  char err[1024] = {0};
  const std::string scene_json = controller_scene_json_text(scene);
  self_ = plugin_->api().create(scene_json.c_str(), config.c_str(), err, sizeof err);
  if (!self_)
    throw PluginError("controller '" + plugin_->name() + "' refused the scene/config: " + (err[0] ? err : "(no reason given)"));
}

ControllerInstance::~ControllerInstance() {
  if (self_) plugin_->api().destroy(self_);
}

int32_t ControllerInstance::step(const lw_observation& obs, lw_command& cmd, std::string& error) {
  const int32_t rc = plugin_->api().step(self_, &obs, &cmd);
  if (rc != LW_OK) {
    const char* e = plugin_->api().last_error(self_);
    error = e && *e ? e : "(no reason given)";
  }
  return rc;
}

}  // namespace limbwave::sim
