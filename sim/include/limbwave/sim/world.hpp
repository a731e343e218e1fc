// The Bullet world of one trial: the limb as a fixed-base btMultiBody driven by joint motors, the
// scenario's objects as rigid bodies, a ground plane, and the contacts Bullet finds. A World is
// built from scratch for every trial and never reset: rebuilding is what makes runs bit-identical
// (save/restore-style resets of a btMultiBodyDynamicsWorld do not restore its solver caches).
//
// Conventions (README.md, "Conventions and outcomes"): everything moves in the x–z plane, x right, z up, gravity −z; angles
// are counter-clockwise there, which is a positive rotation about −y, so every revolute joint has
// the axis −y and a body at angle a has the orientation btQuaternion((0, −1, 0), a).
// Joint coordinates at this interface are the planner's (limbwave/limb.hpp): shoulder angle of the
// upper arm from +x, elbow θ = INTERIOR angle (π = straight), wrist α relative to the forearm.
// Bullet's own joint positions are (shoulder, π − θ, α): the elbow joint is the forearm's rotation
// relative to the upper arm, so its limits [θlo, θhi] become [π − θhi, π − θlo], its velocity and
// torque change sign. The shoulder angle is not wrapped: a sweep past ±π reads beyond ±π.
//
// Decisions written down here:
// - Links are solid cylinders of the limb radius and LimbModel::mass about their centre, the bodies
//   the planner's dynamics assume too (limb_dynamics.hpp) (axis along the link:
//   I_xx = m r²/2, I_yy = I_zz = m(3r² + L²)/12); colliders are btCapsuleShapeX(radius, L) centred
//   on each link, i.e. exactly the planner's capsules (segment between the joints, limb radius).
// - Link damping is LimbPhysics::joint_damping, linear and angular (Bullet's default 0.04 is
//   overridden even when 0). The multibody's gyroscopic term only acts on a floating base and is
//   off; rigid bodies have Bullet's implicit gyroscopic force off (bodies turn only about y, a
//   principal axis, where ω × Iω is zero, so this changes no physics, only rounding).
// - Motors: btMultiBodyJointMotor, max impulse LimbModel::torque_limit · dt, position gain LimbPhysics::kp
//   (fraction of the error removed per step) and velocity gain LimbPhysics::kd. Between two
//   set_joint_targets() calls the position target moves on at the velocity target (q + qd·Δt):
//   Bullet's motor follows a target moving that way with no lag, while a held position target with
//   a non-zero velocity target made the limb overshoot and be dragged back every control period.
// - Joint limits: a btMultiBodyJointLimitConstraint made speculative (world.cpp): Bullet's own adds
//   its row only once the joint has passed the limit, so a fast joint overshot by v·dt (0.85° at
//   45 rad/s); this one stops it on the limit within the step. A −180…180 shoulder has none.
// - Solver: btMultiBodyConstraintSolver with 100 sequential-impulse sweeps (Bullet's 10 left the
//   coupled motors unconverged: a held arm sat 1.4e-4 rad off its target), stopping early once a
//   sweep changes the impulses by < 1e-8 N·s. Costs about half the step rate (~150k → ~65k steps/s).
// - rigid_wrist: the hand is a FIXED link (btMultiBody::setupFixed) at the wrist angle, so the
//   lock is exact by construction (no constraint drift, no motor that a hit could overpower);
//   the limb then has 2 DoF, q()[2] is that angle, qd()[2] and applied_torque()[2] are 0.
// - The ground and the limb carry restitution 1 and friction 1: Bullet multiplies the two bodies'
//   coefficients, so a contact with the limb or the ground uses the object's own values.
// - Polygons are btConvexHullShape prisms shrunk by their collision margin (kShapeMargin), so hull
//   plus margin is the exact prism up to corners rounded by the margin; boxes use the same margin
//   (Bullet's 4 cm default would swallow a 1 cm bar). A dynamic body rotates about its body origin
//   (Bullet's centre of mass): give dynamic polygons vertices about their centroid.
// - Kinematic objects: before each step the body is put at predict(obj, t + dt) and its
//   interpolation transform at the current pose; Bullet derives the velocity the solver uses
//   from those two poses (saveKinematicState), which is the scripted velocity of a piecewise-linear
//   script (exactly the mean velocity over the step at a waypoint corner). Setting both poses
//   to the new one would give a zero velocity: a teleporting wall.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "limbwave/extended.hpp"  // kGroundObject
#include "limbwave/limb.hpp"
#include "limbwave/prediction.hpp"
#include "limbwave/scenario.hpp"

namespace limbwave::sim {

/// A manifold point this close (m) or closer counts as a contact even before the solver pushes:
/// points persist out to Bullet's breaking threshold (centimetres), far beyond touching.
inline constexpr double kContactDistance = 1e-3;
/// Collision margin of boxes and polygons, m (see the header comment).
inline constexpr double kShapeMargin = 1e-3;

/// One touching pair found in the last step, reduced to its strongest manifold point.
struct ContactEvent {
  int link = -1;       ///< the limb segment (limbwave::Segment: 0 upper arm, 1 forearm, 2 hand, …); −1 when the limb is not involved (target–ground)
  int object = -1;     ///< index into Scenario::objects, or kGroundObject for the ground
  double impulse = 0;  ///< applied impulse of the strongest point, N·s
  double distance = 0; ///< signed distance of the closest point, m (negative = penetration)
  Vec2 point{0, 0};    ///< (x, z) of the strongest point (midpoint of its two witness points), m
  int target = -1;     ///< target–ground events: index of the target that touched the ground; else −1
};

class World {
 public:
  /// Builds the world of `s` (a limb of s.limb.segments links); rigid_wrist: the wrist is locked at
  /// `wrist_angle` (rad), one DoF fewer (needs a hand).
  /// Throws std::invalid_argument when the scenario cannot be simulated (rates, limb, shapes).
  explicit World(const Scenario& s, bool rigid_wrist = false, double wrist_angle = 0.0);
  /// The objects and the ground of `s` without the limb (a physics rollout of what the objects do
  /// until a limb touches them). q(), qd() and link_pose() report the initial pose at rest.
  static World objects_only(const Scenario& s);
  /// Removes every Bullet object from the Bullet world before deleting it.
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  World(World&&) noexcept;             ///< the moved-from World may only be destroyed
  World& operator=(World&&) noexcept;

  /// Motor position (rad) and velocity (rad/s) targets, planner convention, for the coming step;
  /// until the next call the position target moves on at qd. Before the first call: the initial
  /// pose at rest. One entry per joint (std::invalid_argument otherwise). Rigid wrist: q[2] and
  /// qd[2] are ignored.
  void set_joint_targets(const JointVec& q, const JointVec& qd);
  /// One physics step of 1/world.physics_rate s: kinematic objects to their scripted pose at the
  /// step's end, stepSimulation(dt, 0), then the contacts of the new state.
  void step();

  /// Simulated time, s (steps() · dt, no accumulated rounding).
  double time() const;
  int steps() const;
  /// Joint angles, rad, planner convention.
  JointVec q() const;
  /// Joint speeds, rad/s, planner convention.
  JointVec qd() const;
  /// Motor torque of the last step (impulse / dt), N·m, as a generalised force on the planner's
  /// coordinates (so the elbow's sign is Bullet's flipped); 0 before the first step.
  JointVec applied_torque() const;
  /// Joint and tip positions (m) and absolute segment angles (rad, in (−π, π]) from Bullet's own
  /// link transforms, to check against limbwave::forward_kinematics(model, q()).
  LimbPose link_pose() const;
  /// Position (x, z), angle, velocity and angular velocity of object i now (m, rad, m/s, rad/s).
  ObjectState object(int i) const;
  /// Limb–object, limb–ground and target–ground contacts of the last step, one event per pair,
  /// sorted by (link, object, target). Object–object contacts are physics, not events.
  const std::vector<ContactEvent>& contacts() const;
  /// FNV-1a 64 over the exact bytes of time, q, qd and, per object, position, angle, velocity and
  /// angular velocity (as object() reports them).
  uint64_t state_hash() const;

  const Scenario& scenario() const;
  bool rigid_wrist() const;

 private:
  World() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace limbwave::sim
