// The oracle controller behind the plugin ABI: the best achievable catch under the GCM's kinematic
// bounds, for the ceiling of catch-rate comparisons. It plans once at the first step with full
// knowledge of the future (the scene's script: ballistic flight and scripted motions from the
// initial state, never the observations; see oracle_search.hpp) and tracks the timed path exactly
// as the GCM does (Trajectory::sample → position and velocity targets). It re-plans only when the
// wrist leaves the plan by more than `replan_tolerance`. No feasible contact: it holds still and
// reports plan_ok = 0, and the trial's outcome (missed) is the answer "infeasible".
//
// Config (JSON object, every key optional): r, K, dt, move_radius, target_margin (OracleParams),
// obstacle_margin (m; default the scenario's planner.obstacle_margin, so the oracle keeps the same
// clearance as the GCM it bounds), replan_tolerance (m, default the scenario's
// planner.replan_tolerance).
#include <algorithm>
#include <chrono>
#include <cmath>

#include "limbwave/controller_sdk.hpp"
#include "oracle_search.hpp"

namespace limbwave {
namespace {

const char* const kConfigKeys[] = {"r", "K", "dt", "move_radius", "obstacle_margin", "target_margin", "replan_tolerance", nullptr};
// Re-plans are at least this far apart, s: a limb that cannot follow (torque limits) would
// otherwise re-plan at every control tick.
constexpr double kMinReplanGap = 0.05;

int config_int(const nlohmann::json& cfg, const char* key, int def) {
  const double v = sdk::config_number(cfg, key, def);
  if (v != std::floor(v)) throw sdk::BadInput(std::string("config key '") + key + "' must be an integer");
  return static_cast<int>(v);
}

class OracleController : public sdk::Controller {
 public:
  OracleController(const Scenario& s, const char* config) : scene_(s) {
    const nlohmann::json cfg = sdk::parse_config(config, kConfigKeys);
    params_.r = config_int(cfg, "r", params_.r);
    params_.K = config_int(cfg, "K", params_.K);
    params_.dt = sdk::config_number(cfg, "dt", params_.dt);
    params_.move_radius = sdk::config_number(cfg, "move_radius", params_.move_radius);
    params_.obstacle_margin = sdk::config_number(cfg, "obstacle_margin", s.planner.obstacle_margin);
    params_.target_margin = sdk::config_number(cfg, "target_margin", params_.target_margin);
    params_.ground_z = s.world.ground_z;
    replan_tol_ = sdk::config_number(cfg, "replan_tolerance", s.planner.replan_tolerance);
    if (params_.r < 2 || params_.K < 2 || !(params_.dt > 0) || !(params_.obstacle_margin >= 0) ||
        !(params_.target_margin >= 0) || !(replan_tol_ > 0))
      throw sdk::BadInput("r and K must be >= 2, dt and replan_tolerance > 0, margins >= 0");
    if (s.first_target() < 0) throw sdk::BadInput("the scene has no target");
    hold_ = s.initial;
  }

  void step(const lw_observation& obs, lw_command& cmd) override {
    const double t = obs.t;
    const JointVec q(obs.q[0], obs.q[1], obs.q[2]);
    if (!tried_) {
      plan(t, q, cmd);
    } else if (has_plan_ && t < plan_t0_ + plan_.contact_time && t >= last_plan_ + kMinReplanGap) {
      JointVec qt, qdt;
      plan_.trajectory.sample(t - plan_t0_, qt, qdt);
      const double err = (forward_kinematics(scene_.limb, q).wrist - forward_kinematics(scene_.limb, qt).wrist).norm();
      if (err > replan_tol_) plan(t, q, cmd);
    }
    if (has_plan_) {
      JointVec qt, qdt;
      plan_.trajectory.sample(t - plan_t0_, qt, qdt);
      for (int i = 0; i < 3; ++i) {
        cmd.q[i] = qt[i];
        cmd.qd[i] = qdt[i];
      }
      cmd.plan_contact_time = plan_t0_ + plan_.contact_time;
      cmd.n_path = static_cast<int32_t>(path_.size() / 2);
      cmd.path = path_.data();
    } else {
      for (int i = 0; i < 3; ++i) cmd.q[i] = hold_[i];
    }
  }

 private:
  void plan(double t, const JointVec& q, lw_command& cmd) {
    tried_ = true;
    last_plan_ = t;
    // The script, re-anchored at this instant: what the scene will do, whatever was observed.
    std::vector<Object> objs;
    for (const Object& o : scene_.objects) objs.push_back(advance(o, t, scene_.world.gravity));
    OracleParams p = params_;
    p.horizon = std::max(p.dt, scene_.world.duration - t);
    const auto w0 = std::chrono::steady_clock::now();
    OracleResult r = oracle_search(scene_.limb, objs, scene_.world.gravity, q, p);
    cmd.planned = 1;
    cmd.plan_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    cmd.plan_ok = r.feasible;
    if (!r.feasible) return;  // keep following the previous plan, if any; else hold still
    plan_ = std::move(r);
    plan_t0_ = t;
    has_plan_ = true;
    path_.clear();
    for (const PathPoint& pt : plan_.trajectory.points) {
      const Vec2 tip = forward_kinematics(scene_.limb, pt.q).tip;
      path_.push_back(tip.x());
      path_.push_back(tip.y());
    }
  }

  Scenario scene_;
  OracleParams params_;
  double replan_tol_ = 0.02;
  bool tried_ = false, has_plan_ = false;
  OracleResult plan_;
  double plan_t0_ = 0, last_plan_ = 0;
  JointVec hold_;
  std::vector<double> path_;
};

}  // namespace
}  // namespace limbwave

LIMBWAVE_EXPORT_CONTROLLER(limbwave::OracleController, "oracle",
                           "Oracle: earliest collision-free contact by safe-interval search over the H3 lattice x time, knowing the script", 3)
