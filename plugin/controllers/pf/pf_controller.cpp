// The potential-field baselines behind the plugin ABI, one source built three times
// (LIMBWAVE_PF_KIND): the same field machinery of pf_field.hpp, differing only in what attracts
// the hand and how obstacles repel.
//   pf-khatib    (0): Khatib 1986. ½k_p‖x − x_d‖² pulls the hand point to the target's current
//                     observed centre; FIRAS ½η(1/ρ − 1/ρ0)² from every obstacle on the nearest
//                     point of every segment (and from the target on the upper arm and forearm).
//   pf-intercept (1): the same field, attracted to the earliest point of the target's predicted
//                     ballistic path that the hand can reach at the speed cap (straight-line time),
//                     recomputed every tick; the current centre if there is none.
//   pf-dynamic   (2): Ge & Cui 2002. Attraction ½k_p‖Δx‖² + ½k_v‖Δv‖² to the target's current
//                     position and velocity; their velocity-dependent repulsion.
// All three: joint-limit potentials, τ = Σ Jᵀ F, q̇ = joint_gain·τ, capped at the compound speed
// c of eq. (17) (as the GCM) and max_joint_speed, clamped inside the joint limits. Every tick is a
// "plan" (planned = 1, plan_ms the field's wall time, plan_ok = 1); the reported path is the
// straight line from the hand point to its attractor.
//
// Parameters (JSON config keys, unknown keys are errors; units, reasons: pf_field.hpp `Params` and
// plugin/README.md "Potential-field baselines"). Common to all three:
//   k_p 200 N/m (pf-dynamic 100) · hand_point 1 (fraction of the hand, and of its fingers, from the wrist: the tip) · eta 1e-3 N·m³
//   (pf-dynamic 0.02 N·m²) · rho0 0.05 m · eta_target 1e-3 N·m³ (pf-dynamic 0.002 N·m²) ·
//   rho0_target 0.03 m · rho_min 0.002 m · ground 1 (0/1) · eta_limit 4e-4 N·m·rad³ ·
//   rho0_limit 0.15 rad · limit_margin 0.02 rad · joint_gain 10 rad/(N·m·s) · speed 0 m/s (= the
//   limb's c) · max_joint_speed 15 rad/s · substeps 10 · tracking_tolerance 0.05 rad;
// pf-intercept also: predict_step 0.005 s · horizon 0 s (= until the target is lost / the trial ends) ·
//   object_contacts 1 (0/1: the prediction includes the objects' contacts with each other);
// pf-dynamic also: k_v 4 N·s/m · a_max 40 m/s² · static_repulsion 1 (0/1) · velocity_lag 0.005 s.
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "limbwave/controller_sdk.hpp"
#include "limbwave/object_contacts.hpp"
#include "pf_field.hpp"

#ifndef LIMBWAVE_PF_KIND
#error "define LIMBWAVE_PF_KIND to 0 (khatib), 1 (intercept) or 2 (dynamic)"
#endif

namespace limbwave {
namespace {

constexpr pf::Kind kKind = static_cast<pf::Kind>(LIMBWAVE_PF_KIND);

#define LW_PF_COMMON_KEYS                                                                                          \
  "k_p", "hand_point", "eta", "rho0", "eta_target", "rho0_target", "rho_min", "ground", "eta_limit", "rho0_limit", \
      "limit_margin", "joint_gain", "speed", "max_joint_speed", "substeps", "tracking_tolerance"
#if LIMBWAVE_PF_KIND == 0
const char* const kConfigKeys[] = {LW_PF_COMMON_KEYS, nullptr};
#elif LIMBWAVE_PF_KIND == 1
const char* const kConfigKeys[] = {LW_PF_COMMON_KEYS, "predict_step", "horizon", "object_contacts", nullptr};
#else
const char* const kConfigKeys[] = {LW_PF_COMMON_KEYS, "k_v", "a_max", "static_repulsion", "velocity_lag", nullptr};
#endif
#undef LW_PF_COMMON_KEYS

class PfController : public sdk::Controller {
 public:
  PfController(const Scenario& s, const char* config) : scene_(s), p_(pf::default_params(kKind)), tracker_(s) {
    const nlohmann::json cfg = sdk::parse_config(config, kConfigKeys);
    auto num = [&cfg](const char* key, double& v) { v = sdk::config_number(cfg, key, v); };
    num("k_p", p_.k_p);
    num("hand_point", p_.hand_point);
    num("eta", p_.eta);
    num("rho0", p_.rho0);
    num("eta_target", p_.eta_target);
    num("rho0_target", p_.rho0_target);
    num("rho_min", p_.rho_min);
    num("ground", p_.ground);
    num("eta_limit", p_.eta_limit);
    num("rho0_limit", p_.rho0_limit);
    num("limit_margin", p_.limit_margin);
    num("joint_gain", p_.joint_gain);
    num("speed", p_.speed);
    num("max_joint_speed", p_.max_joint_speed);
    num("substeps", p_.substeps);
    num("tracking_tolerance", track_tol_);
    if (kKind == pf::Kind::intercept) {
      num("predict_step", p_.predict_step);
      num("horizon", p_.horizon);
      num("object_contacts", contacts_);
    }
    if (kKind == pf::Kind::dynamic) {
      num("k_v", p_.k_v);
      num("a_max", p_.a_max);
      num("static_repulsion", p_.static_repulsion);
      num("velocity_lag", p_.velocity_lag);
    }
    auto require = [](bool ok, const char* what) {
      if (!ok) throw sdk::BadInput(std::string("config: ") + what);
    };
    require(p_.k_p >= 0 && p_.k_v >= 0, "k_p and k_v must be >= 0");
    require(p_.hand_point >= 0 && p_.hand_point <= 1, "hand_point must be in [0, 1] (fraction of the hand, and its fingers, from the wrist)");
    require(p_.eta >= 0 && p_.eta_target >= 0 && p_.eta_limit >= 0, "eta, eta_target and eta_limit must be >= 0");
    require(p_.rho0 > 0 && p_.rho0_target > 0 && p_.rho0_limit > 0, "rho0, rho0_target and rho0_limit must be > 0");
    require(p_.rho_min > 0 && p_.rho_min < std::min(p_.rho0, p_.rho0_target), "rho_min must be > 0 and below rho0 and rho0_target");
    require(p_.limit_margin >= 0, "limit_margin must be >= 0");
    require(p_.joint_gain > 0, "joint_gain must be > 0");
    require(p_.speed >= 0, "speed must be >= 0 (0 = the limb's c)");
    require(p_.max_joint_speed > 0, "max_joint_speed must be > 0");
    require(track_tol_ > 0, "tracking_tolerance must be > 0");
    require(contacts_ == 0 || contacts_ == 1, "object_contacts must be 0 or 1");
    require(p_.substeps >= 1 && p_.substeps <= 1000, "substeps must be in [1, 1000]");
    require(p_.predict_step > 0 && p_.horizon >= 0, "predict_step must be > 0 and horizon >= 0");
    require(p_.a_max > 0, "a_max must be > 0");
    require(p_.velocity_lag >= 0, "velocity_lag must be >= 0");
    if (s.first_target() < 0) throw sdk::BadInput("the scene has no target");
    dt_ = 1.0 / s.world.control_rate;
  }

  void step(const lw_observation& obs, lw_command& cmd) override {
    const auto w0 = std::chrono::steady_clock::now();
    const double g = scene_.world.gravity;
    const JointVec q = sdk::observed_q(obs), qd = sdk::observed_qd(obs);
    tracker_.observe(obs);
    const std::vector<Object> objs = tracker_.objects(obs.t);

    pf::FieldInput in;
    in.q = q;
    in.qd = qd;
    in.ground_z = scene_.world.ground_z;
    in.objects.resize(objs.size());
    for (size_t i = 0; i < objs.size(); ++i) {
      const ObjectState st = predict(objs[i], 0.0, g);
      in.objects[i].shape = place(objs[i].shape, st);
      in.objects[i].velocity = st.velocity;
      in.objects[i].target = objs[i].role == Role::target;
    }

    // The attractor: among the targets still in play, the nearest to the hand point (pf-khatib,
    // pf-dynamic) or the one with the earliest interception (pf-intercept).
    const LimbPose pose = forward_kinematics(scene_.limb, q);
    const Vec2 hand = pf::hand_point(scene_.limb, p_, pose).x;
    double best = std::numeric_limits<double>::infinity();
    double contact_t = std::nan("");
    // pf-intercept looks ahead along the predicted paths, with the objects' contacts with each other
    // in them (object_contacts.hpp) unless object_contacts is 0: the same prediction as the GCM's.
    std::vector<Object> future;
    if (kKind == pf::Kind::intercept) {
      ContactPrediction cp;
      cp.horizon = std::max(0.0, scene_.world.duration - obs.t);
      future = contacts_ != 0 ? predict_object_contacts(objs, g, cp).objects : objs;
    }
    for (size_t i = 0; i < objs.size(); ++i) {
      if (!in.objects[i].target || !in_play(objs[i], in.objects[i].shape.center)) continue;
      Vec2 goal = in.objects[i].shape.center;
      double key = (goal - hand).norm();
      if (kKind == pf::Kind::intercept) {
        const double remaining = std::max(0.0, scene_.world.duration - obs.t);
        const double horizon = p_.horizon > 0 ? std::min(p_.horizon, remaining) : remaining;
        const double contact = objs[i].shape.bounding_radius() + scene_.limb.radius;
        const pf::Intercept ic =
            pf::earliest_intercept(future[i], g, hand, pf::speed_cap(scene_.limb, p_), contact,
                                   scene_.limb.workspace_radius() + contact, horizon, p_.predict_step, scene_.world.ground_z);
        // Found interceptions rank by their time; the fallbacks (current centre) after all of them.
        key = ic.found ? ic.t : 1e6 + key;
        if (ic.found) goal = ic.point;
        if (key < best) contact_t = ic.found ? obs.t + ic.t : std::nan("");
      }
      if (key < best) {
        best = key;
        in.has_goal = true;
        in.goal = goal;
        in.goal_velocity = in.objects[i].velocity;
      }
    }

    // The command starts where the last one left the motors' position target (q_next_), so the
    // target moves continuously across ticks (restarting it at the observed q would drop the motors'
    // few-mm lag and static offset under gravity into the reference every tick). Far from the limb
    // (blocked, or the first tick) it restarts at the observed q.
    const JointVec ref = have_prev_ && (q_next_ - q).cwiseAbs().maxCoeff() < track_tol_ ? q_next_ : q;
    pf::FieldOutput f;
    const pf::JointCommand c = pf::integrate_tick(scene_.limb, p_, kKind, in, ref, dt_, &f);
    q_next_ = c.q + c.qd * dt_;
    sdk::set_targets(cmd, c.q, c.qd);
    cmd.planned = 1;
    cmd.plan_ok = 1;
    cmd.plan_contact_time = contact_t;
    path_.assign({f.hand.x(), f.hand.y()});
    if (in.has_goal) path_.insert(path_.end(), {in.goal.x(), in.goal.y()});
    cmd.n_path = static_cast<int32_t>(path_.size() / 2);
    cmd.path = path_.data();
    have_prev_ = true;
    cmd.plan_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
  }

 private:
  // A target is in play until it falls below its loss height or the ground, or leaves the workspace
  // (the trial's own rules, sim/src/trial.cpp).
  bool in_play(const Object& o, const Vec2& c) const {
    return c.y() >= o.lost_below && c.y() >= scene_.world.ground_z && c.norm() <= scene_.world.workspace_radius;
  }

  Scenario scene_;
  pf::Params p_;
  double dt_ = 0.01;
  double track_tol_ = 0.05;  ///< rad: restart the reference from the observed q beyond this
  double contacts_ = 1;      ///< pf-intercept: predict the objects' contacts with each other (0/1)
  bool have_prev_ = false;
  sdk::ObservationTracker tracker_;
  JointVec q_next_ = JointVec::Zero(3);
  std::vector<double> path_;
};

}  // namespace
}  // namespace limbwave

#if LIMBWAVE_PF_KIND == 0
LIMBWAVE_EXPORT_CONTROLLER(limbwave::PfController, "pf-khatib",
                           "Potential field (Khatib 1986): attraction to the target's current position, FIRAS repulsion, Jacobian transpose", 3)
#elif LIMBWAVE_PF_KIND == 1
LIMBWAVE_EXPORT_CONTROLLER(limbwave::PfController, "pf-intercept",
                           "Potential field (Khatib 1986) attracted to the earliest reachable point of the target's predicted path", 3)
#else
LIMBWAVE_EXPORT_CONTROLLER(limbwave::PfController, "pf-dynamic",
                           "Potential field for moving targets and obstacles (Ge & Cui 2002): position+velocity attraction, velocity-dependent repulsion", 3)
#endif
