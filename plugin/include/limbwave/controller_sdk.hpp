// Helpers for writing a controller plugin in C++ behind the C ABI of controller_abi.h: derive from
// Controller, and LIMBWAVE_EXPORT_CONTROLLER(Class, "name", "description", dof) exports it (or
// LIMBWAVE_EXPORT_CONTROLLER_WITH_FLAGS(..., dof, LW_FLAG_...) with ABI flags). Every
// exception is caught at the boundary and becomes a status code plus last_error().
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "limbwave/controller_abi.h"
#include "limbwave/prediction.hpp"
#include "limbwave/scenario.hpp"
#include "limbwave/scenario_json.hpp"

namespace limbwave::sdk {

/// Bad scene or configuration: reported as LW_BAD_INPUT.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// Fills the command (pre-zeroed, plan_contact_time NaN). Throw to fail the step.
  virtual void step(const lw_observation& obs, lw_command& cmd) = 0;
  std::string error;
};

/// Reads a number from the config object, or `def` if absent; BadInput names the key otherwise.
inline double config_number(const nlohmann::json& cfg, const char* key, double def) {
  if (!cfg.contains(key)) return def;
  if (!cfg[key].is_number()) throw BadInput(std::string("config key '") + key + "' must be a number");
  return cfg[key].get<double>();
}

/// Parses the config text (empty means {}); rejects keys not in `allowed` (nullptr-terminated).
inline nlohmann::json parse_config(const char* text, const char* const* allowed) {
  nlohmann::json cfg = nlohmann::json::object();
  if (text && *text) {
    try {
      cfg = nlohmann::json::parse(text);
    } catch (const std::exception& e) {
      throw BadInput(std::string("config is not valid JSON: ") + e.what());
    }
    if (!cfg.is_object()) throw BadInput("config must be a JSON object, e.g. {\"gain\": 2}");
  }
  for (auto it = cfg.begin(); it != cfg.end(); ++it) {
    bool ok = false;
    std::string list;
    for (const char* const* a = allowed; a && *a; ++a) {
      ok |= it.key() == *a;
      list += std::string(list.empty() ? "" : ", ") + *a;
    }
    if (!ok) throw BadInput("unknown config key '" + it.key() + "' (expected one of: " + (list.empty() ? "none" : list) + ")");
  }
  return cfg;
}

/// The observed joint angles, one per joint of the limb (rad).
inline JointVec observed_q(const lw_observation& o) {
  return o.n_joints > 0 ? JointVec(Eigen::Map<const JointVec>(o.q_all, o.n_joints)) : joints({o.q[0], o.q[1], o.q[2]});
}
/// The observed joint speeds (rad/s).
inline JointVec observed_qd(const lw_observation& o) {
  return o.n_joints > 0 ? JointVec(Eigen::Map<const JointVec>(o.qd_all, o.n_joints)) : joints({o.qd[0], o.qd[1], o.qd[2]});
}
/// Writes position and velocity targets for every joint into the command (n_joints, q_all,
/// qd_all; q and qd get the first three, for hosts and tools that read those).
inline void set_targets(lw_command& c, const JointVec& q, const JointVec& qd) {
  const Eigen::Index n = std::min<Eigen::Index>(q.size(), LW_MAX_JOINTS);
  c.n_joints = static_cast<int32_t>(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    c.q_all[i] = q[i];
    c.qd_all[i] = i < qd.size() ? qd[i] : 0.0;
    if (i < 3) {
      c.q[i] = c.q_all[i];
      c.qd[i] = c.qd_all[i];
    }
  }
}
/// A position target held still.
inline void set_targets(lw_command& c, const JointVec& q) { set_targets(c, q, JointVec::Zero(q.size())); }

/// The core's ObjectTracker (prediction.hpp) fed from the ABI's observations: what every
/// controller knows of the objects, with the same filter, latency and dropped-observation rules.
class ObservationTracker {
 public:
  explicit ObservationTracker(const Scenario& scene) : core_(scene) {}
  /// Folds in one observation.
  void observe(const lw_observation& obs) {
    for (int32_t k = 0; k < obs.n_objects; ++k) {
      const lw_object_obs& o = obs.objects[k];
      core_.observe(obs.t, {o.id, o.visible != 0, Vec2(o.position[0], o.position[1]), Vec2(o.velocity[0], o.velocity[1]), o.angle,
                            o.angular_velocity});
    }
  }
  /// Every object re-anchored at time t.
  std::vector<Object> objects(double t) const { return core_.objects(t); }

 private:
  ObjectTracker core_;
};

template <class C>
struct Exporter {
  static void* create(const char* scene, const char* config, char* err, size_t n) {
    try {
      const Scenario s = scenario_from_json_text(scene ? scene : "");
      return new C(s, config ? config : "");
    } catch (const std::exception& e) {
      if (err && n) {
        std::strncpy(err, e.what(), n - 1);
        err[n - 1] = '\0';
      }
    } catch (...) {
      if (err && n) std::strncpy(err, "unknown exception", n - 1);
    }
    return nullptr;
  }
  static int32_t step(void* self, const lw_observation* obs, lw_command* cmd) {
    auto* c = static_cast<C*>(self);
    try {
      std::memset(cmd, 0, sizeof(*cmd));
      cmd->plan_contact_time = std::nan("");
      c->error.clear();
      c->step(*obs, *cmd);
      return LW_OK;
    } catch (const BadInput& e) {
      c->error = e.what();
      return LW_BAD_INPUT;
    } catch (const std::exception& e) {
      c->error = e.what();
      return LW_ERROR;
    } catch (...) {
      c->error = "unknown exception";
      return LW_ERROR;
    }
  }
  static const char* last_error(void* self) { return static_cast<C*>(self)->error.c_str(); }
  static void destroy(void* self) { delete static_cast<C*>(self); }
};

}  // namespace limbwave::sdk

#define LIMBWAVE_EXPORT_CONTROLLER(Class, NAME, DESCRIPTION, DOF) LIMBWAVE_EXPORT_CONTROLLER_WITH_FLAGS(Class, NAME, DESCRIPTION, DOF, 0u)

/// The same with lw_controller_api::flags (LW_FLAG_*).
#define LIMBWAVE_EXPORT_CONTROLLER_WITH_FLAGS(Class, NAME, DESCRIPTION, DOF, FLAGS)                        \
  extern "C" __attribute__((visibility("default"))) const lw_controller_api* limbwave_controller_api(void) { \
    static const lw_controller_api api = {LW_CONTROLLER_ABI_VERSION,                                      \
                                          NAME,                                                           \
                                          DESCRIPTION,                                                    \
                                          DOF,                                                            \
                                          &::limbwave::sdk::Exporter<Class>::create,                      \
                                          &::limbwave::sdk::Exporter<Class>::step,                        \
                                          &::limbwave::sdk::Exporter<Class>::last_error,                  \
                                          &::limbwave::sdk::Exporter<Class>::destroy,                     \
                                          FLAGS};                                                         \
    return &api;                                                                                          \
  }
