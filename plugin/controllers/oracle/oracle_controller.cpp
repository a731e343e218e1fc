// The oracle controller behind the plugin ABI: the best achievable catch under the GCM's kinematic
// bounds, for the ceiling of catch-rate comparisons. It knows the future exactly: the host gives it
// the objects as the physics will move them without the limb (LW_FLAG_PHYSICS_FUTURE: a ball
// knocked by a bar or by the other ball, a bounce off the ground), never the observations; and it
// knows how its own motors will follow a plan: the host plays any command schedule it asks for in
// a copy of the trial's world (LW_FLAG_PHYSICS_ROLLOUT, the trial's own rules deciding). It tracks
// the timed path exactly as the GCM does (Trajectory::sample → position and velocity targets).
// It plans for a limb of 3, 4 or 5 segments in its handspace H3, H4 or H5 (the wrist × every
// distal angle); a limb of 2 segments, without a wrist, is refused at create().
//
// A plan is a cascade of searches (oracle_search.hpp), each tried only when the ones before found
// no confirmed catch, so the common case stays cheap and the ceiling is not lowered by the
// resolution:
//   1. r × K (× K_distal per further distal joint) lattice, ticks of dt, the scenario's obstacle margin (what the GCM keeps); then, if it
//      found a catch the rollout refutes, the margin doubled, and the lag-robust search (every
//      pose clear until motors fast_lag late have left it, OracleParams::lag);
//   2. the same lattice with the tight margin (1.5 mm: the host counts a pair within 1 mm as touching);
//   3. the fine lattice fine_r × fine_K (× fine_K_distal), ticks of fine_dt, the tight margin (for
//      4 or 5 segments only when the config sets fine_r, fine_K or fine_K_distal: in H4 the fine
//      lattice is ≈ 10 M open cells, a search of a minute and 2.6 GB);
//   4. stage 1's lattice, the wrist speed c doubled (then doubled again, up to fast_wrist_speed)
//      with the ticks shortened as much and the joint speed bound raised to fast_joint_speed; at
//      each speed the lag-robust search, the margin alone, then (rollout only) the margin doubled,
//      joints below 20 rad/s lag-robust, the margin tripled, joints below 20 rad/s; last the tight
//      margin. c is the GCM's planning bound (eq. 17), the motors are bounded only by torque, and a
//      controller that swings faster catches balls that fall onto the limb within ≈ 0.1 s
//      (plugin/README.md, "The oracle").
// Every catch found is played in the rollout; the first the physics confirms is taken and never
// planned again (the future is deterministic: it will catch, at the instant the note says). A
// refuted catch — the torque-limited motors lag a fast plan, then overshoot it, by centimetres —
// moves the cascade on. None confirmed: the first catch found is followed, the note says so, and
// the oracle re-plans when the wrist leaves the plan by more than `replan_tolerance`, when a
// per-tick check of the plan, as late as the motors now are, finds an obstacle ahead, or when the
// planned contact passed. No contact at any stage: the oracle dodges — the earliest state from
// which it can stay clear of everything until the end (same lattice, margin as stage 1, then
// tight) — reports plan_ok = 0, and the trial's outcome (missed) is the answer "infeasible".
// The plan's note says which search found the catch (a catch only stages 2–4 find is a narrow
// one) and what the rollout said.
//
// Config (JSON object, every key optional): r, K, K_distal (16, limbs of 4 or 5 segments), dt,
// move_radius, target_margin, max_joint_speed (OracleParams of stages 1–2; max_joint_speed for
// every stage), obstacle_margin (m; default the
// scenario's planner.obstacle_margin), tight_margin (m, 0.0015), fine_r (64), fine_K (32), fine_K_distal
// (24), fine_dt (s, 0.001), fast_wrist_speed (m/s, 6), fast_joint_speed (rad/s, 40), fast_lag (s, 0.02: the
// lag-robust searches' lag, 0 for none), stages (1–4, default 4: the last stage tried), rollout
// (1; 0: take the first catch found, unchecked), replan_tolerance (m, default 0.02).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "limbwave/controller_sdk.hpp"
#include "oracle_search.hpp"

namespace limbwave {
namespace {

const char* const kConfigKeys[] = {"r",      "K",      "dt",      "move_radius", "obstacle_margin", "target_margin", "tight_margin",
                                   "fine_r", "fine_K", "fine_dt", "K_distal", "fine_K_distal", "stages",      "replan_tolerance", "max_joint_speed",
                                   "fast_wrist_speed", "fast_joint_speed", "fast_lag", "rollout", nullptr};
// The tight margin, m: the host counts a limb–object pair within 1 mm as touching (sim/world.hpp,
// kContactDistance), so 1.5 mm is the least clearance that is still certainly not a contact.
constexpr double kTightMargin = 0.0015;
// Effort cap of the fine stage, moves checked (≈ 10 s of one core at most); a search that hits it
// reports "not proven infeasible" in the plan note.
constexpr size_t kFineMaxMoves = 2'000'000;
// Stage 4: the wrist speed and joint speed bound of a search tried when no catch keeps eq. 17's c.
constexpr double kFastWristSpeed = 6.0;
// The lag-robust searches' lag, s: how late the torque-limited motors follow a fast plan, measured
// in the campaigns (plan_contact_time against the wrist's trace): 5–20 mm behind a 3 m/s plan,
// i.e. up to ≈ 15 ms.
constexpr double kLagAllowance = 0.02;
constexpr double kFastJointSpeed = 40.0;
// Stage 4's variant with slower joints, rad/s: about what the shoulder's 80 N·m reaches in the
// ≈ 20 ms a fast plan leaves (the motors overshoot a 40 rad/s command after lagging it).
constexpr double kSlowJointSpeed = 20.0;
// A planned contact this long past without the trial ending is a miss to plan again from, s.
constexpr double kMissedContact = 0.01;
// Re-plans are at least this far apart, s: a limb that cannot follow (torque limits) would
// otherwise re-plan at every control tick.
constexpr double kMinReplanGap = 0.05;
// The threat check of every control tick: how far ahead, how finely, how much lag it looks for, s;
// and how often it may trigger a re-plan.
constexpr double kThreatHorizon = 0.1;
constexpr double kThreatStep = 0.0025;
constexpr double kMaxLag = 0.05;
constexpr double kMinThreatGap = 0.02;

int config_int(const nlohmann::json& cfg, const char* key, int def) {
  const double v = sdk::config_number(cfg, key, def);
  if (v != std::floor(v)) throw sdk::BadInput(std::string("config key '") + key + "' must be an integer");
  return static_cast<int>(v);
}

class OracleController : public sdk::Controller {
 public:
  OracleController(const Scenario& s, const char* config) : scene_(s) {
    if (s.limb.segments < 3)
      throw sdk::BadInput("the oracle searches the handspace H3, H4 or H5 of a limb of 3 to 5 segments (it has a wrist "
                          "and a hand); this limb has " + std::to_string(s.limb.segments));
    const nlohmann::json cfg = sdk::parse_config(config, kConfigKeys);
    params_.r = config_int(cfg, "r", params_.r);
    params_.K = config_int(cfg, "K", params_.K);
    params_.K_distal = config_int(cfg, "K_distal", params_.K_distal);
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
    fine_.K_distal = config_int(cfg, "fine_K_distal", 24);
    // In H4 and H5 the fine lattice holds some 10 M open cells (a search of ≈ 70 s and 2.6 GB on the
    // dodge suite): stage 3 runs there only when the config asks for a fine lattice.
    fine_on_ = s.limb.segments == 3 || cfg.contains("fine_r") || cfg.contains("fine_K") || cfg.contains("fine_K_distal");
    fine_.dt = sdk::config_number(cfg, "fine_dt", 0.001);
    fine_.obstacle_margin = tight_;
    fine_.max_moves = kFineMaxMoves;
    fast_c_ = sdk::config_number(cfg, "fast_wrist_speed", kFastWristSpeed);
    fast_ = params_;
    fast_.obstacle_margin = tight_;
    fast_.max_joint_speed = sdk::config_number(cfg, "fast_joint_speed", kFastJointSpeed);
    fast_lag_ = sdk::config_number(cfg, "fast_lag", kLagAllowance);
    if (!(fast_lag_ >= 0 && fast_lag_ <= 0.2)) throw sdk::BadInput("config key 'fast_lag' must be in [0, 0.2] s, got " + std::to_string(fast_lag_));
    stages_ = config_int(cfg, "stages", 4);
    use_rollout_ = config_int(cfg, "rollout", 1);
    if (use_rollout_ != 0 && use_rollout_ != 1) throw sdk::BadInput("config key 'rollout' must be 0 or 1, got " + std::to_string(use_rollout_));
    replan_tol_ = sdk::config_number(cfg, "replan_tolerance", 0.02);
    if (params_.r < 2 || params_.K < 2 || fine_.r < 2 || fine_.K < 2 || params_.K_distal < 2 || fine_.K_distal < 2 || !(params_.dt > 0) || !(fine_.dt > 0) ||
        !(params_.obstacle_margin >= 0) || !(tight_ >= 0) || !(params_.target_margin >= 0) || !(replan_tol_ > 0) ||
        !(params_.max_joint_speed >= 0))
      throw sdk::BadInput("r, K, K_distal, fine_r, fine_K and fine_K_distal must be >= 2, dt, fine_dt and replan_tolerance > 0, margins and max_joint_speed >= 0");
    if (stages_ < 1 || stages_ > 4) throw sdk::BadInput("config key 'stages' must be 1, 2, 3 or 4, got " + std::to_string(stages_));
    if (!(fast_c_ > 0) || !(fast_.max_joint_speed >= 0))
      throw sdk::BadInput("fast_wrist_speed must be > 0 and fast_joint_speed >= 0");
    if (s.first_target() < 0) throw sdk::BadInput("the scene has no target");
    n_ = s.limb.segments;
    hold_ = s.initial;
  }

  void step(const lw_observation& obs, lw_command& cmd) override {
    const double t = obs.t;
    const JointVec q = n_ == 3 ? joints({obs.q[0], obs.q[1], obs.q[2]}) : sdk::observed_q(obs);
    if (!tried_) {
      plan(obs, q, cmd);
    } else if (verified_) {
      // The physics rollout played these very commands to a catch: nothing to look at again.
    } else if (has_plan_ && t >= last_plan_ + kMinThreatGap && threatened(t, q)) {
      // Following the plan as late as the motors now are, the limb would touch an obstacle: plan
      // again from where it is, at once.
      plan(obs, q, cmd);
    } else if (has_plan_ && t >= last_plan_ + kMinReplanGap) {
      const double contact = plan_t0_ + plan_.contact_time;
      if (t < contact) {
        JointVec qt, qdt;
        plan_.trajectory.sample(t - plan_t0_, qt, qdt);
        const double err = (forward_kinematics(scene_.limb, q).wrist - forward_kinematics(scene_.limb, qt).wrist).norm();
        if (err > replan_tol_) plan(obs, q, cmd);
      } else if (!plan_.survival && t >= contact + kMissedContact) {
        // The planned contact did not happen (the trial goes on): the limb lagged its plan. Plan
        // again from where it is — the future is known, the target may still be in play.
        plan(obs, q, cmd);
      }
    }
    if (has_plan_) {
      JointVec qt, qdt;
      plan_.trajectory.sample(t - plan_t0_, qt, qdt);
      if (n_ == 3) {
        for (int i = 0; i < 3; ++i) {
          cmd.q[i] = qt[i];
          cmd.qd[i] = qdt[i];
        }
      } else {
        sdk::set_targets(cmd, qt, qdt);
      }
      if (!plan_.survival) cmd.plan_contact_time = plan_t0_ + plan_.contact_time;
      cmd.n_path = static_cast<int32_t>(path_.size() / 2);
      cmd.path = path_.data();
    } else if (n_ == 3) {
      for (int i = 0; i < 3; ++i) cmd.q[i] = hold_[i];
    } else {
      sdk::set_targets(cmd, hold_);
    }
  }

 private:
  void plan(const lw_observation& obs, const JointVec& q, lw_command& cmd) {
    const double t = obs.t;
    tried_ = true;
    last_plan_ = t;
    // The script, re-anchored at this instant: what the scene will do, whatever was observed.
    std::vector<Object> objs;
    for (const Object& o : scene_.objects) objs.push_back(advance(o, t, scene_.world.gravity));
    const double horizon = std::max(params_.dt, scene_.world.duration - t);
    const auto w0 = std::chrono::steady_clock::now();
    OracleResult r = cascade(objs, q, horizon, obs);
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

  // Whether the limb, following its plan as late as it now is, touches an obstacle (tight margin)
  // within kThreatHorizon. The lag is the plan time, up to kMaxLag back, whose wrist is nearest the
  // measured wrist; the future is the script, known exactly.
  bool threatened(double t, const JointVec& q) const {
    const Vec2 w = forward_kinematics(scene_.limb, q).wrist;
    JointVec qt, qdt;
    double lag = 0, best = std::numeric_limits<double>::infinity();
    for (double d = 0; d <= kMaxLag + 1e-12 && t - d >= plan_t0_; d += kThreatStep) {
      plan_.trajectory.sample(t - d - plan_t0_, qt, qdt);
      const double e = (forward_kinematics(scene_.limb, qt).wrist - w).norm();
      if (e < best) {
        best = e;
        lag = d;
      }
    }
    std::vector<Object> objs;
    for (const Object& o : scene_.objects) objs.push_back(advance(o, t, scene_.world.gravity));
    ExtendedOptions eo;
    eo.obstacle_margin = tight_;
    eo.ground_z = scene_.world.ground_z;
    ExtendedObjects ext(scene_.limb, std::move(objs), scene_.world.gravity, eo);
    for (double u = 0; u <= kThreatHorizon + 1e-12; u += kThreatStep) {
      plan_.trajectory.sample(t + u - lag - plan_t0_, qt, qdt);
      ext.set_time(u);
      const Touch tc = ext.classify(forward_kinematics(scene_.limb, qt));
      if (tc.cls == CellClass::obstacle) return true;
      if (tc.cls == CellClass::target) return false;  // a catch ends the trial first
    }
    return false;
  }

  // Plays r's trajectory from the observation's instant in the host's physics (lw_rollout_fn):
  // command k is what step() will command at control tick k, computed with the same arithmetic
  // (the tick's time is steps · dt, as the host's clock), so a caught rollout is the trial's future.
  lw_rollout_result play(const OracleResult& r, const lw_observation& obs) const {
    const double dt = 1.0 / scene_.world.physics_rate;
    const long per = scene_.steps_per_control();
    const long s0 = std::lround(obs.t * scene_.world.physics_rate);
    const long total = std::lround(scene_.world.duration * scene_.world.physics_rate);
    std::vector<double> qs, qds;
    JointVec qt, qdt;
    for (long st = s0; st <= total; st += per) {
      r.trajectory.sample(static_cast<double>(st) * dt - obs.t, qt, qdt);
      for (int i = 0; i < n_; ++i) {
        qs.push_back(qt[i]);
        qds.push_back(qdt[i]);
      }
    }
    lw_rollout_result out{LW_ROLLOUT_NONE, 0.0, -1, -1};
    if (obs.rollout(obs.rollout_ctx, static_cast<int32_t>(qs.size() / static_cast<size_t>(n_)), qs.data(), qds.data(), &out) != LW_OK)
      throw std::runtime_error("the host's physics rollout refused the oracle's commands");
    return out;
  }

  static std::string rollout_words(const lw_rollout_result& o) {
    char b[96];
    const char* what = o.outcome == LW_ROLLOUT_CAUGHT     ? "caught"
                       : o.outcome == LW_ROLLOUT_COLLIDED ? "collided"
                       : o.outcome == LW_ROLLOUT_MISSED   ? "missed"
                                                          : "undecided";
    std::snprintf(b, sizeof b, "%s at t = %.3f s", what, o.time);
    return b;
  }

  // The searches of the header comment in order. Without a physics rollout the first catch found
  // wins. With one (LW_FLAG_PHYSICS_ROLLOUT), a catch wins only when the host's physics, playing
  // exactly the commands the oracle will give, confirms it; a catch the motors would not follow
  // (they lag and overshoot a fast plan by centimetres) goes on to the next search, with more
  // robust variants in between: a doubled margin, the lag-robust search (OracleParams::lag), a
  // lower joint speed bound. No search confirmed: the first catch found, said so in the note.
  // No catch at all: the dodge.
  OracleResult cascade(const std::vector<Object>& objs, const JointVec& q, double horizon, const lw_observation& obs) {
    const bool verify = obs.rollout != nullptr && use_rollout_ == 1;
    std::string why;       // what the first search that found nothing said
    OracleResult first;    // the first catch found (kept when none is confirmed)
    std::string first_what, refuted, confirmed;
    int tries = 0;
    auto attempt = [&](const LimbModel& limb, OracleParams p, const std::string& what) -> bool {
      p.horizon = horizon;
      OracleResult r = oracle_search(limb, objs, scene_.world.gravity, q, p);
      if (!r.feasible) {
        if (why.empty()) why = r.reason;
        if (r.gave_up) why += "; on the fine lattice, " + r.reason;
        return false;
      }
      ++tries;
      if (verify) {
        const lw_rollout_result o = play(r, obs);
        if (o.outcome != LW_ROLLOUT_CAUGHT) {
          if (refuted.empty()) refuted = rollout_words(o);
          if (!first.feasible) {
            first = std::move(r);
            first_what = what;
          }
          return false;
        }
        verified_ = true;
        confirmed = rollout_words(o);
      }
      first = std::move(r);
      first_what = what;
      return true;
    };
    const double m0 = params_.obstacle_margin;
    auto with = [](OracleParams p, double margin, double lag, double joint_speed) {
      p.obstacle_margin = margin;
      p.lag = lag;
      if (joint_speed > 0) p.max_joint_speed = joint_speed;
      return p;
    };
    auto done = [&]() { return first.feasible && (!verify || verified_); };
    verified_ = false;
    // Stages 1–3 at eq. 17's c; the robust variants only where a rollout can tell them apart.
    attempt(scene_.limb, params_, "");
    if (!done() && verify && first.feasible) {
      attempt(scene_.limb, with(params_, 2 * m0, 0, 0), "with a doubled margin") ||
          attempt(scene_.limb, with(params_, m0, fast_lag_, 0), "robust to the motors' lag");
    }
    if (!done() && stages_ >= 2 && tight_ < m0) attempt(scene_.limb, with(params_, tight_, 0, 0), "a narrow catch: found only with the tight margin");
    if (!done() && stages_ >= 3 && fine_on_) attempt(scene_.limb, fine_, "a narrow catch: found only on the fine lattice with the tight margin");
    // Stage 4: the wrist speed doubled, and doubled again, up to fast_wrist_speed, with ticks
    // shortened by c0/c so the limb moves as far per tick as at c0 (≤ 3.75 mm in eq. 17's metric)
    // and the checks between samples miss no more overlap than at stage 1.
    if (!done() && stages_ >= 4 && fast_c_ > scene_.limb.c) {
      for (double c = std::min(2 * scene_.limb.c, fast_c_); !done(); c = std::min(2 * c, fast_c_)) {
        LimbModel fast_limb = scene_.limb;
        fast_limb.c = c;
        OracleParams sp = fast_;
        sp.dt = fast_.dt * scene_.limb.c / c;
        char at[48];
        std::snprintf(at, sizeof at, "at %.2g m/s", c);
        const std::string base = std::string("a narrow catch: found only faster than the wrist speed c, ") + at;
        struct V {
          double margin, lag, joint;
          const char* what;
          bool verify_only;
        };
        const V variants[] = {{m0, fast_lag_, 0, ", robust to the motors' lag", false},
                              {m0, 0, 0, "", false},
                              {2 * m0, 0, 0, " with a doubled margin", true},
                              {m0, fast_lag_, kSlowJointSpeed, " with joints below 20 rad/s, robust to the motors' lag", true},
                              {3 * m0, 0, 0, " with a tripled margin", true},
                              {m0, 0, kSlowJointSpeed, " with joints below 20 rad/s", true},
                              {tight_, 0, 0, " with the tight margin", false}};
        for (const V& v : variants) {
          if (done()) break;
          if (v.verify_only && !verify) continue;
          if (v.lag > 0 && !(fast_lag_ > 0)) continue;
          if (v.margin == tight_ && !(tight_ < m0)) continue;
          attempt(fast_limb, with(sp, v.margin, v.lag, v.joint), base + v.what);
        }
        if (c >= fast_c_) break;
      }
    }
    if (first.feasible) {
      std::string note = first_what;
      if (!why.empty()) note += (note.empty() ? "" : " ") + ("(" + why + ")");
      if (verify && verified_) {
        note += std::string(note.empty() ? "" : "; ") + "the physics rollout confirms it: " + confirmed;
        if (tries > 1)
          note += " (after " + std::to_string(tries - 1) + " catch" + (tries > 2 ? "es" : "") + " the motors would not follow, the first " +
                  refuted + ")";
      } else if (verify && !verified_)
        note += std::string(note.empty() ? "" : "; ") + "not confirmed by the physics rollout: every catch found was " +
                "refuted (the first " + refuted + ")";
      first.reason = note;
      return first;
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
  int n_ = 3;  // joints (= segments)
  bool fine_on_ = true;  // stage 3 runs (see the constructor)
  OracleParams params_, fine_, fast_;
  double fast_c_ = kFastWristSpeed;
  double fast_lag_ = kLagAllowance;
  double tight_ = kTightMargin;
  int stages_ = 3;
  double replan_tol_ = 0.02;
  bool tried_ = false, has_plan_ = false;
  int use_rollout_ = 1;
  bool verified_ = false;  // the plan being followed is a catch the physics rollout confirmed
  OracleResult plan_;
  double plan_t0_ = 0, last_plan_ = 0;
  JointVec hold_;
  std::vector<double> path_;
  std::string note_;
};

}  // namespace
}  // namespace limbwave

LIMBWAVE_EXPORT_CONTROLLER_WITH_FLAGS(limbwave::OracleController, "oracle",
                                      "Oracle: earliest collision-free contact by safe-interval search over the handspace lattice (H3, H4, H5) x time, knowing the future, each catch confirmed in a physics rollout",
                                      3, LW_FLAG_PHYSICS_FUTURE | LW_FLAG_PHYSICS_ROLLOUT)
