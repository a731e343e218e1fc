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
    case Segment::finger: return "finger";
    case Segment::fingertip: return "fingertip";
  }
  return "?";
}

const char* joint_name(int k) {
  static const char* const names[kMaxSegments] = {"shoulder", "elbow", "wrist", "knuckle", "finger joint"};
  return k >= 0 && k < kMaxSegments ? names[k] : "?";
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
  const double a = upper_arm(), l = forearm();
  const double r2 = a * a + l * l - 2 * a * l * std::cos(theta);
  return std::sqrt(std::max(0.0, r2));
}

double LimbModel::distal_length() const {
  double d = 0;
  for (int k = 2; k < segments; ++k) d += length[k];
  return d;
}

double LimbModel::workspace_radius() const { return upper_arm() + forearm() + distal_length(); }

std::string LimbModel::check() const {
  std::ostringstream o;
  if (!(segments >= 2 && segments <= kMaxSegments)) {
    o << "a limb has 2 to " << kMaxSegments << " segments (got " << segments << ")";
    return o.str();
  }
  for (int k = 0; k < segments; ++k)
    if (!(length[k] > 0))
      o << segment_name(static_cast<Segment>(k)) << " length must be > 0 (got " << length[k] << "); ";
  if (!(radius > 0)) o << "capsule radius must be > 0 (got " << radius << "); ";
  if (!(elbow().lo >= -1e-12 && elbow().hi <= kPi + 1e-12 && elbow().lo < elbow().hi))
    o << "elbow limits must satisfy 0 <= lo < hi <= 180 deg; ";
  if (!(shoulder().lo < shoulder().hi && shoulder().lo >= -kPi - 1e-12 && shoulder().hi <= kPi + 1e-12))
    o << "shoulder limits must satisfy -180 <= lo < hi <= 180 deg; ";
  for (int k = 2; k < segments; ++k) {
    if (!(limits[k].lo <= limits[k].hi && limits[k].lo > -kPi && limits[k].hi < kPi))
      o << joint_name(k) << " limits must satisfy -180 < lo <= hi < 180 deg; ";
    if (!(gamma0[k] > 0)) o << joint_name(k) << " gamma0 must be > 0 (got " << gamma0[k] << "); ";
  }
  if (!(c > 0)) o << "wrist speed bound c must be > 0; ";
  for (int k = 0; k < segments; ++k) {
    if (!(mass[k] > 0)) o << segment_name(static_cast<Segment>(k)) << " mass must be > 0 kg (got " << mass[k] << "); ";
    // 0 is a free joint (the Bullet world's tests swing one); a scenario file is held to > 0.
    if (!(torque_limit[k] >= 0))
      o << joint_name(k) << " torque limit must be >= 0 N·m (got " << torque_limit[k] << "); ";
  }
  std::string s = o.str();
  if (!s.empty()) s.resize(s.size() - 2);
  return s;
}

LimbModel default_limb(int n) {
  LimbModel m;
  m.segments = n;
  if (n >= 4) {
    // The hand's 0.12 m and 0.25 kg shared among palm and fingers, each finger joint half as
    // strong as the one before it.
    const double palm = n == 4 ? 0.07 : 0.06;
    m.length[2] = palm;
    for (int k = 3; k < n; ++k) m.length[k] = (0.12 - palm) / (n - 3);
    m.mass[2] = 0.25 * palm / 0.12;
    for (int k = 3; k < n; ++k) m.mass[k] = 0.25 * m.length[k] / 0.12;
    for (int k = 3; k < n; ++k) m.limits[k] = {-kPi / 2, kPi / 2};
  }
  return m;
}

LimbPose LimbPose::chain(int n, const std::array<Vec2, kMaxSegments + 1>& point, const std::array<double, kMaxSegments>& angle) {
  LimbPose p;
  p.segments = n;
  p.point = point;
  p.angle = angle;
  p.shoulder = point[0];
  p.elbow = point[1];
  p.wrist = point[2];
  p.tip = point[static_cast<size_t>(n)];
  p.upper_angle = angle[0];
  p.forearm_angle = angle[1];
  p.hand_angle = n >= 3 ? angle[2] : angle[1];
  return p;
}

std::array<Vec2, 2> LimbPose::segment(Segment s) const {
  const int k = static_cast<int>(s);
  if (k >= segments) return {tip, tip};
  return {point[k], point[k + 1]};
}

static Vec2 dir(double a) { return {std::cos(a), std::sin(a)}; }

LimbPose forward_kinematics(const LimbModel& m, const JointVec& q) {
  const int n = m.segments;
  std::array<double, kMaxSegments> angle{};
  std::array<Vec2, kMaxSegments + 1> point{};
  angle[0] = q[0];
  angle[1] = q[0] + kPi - q[1];
  for (int k = 2; k < n; ++k) angle[k] = angle[k - 1] + q[k];
  point[0] = Vec2::Zero();
  point[1] = m.length[0] * dir(angle[0]);
  for (int k = 1; k < n; ++k) point[k + 1] = point[k] + m.length[k] * dir(angle[k]);
  return LimbPose::chain(n, point, angle);
}

IkResult inverse_kinematics(const LimbModel& m, const Vec2& xh, double alpha, double tol) {
  IkResult r;
  r.q = JointVec::Zero(m.segments);
  const double a = m.upper_arm(), l = m.forearm();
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
  r.q[0] = wrap_angle(phi_x - beta);
  r.q[1] = theta;
  if (m.segments >= 3) r.q[2] = alpha;
  if (!m.elbow().contains(theta, 1e-12)) r.status = IkStatus::elbow_limit;
  else if (!m.shoulder().contains(r.q[0], 1e-12)) r.status = IkStatus::shoulder_limit;
  else if (m.segments >= 3 && !m.limits[2].contains(alpha, 1e-12)) r.status = IkStatus::wrist_limit;
  return r;
}

IkResult inverse_kinematics(const LimbModel& m, const Vec2& xh, const JointVec& distal, double tol) {
  IkResult r = inverse_kinematics(m, xh, distal.size() > 0 ? distal[0] : 0.0, tol);
  if (r.status == IkStatus::outside_annulus) return r;
  for (int k = 3; k < m.segments && k - 2 < distal.size(); ++k) {
    r.q[k] = distal[k - 2];
    if (r.status == IkStatus::ok && !m.limits[k].contains(r.q[k], 1e-12)) r.status = IkStatus::wrist_limit;
  }
  return r;
}

bool within_limits(const LimbModel& m, const JointVec& q, double eps) {
  for (int k = 0; k < m.segments; ++k)
    if (!m.limits[k].contains(q[k], eps)) return false;
  return true;
}

// The absolute direction of segment k is q0 + (π − q1) [k ≥ 1] + q2 + … + qk, so its derivative
// with respect to joint j is +1 for j = 0 and 2 ≤ j ≤ k, −1 for the elbow (j = 1 ≤ k), 0 beyond k.
static double dir_derivative(int k, int j) { return j > k ? 0.0 : (j == 1 ? -1.0 : 1.0); }

PointJacobian jacobian_point(const LimbModel& m, const JointVec& q, Segment seg, double s) {
  const LimbPose p = forward_kinematics(m, q);
  const int n = static_cast<int>(seg), N = m.segments;
  PointJacobian J = PointJacobian::Zero(2, N);
  for (int k = 0; k <= n && k < N; ++k) {
    const double L = (k == n) ? s : m.length[k];
    const Vec2 perp(-std::sin(p.angle[k]), std::cos(p.angle[k]));  // d/dφ of dir(φ)
    for (int j = 0; j < N; ++j) J.col(j) += L * dir_derivative(k, j) * perp;
  }
  return J;
}

Eigen::Matrix3d jacobian_handspace(const LimbModel& m, const JointVec& q) {
  // A 2-segment limb has no α: its column and row are the identity's.
  if (m.segments < 3) {
    Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
    J.topLeftCorner<2, 2>() = jacobian_point(m, q, Segment::forearm, m.forearm());
    return J;
  }
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  J.topRows<2>() = jacobian_point(m, q, Segment::forearm, m.forearm()).leftCols<3>();
  J(2, 2) = 1.0;
  return J;
}

PointJacobian jacobian_tip(const LimbModel& m, const JointVec& q) {
  const int last = m.segments - 1;
  return jacobian_point(m, q, static_cast<Segment>(last), m.length[last]);
}

}  // namespace limbwave
