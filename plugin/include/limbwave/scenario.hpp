// Plain data describing one situation: the limb, the world, the objects and the planner
// settings. SI units and radians everywhere in code (the YAML files use degrees; the loader in
// sim/ converts). Every default is the member initialiser written here and nowhere else.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "limbwave/limb.hpp"

namespace limbwave {

enum class Role { target, obstacle };
enum class ShapeType { sphere, box, capsule, polygon };
enum class MotionType { dynamic, fixed, kinematic };  ///< fixed = static
const char* role_name(Role r);
const char* shape_name(ShapeType s);
const char* motion_name(MotionType m);

/// A shape in its body frame: the body's x axis is the world x axis rotated by the body angle.
struct Shape {
  ShapeType type = ShapeType::sphere;
  double radius = 0.03;        ///< sphere, capsule: m
  Vec2 size{0.01, 0.1};        ///< box: full extents along body x and z, m
  double length = 0.1;         ///< capsule: distance between the two cap centres (along body z), m
  std::vector<Vec2> vertices;  ///< polygon: convex, counter-clockwise, body frame (x, z), m
  double depth = 0.1;          ///< extrusion along y for the 3-D engines (box, polygon), m
  /// Radius of the smallest circle about the body origin containing the shape, m.
  double bounding_radius() const;
};

struct Waypoint {
  double t = 0;      ///< s
  Vec2 position{0, 0};  ///< m
  double angle = 0;  ///< rad
};

struct Motion {
  MotionType type = MotionType::dynamic;
  Vec2 position{0, 0};  ///< initial position of the body origin, m
  double angle = 0;     ///< initial body angle, rad
  Vec2 velocity{0, 0};  ///< initial linear velocity, m/s (dynamic, kinematic constant velocity)
  double angular_velocity = 0;  ///< rad/s (kinematic constant velocity)
  std::vector<Waypoint> waypoints;  ///< kinematic: piecewise-linear timed path (overrides velocity)
};

struct Object {
  std::string name;
  Role role = Role::obstacle;
  Shape shape;
  Motion motion;
  double mass = 0.05;         ///< kg (dynamic bodies)
  double restitution = 0.3;
  double friction = 0.5;
  /// A target whose centre falls below this height (m) is lost: the trial ends `missed` and the
  /// planner does not plan contacts after that instant. −inf: only the ground loses it.
  double lost_below = -std::numeric_limits<double>::infinity();
  /// A target is also lost from this time on (s, in the Motion's time), whatever its height: set
  /// by a physics rollout (the instant the ball hit the ground or left the workspace). +inf: never.
  double lost_at = std::numeric_limits<double>::infinity();
};

/// How the Bullet world damps the limb and drives its motors: the simulator's settings, which the
/// planner does not see (the masses and torque limits are the limb's own, LimbModel).
struct LimbPhysics {
  double joint_damping = 0.0;         ///< Bullet link damping (linear and angular)
  double kp = 0.3;   ///< motor position gain: fraction of the position error removed per physics step
  double kd = 1.0;   ///< motor velocity gain (1 = track the velocity target exactly when torque allows)
};

struct World {
  double gravity = 9.81;       ///< m/s², along −z
  double ground_z = -1.0;      ///< height of the ground plane, m
  double duration = 1.0;       ///< trial length, s
  double physics_rate = 1000;  ///< Hz
  double control_rate = 100;   ///< Hz; must divide physics_rate
  double workspace_radius = 3.0;  ///< a target farther than this from the shoulder is lost, m
};

/// H2: the wrist's position (rigid wrist at α*); H3: × the wrist angle α (3 segments); H4, H5:
/// the handspace H_n of a limb of 4 or 5 segments, the wrist × its n − 2 distal angles.
enum class Space { H2, H3, H4, H5 };
enum class StencilKind { compact, isotropic };  ///< 5/7-point, or 9-point (+3-point in α)
enum class TargetPolicy { earliest, kick_angle, least_effort };
/// paper: eqs. (22)–(23) as printed — a map offers only the targets its front meets, and a limb
/// without one holds still. extended: also late targets (reached cells the target comes to later,
/// where the limb waits), refuges when there is no target, and threat checks every control tick
/// (plugin/README.md, "Waiting").
enum class PlanMode { paper, extended };
const char* space_name(Space s);
const char* stencil_name(StencilKind s);
const char* policy_name(TargetPolicy p);
const char* plan_mode_name(PlanMode m);

struct PlannerSettings {
  Space space = Space::H3;
  int r = 0;                 ///< cells across the wrist radius ρ+1; 0 = default (H2 100, H3 64, H4 and H5 48)
  int K = 32;                ///< levels across J (H3; in H4, H5 the first distal joint's)
  double alpha_star = 0.0;   ///< rigid-wrist angle of H2, rad
  StencilKind stencil = StencilKind::isotropic;
  double d0 = 0.3;           ///< diffusion coefficient of eq. (19) (benchmarks/README.md: why 0.3)
  double h = 0.4;            ///< explicit step of mental time τ (≤ the monotone bound, wave.hpp)
  double u_th = 0.5;         ///< threshold defining b_I (eq. 21)
  double start_radius = 2.5; ///< radius of the start spheroid L, cells (in x; α radius scaled by √γ)
  double horizon = 0;        ///< planning horizon, s after the plan starts; 0 = world duration
  TargetPolicy policy = TargetPolicy::earliest;
  PlanMode mode = PlanMode::extended;  ///< see PlanMode
  double kick_angle = 0.0;   ///< wanted absolute hand angle at contact, rad (policy kick_angle)
  Vec3 effort_weights{1.0, 1.0, 1.0};  ///< per-joint weights (policy least_effort)
  double obstacle_margin = 0.01;  ///< extra clearance kept from obstacles (limb radius grows), m
  double target_margin = 0.0;     ///< extra reach towards targets (hand radius grows), m
  /// A moving object's clearance grows by its speed × this, s: the map knows when a cell is reached
  /// only to about one cell of travel (cell/c ≈ 6 ms), a fast bar covers that much more ground.
  double time_slack = 0.008;
  int threads = 1;                ///< wave threads (results identical for any count)
  /// H4, H5: levels across each further distal joint's range (0 = K). Not in scenario files yet:
  /// the gcm-h4 controller sets it.
  int K_distal = 0;
};

struct ObservationNoise {
  double position_sigma = 0;  ///< m, Gaussian, per axis
  double velocity_sigma = 0;  ///< m/s, Gaussian, per axis
  double drop_probability = 0;  ///< probability that an object is missing from one observation
  double latency = 0;         ///< s; observations describe the world this long ago
};

struct Scenario {
  std::string name = "unnamed";
  std::string description;
  LimbModel limb;
  LimbPhysics physics;
  JointVec initial = joints({deg2rad(-60), deg2rad(100), 0.0});  ///< one angle per joint: shoulder, elbow θ, wrist α … (rad)
  World world;
  std::vector<Object> objects;
  PlannerSettings planner;
  ObservationNoise noise;

  int steps_per_control() const { return static_cast<int>(world.physics_rate / world.control_rate + 0.5); }
  /// Index of the first target, or −1.
  int first_target() const;
};

/// Default lattice radius for the space when PlannerSettings::r is 0.
int default_r(Space s);

}  // namespace limbwave
