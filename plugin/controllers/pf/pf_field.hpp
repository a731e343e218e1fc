// The potential fields of the baseline controllers pf-khatib, pf-intercept and pf-dynamic, as pure
// functions (no ABI, no state), so tests/test_baselines.cpp checks them without physics. Private
// to the plugins (plugin/controllers/pf/): not installed, not part of the public headers.
//
// Units. The fields are written as forces: an attractive potential ½k_p‖x − x_d‖² (J) pulls the
// hand point with k_p (x_d − x) (N), repulsive potentials push limb points away from objects (N),
// joint-limit potentials push joints away from their stops (N·m). Repulsion acts, as Khatib's
// "points subject to potential", on the point of each segment nearest to each object (exact
// closest pairs below; their distance is geometry2d's segment_shape_distance) with ρ the clearance
// to the limb's surface (distance − capsule radius). Workspace forces become joint torques by the
// Jacobian transpose, τ = Σ_i J_iᵀ F_i (N·m), J_i = jacobian_point() at the point the force acts
// on. The limb is velocity-controlled, so τ becomes a joint velocity through a viscous joint model,
// q̇ = joint_gain · τ (rad/s), which is then capped: the compound speed of eq. (17),
// √(‖ẋ_wrist‖² + γ0 α̇²), at most `speed` (default LimbModel::c: the GCM's bound, in the GCM's
// metric, so the tip may move up to ≈ 13 % faster than c for both), and every joint at most
// max_joint_speed; then clamped so that no joint target leaves its limits (minus a margin).
//
// Time. The field defines a flow q̇(q); each 10 ms control tick integrates it in 1 ms steps from
// the observed configuration (integrate_tick) and commands the mean velocity. The host moves the
// motors' position target from the command's q at its q̇ during the tick (controller_abi.h), so
// the command q is the target now and q + q̇·dt the target at the next tick.
//
// Every default, its unit and why it is what it is: the comments on Params below and the section
// "Potential-field baselines" of plugin/README.md.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Cholesky>

#include "limbwave/geometry2d.hpp"
#include "limbwave/limb.hpp"
#include "limbwave/prediction.hpp"

namespace limbwave::pf {

/// Which of the three baselines a field belongs to.
enum class Kind { khatib, intercept, dynamic };

/// Every tunable of the fields; each is a key of the plugin's JSON config (same name). The defaults
/// come from the limb's scale (0.72 m reach, c = 1.5 m/s, 15 mm capsules, 3 cm balls, 100 Hz
/// control) and were checked on the figure scenarios and a few `--set` variants of them (ball
/// dropped elsewhere or thrown, the bar moved); a tuning campaign on its own suite may change them.
/// "Typical attraction" below is k_p × a 0.3 m approach = 30 N.
struct Params {
  // ---- attraction ----
  /// Attractive stiffness k_p of ½k_p‖x − x_d‖², N/m. Only k_p·joint_gain sets the speed (see
  /// joint_gain); 100 N/m puts the forces in round numbers: 30 N typical, 4.5 N at contact.
  double k_p = 100.0;
  /// Relative-velocity gain k_v of Ge & Cui's ½k_v‖v_d − v‖² (pf-dynamic only), N·s/m. With
  /// F = k_p(Δx + (k_v/k_p)Δv), k_v/k_p is a look-ahead time: 2 N·s/m = 20 ms, two control ticks
  /// (0.6 and 2 caught the same tuning variants).
  double k_v = 2.0;
  /// Where the attraction acts: this fraction of the hand's length from the wrist (1 = tip). The
  /// tip reaches farthest (0.72 m against 0.66 m for the middle) and meets the ball a hand length
  /// (12 cm) ahead of the forearm, whose touch is a collision. With the middle (0.5) pf-khatib
  /// missed Fig. 2 and a drop at x = 0.66 m, which the tip caught.
  double hand_point = 1.0;
  // ---- repulsion ----
  /// Obstacle repulsion gain η. FIRAS ½η(1/ρ − 1/ρ0)² (pf-khatib, pf-intercept), N·m³: 1e-3 gives
  /// F = 15 N at ρ = 3 cm, 75 N at 2 cm, 207 N at 1.5 cm, i.e. it overtakes the typical attraction
  /// at ≈ 2.5 cm, a control tick at c (1.5 cm) before contact. Ge & Cui η(1/(ρs − ρm) − 1/ρ0)
  /// (pf-dynamic), N·m², default_params: 0.02 gives η/ρ² = 8 N at ρ0 (their force steps there),
  /// 32 N at 2.5 cm, 89 N at 1.5 cm (at rest; approaching, everything moves out by ρm).
  double eta = 1e-3;
  /// Influence distance ρ0 of the obstacle repulsion, m (clearance from the limb's surface): 5 cm
  /// is 3 control ticks at c, and about the ball's diameter plus the limb's.
  double rho0 = 0.05;
  /// Repulsion of the targets from the upper arm and forearm (their touch is a collision): gain (the
  /// units of eta) and influence, m. 3 cm, shorter than rho0: the hand closes on the target with
  /// the forearm 12 cm behind the tip, and a wide zone pushes the whole limb off the ball. FIRAS
  /// 1e-3 N·m³ (11 N at 2.5 cm, 42 N at 2 cm, 670 N at 1 cm); Ge & Cui 0.002 N·m² (2.2 N at ρ0,
  /// 8.9 N at 1.5 cm): their force steps to η/ρ0² at ρ0, and 0.02 (22 N there) kept the hand off
  /// a ball falling beside the forearm (tuning variant: ball dropped at x = 0.2 m).
  double eta_target = 1e-3;
  double rho0_target = 0.03;
  /// Approach deceleration a_max of Ge & Cui's ρm = v_RO²/(2a_max) (pf-dynamic), m/s². The motors
  /// brake a limb point at > 100 m/s²; 40 m/s² allows for the 10 ms control period: stopping from c
  /// then takes ρm = 2.8 cm plus 1.5 cm of reaction, about rho0.
  double a_max = 40.0;
  /// 1: an obstacle that recedes (v_RO ≤ 0) repels like one at rest (pf-dynamic); 0: not at all
  /// (Ge & Cui's original, whose force then jumps from η/ρs² to 0 as v_RO changes sign). Both caught
  /// the same tuning variants; 1 kept up to 4 mm more clearance and is continuous in v_RO.
  double static_repulsion = 1.0;
  /// Floor of every clearance in 1/ρ terms, m: keeps forces finite in contact (2 mm ≈ the motors'
  /// tracking error).
  double rho_min = 0.002;
  /// 1: the ground plane z = world.ground_z repels like an obstacle.
  double ground = 1.0;
  // ---- joint limits ----
  /// Joint-limit potential ½η_q(1/d − 1/d0)² of the distance d to each stop: gain, N·m·rad³, and
  /// influence d0, rad. 4e-4 gives 12 N·m (the typical attraction at the elbow's 0.4 m lever) at
  /// d = 0.03 rad; d0 = 0.15 rad (8.6°) costs the straight elbow < 1 mm of reach.
  double eta_limit = 4e-4;
  double rho0_limit = 0.15;
  /// Commands stay this far inside every joint limit, rad (0.02 ≈ 1.1°).
  double limit_margin = 0.02;
  // ---- joint-space mapping ----
  /// q̇ = joint_gain · τ, rad/(N·m·s) (a joint damping of 0.1 N·m·s/rad). The speed cap binds while
  /// joint_gain·k_p·σ²·‖Δx‖ > c, σ the hand Jacobian's singular value along Δx: σ² ≈ 0.2–0.7 m²
  /// across the limb, only 0.03–0.05 m² radially with the elbow bent (→ 0 as it straightens). At
  /// 10 the hand slows within ≈ 4 cm radially (≈ 3 mm across) of its goal, inside the 4.5 cm at
  /// which it touches a 3 cm ball: it arrives at speed c. At 1 it slowed 20 cm out and missed Fig. 2;
  /// 30 caught nothing that 10 did not. And joint_gain·k_p·σ²_max·h = 10·100·0.72·1 ms = 0.72 < 1
  /// keeps the explicit integration of the attraction free of overshoot.
  double joint_gain = 10.0;
  /// Cap on the compound speed of eq. (17), √(‖ẋ_wrist‖² + γ0 α̇²), m/s; 0 = the limb's c, the bound
  /// the GCM plans with.
  double speed = 0.0;
  /// Cap on every joint speed, rad/s: eq. (17) does not bound the shoulder when the wrist is near
  /// it. 15 rad/s is twice what the baselines reach on the figure scenarios (≈ 7 rad/s).
  double max_joint_speed = 15.0;
  /// Response time of pf-dynamic's limb velocity, s. Ge & Cui's forces depend on the limb's own
  /// velocity, which a velocity-controlled limb sets from those very forces: with the velocity just
  /// commanded, the repulsion switches on (approaching), pushes the limb back, switches off
  /// (receding), every integration step. As for their robot, whose velocity is a state changed by
  /// forces through its inertia, the flow's velocity follows the field's with this lag. 5 ms
  /// smooths the switching (tracking error 4 → 0.5 mm); 10–50 ms made catches later or lost them.
  double velocity_lag = 0.005;
  /// The field's flow q̇ = joint_gain·τ(q) is integrated over each control tick in this many
  /// explicit steps (10 → 1 ms, the physics rate), and the command is the mean velocity. One step
  /// per 10 ms tick is unstable against the stiff 1/ρ² repulsion: the limb chattered at the control
  /// rate between "pushed off" and "pulled in", ±c·dt = ±1.5 cm, into the bar of Fig. 4; at 1 ms
  /// the speed cap bounds any such chatter to ±1.5 mm, and the mean slides along the obstacle.
  double substeps = 10;
  // ---- interception (pf-intercept) ----
  /// Sampling step of the predicted ballistic path, s (the first hit refined by bisection to 0.1 ms).
  double predict_step = 0.005;
  /// Longest look-ahead for an interception point, s (0 = until the target is lost or the trial
  /// ends).
  double horizon = 0.0;
};

/// Defaults of one baseline (Ge & Cui's η has other units than FIRAS's). The gains below were
/// tuned on assets/suites/tuning.yaml only (seed 7, 60 trials per cell; benchmarks/tune_baselines.sh):
/// the cell with the highest catch rate among those whose explicit integration is stable
/// (joint_gain·k_p·σ²_max·h < 2, i.e. k_p ≤ 270 N/m), then, within one trial of that rate, the one
/// with the fewest collisions. pf-khatib: k_p 200, η 1e-3 (48.3% vs 50.0% best, 11.7% collided);
/// pf-intercept: k_p 200, η 1e-3 (66.7% vs 68.3%, 8.3% collided); pf-dynamic: k_v 4, η 0.02
/// (45.0% vs 46.7%, 8.3% collided). k_p = 400 scored within noise of these but overshoots.
inline Params default_params(Kind k) {
  Params p;
  if (k == Kind::dynamic) {
    p.eta = 0.02;          // N·m²
    p.eta_target = 0.002;  // N·m²
    p.k_v = 4.0;           // N·s/m: a 40 ms look-ahead
  } else {
    p.k_p = 200.0;  // N/m
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// Geometry: closest points between a limb segment and an object (geometry2d gives the distance
// only; a force needs the direction too).

/// Closest pair between a limb segment and a shape.
struct Closest {
  double distance = std::numeric_limits<double>::infinity();  ///< m, 0 when overlapping (= segment_shape_distance)
  Vec2 on_limb{0, 0};   ///< m, world
  double s = 0;         ///< distance of on_limb from the segment's start, m
  Vec2 normal{0, 1};    ///< unit, from the shape towards the limb point (the direction of repulsion)
};

namespace detail {
inline Vec2 unit_or(const Vec2& v, const Vec2& fallback) {
  const double n = v.norm();
  return n > 1e-12 ? Vec2(v / n) : fallback;
}
inline Vec2 segment_normal(const Vec2& a, const Vec2& b) {
  const Vec2 d = unit_or(b - a, Vec2(1, 0));
  return {-d.y(), d.x()};
}
// Closest pair (limb point, shape-core point) of [a, b] and [c, d], both outside each other.
inline void segment_pair(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, Vec2& on_ab, Vec2& on_cd) {
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](const Vec2& p, const Vec2& q) {
    const double dd = (p - q).squaredNorm();
    if (dd < best) {
      best = dd;
      on_ab = p;
      on_cd = q;
    }
  };
  consider(a, closest_on_segment(a, c, d));
  consider(b, closest_on_segment(b, c, d));
  consider(closest_on_segment(c, a, b), c);
  consider(closest_on_segment(d, a, b), d);
}
}  // namespace detail

/// Closest pair between the limb segment [a, b] (its axis; the capsule radius is the caller's) and a
/// placed shape. Exact for the convex shapes of geometry2d: for disjoint convex sets in the plane one
/// point of the closest pair is a vertex or segment end. When they overlap the distance is 0 and
/// the normal points from the shape's centre to the limb's nearest axis point.
inline Closest segment_shape_closest(const Vec2& a, const Vec2& b, const PlacedShape& sh) {
  Closest c;
  const double L = (b - a).norm();
  auto finish = [&](const Vec2& on_limb, const Vec2& core, double core_radius) {
    c.on_limb = on_limb;
    c.s = (on_limb - a).norm();
    c.s = std::min(c.s, L);
    const Vec2 d = on_limb - core;
    c.normal = detail::unit_or(d, detail::segment_normal(a, b));
    c.distance = std::max(0.0, d.norm() - core_radius);
  };
  switch (sh.type) {
    case ShapeType::sphere: finish(closest_on_segment(sh.center, a, b), sh.center, sh.radius); break;
    case ShapeType::capsule: {
      Vec2 p = Vec2::Zero(), q = Vec2::Zero();
      detail::segment_pair(a, b, sh.cap_a, sh.cap_b, p, q);
      if (segment_segment_distance(a, b, sh.cap_a, sh.cap_b) == 0.0) {
        finish(closest_on_segment(sh.center, a, b), sh.center, 0.0);
        c.distance = 0.0;
      } else {
        finish(p, q, sh.radius);
      }
      break;
    }
    case ShapeType::box:
    case ShapeType::polygon: {
      if (segment_polygon_distance(a, b, sh.polygon) == 0.0) {
        Vec2 centroid = Vec2::Zero();
        for (const Vec2& v : sh.polygon) centroid += v;
        centroid /= static_cast<double>(std::max<size_t>(1, sh.polygon.size()));
        finish(closest_on_segment(centroid, a, b), centroid, 0.0);
        c.distance = 0.0;
        break;
      }
      double best = std::numeric_limits<double>::infinity();
      Vec2 bp = a, bq = a;
      const size_t n = sh.polygon.size();
      for (size_t i = 0; i < n; ++i) {
        Vec2 p = Vec2::Zero(), q = Vec2::Zero();
        detail::segment_pair(a, b, sh.polygon[i], sh.polygon[(i + 1) % n], p, q);
        const double dd = (p - q).squaredNorm();
        if (dd < best) {
          best = dd;
          bp = p;
          bq = q;
        }
      }
      finish(bp, bq, 0.0);
      break;
    }
  }
  return c;
}

/// Closest point of [a, b] to the ground plane z = ground_z (the lower end; the normal is +z).
inline Closest segment_ground_closest(const Vec2& a, const Vec2& b, double ground_z) {
  Closest c;
  const bool use_a = a.y() <= b.y();
  c.on_limb = use_a ? a : b;
  c.s = use_a ? 0.0 : (b - a).norm();
  c.normal = Vec2(0, 1);
  c.distance = std::max(0.0, c.on_limb.y() - ground_z);
  return c;
}

// ---------------------------------------------------------------------------------------------
// Potentials.

/// FIRAS potential ½η(1/ρ − 1/ρ0)² for ρ ≤ ρ0, else 0; J for η in N·m³ (ρ floored at rho_min).
inline double firas_potential(double rho, double rho0, double eta, double rho_min) {
  if (!(rho < rho0)) return 0.0;
  const double r = std::max(rho, rho_min);
  const double d = 1.0 / r - 1.0 / rho0;
  return 0.5 * eta * d * d;
}

/// Magnitude of the FIRAS force −dU/dρ = η(1/ρ − 1/ρ0)/ρ², N; 0 for ρ ≥ ρ0, growing without bound
/// (up to the rho_min floor) as ρ → 0.
inline double firas_force(double rho, double rho0, double eta, double rho_min) {
  if (!(rho < rho0)) return 0.0;
  const double r = std::max(rho, rho_min);
  return eta * (1.0 / r - 1.0 / rho0) / (r * r);
}

/// Ge & Cui's (2002) repulsive force on a limb point, N: ρs the clearance (m), `away` the unit
/// vector from the obstacle to the limb point, v_rel the limb point's velocity relative to the
/// obstacle (m/s). With v_RO = v_rel·(−away) the approach speed and ρm = v_RO²/(2a_max) the
/// distance needed to stop, U = η(1/(ρs − ρm) − 1/ρ0) for 0 ≤ ρs − ρm < ρ0, and
///   F = η/(ρs − ρm)² (1 + v_RO/a_max) away  +  η v_RO/(ρs a_max (ρs − ρm)²) v_⊥
/// (their F_rep1 + F_rep2; v_⊥ = v_rel − v_RO n_RO, so F_rep2 steers the point on round the side
/// it already passes). ρs − ρm ≤ 0 (a collision they call unavoidable) saturates at rho_min. A
/// receding obstacle (v_RO ≤ 0) repels as one at rest if static_part, else not at all (theirs).
inline Vec2 ge_cui_force(double rho_s, const Vec2& away, const Vec2& v_rel, double rho0, double eta, double a_max,
                         double rho_min, bool static_part) {
  const Vec2 n_ro = -away;
  double v_ro = v_rel.dot(n_ro);
  if (v_ro <= 0) {
    if (!static_part) return Vec2::Zero();
    v_ro = 0;
  }
  const double rho_m = v_ro * v_ro / (2 * a_max);
  if (rho_s - rho_m >= rho0) return Vec2::Zero();
  const double e = std::max(rho_s - rho_m, rho_min);
  const Vec2 v_perp = v_rel - v_rel.dot(n_ro) * n_ro;
  return eta / (e * e) * (1 + v_ro / a_max) * away + eta * v_ro / (std::max(rho_s, rho_min) * a_max * e * e) * v_perp;
}

/// Joint-space force of the joint-limit potentials ½η(1/d − 1/d0)² on both stops of every joint,
/// N·m (a continuous shoulder has no stops).
inline JointVec joint_limit_torque(const LimbModel& m, const JointVec& q, const Params& p) {
  JointVec tau = JointVec::Zero(m.segments);
  for (int i = 0; i < m.segments; ++i) {
    if (i == 0 && m.shoulder_continuous) continue;
    const JointLimits& lim = m.limits[i];
    tau[i] += firas_force(q[i] - lim.lo, p.rho0_limit, p.eta_limit, 1e-3);
    tau[i] -= firas_force(lim.hi - q[i], p.rho0_limit, p.eta_limit, 1e-3);
  }
  return tau;
}

// ---------------------------------------------------------------------------------------------
// The whole field.

/// One object as the field sees it at this instant.
struct FieldObject {
  PlacedShape shape;
  Vec2 velocity{0, 0};  ///< m/s
  bool target = false;  ///< repels the upper arm and forearm only (the hand is meant to touch it)
};

struct FieldInput {
  JointVec q = JointVec::Zero(3);   ///< observed joint angles, rad
  JointVec qd = JointVec::Zero(3);  ///< joint speeds, rad/s (pf-dynamic only: the velocity state, see integrate_tick)
  bool has_goal = false;
  Vec2 goal{0, 0};                 ///< attractor x_d, m
  Vec2 goal_velocity{0, 0};        ///< its velocity, m/s (pf-dynamic)
  std::vector<FieldObject> objects;
  double ground_z = -std::numeric_limits<double>::infinity();  ///< m
};

struct FieldOutput {
  JointVec tau_att = JointVec::Zero(3), tau_rep = JointVec::Zero(3), tau_lim = JointVec::Zero(3);  ///< N·m
  JointVec tau = JointVec::Zero(3);  ///< their sum, N·m
  JointVec qd = JointVec::Zero(3);   ///< joint_gain · tau, before any cap, rad/s
  Vec2 hand{0, 0};                  ///< the attracted hand point, m
  double min_clearance = std::numeric_limits<double>::infinity();  ///< limb surface to any obstacle, m
};

/// The hand point the attraction acts on, and its distance from the wrist (m).
inline double hand_point_s(const LimbModel& m, const Params& p) { return std::clamp(p.hand_point, 0.0, 1.0) * m.distal_length(); }

/// The point the attraction pulls: hand_point of the way along everything beyond the wrist (the
/// hand; for a limb with fingers, palm and fingers end to end, so 1 is the fingertip), as its
/// segment, its distance from that segment's start (m) and its position. A limb without a hand
/// is pulled at its tip.
struct HandPoint {
  Segment segment;
  double s;
  Vec2 x;
};
inline HandPoint hand_point(const LimbModel& m, const Params& p, const LimbPose& pose) {
  if (m.segments < 3) return {Segment::forearm, m.forearm(), pose.tip};
  double s = hand_point_s(m, p);
  int k = 2;
  while (k + 1 < m.segments && s > m.length[static_cast<size_t>(k)]) s -= m.length[static_cast<size_t>(k++)];
  const double a = pose.angle[static_cast<size_t>(k)];
  return {static_cast<Segment>(k), s, pose.point[static_cast<size_t>(k)] + s * Vec2(std::cos(a), std::sin(a))};
}

/// Evaluates the field of `kind` at the input's configuration.
inline FieldOutput evaluate(const LimbModel& m, const Params& p, Kind kind, const FieldInput& in) {
  FieldOutput out;
  out.tau_att = out.tau_rep = JointVec::Zero(m.segments);
  const LimbPose pose = forward_kinematics(m, in.q);
  const HandPoint hp = hand_point(m, p, pose);
  const PointJacobian Jh = jacobian_point(m, in.q, hp.segment, hp.s);
  out.hand = hp.x;
  if (in.has_goal) {
    Vec2 f = p.k_p * (in.goal - out.hand);
    // Ge & Cui's relative-velocity attraction; in.qd is the limb's velocity state (integrate_tick).
    if (kind == Kind::dynamic) f += p.k_v * (in.goal_velocity - Jh * in.qd);
    out.tau_att = Jh.transpose() * f;
  }
  auto repel = [&](Segment seg, const Closest& c, const Vec2& obj_velocity, bool target) {
    const double rho = c.distance - m.radius;
    if (!target) out.min_clearance = std::min(out.min_clearance, rho);
    const double rho0 = target ? p.rho0_target : p.rho0, eta = target ? p.eta_target : p.eta;
    if (kind != Kind::dynamic && rho >= rho0) return;  // FIRAS is 0 there (Ge & Cui's reach grows by ρm)
    const PointJacobian J = jacobian_point(m, in.q, seg, c.s);
    Vec2 f;
    if (kind == Kind::dynamic)
      f = ge_cui_force(rho, c.normal, J * in.qd - obj_velocity, rho0, eta, p.a_max, p.rho_min, p.static_repulsion != 0);
    else
      f = firas_force(rho, rho0, eta, p.rho_min) * c.normal;
    out.tau_rep += J.transpose() * f;
  };
  for (int k = 0; k < m.segments; ++k) {
    const Segment seg = static_cast<Segment>(k);
    const auto [a, b] = pose.segment(seg);
    for (const FieldObject& o : in.objects) {
      if (o.target && seg >= Segment::hand) continue;  // the hand and its fingers may touch a target
      repel(seg, segment_shape_closest(a, b, o.shape), o.velocity, o.target);
    }
    if (p.ground != 0 && std::isfinite(in.ground_z)) repel(seg, segment_ground_closest(a, b, in.ground_z), Vec2::Zero(), false);
  }
  out.tau_lim = joint_limit_torque(m, in.q, p);
  out.tau = out.tau_att + out.tau_rep + out.tau_lim;
  out.qd = p.joint_gain * out.tau;
  return out;
}

// ---------------------------------------------------------------------------------------------
// From a joint velocity to a command.

/// Compound speed of eq. (17) of the joint velocity qd at q: √(‖ẋ_wrist‖² + Σ_k γ0_k q̇_k²) over
/// the distal joints k, m/s — the metric in which the GCM bounds its paths by c.
inline double compound_speed(const LimbModel& m, const JointVec& q, const JointVec& qd) {
  const Vec2 v = jacobian_point(m, q, Segment::forearm, m.forearm()) * qd;
  double s2 = v.x() * v.x() + v.y() * v.y();
  for (int k = 2; k < m.segments; ++k) s2 += m.gamma0[k] * qd[k] * qd[k];
  return std::sqrt(s2);
}

/// The speed cap of a limb under these parameters, m/s.
inline double speed_cap(const LimbModel& m, const Params& p) { return p.speed > 0 ? p.speed : m.c; }

struct JointCommand {
  JointVec q = JointVec::Zero(3);   ///< position target at the start of the tick, rad
  JointVec qd = JointVec::Zero(3);  ///< velocity target over the tick, rad/s
};

/// Joint limits narrowed by the margin (never inverted).
inline void inner_limits(const LimbModel& m, const Params& p, int i, double& lo, double& hi) {
  const JointLimits& l = m.limits[i];
  const double mg = std::min(p.limit_margin, 0.25 * l.width());
  lo = l.lo + mg;
  hi = l.hi - mg;
  if (i == 0 && m.shoulder_continuous) {
    lo = -std::numeric_limits<double>::infinity();
    hi = std::numeric_limits<double>::infinity();
  }
}

/// The command for one control tick of dt seconds from the reference q_ref (where the motors' target
/// is now) and the field's velocity qd: the host moves the position target from q at qd during the
/// tick, so q is clamped inside the limits (with the margin) and qd so that q + qd·dt is too; then
/// qd is scaled down uniformly (the direction kept) until the compound speed at q_obs is ≤ the
/// speed cap and every joint ≤ max_joint_speed. Uniform scaling keeps the limits: the end of the
/// tick only moves back towards q.
inline JointCommand shape_command(const LimbModel& m, const Params& p, const JointVec& q_obs, const JointVec& q_ref,
                                  const JointVec& qd, double dt) {
  JointCommand c;
  c.q = c.qd = JointVec::Zero(m.segments);
  for (int i = 0; i < m.segments; ++i) {
    double lo, hi;
    inner_limits(m, p, i, lo, hi);
    c.q[i] = std::clamp(q_ref[i], lo, hi);
    double v = std::isfinite(qd[i]) ? qd[i] : 0.0;
    const double end = c.q[i] + v * dt;
    if (end > hi) v = (hi - c.q[i]) / dt;
    if (end < lo) v = (lo - c.q[i]) / dt;
    c.qd[i] = v;
  }
  double scale = 1.0;
  const double sp = compound_speed(m, q_obs, c.qd), cap = speed_cap(m, p);
  if (sp > cap) scale = cap / sp;
  const double peak = c.qd.cwiseAbs().maxCoeff();
  if (peak * scale > p.max_joint_speed) scale = p.max_joint_speed / peak;
  c.qd *= scale;
  return c;
}

/// One control tick of dt seconds: the flow q̇ = shape(joint_gain·τ(q)) integrated from the observed
/// configuration in.q in `substeps` explicit steps (each capped and clamped like a command), the
/// objects held where they were observed. pf-dynamic's velocity is a state: it starts at the
/// observed q̇ and follows the field's velocity with the lag `velocity_lag`; the other two follow the
/// field at once (their fields do not depend on velocity). The command starts at q_ref (where
/// the motors' target is) with the mean velocity of the flow, shaped once more at in.q so the caps
/// and limits hold exactly. `first` receives the field at in.q (what the plugin reports).
inline JointCommand integrate_tick(const LimbModel& m, const Params& p, Kind kind, FieldInput in, const JointVec& q_ref,
                                   double dt, FieldOutput* first = nullptr) {
  const int n = std::clamp(static_cast<int>(std::lround(p.substeps)), 1, 1000);
  const double h = dt / n;
  const JointVec q0 = in.q;
  const double lag = kind == Kind::dynamic ? std::clamp(h / std::max(p.velocity_lag, 1e-9), 0.0, 1.0) : 1.0;
  for (int k = 0; k < n; ++k) {
    const FieldOutput f = evaluate(m, p, kind, in);
    if (k == 0 && first) *first = f;
    const JointVec want = shape_command(m, p, in.q, in.q, f.qd, h).qd;
    const JointCommand c = shape_command(m, p, in.q, in.q, in.qd + lag * (want - in.qd), h);
    in.q = c.q + c.qd * h;
    in.qd = c.qd;
  }
  return shape_command(m, p, q0, q_ref, (in.q - q0) / dt, dt);
}

// ---------------------------------------------------------------------------------------------
// Interception (pf-intercept).

struct Intercept {
  bool found = false;
  double t = std::nan("");  ///< s after the object's anchor instant
  Vec2 point{0, 0};         ///< the object's predicted centre then, m
};

/// The earliest point of o's predicted path (limbwave::predict from its anchor, no later than
/// `horizon` s and before it is lost: lost_time, or its centre below ground_z) that a hand point at
/// `hand` moving straight at `speed` can touch: ‖p(t) − hand‖ − contact ≤ speed·t, with p(t) also
/// within `reach` of the shoulder (a point beyond the stretched limb is not a way to touch it).
/// Sampled every `step` s, the first crossing refined by bisection to 0.1 ms.
inline Intercept earliest_intercept(const Object& o, double g, const Vec2& hand, double speed, double contact,
                                    double reach, double horizon, double step, double ground_z) {
  Intercept r;
  // Never unbounded: a target that is never lost (e.g. rising at constant velocity) stops at 60 s.
  const double t_end = std::min({horizon, lost_time(o, g), 60.0});
  auto ok = [&](double t, Vec2& pos) {
    pos = predict(o, t, g).position;
    return pos.norm() <= reach && (pos - hand).norm() - contact <= speed * t;
  };
  auto in_play = [&](const Vec2& pos) { return pos.y() >= ground_z; };
  Vec2 pos = Vec2::Zero();
  double prev = 0;
  for (int k = 0;; ++k) {
    const double t = std::min(k * step, t_end);
    const bool good = ok(t, pos);
    if (!in_play(pos)) break;
    if (good) {
      double lo = prev, hi = t;  // ok(lo) false (or lo = t = 0)
      if (k > 0) {
        for (int it = 0; it < 60 && hi - lo > 1e-4; ++it) {
          const double mid = 0.5 * (lo + hi);
          Vec2 pm = Vec2::Zero();
          if (ok(mid, pm)) hi = mid;
          else lo = mid;
        }
      }
      r.found = true;
      r.t = hi;
      r.point = predict(o, hi, g).position;
      return r;
    }
    if (t >= t_end || !std::isfinite(t)) break;
    prev = t;
  }
  return r;
}

}  // namespace limbwave::pf
