// Rigid-body dynamics of the limb, for plans the motors can follow: the joint-space mass matrix,
// the gravity and velocity torques, and the fastest speeds along a path that the torques allow.
//
// Each segment is a uniform solid cylinder of the limb radius r and the segment's length L about
// its centre (moment about the joint axis m(3r² + L²)/12), exactly the bodies the Bullet world
// builds (sim/world.hpp). Gravity g acts along −z in the limb's plane.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "limbwave/limb.hpp"

namespace limbwave {

/// M(q), n × n, kg·m²: the limb's kinetic energy is ½ q̇ᵀ M(q) q̇ (joints as in limb.hpp: shoulder,
/// elbow θ, then the distal joints). Symmetric positive definite.
JointMatrix mass_matrix(const LimbModel& m, const JointVec& q);

/// The torques that hold the limb still at q against gravity g (m/s²), N·m: ∂V/∂q of the
/// segments' potential energy.
JointVec gravity_torque(const LimbModel& m, const JointVec& q, double g);

/// C(q, q̇) q̇, N·m: the Coriolis and centrifugal torques of the joint speeds q̇, from the
/// Christoffel symbols of M (h_i = Σ_jk ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_j q̇_k, the
/// derivatives of M by central differences). With it M q̈ + C q̇ + G = τ is the limb's motion.
JointVec velocity_torque(const LimbModel& m, const JointVec& q, const JointVec& qd);

/// The fastest speeds along a path that the limb's dynamics allow: time-optimal path
/// parameterisation on a grid (Bobrow, Dubowsky and Gibson 1985; the discretisation of Pham and Pham's
/// TOPP-RA, 2018: a constant s̈ per grid step). The path is given at path lengths s[0] < … < s[n−1]
/// (m, eq.-17 metric) by its joint configurations q[k]; derivatives along s are finite differences
/// on that grid, so a sharp corner counts as a bend of about one grid step. With x = ṡ² and u = s̈,
/// every point must keep
///   - each joint torque τ = M q' u + (M q'' + C(q, q') q') x + G within ±torque_limit, and
///   - each component of the acceleration of every joint beyond the shoulder and of the tip p' u + p'' x within
///     ±point_acceleration/√2 (so the acceleration stays within a disc of about that radius).
/// Returns the speed at every point, m/s: at most `speed_cap` (eq. 17's c), from `v0` at s[0],
/// speeding up as fast as allowed and slowing down in time for every point where the constraints
/// cap the speed (a tight bend, a fast swing of the forearm). `rigid_wrist`: the wrist is locked,
/// its torque does not count. Empty when the limb cannot hold the path's start against gravity.
std::vector<double> dynamic_speeds(const LimbModel& m, const std::vector<double>& s, const std::vector<JointVec>& q,
                                          double speed_cap, double v0, double g, bool rigid_wrist,
                                          double point_acceleration = std::numeric_limits<double>::infinity());


}  // namespace limbwave
