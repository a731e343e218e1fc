// The GCM controller (paper §IV) behind the plugin ABI: plans with the wave from the observed
// state and the predicted object motion, re-plans periodically and whenever the target leaves its
// prediction, and tracks the timed joint path (position + velocity feed-forward). Built three
// times: gcm-h3 (bending wrist, H3), gcm-h2 (rigid wrist at α*, H2) and gcm-h4 (a limb of 4
// segments, the hand a palm and a finger, in its handspace H4).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "limbwave/controller_sdk.hpp"
#include "limbwave/gcm.hpp"
#include "limbwave/object_contacts.hpp"

#ifndef LIMBWAVE_GCM_SPACE
#error "define LIMBWAVE_GCM_SPACE to 2, 3 or 4"
#endif

namespace limbwave {
namespace {

constexpr int kSpaceN = LIMBWAVE_GCM_SPACE;
constexpr bool kH3 = kSpaceN >= 3;    // the wrist angle is planned (H3, H4)
constexpr bool kHn = kSpaceN >= 4;    // H4: every joint of a 4-segment limb
constexpr int kSegments = kHn ? kSpaceN : 3;
constexpr const char* kName = kSpaceN == 4 ? "gcm-h4" : kSpaceN == 3 ? "gcm-h3" : "gcm-h2";
constexpr const char* kSpaceName = kSpaceN == 4 ? "H4" : kSpaceN == 3 ? "H3" : "H2";
const char* const kConfigKeys[] = {"replan_period", "retry_period", "replan_tolerance", "commit_time", "plan_latency",
                                   "mode",          "threat_horizon", "object_contacts", "fast_wrist_speed",
                                   "dynamic_timing", kHn ? "levels" : nullptr, kHn ? "finger_levels" : nullptr, nullptr};
// gcm-h4's lattice: r = 48 cells across the reach (default_r), 12 levels across the palm's joint
// range and 12 across the finger's: 1.0 million open cells, a plan of about 0.2–0.3 s on one core
// (benchmarks/README.md, "Cost per DoF"). Config "levels" and "finger_levels" change them.
constexpr int kHnLevels = 12;

// The wrist speeds of the maps tried, in order, when the map at c meets no target: config
// "fast_wrist_speed", one speed or a list of them, each above c and above the one before (m/s);
// 0 or [] = none. Default: one map at 2c.
std::vector<double> fast_speeds(const nlohmann::json& cfg, double c) {
  if (!cfg.contains("fast_wrist_speed")) return {2 * c};
  const nlohmann::json& v = cfg["fast_wrist_speed"];
  std::vector<double> out;
  const auto bad = [&](const std::string& why) {
    char cs[32];
    std::snprintf(cs, sizeof cs, "%g", c);
    return sdk::BadInput(std::string("config key 'fast_wrist_speed' must be a speed or a list of increasing speeds above the wrist speed c = ") +
                         cs + " m/s (0 = no second map); " + why);
  };
  if (v.is_number()) {
    if (v.get<double>() == 0) return out;
    out.push_back(v.get<double>());
  } else if (v.is_array()) {
    for (const auto& e : v) {
      if (!e.is_number()) throw bad("got a list with " + e.dump());
      out.push_back(e.get<double>());
    }
  } else {
    throw bad("got " + v.dump());
  }
  for (size_t k = 0; k < out.size(); ++k)
    if (!(out[k] > (k ? out[k - 1] : c))) throw bad("got " + v.dump());
  return out;
}

class GcmController : public sdk::Controller {
 public:
  GcmController(const Scenario& s, const char* config) : scene_(s), tracker_(s) {
    if (s.limb.segments != kSegments)
      throw sdk::BadInput(std::string(kName) + " plans in the handspace " + kSpaceName + " of a limb of " + std::to_string(kSegments) +
                          (kHn ? " segments (upper arm, forearm, palm, finger)" : " segments (upper arm, forearm, hand)") + "; this limb has " +
                          std::to_string(s.limb.segments) + (s.limb.segments == 4 ? " (plan it with gcm-h4)" : s.limb.segments == 3 ? " (plan it with gcm-h3 or gcm-h2)" : " (no GCM plans it yet)"));
    const nlohmann::json cfg = sdk::parse_config(config, kConfigKeys);
    PlannerSettings ps = s.planner;
    ps.space = kHn ? Space::H4 : kH3 ? Space::H3 : Space::H2;
    if constexpr (kHn) {
      for (const char* k : {"levels", "finger_levels"}) {
        const double v = sdk::config_number(cfg, k, kHnLevels);
        if (!(v >= 2 && v <= 64 && v == std::floor(v)))
          throw sdk::BadInput(std::string("config key '") + k + "' must be a whole number of lattice levels from 2 to 64, got " + std::to_string(v));
      }
      ps.K = static_cast<int>(sdk::config_number(cfg, "levels", kHnLevels));
      ps.K_distal = static_cast<int>(sdk::config_number(cfg, "finger_levels", kHnLevels));
    }
    replan_period_ = sdk::config_number(cfg, "replan_period", 0.1);
    replan_tol_ = sdk::config_number(cfg, "replan_tolerance", 0.02);
    // Within this time of the planned contact the plan is kept: a new map from a limb already in
    // motion cannot improve a contact a few cells away, and switching targets then costs catches.
    commit_ = sdk::config_number(cfg, "commit_time", 0.05);
    // Without a plan the limb holds still and looks again soon: the wave only meets targets that
    // enter the region it has not reached yet (the causality principle), so a target that becomes
    // reachable "behind" the front of one map is found by a later map started from rest.
    retry_ = sdk::config_number(cfg, "retry_period", 0.02);
    // Modelled planning time (s of simulated time): a plan asked for at t starts from the state the
    // limb will be in at t + plan_latency (the plan it follows, or holding), with the objects
    // predicted to then, and is followed from then on. The world does not wait for the planner, as
    // with a planner running beside a real limb, and the trial stays deterministic (the wall-clock
    // planning time only decides whether a real machine would keep up: plan_ms ≤ latency).
    latency_ = sdk::config_number(cfg, "plan_latency", 0.0);
    // paper / extended (PlannerSettings::mode), overriding the scenario's planner.mode.
    if (cfg.contains("mode")) {
      const std::string m = cfg["mode"].is_string() ? cfg["mode"].get<std::string>() : "";
      if (m == "paper") ps.mode = PlanMode::paper;
      else if (m == "extended") ps.mode = PlanMode::extended;
      else throw sdk::BadInput("config key 'mode' must be \"paper\" or \"extended\"");
    }
    extended_ = ps.mode == PlanMode::extended;
    // Extended mode: every control tick, what the limb is about to do (the plan it follows, or
    // holding still) is checked against the predicted objects this far ahead; a forbidden contact
    // there re-plans at once (at most every retry_period).
    threat_horizon_ = sdk::config_number(cfg, "threat_horizon", 0.3);
    // Whether the prediction includes the objects' contacts with each other (object_contacts.hpp: a
    // bar that sweeps into a falling ball knocks it, a ball bounces off a bar). Default: in the
    // extended mode; the paper mode flies every object on its own, as the paper's experiments do.
    contacts_ = extended_;
    if (cfg.contains("object_contacts")) {
      if (!cfg["object_contacts"].is_boolean()) throw sdk::BadInput("config key 'object_contacts' must be true or false");
      contacts_ = cfg["object_contacts"].get<bool>();
    }
    // Extended mode: when the map at the wrist speed c (eq. 17) meets no target, maps at these
    // speeds are tried in turn, and the first catch taken: c is the planner's bound, the motors
    // are bounded by torque only and follow a 3 m/s plan within 5–20 mm (the oracle's stage 4
    // shows the same catches exist). 0 or []: never; default one map at 2c.
    fast_cs_ = fast_speeds(cfg, s.limb.c);
    const std::pair<const char*, double> nonneg[] = {
        {"replan_period", replan_period_}, {"commit_time", commit_}, {"plan_latency", latency_}, {"threat_horizon", threat_horizon_}};
    for (const auto& [k, v] : nonneg)
      if (!(v >= 0)) throw sdk::BadInput(std::string(k) + " must be >= 0 (s), got " + std::to_string(v));
    // How plans are timed (gcm.hpp, PathTiming): "off" by eq. 17 alone; "second-map" the plans of
    // the maps beyond c also by the limb's dynamics — the first map's speed c is the bound the
    // paper plans with, the others' are beyond it and their plans are what the motors failed to follow
    // (plugin/README.md, "Timing by the limb's dynamics"); "all" every plan. Off by default: with
    // `fast_wrist_speed` [2c, 4c] it collides in 5 evaluation trials instead of 12 and catches as
    // many, but it changes which (the same README section).
    if (cfg.contains("dynamic_timing")) {
      const std::string v = cfg["dynamic_timing"].is_string() ? cfg["dynamic_timing"].get<std::string>() : "";
      if (v == "off") dyn_first_ = dyn_second_ = false;
      else if (v == "second-map") dyn_second_ = true;
      else if (v == "all") dyn_first_ = dyn_second_ = true;
      else throw sdk::BadInput("config key 'dynamic_timing' must be \"off\", \"second-map\" or \"all\"");
    }
    // A limb point's acceleration under dynamic timing: the motors follow a target that moves on at
    // the commanded velocity until the next control tick, Δt later; a path accelerating at a
    // leaves that line by a Δt²/2 by then, which should stay within the obstacle margin m:
    // a ≤ 2 m / Δt² (200 m/s² for the default 1 cm at 100 Hz). A margin of 0 would forbid every
    // move; 1 mm is the floor (a path then deviates by at most that between two ticks).
    point_acceleration_ = 2 * std::max(ps.obstacle_margin, 1e-3) * s.world.control_rate * s.world.control_rate;
    const std::pair<const char*, double> pos[] = {{"replan_tolerance", replan_tol_}, {"retry_period", retry_}};
    for (const auto& [k, v] : pos)
      if (!(v > 0)) throw sdk::BadInput(std::string(k) + " must be > 0, got " + std::to_string(v));
    target_ = s.first_target();
    if (target_ < 0) throw sdk::BadInput("the scene has no target");
    planner_ = std::make_unique<GcmPlanner>(s.limb, ps);
    hold_ = s.initial;
    if (!kH3) hold_[2] = ps.alpha_star;
  }

  void step(const lw_observation& obs, lw_command& cmd) override {
    tracker_.observe(obs);
    const double t = obs.t;
    const JointVec q = kHn ? sdk::observed_q(obs) : joints({obs.q[0], obs.q[1], obs.q[2]});
    if (pending_ && t + 1e-9 >= pending_->t0) adopt();
    const bool chasing = has_plan_ && !refuge_;  // following a plan to a target
    bool want = !chasing ? t + 1e-9 >= next_try_ : false;
    if (chasing) {
      const double contact = plan_t0_ + plan_.trajectory.contact_time;
      if (t < contact - commit_) {
        want |= replan_period_ > 0 && t + 1e-9 >= next_try_;
        want |= target_deviation(obs) > replan_tol_;
      } else if (extended_ && t < contact + kMissedContact) {
        // Committed, but the target has jumped off its prediction (knocked by a bar, the other ball).
        want |= target_deviation(obs) > kKnockedFactor * replan_tol_;
      } else if (extended_) {
        // The planned contact has passed and the trial goes on: the catch did not happen.
        want |= t + 1e-9 >= next_try_;
      }
    }
    // A forbidden contact ahead of what the limb is doing now: look again at once.
    if (extended_ && !want && t + 1e-9 >= last_plan_ + retry_ && threatened(obs.t)) want = true;
    if (want && !pending_) replan(obs, q, cmd);
    if (has_plan_) {
      JointVec qt, qdt;
      plan_.trajectory.sample(t - plan_t0_, qt, qdt);
      if constexpr (kHn) {
        sdk::set_targets(cmd, qt, qdt);
      } else {
        for (int i = 0; i < 3; ++i) {
          cmd.q[i] = qt[i];
          cmd.qd[i] = qdt[i];
        }
      }
      hold_ = qt;
      if (!refuge_) cmd.plan_contact_time = plan_t0_ + plan_.trajectory.contact_time;
      cmd.n_path = static_cast<int32_t>(path_.size() / 2);
      cmd.path = path_.data();
    } else if constexpr (kHn) {
      sdk::set_targets(cmd, hold_);
    } else {
      for (int i = 0; i < 3; ++i) cmd.q[i] = hold_[i];
    }
  }

 private:
  // A plan made, waiting for its start time (plan_latency) to be adopted.
  struct Pending {
    double t0 = 0;  // when it starts (its time 0), s
    Plan plan;
    std::vector<Object> objects;  // anchored at t0
  };

  // The objects as now estimated, re-anchored at t, their contacts with each other predicted until
  // the trial's end when contacts_ (one computation per instant: the threat check and a re-plan of
  // the same tick share it).
  const std::vector<Object>& predicted(double t) const {
    if (cache_t_ != t) {
      cache_ = tracker_.objects(t);
      if (contacts_) {
        ContactPrediction cp;
        cp.horizon = std::max(0.0, scene_.world.duration - t);
        cache_ = predict_object_contacts(cache_, scene_.world.gravity, cp).objects;
      }
      cache_t_ = t;
    }
    return cache_;
  }

  // Distance between the target's current estimate and where the plan predicted it, m.
  double target_deviation(const lw_observation& obs) const {
    const std::vector<Object> now = tracker_.objects(obs.t);
    const ObjectState p = predict(plan_objects_[target_], obs.t - plan_t0_, scene_.world.gravity);
    return (now[target_].motion.position - p.position).norm();
  }

  // Whether the limb, doing what it does now (following its plan, or holding hold_), is predicted to
  // touch something it must not within threat_horizon of `now` (the objects as now estimated).
  bool threatened(double now) const {
    ExtendedObjects ext = extended(predicted(now), has_plan_ ? plan_.margin_used : scene_.planner.obstacle_margin);
    Trajectory tr;
    double t0 = now;
    if (has_plan_) {
      tr = plan_.trajectory;
      t0 = plan_t0_;
    } else {
      tr.model = scene_.limb;
      PathPoint p;
      p.q = hold_;
      tr.points.push_back(p);
    }
    return std::isfinite(first_forbidden(tr, t0, ext, now, threat_horizon_));
  }

  // The extended objects of `objs` for the closed-loop checks: the true capsules plus half the
  // plan's obstacle margin (the planner's own target margin).
  ExtendedObjects extended(const std::vector<Object>& objs, double margin) const {
    ExtendedOptions eo;
    eo.obstacle_margin = 0.5 * margin;
    eo.target_margin = scene_.planner.target_margin;
    eo.ground_z = scene_.world.ground_z;
    return ExtendedObjects(scene_.limb, objs, scene_.world.gravity, eo);
  }

  // When `tr` (started at t_start), followed from `now` on, first touches something it must not,
  // s after now, under `ext` anchored at now; infinity if nothing within `span` (a catch on the way
  // ends the trial first: nothing after it counts).
  double first_forbidden(const Trajectory& tr, double t_start, ExtendedObjects& ext, double now, double span) const {
    JointVec q, qd;
    for (double s = 0; s <= span + 1e-12; s += kCheckStep) {
      tr.sample(now + s - t_start, q, qd);
      ext.set_time(s);
      const Touch tc = ext.classify(forward_kinematics(scene_.limb, q));
      if (tc.cls == CellClass::obstacle) return s;
      if (tc.cls == CellClass::target) break;
    }
    return std::numeric_limits<double>::infinity();
  }

  // Whether the limb on its way to a refuge should go on rather than take the new refuge plan `pd`:
  // when going on stays clear for longer under pd's objects. A new plan made from halfway may only
  // offer to hold still there, where the object it fled will hit it (thrown trial 46 of seed 1 with
  // the maps at c, 2c, 4c: the 4c refuge of t = 0 was replaced at 0.04 s by holding still).
  bool keep_refuge(const Pending& pd) const {
    ExtendedObjects ext = extended(pd.objects, std::min(plan_.margin_used, pd.plan.margin_used));
    const double span = plan_horizon(pd.t0);
    const double go_on = first_forbidden(plan_.trajectory, plan_t0_, ext, pd.t0, span);
    const double take = first_forbidden(pd.plan.trajectory, pd.t0, ext, pd.t0, span);
    return go_on > take + kCheckStep;
  }

  // The span a plan starting at t0 looks ahead: the planner's horizon, within the trial.
  double plan_horizon(double t0) const {
    const double left = scene_.world.duration - t0;
    return std::max(0.0, scene_.planner.horizon > 0 ? std::min(scene_.planner.horizon, left) : left);
  }

  void replan(const lw_observation& obs, const JointVec& q, lw_command& cmd) {
    last_plan_ = obs.t;
    // The plan starts at t0 = now + latency: from where the limb will be then, objects predicted to then.
    const double t0 = obs.t + latency_;
    std::vector<Object> objs = predicted(obs.t);
    if (latency_ > 0)
      for (Object& o : objs) o = advance(o, latency_, scene_.world.gravity);
    const double horizon = plan_horizon(t0);
    // The plan starts from the limb's pose and joint speeds (a dynamically timed path leaves at the
    // speed the limb already has along it); with a latency, from where the plan being followed
    // will have them then.
    JointVec q0 = q;
    JointVec qd0 = kHn ? sdk::observed_qd(obs) : joints({obs.qd[0], obs.qd[1], obs.qd[2]});
    if (latency_ > 0) {
      if (has_plan_) {
        plan_.trajectory.sample(t0 - plan_t0_, q0, qd0);
      } else {
        q0 = hold_;
        qd0.setZero();
      }
    }
    if (!kH3) {
      q0[2] = scene_.planner.alpha_star;
      qd0[2] = 0;
    }
    GcmOptions go, gf;  // the first map's, and those of the maps beyond c
    for (GcmOptions* o : {&go, &gf}) {
      o->timing.dynamic = o == &go ? dyn_first_ : dyn_second_;
      o->timing.qd0 = qd0;
      o->timing.point_acceleration = point_acceleration_;
    }
    const auto w0 = std::chrono::steady_clock::now();
    Plan p = planner_->plan(q0, objs, scene_.world.gravity, horizon, scene_.world.ground_z, go);
    const std::string at_c = p.reason;
    for (size_t k = 0; extended_ && !p.ok() && k < fast_cs_.size(); ++k) {
      if (fast_planners_.size() <= k) {
        LimbModel m = scene_.limb;
        m.c = fast_cs_[k];
        fast_planners_.push_back(std::make_unique<GcmPlanner>(m, planner_->settings()));
      }
      Plan f = fast_planners_[k]->plan(q0, objs, scene_.world.gravity, horizon, scene_.world.ground_z, gf);
      // Its catch; or, when the refuge found so far is hit before the horizon, its refuge if that
      // one stays clear longer (a stone about to land on the arm: the faster limb gets out of the way).
      const bool hit = p.status == PlanStatus::refuge && p.clear_until < horizon - 1e-9;
      if (f.ok() || (hit && f.status == PlanStatus::refuge && f.clear_until > p.clear_until + 1e-9)) {
        char at[48];
        std::snprintf(at, sizeof at, "%.2g m/s", fast_cs_[k]);
        f.reason = std::string(f.ok() ? "a catch" : "a refuge clear for longer") + " found only faster than the wrist speed c, at " + at +
                   " (" + at_c + ")" + (f.reason.empty() ? "" : ": " + f.reason);
        p = std::move(f);
      }
    }
    cmd.planned = 1;
    cmd.plan_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    cmd.plan_ok = p.ok();
    note_ = p.reason;
    cmd.plan_note = note_.c_str();
    const bool chasing = has_plan_ && !refuge_;
    if (p.status == PlanStatus::refuge) {
      // No target yet: wait where it is safest, and look for a target again soon.
      next_try_ = obs.t + retry_;
      pending_ = Pending{t0, std::move(p), std::move(objs)};
      if (latency_ <= 0) adopt();
      return;
    }
    if (!p.ok()) {  // keep following the previous plan, if any; else look again soon
      next_try_ = obs.t + (chasing ? (replan_period_ > 0 ? replan_period_ : 1e9) : retry_);
      return;
    }
    next_try_ = obs.t + (replan_period_ > 0 ? replan_period_ : 1e9);
    pending_ = Pending{t0, std::move(p), std::move(objs)};
    if (latency_ <= 0) adopt();
  }

  // Takes the pending plan at its start time. A limb in motion cannot jump onto a new path at full
  // speed: keep the current plan while it is still valid under the new predictions (no forbidden
  // contact along the rest of it, the hand still meets the target at its end), and switch only
  // when it is not.
  void adopt() {
    Pending pd = std::move(*pending_);
    pending_.reset();
    const bool to_refuge = pd.plan.status == PlanStatus::refuge;
    // A moving limb keeps a plan to a target while it stays valid (also against a refuge).
    if (has_plan_ && !refuge_ && still_valid(pd.objects, pd.t0)) return;
    // One on its way to a refuge goes on while that stays clear longer than the new way out.
    if (has_plan_ && refuge_ && to_refuge && keep_refuge(pd)) return;
    if (to_refuge && !has_plan_ && pd.plan.trajectory.points.size() <= 1) return;  // holding still already
    refuge_ = to_refuge;
    plan_ = std::move(pd.plan);
    plan_objects_ = std::move(pd.objects);
    plan_t0_ = pd.t0;
    has_plan_ = true;
    path_.clear();
    for (const PathPoint& pt : plan_.trajectory.points) {
      const Vec2 tip = forward_kinematics(scene_.limb, pt.q).tip;
      path_.push_back(tip.x());
      path_.push_back(tip.y());
    }
  }

  // Whether the plan being followed, executed from now on, stays clear of every obstacle (and of
  // the target for the arm) and touches the target at its end, under the objects predicted from
  // `objs` (anchored at `now`). Checked every 2.5 ms with the true capsules plus half the margin.
  // The end may be a few mm short of the ball, so the hand coming within 5 mm of it counts as a
  // touch, but only the true touch (at the planner's own target margin) ends the check: until
  // then the plan goes on and the ball may still hit the arm (thrown trial 105 of the evaluation
  // campaign: within 5 mm at 0.06 s, on the upper arm at 0.285 s).
  bool still_valid(const std::vector<Object>& objs, double now) const {
    ExtendedObjects exact = extended(objs, plan_.margin_used);
    ExtendedOptions eo = exact.options();
    eo.target_margin += kNearTarget;
    ExtendedObjects ext(scene_.limb, objs, scene_.world.gravity, eo);
    const double end = plan_t0_ + plan_.trajectory.contact_time;
    bool near = false;  // the hand came within kNearTarget of the target
    for (double t = now; t <= end + 0.01; t += kCheckStep) {
      JointVec q, qd;
      plan_.trajectory.sample(t - plan_t0_, q, qd);
      ext.set_time(t - now);
      const LimbPose pose = forward_kinematics(scene_.limb, q);
      const Touch tc = ext.classify(pose);
      if (tc.cls == CellClass::obstacle) return false;  // forbidden before any catch: invalid
      if (tc.cls != CellClass::target) continue;
      exact.set_time(t - now);
      if (exact.classify(pose).cls == CellClass::target) return true;  // the catch ends the trial first
      near = true;
    }
    return near;  // a plan that ends a few mm short of the ball, clear until then, still stands
  }

  static constexpr double kCheckStep = 0.0025;     // s: sampling of the plan checks (as still_valid)
  static constexpr double kNearTarget = 0.005;     // m: a plan's end this close to the ball still meets it
  static constexpr double kMissedContact = 0.01;   // s: a planned contact this long past did not happen
  static constexpr double kKnockedFactor = 2.5;    // × replan_tolerance: a target knocked off its path

  Scenario scene_;
  sdk::ObservationTracker tracker_;
  int target_ = -1;
  double replan_period_ = 0.1, replan_tol_ = 0.02, commit_ = 0.05, retry_ = 0.02, latency_ = 0.0;
  bool extended_ = true;
  double threat_horizon_ = 0.3;
  bool contacts_ = false;  // predict the objects' contacts with each other
  std::vector<double> fast_cs_;  // wrist speeds of the maps tried after the one at c, m/s
  bool dyn_first_ = false, dyn_second_ = false;  // dynamic_timing of the map at c and those beyond
  double point_acceleration_ = 0;                // PathTiming::point_acceleration, m/s²
  std::vector<std::unique_ptr<GcmPlanner>> fast_planners_;  // each built at the first plan that needs it
  mutable std::vector<Object> cache_;
  mutable double cache_t_ = std::numeric_limits<double>::quiet_NaN();
  bool refuge_ = false;     // the plan being followed leads to a refuge, not to a target
  double last_plan_ = -1e9;  // sim time of the last plan, s
  std::optional<Pending> pending_;
  std::unique_ptr<GcmPlanner> planner_;
  bool has_plan_ = false;
  Plan plan_;
  std::vector<Object> plan_objects_;
  double plan_t0_ = 0, next_try_ = 0;
  JointVec hold_;
  std::vector<double> path_;
  std::string note_;
};

}  // namespace
}  // namespace limbwave

#if LIMBWAVE_GCM_SPACE == 4
LIMBWAVE_EXPORT_CONTROLLER(limbwave::GcmController, "gcm-h4",
                           "Generalized cognitive map in H4 (a 4-segment limb: wrist x palm and finger angles): wave of eq. 19, effective objects, timed descent", 3)
#elif LIMBWAVE_GCM_SPACE == 3
LIMBWAVE_EXPORT_CONTROLLER(limbwave::GcmController, "gcm-h3",
                           "Generalized cognitive map in H3 (bending wrist): wave of eq. 19, effective objects, timed descent", 3)
#else
LIMBWAVE_EXPORT_CONTROLLER(limbwave::GcmController, "gcm-h2",
                           "Generalized cognitive map in H2 (rigid wrist at alpha*): wave of eq. 19, effective objects, timed descent", 2)
#endif
