// Helpers for writing a controller plugin in C++ behind the C ABI of controller_abi.h: derive from
// Controller, and LIMBWAVE_EXPORT_CONTROLLER(Class, "name", "description", dof) exports it (or
// LIMBWAVE_EXPORT_CONTROLLER_WITH_FLAGS(..., dof, LW_FLAG_...) with ABI flags). Every
// exception is caught at the boundary and becomes a status code plus last_error().
#pragma once

#include <cmath>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "limbwave/controller_abi.h"
#include "limbwave/kalman.hpp"
#include "limbwave/motion.hpp"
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

/// The scene's objects re-anchored at the observation's instant: dynamic bodies fly ballistically
/// from their observed position and velocity, kinematic ones keep their observed velocity (a
/// controller does not know their script), static ones stay. An object missing from the
/// observation keeps `previous[i]` advanced to obs.t (from the scene's initial state if none).
inline std::vector<Object> objects_from_observation(const Scenario& scene, const lw_observation& obs,
                                                    const std::vector<Object>* previous, double previous_t) {
  std::vector<Object> out;
  out.reserve(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& base = scene.objects[i];
    const lw_object_obs* o = nullptr;
    for (int32_t k = 0; k < obs.n_objects; ++k)
      if (obs.objects[k].id == static_cast<int32_t>(i)) o = &obs.objects[k];
    if (!o || !o->visible) {
      if (previous && i < previous->size()) out.push_back(advance((*previous)[i], obs.t - previous_t, scene.world.gravity));
      else out.push_back(advance(base, obs.t, scene.world.gravity));
      continue;
    }
    Object x = base;
    x.motion.waypoints.clear();
    x.motion.position = Vec2(o->position[0], o->position[1]);
    x.motion.angle = o->angle;
    x.motion.velocity = base.motion.type == MotionType::fixed ? Vec2::Zero() : Vec2(o->velocity[0], o->velocity[1]);
    x.motion.angular_velocity = base.motion.type == MotionType::kinematic ? o->angular_velocity : 0.0;
    out.push_back(x);
  }
  return out;
}

/// Keeps an estimate of every object from a stream of observations: a Kalman filter per moving
/// object (ballistic for dynamic bodies, constant velocity for kinematic ones) with the scene's
/// stated noise, observations taken `latency` ago moved to the present, dropped observations
/// bridged by prediction. Exact observations (no noise) pass through unchanged.
class ObservationTracker {
 public:
  explicit ObservationTracker(const Scenario& scene) : scene_(scene) {
    for (const Object& o : scene.objects) {
      KalmanParams kp;
      kp.gravity = o.motion.type == MotionType::dynamic ? scene.world.gravity : 0.0;
      kp.position_sigma = scene.noise.position_sigma;
      kp.velocity_sigma = scene.noise.velocity_sigma;
      filters_.emplace_back(kp);
    }
  }
  /// Folds in one observation.
  void observe(const lw_observation& obs) {
    const bool exact = scene_.noise.position_sigma == 0 && scene_.noise.velocity_sigma == 0;
    const double t_meas = obs.t - scene_.noise.latency;
    for (int32_t k = 0; k < obs.n_objects; ++k) {
      const lw_object_obs& o = obs.objects[k];
      if (o.id < 0 || o.id >= static_cast<int32_t>(filters_.size()) || !o.visible) continue;
      const Vec2 p(o.position[0], o.position[1]), v(o.velocity[0], o.velocity[1]);
      if (exact) {
        raw_[o.id] = {t_meas, p, v, o.angle, o.angular_velocity};
      } else {
        filters_[o.id].update(t_meas, p, v);
        raw_[o.id] = {t_meas, filters_[o.id].position(), filters_[o.id].velocity(), o.angle, o.angular_velocity};
      }
    }
  }
  /// Every object re-anchored at time t: a state seen earlier is flown forward with the object's
  /// motion model; an object never seen keeps the scene's own initial motion.
  std::vector<Object> objects(double t) const {
    std::vector<Object> out;
    out.reserve(scene_.objects.size());
    for (size_t i = 0; i < scene_.objects.size(); ++i) {
      const Object& base = scene_.objects[i];
      auto it = raw_.find(static_cast<int32_t>(i));
      if (it == raw_.end()) {
        out.push_back(advance(base, t, scene_.world.gravity));
        continue;
      }
      const Seen& s = it->second;
      Object x = base;
      x.motion.waypoints.clear();
      x.motion.position = s.p;
      x.motion.angle = s.angle;
      x.motion.velocity = base.motion.type == MotionType::fixed ? Vec2::Zero() : s.v;
      x.motion.angular_velocity = base.motion.type == MotionType::kinematic ? s.omega : 0.0;
      if (base.motion.type == MotionType::kinematic) x.motion.type = MotionType::kinematic;
      out.push_back(advance(x, t - s.t, scene_.world.gravity));
    }
    return out;
  }

 private:
  struct Seen {
    double t;
    Vec2 p, v;
    double angle, omega;
  };
  Scenario scene_;
  std::vector<ObjectFilter> filters_;
  std::map<int32_t, Seen> raw_;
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
