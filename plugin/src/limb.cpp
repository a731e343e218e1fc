#include "limbwave/limb.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace limbwave {

double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  a -= kPi;
  return a == -kPi ? kPi : a;
}

const char* segment_name(Segment s) {
  switch (s) {
    case Segment::upper_arm: return "upper_arm";
    case Segment::forearm: return "forearm";
    case Segment::hand: return "hand";
  }
  return "?";
}

const char* ik_status_name(IkStatus s) {
  switch (s) {
    case IkStatus::ok: return "ok";
    case IkStatus::outside_annulus: return "outside the reachable annulus";
    case IkStatus::elbow_limit: return "outside the elbow limits";
    case IkStatus::shoulder_limit: return "outside the shoulder limits";
    case IkStatus::wrist_limit: return "outside the wrist limits";
  }
  return "?";
}

double LimbModel::wrist_radius(double theta) const {
  // Law of cosines on the triangle shoulder–elbow–wrist with interior angle θ at the elbow.
  const double r2 = upper_arm * upper_arm + forearm * forearm - 2 * upper_arm * forearm * std::cos(theta);
  return std::sqrt(std::max(0.0, r2));
}

std::string LimbModel::check() const {
  std::ostringstream o;
  if (!(upper_arm > 0)) o << "upper arm length must be > 0 (got " << upper_arm << "); ";
  if (!(forearm > 0)) o << "forearm length must be > 0 (got " << forearm << "); ";
  if (!(hand > 0)) o << "hand length must be > 0 (got " << hand << "); ";
  if (!(radius > 0)) o << "capsule radius must be > 0 (got " << radius << "); ";
  if (!(elbow.lo >= -1e-12 && elbow.hi <= kPi + 1e-12 && elbow.lo < elbow.hi))
    o << "elbow limits must satisfy 0 <= lo < hi <= 180 deg; ";
  if (!(shoulder.lo < shoulder.hi && shoulder.lo >= -kPi - 1e-12 && shoulder.hi <= kPi + 1e-12))
    o << "shoulder limits must satisfy -180 <= lo < hi <= 180 deg; ";
  if (!(wrist.lo <= wrist.hi && wrist.lo > -kPi && wrist.hi < kPi))
    o << "wrist limits must satisfy -180 < lo <= hi < 180 deg; ";
  if (!(c > 0)) o << "wrist speed bound c must be > 0; ";
  if (!(gamma0 > 0)) o << "gamma0 must be > 0; ";
  if (!(mass.minCoeff() > 0)) o << "every segment mass must be > 0 kg; ";
  // 0 is a free joint (the Bullet world's tests swing one); a scenario file is held to > 0.
  if (!(torque_limit.minCoeff() >= 0)) o << "every joint torque limit must be >= 0 N·m; ";
  std::string s = o.str();
  if (!s.empty()) s.resize(s.size() - 2);
  return s;
}

std::array<Vec2, 2> LimbPose::segment(Segment s) const {
  switch (s) {
    case Segment::upper_arm: return {shoulder, elbow};
    case Segment::forearm: return {elbow, wrist};
    case Segment::hand: return {wrist, tip};
  }
  return {shoulder, shoulder};
}

static Vec2 dir(double a) { return {std::cos(a), std::sin(a)}; }

LimbPose forward_kinematics(const LimbModel& m, const JointVec& q) {
  LimbPose p;
  p.upper_angle = q[0];
  p.forearm_angle = q[0] + kPi - q[1];
  p.hand_angle = p.forearm_angle + q[2];
  p.elbow = m.upper_arm * dir(p.upper_angle);
  p.wrist = p.elbow + m.forearm * dir(p.forearm_angle);
  p.tip = p.wrist + m.hand * dir(p.hand_angle);
  return p;
}

IkResult inverse_kinematics(const LimbModel& m, const Vec2& xh, double alpha, double tol) {
  IkResult r;
  const double a = m.upper_arm, l = m.forearm;
  const double d = xh.norm();
  const double rmin = std::abs(a - l), rmax = a + l;
  if (!std::isfinite(d) || !std::isfinite(alpha) || d < rmin - tol || d > rmax + tol ||
      (d == 0.0 && rmin > 0)) {
    r.status = IkStatus::outside_annulus;
    return r;
  }
  // Elbow from the law of cosines in half-angle form, d² = (a − l)² + 4al sin²(θ/2) =
  // (a + l)² − 4al cos²(θ/2), clamped for points on the rim within tol. acos of the cosine rounds
  // θ to 0 once d² < ε·2al (d ≲ 5 nm for the default limb) and a − l cos θ cancels when a = l, so
  // near the hole the elbow came out on the wrong side (q0 off by up to π/2).
  const double s2 = std::max(0.0, (d - rmin) * (d + rmin)), c2 = std::max(0.0, (rmax - d) * (rmax + d));
  const double n2 = s2 + c2;  // 4al, up to the clamps
  const double theta = 2 * std::atan2(std::sqrt(s2), std::sqrt(c2));
  // In the frame of the upper arm the wrist is at (a − l cos θ, l sin θ) (paper eq. 6), with
  // a − l cos θ = (a − l) + 2l sin²(θ/2); its polar angle β is how far the wrist lies
  // counter-clockwise of the upper arm.
  const double beta = std::atan2(2 * l * std::sqrt(s2 * c2) / n2, (a - l) + 2 * l * s2 / n2);
  const double phi_x = (d == 0.0) ? 0.0 : std::atan2(xh.y(), xh.x());
  r.q = JointVec(wrap_angle(phi_x - beta), theta, alpha);
  if (!m.elbow.contains(theta, 1e-12)) r.status = IkStatus::elbow_limit;
  else if (!m.shoulder.contains(r.q[0], 1e-12)) r.status = IkStatus::shoulder_limit;
  else if (!m.wrist.contains(alpha, 1e-12)) r.status = IkStatus::wrist_limit;
  return r;
}

bool within_limits(const LimbModel& m, const JointVec& q, double eps) {
  return m.shoulder.contains(q[0], eps) && m.elbow.contains(q[1], eps) && m.wrist.contains(q[2], eps);
}

// Derivatives of the absolute segment directions with respect to q: upper = q0,
// forearm = q0 + π − q1, hand = q0 + π − q1 + q2.
static const double kDir[3][3] = {{1, 0, 0}, {1, -1, 0}, {1, -1, 1}};

Eigen::Matrix<double, 2, 3> jacobian_point(const LimbModel& m, const JointVec& q, Segment seg, double s) {
  const LimbPose p = forward_kinematics(m, q);
  const double ang[3] = {p.upper_angle, p.forearm_angle, p.hand_angle};
  const double len[3] = {m.upper_arm, m.forearm, m.hand};
  const int n = static_cast<int>(seg);
  Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Zero();
  for (int k = 0; k <= n; ++k) {
    const double L = (k == n) ? s : len[k];
    const Vec2 perp(-std::sin(ang[k]), std::cos(ang[k]));  // d/dφ of dir(φ)
    for (int j = 0; j < 3; ++j) J.col(j) += L * kDir[k][j] * perp;
  }
  return J;
}

Eigen::Matrix3d jacobian_handspace(const LimbModel& m, const JointVec& q) {
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  J.topRows<2>() = jacobian_point(m, q, Segment::forearm, m.forearm);
  J(2, 2) = 1.0;
  return J;
}

Eigen::Matrix<double, 2, 3> jacobian_tip(const LimbModel& m, const JointVec& q) {
  return jacobian_point(m, q, Segment::hand, m.hand);
}

}  // namespace limbwave
