// The planar limb of n = 2 … 5 segments: geometry, joint limits, forward/inverse kinematics,
// Jacobians.
//
// Conventions (README.md, "Conventions and outcomes"): the limb moves in the x–z plane; a 2-vector is (x, z) relative to
// the shoulder, in metres. Angles are counter-clockwise with x to the right and z up, in radians.
// Segments, from the base: upper arm, forearm, then the distal segments (the hand; for n ≥ 4 the
// hand is the palm and a finger, a fingertip, follow it).
//   q[0] shoulder: angle of the upper arm from +x.
//   q[1] elbow θ:  interior angle between upper arm and forearm, θ ∈ [0, π] (π = straight). The
//                  forearm points along q[0] + π − θ, i.e. the elbow always bends counter-clockwise,
//                  which is what makes (x_h, α) → q unique (paper eq. 6: x_h = M(ρ − cos θ, sin θ)).
//   q[2] wrist α:  angle of the hand relative to the forearm's direction (0 = straight).
//   q[k], k ≥ 3:   angle of segment k relative to segment k − 1 (0 = straight), like the wrist.
// The handspace H_n is the wrist (the end of the forearm, which fixes shoulder and elbow) × the
// n − 2 distal angles q[2 …]; H2 and H3 are n = 2 and 3.
// Bullet's elbow joint is the relative rotation π − θ (see sim/world.cpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <initializer_list>
#include <numbers>
#include <string>

namespace limbwave {

/// The most segments a limb may have (a handspace of at most 2 + 3 dimensions).
inline constexpr int kMaxSegments = 5;

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
/// Storage of the joint-space types below: one more than kMaxSegments, so that a JointVec is 48
/// bytes and Eigen aligns it to 16. Eigen's vectorised sums start at the first 16-byte boundary of
/// the data, so an 8-aligned vector summed its three entries as (q1 + q2) + q0 here and (q0 + q1) + q2
/// there, depending on where it lived; aligned, every sum, norm and product runs in the order of
/// the fixed 3-vectors it replaced (tests/test_limb.cpp checks this bit for bit).
inline constexpr int kJointCapacity = kMaxSegments + 1;
/// One value per joint (shoulder, elbow θ, then the distal joints), rad: as many as the limb has
/// segments. Fixed capacity, so it never allocates.
using JointVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kJointCapacity, 1>;
/// ∂p/∂q of a point of the limb: 2 × (segments).
using PointJacobian = Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::ColMajor, 2, kJointCapacity>;
/// A joint-space matrix (segments × segments), e.g. the mass matrix.
using JointMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kJointCapacity, kJointCapacity>;
/// M · v. A 3 × 3 product goes through Eigen's fixed-size kernel, so 3-segment limbs keep the bits
/// they had when M was a Matrix3d (Eigen's dynamic-size kernel sums in another order); larger ones
/// sum Σ_j M(i, j) v_j from j = 0.
inline JointVec multiply(const JointMatrix& M, const JointVec& v) {
  if (M.rows() == 3 && M.cols() == 3) {
    const Eigen::Vector3d r = Eigen::Matrix3d(M) * Eigen::Vector3d(v);
    JointVec out(3);
    out << r[0], r[1], r[2];
    return out;
  }
  JointVec out(M.rows());
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    double s = M(i, 0) * v[0];
    for (Eigen::Index j = 1; j < M.cols(); ++j) s += M(i, j) * v[j];
    out[i] = s;
  }
  return out;
}

/// A joint vector from its values: joints({q0, q1, q2}).
inline JointVec joints(std::initializer_list<double> v) {
  JointVec q(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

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

/// A segment by its index from the base (segment k ends at joint k + 1).
enum class Segment : int { upper_arm = 0, forearm = 1, hand = 2, finger = 3, fingertip = 4 };
const char* segment_name(Segment s);
/// The joint at the base of segment k: "shoulder", "elbow", "wrist", "knuckle", "finger joint".
const char* joint_name(int k);

/// Constant description of the limb. Lengths in metres; ρ = upper_arm/forearm, h = hand/forearm.
/// Per-segment arrays hold the segment's value at its index and are unused beyond `segments`.
struct LimbModel {
  int segments = 3;  ///< n, 2 … kMaxSegments
  /// Segment lengths, m: upper arm (ρ·l), forearm (l, the planner's unit length, 1 a.u.), then the
  /// distal segments (the hand, h·l).
  std::array<double, kMaxSegments> length{0.30, 0.30, 0.12, 0.0, 0.0};
  double radius = 0.015;  ///< capsule radius of every segment, m
  /// Limits of the joint at each segment's base: the shoulder's, the elbow's interior angle θ
  /// (within [0, π]), then each distal joint's (J = [α_min, α_max] for the wrist).
  std::array<JointLimits, kMaxSegments> limits{
      JointLimits{-kPi, kPi}, JointLimits{0.0, kPi}, JointLimits{-kPi / 3, kPi / 3}, JointLimits{-kPi / 3, kPi / 3},
      JointLimits{-kPi / 3, kPi / 3}};
  bool shoulder_continuous = false;  ///< true: no cut where the shoulder angle wraps
  double c = 1.5;  ///< wrist speed bound of eq. (17), m/s
  /// Each distal joint's bias of eq. (17), m²/rad² (index ≥ 2; that joint alone turns at c/√γ0):
  /// ‖ẋ_h‖² + Σ_k γ0_k q̇_k² ≤ c².
  std::array<double, kMaxSegments> gamma0{0.0, 0.0, 0.05, 0.05, 0.05};
  /// The segments' masses, kg: uniform rods of the segment's length (limb_dynamics.hpp; the Bullet
  /// world builds the same bodies).
  std::array<double, kMaxSegments> mass{1.2, 0.8, 0.25, 0.1, 0.05};
  /// Largest motor torque of the joint at each segment's base, N·m.
  std::array<double, kMaxSegments> torque_limit{80.0, 50.0, 8.0, 4.0, 2.0};

  double upper_arm() const { return length[0]; }
  double forearm() const { return length[1]; }
  /// The hand's length, m (0 for a 2-segment limb).
  double hand() const { return segments >= 3 ? length[2] : 0.0; }
  const JointLimits& shoulder() const { return limits[0]; }
  const JointLimits& elbow() const { return limits[1]; }
  /// The wrist's limits J (a 2-segment limb has no wrist: {0, 0}).
  JointLimits wrist() const { return segments >= 3 ? limits[2] : JointLimits{0.0, 0.0}; }
  /// γ0 of the wrist (eq. 17).
  double wrist_gamma0() const { return gamma0[2]; }

  double rho() const { return upper_arm() / forearm(); }
  /// The hand's length in forearm units: the paper's h of Fig. 1 (the paper also calls the mental-time
  /// step h, which is PlannerSettings::h here).
  double hand_ratio() const { return hand() / forearm(); }
  /// Wrist distance from the shoulder at elbow angle θ, m.
  double wrist_radius(double theta) const;
  /// Smallest / largest wrist distance allowed by the elbow limits, m.
  double reach_min() const { return wrist_radius(elbow().lo); }
  double reach_max() const { return wrist_radius(elbow().hi); }
  /// Largest distance of any limb point from the shoulder, m (without the capsule radius).
  double workspace_radius() const;
  /// Length of everything beyond the wrist, m (the hand, and its fingers for n ≥ 4).
  double distal_length() const;
  /// Largest wrist angular speed allowed by eq. (17) with the wrist alone moving, rad/s.
  double max_wrist_rate() const { return c / std::sqrt(wrist_gamma0()); }
  /// Empty if the model is usable, else a sentence saying what is wrong.
  std::string check() const;
};

/// A limb of the default's proportions with `n` segments: n = 3 is LimbModel{}; n = 2 drops the
/// hand; n = 4 and 5 split the hand's 0.12 m into a palm and one or two finger segments.
LimbModel default_limb(int n);

/// Positions of every joint and the hand tip for one configuration (m, rad).
struct LimbPose {
  int segments = 3;
  /// point[0] the shoulder, point[k] the joint at the end of segment k − 1, point[n] the tip.
  std::array<Vec2, kMaxSegments + 1> point{};
  std::array<double, kMaxSegments> angle{};  ///< absolute direction of each segment
  // The same values by name: elbow = point[1], wrist = point[2], tip = point[n]; a 2-segment
  // limb's wrist is its tip and its hand_angle the forearm's.
  Vec2 shoulder{0, 0}, elbow, wrist, tip;
  double upper_angle = 0, forearm_angle = 0, hand_angle = 0;  ///< absolute segment directions
  /// The pose of a chain of n segments: its points and angles, and the named joints set from them
  /// (every LimbPose is made here, so the two views cannot disagree).
  static LimbPose chain(int n, const std::array<Vec2, kMaxSegments + 1>& point, const std::array<double, kMaxSegments>& angle);
  /// Start and end point of a segment.
  std::array<Vec2, 2> segment(Segment s) const;
  std::array<Vec2, 2> segment(int k) const { return {point[k], point[k + 1]}; }
};

LimbPose forward_kinematics(const LimbModel& m, const JointVec& q);

enum class IkStatus { ok, outside_annulus, elbow_limit, shoulder_limit, wrist_limit };
const char* ik_status_name(IkStatus s);

struct IkResult {
  IkStatus status = IkStatus::ok;
  JointVec q;  ///< valid whenever the point is inside the annulus, even if a limit is violated; else 0
  bool ok() const { return status == IkStatus::ok; }
};

/// Joint angles of the handspace point (x_h in m, α in rad; for n ≥ 4 the further distal angles
/// are 0). Never NaN: an unreachable point gives status outside_annulus (and q = 0); a reachable
/// point outside a joint limit gives that limit's status with the geometric solution in q. `tol`
/// widens the annulus for points exactly on its rim (rounding).
IkResult inverse_kinematics(const LimbModel& m, const Vec2& xh, double alpha, double tol = 1e-12);
/// The same for a point of H_n: the wrist x_h and the n − 2 distal angles (distal.size() must be
/// n − 2). wrist_limit means any distal joint's limit.
IkResult inverse_kinematics(const LimbModel& m, const Vec2& xh, const JointVec& distal, double tol = 1e-12);

/// ∂(x_h, α)/∂q, 3×3: rows x, z, α; columns shoulder, elbow, wrist.
Eigen::Matrix3d jacobian_handspace(const LimbModel& m, const JointVec& q);
/// ∂p/∂q of the point at distance s (m) from the start of segment `seg`, 2 × n. s = length → joint.
PointJacobian jacobian_point(const LimbModel& m, const JointVec& q, Segment seg, double s);
/// ∂tip/∂q, 2 × n.
PointJacobian jacobian_tip(const LimbModel& m, const JointVec& q);

/// Whether q is within every joint limit.
bool within_limits(const LimbModel& m, const JointVec& q, double eps = 1e-12);

}  // namespace limbwave
