// The oracle controller behind the plugin ABI: the best achievable catch under the GCM's kinematic
// bounds, for the ceiling of catch-rate comparisons. It knows the future exactly: the host gives it
// the objects as the physics will move them without the limb (LW_FLAG_PHYSICS_FUTURE: a ball
// knocked by a bar or by the other ball, a bounce off the ground), never the observations. It plans
// at the first step and tracks the timed path exactly as the GCM does (Trajectory::sample →
// position and velocity targets); it re-plans only when the wrist leaves the plan by more than
// `replan_tolerance`.
//
// A plan is a cascade of searches (oracle_search.hpp), each tried only when the ones before found
// no contact, so the common case stays cheap and the ceiling is not lowered by the resolution:
//   1. r × K lattice, ticks of dt, the scenario's obstacle margin (what the GCM keeps);
//   2. the same lattice with the tight margin (1.5 mm: the host counts a pair within 1 mm as touching);
//   3. the fine lattice fine_r × fine_K, ticks of fine_dt, the tight margin;
//   4. stage 1's lattice, the wrist speed c doubled (then doubled again, up to fast_wrist_speed)
//      with the ticks shortened as much, the joint speed bound raised to fast_joint_speed, the
//      obstacle margin then the tight one: the slowest speed whose catch leaves the motors time to
//      lag wins. c is the GCM's planning bound (eq. 17), the
//      motors are bounded only by torque, and a controller that swings faster catches balls that
//      fall onto the limb within ≈ 0.1 s (plugin/README.md, "The oracle").
// The plan's note says which stage found the catch (a catch only stages 2–4 find is a narrow one:
// the result says so). No contact at any stage: the oracle dodges — the earliest state from which
// it can stay clear of everything until the end (same lattice, margin as stage 1, then tight) —
// reports plan_ok = 0, and the trial's outcome (missed) is the answer "infeasible".
//
// Config (JSON object, every key optional): r, K, dt, move_radius, target_margin, max_joint_speed
// (OracleParams of stages 1–2; max_joint_speed for every stage), obstacle_margin (m; default the scenario's planner.obstacle_margin), tight_margin
// (m, 0.0015), fine_r (64), fine_K (32), fine_dt (s, 0.001), fast_wrist_speed (m/s, 6),
// fast_joint_speed (rad/s, 40), stages (1–4, default 4: the last stage tried), replan_tolerance (m,
// default the scenario's planner.replan_tolerance).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "limbwave/controller_sdk.hpp"
#include "oracle_search.hpp"

namespace limbwave {
namespace {

const char* const kConfigKeys[] = {"r",      "K",      "dt",      "move_radius", "obstacle_margin", "target_margin", "tight_margin",
                                   "fine_r", "fine_K", "fine_dt", "stages",      "replan_tolerance", "max_joint_speed",
                                   "fast_wrist_speed", "fast_joint_speed", nullptr};
// The tight margin, m: the host counts a limb–object pair within 1 mm as touching (sim/world.hpp,
// kContactDistance), so 1.5 mm is the least clearance that is still certainly not a contact.
constexpr double kTightMargin = 0.0015;
// Effort cap of the fine stage, moves checked (≈ 10 s of one core at most); a search that hits it
// reports "not proven infeasible" in the plan note.
constexpr size_t kFineMaxMoves = 2'000'000;
// Stage 4: the wrist speed and joint speed bound of a search tried when no catch keeps eq. 17's c.
constexpr double kFastWristSpeed = 6.0;
// Stage 4: how late the torque-limited motors follow a fast plan, s. Measured in the campaigns
// (plan_contact_time against the wrist's trace): 5–20 mm behind a 3 m/s plan, i.e. up to ≈ 15 ms.
constexpr double kLagAllowance = 0.02;
constexpr double kFastJointSpeed = 40.0;
// A planned contact this long past without the trial ending is a miss to plan again from, s.
constexpr double kMissedContact = 0.01;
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
    params_.max_joint_speed = sdk::config_number(cfg, "max_joint_speed", params_.max_joint_speed);
    tight_ = sdk::config_number(cfg, "tight_margin", kTightMargin);
    fine_ = params_;
    fine_.r = config_int(cfg, "fine_r", 64);
    fine_.K = config_int(cfg, "fine_K", 32);
    fine_.dt = sdk::config_number(cfg, "fine_dt", 0.001);
    fine_.obstacle_margin = tight_;
    fine_.max_moves = kFineMaxMoves;
    fast_c_ = sdk::config_number(cfg, "fast_wrist_speed", kFastWristSpeed);
    fast_ = params_;
    fast_.obstacle_margin = tight_;
    fast_.max_joint_speed = sdk::config_number(cfg, "fast_joint_speed", kFastJointSpeed);
    stages_ = config_int(cfg, "stages", 4);
    replan_tol_ = sdk::config_number(cfg, "replan_tolerance", s.planner.replan_tolerance);
    if (params_.r < 2 || params_.K < 2 || fine_.r < 2 || fine_.K < 2 || !(params_.dt > 0) || !(fine_.dt > 0) ||
        !(params_.obstacle_margin >= 0) || !(tight_ >= 0) || !(params_.target_margin >= 0) || !(replan_tol_ > 0) ||
        !(params_.max_joint_speed >= 0))
      throw sdk::BadInput("r, K, fine_r and fine_K must be >= 2, dt, fine_dt and replan_tolerance > 0, margins and max_joint_speed >= 0");
    if (stages_ < 1 || stages_ > 4) throw sdk::BadInput("config key 'stages' must be 1, 2, 3 or 4, got " + std::to_string(stages_));
    if (!(fast_c_ > 0) || !(fast_.max_joint_speed >= 0))
      throw sdk::BadInput("fast_wrist_speed must be > 0 and fast_joint_speed >= 0");
    if (s.first_target() < 0) throw sdk::BadInput("the scene has no target");
    hold_ = s.initial;
  }

  void step(const lw_observation& obs, lw_command& cmd) override {
    const double t = obs.t;
    const JointVec q(obs.q[0], obs.q[1], obs.q[2]);
    if (!tried_) {
      plan(t, q, cmd);
    } else if (has_plan_ && t >= last_plan_ + kMinReplanGap) {
      const double contact = plan_t0_ + plan_.contact_time;
      if (t < contact) {
        JointVec qt, qdt;
        plan_.trajectory.sample(t - plan_t0_, qt, qdt);
        const double err = (forward_kinematics(scene_.limb, q).wrist - forward_kinematics(scene_.limb, qt).wrist).norm();
        if (err > replan_tol_) plan(t, q, cmd);
      } else if (!plan_.survival && t >= contact + kMissedContact) {
        // The planned contact did not happen (the trial goes on): the limb lagged its plan. Plan
        // again from where it is — the future is known, the target may still be in play.
        plan(t, q, cmd);
      }
    }
    if (has_plan_) {
      JointVec qt, qdt;
      plan_.trajectory.sample(t - plan_t0_, qt, qdt);
      for (int i = 0; i < 3; ++i) {
        cmd.q[i] = qt[i];
        cmd.qd[i] = qdt[i];
      }
      if (!plan_.survival) cmd.plan_contact_time = plan_t0_ + plan_.contact_time;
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
    const double horizon = std::max(params_.dt, scene_.world.duration - t);
    const auto w0 = std::chrono::steady_clock::now();
    OracleResult r = cascade(objs, q, horizon);
    cmd.planned = 1;
    cmd.plan_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    cmd.plan_ok = r.feasible && !r.survival;
    note_ = r.reason;
    cmd.plan_note = note_.c_str();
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

  // The stages of the header comment; the first that finds a contact wins, else the dodge.
  OracleResult cascade(const std::vector<Object>& objs, const JointVec& q, double horizon) const {
    const char* const names[] = {"", "found only with the tight margin", "found only on the fine lattice with the tight margin",
                                 "found only faster than the wrist speed c"};
    OracleParams st[3] = {params_, params_, fine_};
    st[1].obstacle_margin = tight_;
    std::string why;
    for (int k = 0; k < std::min(stages_, 3); ++k) {
      if (k == 1 && !(tight_ < params_.obstacle_margin)) continue;  // stage 2 would repeat stage 1
      st[k].horizon = horizon;
      OracleResult r = oracle_search(scene_.limb, objs, scene_.world.gravity, q, st[k]);
      if (r.feasible) {
        if (k > 0) r.reason = std::string("a narrow catch: ") + names[k] + " (" + why + ")";
        return r;
      }
      if (why.empty()) why = r.reason;
      if (r.gave_up) why += "; the fine stage " + r.reason;
    }
    // Stage 4: the wrist speed doubled, and doubled again, up to fast_wrist_speed: the slowest
    // speed whose catch leaves the motors kLagAllowance before the search's end (the last target
    // lost, or the horizon), since they lag a faster plan further; when every catch found is that
    // late, the earliest one (a faster plan arrives sooner even when it lags).
    if (stages_ >= 4 && fast_c_ > scene_.limb.c) {
      OracleResult best;
      double best_c = 0;
      // At each speed the scenario's obstacle margin first, then the tight one: the motors follow
      // a fast plan 5–20 mm behind, which a 1.5 mm margin does not absorb near a falling stone.
      double best_margin = 0, best_end = 0;  // the catch's margin and its search's end, s
      bool done = false;
      for (double c = std::min(2 * scene_.limb.c, fast_c_); !done; c = std::min(2 * c, fast_c_)) {
        LimbModel fast_limb = scene_.limb;
        fast_limb.c = c;
        std::vector<double> margins = {params_.obstacle_margin};
        if (tight_ < params_.obstacle_margin) margins.push_back(tight_);
        for (const double m : margins) {
          OracleParams sp = fast_;
          sp.obstacle_margin = m;
          sp.horizon = horizon;
          // Ticks shortened by c0/c: the limb moves as far per tick as at c0 (≤ 3.75 mm in eq.
          // 17's metric), so the checks between samples miss no more overlap than at stage 1.
          sp.dt = fast_.dt * scene_.limb.c / c;
          OracleResult r = oracle_search(fast_limb, objs, scene_.world.gravity, q, sp);
          if (r.feasible && (!best.feasible || r.contact_time < best.contact_time)) {
            best = std::move(r);
            best_c = c;
            best_margin = m;
            best_end = best.ticks * sp.dt;
            if (best.contact_time + kLagAllowance <= best_end) {
              done = true;
              break;
            }
          }
        }
        if (c >= fast_c_) break;
      }
      if (best.feasible) {
        char at[128];
        const bool late = best.contact_time + kLagAllowance > best_end;
        std::snprintf(at, sizeof at, ", at %.2g m/s%s%s", best_c, best_margin < params_.obstacle_margin ? " with the tight margin" : "",
                      late ? ", less than 20 ms before the target is lost" : "");
        best.reason = std::string("a narrow catch: ") + names[3] + at + " (" + why + ")";
        return best;
      }
    }
    // No catch: the earliest state that stays clear until the end, robust margin first.
    for (const double m : {params_.obstacle_margin, tight_}) {
      OracleParams sv = params_;
      sv.obstacle_margin = m;
      sv.horizon = horizon;
      sv.survive = true;
      OracleResult r = oracle_search(scene_.limb, objs, scene_.world.gravity, q, sv);
      if (r.feasible) {
        r.survival = true;
        r.reason = why + "; dodging: a pose that stays clear until the end" + (m == tight_ ? " with the tight margin" : "");
        return r;
      }
    }
    OracleResult none;
    none.reason = why + "; and no pose stays clear until the end";
    return none;
  }

  Scenario scene_;
  OracleParams params_, fine_, fast_;
  double fast_c_ = kFastWristSpeed;
  double tight_ = kTightMargin;
  int stages_ = 3;
  double replan_tol_ = 0.02;
  bool tried_ = false, has_plan_ = false;
  OracleResult plan_;
  double plan_t0_ = 0, last_plan_ = 0;
  JointVec hold_;
  std::vector<double> path_;
  std::string note_;
};

}  // namespace
}  // namespace limbwave

LIMBWAVE_EXPORT_CONTROLLER_WITH_FLAGS(limbwave::OracleController, "oracle",
                                      "Oracle: earliest collision-free contact by safe-interval search over the H3 lattice x time, knowing the future",
                                      3, LW_FLAG_PHYSICS_FUTURE)
