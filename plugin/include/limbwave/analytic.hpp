// Analytic point-object images E1, E2, E3 (paper §III-B, eqs. 4–16, with the corrections derived
// in ../../src/analytic.cpp and ../../README.md "Paper corrections"): every limb configuration
// (x_h, α) one of whose segments passes through a point x of the workspace. This is the
// independent reference the FCL extended-object module (extended.hpp) is tested against, and a
// cheap way to draw a point object's image.
//
// Units: metres and radians at the interface; the closed forms run in the paper's normalised
// units (forearm = 1, ρ = upper_arm/forearm, h = hand/forearm).
//
// What is dropped (so every returned sample is a configuration within every joint limit, which
// inverse_kinematics() maps back to `q`):
//   - a point at the shoulder (|x| ≤ 1e-12·forearm): every configuration touches it with the
//     upper arm, a 3-D set no curve sampling represents; all three functions return nothing;
//   - α values outside the wrist range J;
//   - configurations outside the elbow or shoulder limits (the elbow limits are what narrow the
//     reachable annulus), and E3 branches whose elbow would bend clockwise;
//   - E2 with the point at the elbow (the forearm direction is free there; those configurations
//     are E1's, since the point is the upper arm's end too);
//   - a wrist within 1e-6·forearm of the shoulder (only ρ = 1, θ ≈ 0): (x_h, α) does not fix the
//     shoulder angle there, and eq. (2) removes that point from the handspace.
#pragma once

#include <optional>
#include <utility>
#include <vector>

#include "limbwave/limb.hpp"

namespace limbwave {

/// One configuration touching the point with `segment`.
struct HandspaceSample {
  Vec2 xh{0, 0};     ///< wrist position, m
  double alpha = 0;  ///< wrist angle α, rad
  Segment segment = Segment::hand;
  double param = 0;  ///< curve parameter: θ (E1, rad), φ (E2, rad), d (E3, distance wrist→point, m)
  /// The same configuration as joint angles (shoulder in (−π, π]), rad.
  JointVec q = JointVec::Zero(3);
};

/// E1 (eqs. 5–7): the upper arm through x (m). n ≥ 2 samples of θ evenly over the elbow limits
/// (ends included), repeated for each α in `alphas` (rad; a single α* for H2). Order: α outer,
/// θ ascending. Empty unless 0 < |x| ≤ upper_arm and the shoulder limits allow the direction of x.
std::vector<HandspaceSample> sample_E1(const LimbModel& m, const Vec2& x, int n,
                                       const std::vector<double>& alphas);

/// E2 (eqs. 8–11): the forearm through x (m). n ≥ 2 samples of φ evenly over [−φ_max, 0] (φ = the
/// upper arm's angle from the direction of x, ≤ 0 because the elbow bends counter-clockwise),
/// for each α. Order: α outer, φ ascending.
std::vector<HandspaceSample> sample_E2(const LimbModel& m, const Vec2& x, int n,
                                       const std::vector<double>& alphas);

/// E3 (eqs. 12–16, corrected): the hand through x (m) at distance d from the wrist. For each α,
/// n ≥ 2 samples of d evenly over the admissible set (one interval, or up to two when |α| > π/2; n
/// is split between them by length), each giving up to two elbow branches. Order: α outer, then
/// branch (elbow clockwise of x first), then d ascending.
std::vector<HandspaceSample> sample_E3(const LimbModel& m, const Vec2& x, int n,
                                       const std::vector<double>& alphas);

/// E = E1 ∪ E2 ∪ E3 (eq. 4), concatenated in that order.
std::vector<HandspaceSample> sample_E(const LimbModel& m, const Vec2& x, int n,
                                      const std::vector<double>& alphas);

/// The single closed forms behind the samplers (same drops; nothing when dropped).
/// F1 of eq. (6) at elbow angle θ (rad).
std::optional<HandspaceSample> E1_at(const LimbModel& m, const Vec2& x, double theta, double alpha);
/// F2 of eq. (9) at upper-arm angle φ (rad) from the direction of x.
std::optional<HandspaceSample> E2_at(const LimbModel& m, const Vec2& x, double phi, double alpha);
/// F3 of eq. (13) at distance d (m) from the wrist: the valid ones of the two elbow branches.
std::vector<HandspaceSample> E3_at(const LimbModel& m, const Vec2& x, double d, double alpha);

/// φ_max of eq. (11) for x (m), rad; negative when the forearm cannot reach x.
double E2_phi_max(const LimbModel& m, const Vec2& x);
/// Admissible intervals of d (m) for the hand at α (corrected eq. 16 plus the upper bound the
/// paper omits), ascending; empty when the hand cannot reach x at that α. Joint limits and the
/// elbow's bending direction are not applied here (they drop samples afterwards).
std::vector<std::pair<double, double>> E3_d_intervals(const LimbModel& m, const Vec2& x,
                                                      double alpha);

}  // namespace limbwave
