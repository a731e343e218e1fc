// The planar 3-segment limb: geometry, joint limits, forward/inverse kinematics, Jacobians.
//
// Conventions (README.md, "Conventions and outcomes"): the limb moves in the x–z plane; a 2-vector is (x, z) relative to
// the shoulder, in metres. Angles are counter-clockwise with x to the right and z up, in radians.
//   q[0] shoulder: angle of the upper arm from +x.
//   q[1] elbow θ:  interior angle between upper arm and forearm, θ ∈ [0, π] (π = straight). The
//                  forearm points along q[0] + π − θ, i.e. the elbow always bends counter-clockwise,
//                  which is what makes (x_h, α) → q unique (paper eq. 6: x_h = M(ρ − cos θ, sin θ)).
//   q[2] wrist α:  angle of the hand relative to the forearm's direction (0 = straight).
// Bullet's elbow joint is the relative rotation π − θ (see sim/world.cpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <numbers>
#include <string>

namespace limbwave {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using JointVec = Eigen::Vector3d;  // (shoulder, elbow θ, wrist α), rad

inline constexpr double kPi = std::numbers::pi;
inline double deg2rad(double d) { return d * kPi / 180.0; }
inline double rad2deg(double r) { return r * 180.0 / kPi; }
/// Wraps an angle to (−π, π].
double wrap_angle(double a);

struct JointLimits {
  double lo = -kPi;  ///< rad
  double hi = kPi;   ///< rad
  bool contains(double q, double eps = 1e-12) const { return q >= lo - eps && q <= hi + eps; }
  double width() const { return hi - lo; }
};

enum class Segment : int { upper_arm = 0, forearm = 1, hand = 2 };
inline constexpr int kSegments = 3;
const char* segment_name(Segment s);

/// Constant description of the limb. Lengths in metres; ρ = upper_arm/forearm, h = hand/forearm.
struct LimbModel {
  double upper_arm = 0.30;  ///< ρ·l, m
  double forearm = 0.30;    ///< l, m (the planner's unit length, 1 a.u.)
  double hand = 0.12;       ///< h·l, m
  double radius = 0.015;    ///< capsule radius of every segment, m
  JointLimits shoulder{-kPi, kPi};
  JointLimits elbow{0.0, kPi};  ///< interior angle θ, must lie within [0, π]
  JointLimits wrist{-kPi / 3, kPi / 3};  ///< J = [α_min, α_max]
  bool shoulder_continuous = false;  ///< true: no cut where the shoulder angle wraps
  double c = 1.5;       ///< wrist speed bound of eq. (17), m/s
  double gamma0 = 0.05; ///< wrist-rotation bias of eq. (17), m²/rad² (wrist alone: c/√γ0 rad/s)
  /// The segments' masses, kg: uniform rods of the segment's length (limb_dynamics.hpp; the Bullet
  /// world builds the same bodies). Upper arm, forearm, hand.
  Vec3 mass{1.2, 0.8, 0.25};
  Vec3 torque_limit{80.0, 50.0, 8.0};  ///< largest motor torque of shoulder, elbow, wrist, N·m

  double rho() const { return upper_arm / forearm; }
  /// The hand's length in forearm units: the paper's h of Fig. 1 (the paper also calls the mental-time
  /// step h, which is PlannerSettings::h here).
  double hand_ratio() const { return hand / forearm; }
  /// Wrist distance from the shoulder at elbow angle θ, m.
  double wrist_radius(double theta) const;
  /// Smallest / largest wrist distance allowed by the elbow limits, m.
  double reach_min() const { return wrist_radius(elbow.lo); }
  double reach_max() const { return wrist_radius(elbow.hi); }
  /// Largest distance of any limb point from the shoulder, m (without the capsule radius).
  double workspace_radius() const { return upper_arm + forearm + hand; }
  /// Largest wrist angular speed allowed by eq. (17) with the wrist alone moving, rad/s.
  double max_wrist_rate() const { return c / std::sqrt(gamma0); }
  /// Empty if the model is usable, else a sentence saying what is wrong.
  std::string check() const;
};

/// Positions of every joint and the hand tip for one configuration (m, rad).
struct LimbPose {
  Vec2 shoulder{0, 0}, elbow, wrist, tip;
  double upper_angle = 0, forearm_angle = 0, hand_angle = 0;  ///< absolute segment directions
  /// Start and end point of a segment.
  std::array<Vec2, 2> segment(Segment s) const;
};

LimbPose forward_kinematics(const LimbModel& m, const JointVec& q);

enum class IkStatus { ok, outside_annulus, elbow_limit, shoulder_limit, wrist_limit };
const char* ik_status_name(IkStatus s);

struct IkResult {
  IkStatus status = IkStatus::ok;
  JointVec q = JointVec::Zero();  ///< valid whenever the point is inside the annulus, even if a limit is violated
  bool ok() const { return status == IkStatus::ok; }
};

/// Joint angles of the handspace point (x_h in m, α in rad). Never NaN: an unreachable point
/// gives status outside_annulus (and q = 0); a reachable point outside a joint limit gives that
/// limit's status with the geometric solution in q. `tol` widens the annulus for points exactly
/// on its rim (rounding).
IkResult inverse_kinematics(const LimbModel& m, const Vec2& xh, double alpha, double tol = 1e-12);

/// ∂(x_h, α)/∂q, 3×3: rows x, z, α; columns shoulder, elbow, wrist.
Eigen::Matrix3d jacobian_handspace(const LimbModel& m, const JointVec& q);
/// ∂p/∂q of the point at distance s (m) from the start of segment `seg`, 2×3. s = length → joint.
Eigen::Matrix<double, 2, 3> jacobian_point(const LimbModel& m, const JointVec& q, Segment seg,
                                           double s);
/// ∂tip/∂q, 2×3.
Eigen::Matrix<double, 2, 3> jacobian_tip(const LimbModel& m, const JointVec& q);

/// Whether q is within every joint limit.
bool within_limits(const LimbModel& m, const JointVec& q, double eps = 1e-12);

}  // namespace limbwave
