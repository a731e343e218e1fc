// Scenes shared by the wave and GCM tests: the figure situations built in code (the YAML files
// are tested separately) so the core tests need no loader.
#pragma once

#include <cmath>

#include "limbwave/gcm.hpp"

namespace limbwave::fixtures {

inline Object falling_ball(Vec2 p = {0.58, 0.60}, double lost_below = -0.05) {
  Object o;
  o.name = "ball";
  o.role = Role::target;
  o.shape.type = ShapeType::sphere;
  o.shape.radius = 0.03;
  o.motion.type = MotionType::dynamic;
  o.motion.position = p;
  o.lost_below = lost_below;
  return o;
}

inline Object box_obstacle(Vec2 centre, Vec2 size, std::string name = "bar") {
  Object o;
  o.name = std::move(name);
  o.role = Role::obstacle;
  o.shape.type = ShapeType::box;
  o.shape.size = size;
  o.motion.type = MotionType::fixed;
  o.motion.position = centre;
  return o;
}

/// fig2_falling_ball.yaml: the ball alone, start (−60°, 100°, 0°).
struct Fig2 {
  std::vector<Object> objects{falling_ball()};
  JointVec q0 = joints({deg2rad(-60), deg2rad(100), 0.0});
  double horizon = 0.6;
};

/// fig4_hidden_ball.yaml: ball at (0.505, 0.50) lost below 0.03, bar 1 cm wide at x = 0.45 from
/// z = -0.05 up; start (−75°, 110°, 0°).
struct Fig4 {
  std::vector<Object> objects{falling_ball({0.505, 0.50}, 0.03), box_obstacle({0.45, 0.625}, {0.01, 1.35})};
  JointVec q0 = joints({deg2rad(-75), deg2rad(110), 0.0});
  double horizon = 0.5;
  /// The objects as a map started `t0` after the trial start sees them (the limb held still).
  std::vector<Object> at(double t0) const {
    std::vector<Object> o;
    for (const Object& x : objects) o.push_back(advance(x, t0, 9.81));
    return o;
  }
};

/// A trajectory executed in time against the predicted objects every 0.25 ms with the true limb
/// radius and no margins: the first hand–target instant, the number of forbidden samples before
/// it, and the peak compound speed of eq. (17) (the kinematic validation of plans).
struct Execution {
  double first_target = -1;  ///< s, −1 if the hand never touched a target
  int forbidden = 0;
  double vmax = 0;  ///< m/s
};

inline Execution execute(const LimbModel& m, const Trajectory& tr, const std::vector<Object>& objs, double until) {
  Execution e;
  ExtendedObjects ext(m, objs, 9.81, {});
  JointVec qp, qd;
  tr.sample(0, qp, qd);
  const double dt = 2.5e-4;
  for (int n = 0; n * dt <= until; ++n) {  // integer steps: no drift of the sample times
    const double t = n * dt;
    JointVec q;
    tr.sample(t, q, qd);
    ext.set_time(t);
    const Touch tc = ext.classify(forward_kinematics(m, q));
    if (tc.cls == CellClass::obstacle) ++e.forbidden;
    if (tc.cls == CellClass::target && e.first_target < 0) e.first_target = t;
    if (n > 0) {
      const LimbPose a = forward_kinematics(m, qp), b = forward_kinematics(m, q);
      double s2 = (b.wrist - a.wrist).squaredNorm();  // eq. 17: ‖Δx_h‖² + Σ_k γ0_k Δq_k² over the distal joints
      for (int k = 2; k < m.segments; ++k) s2 += m.gamma0[static_cast<size_t>(k)] * (q[k] - qp[k]) * (q[k] - qp[k]);
      e.vmax = std::max(e.vmax, std::sqrt(s2) / dt);
    }
    if (e.first_target >= 0) break;
    qp = q;
  }
  return e;
}

}  // namespace limbwave::fixtures
