#include "limbwave/limb_dynamics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace limbwave {

namespace {

// The absolute direction of segment k changes with joint j at this rate (limb.hpp: upper = q0,
// forearm = q0 + π − q1, segment k ≥ 2 = forearm + q2 + … + qk); a segment's angular velocity is
// Σ_j dir_rate(k, j) q̇_j.
double dir_rate(int k, int j) { return j > k ? 0.0 : (j == 1 ? -1.0 : 1.0); }

// ∂(centre of segment k)/∂q, 2 × n.
PointJacobian centre_jacobian(const LimbModel& m, const JointVec& q, int k) {
  return jacobian_point(m, q, static_cast<Segment>(k), m.length[k] / 2);
}

}  // namespace

JointMatrix mass_matrix(const LimbModel& m, const JointVec& q) {
  const int n = m.segments;
  JointMatrix M = JointMatrix::Zero(n, n);
  for (int k = 0; k < n; ++k) {
    const double mk = m.mass[k], len = m.length[k];
    const double Ik = mk * (3 * m.radius * m.radius + len * len) / 12;
    const PointJacobian Jv = centre_jacobian(m, q, k);
    Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kJointCapacity> Jw(n);
    for (int j = 0; j < n; ++j) Jw[j] = dir_rate(k, j);
    M += mk * Jv.transpose() * Jv + Ik * Jw.transpose() * Jw;
  }
  return M;
}

JointVec gravity_torque(const LimbModel& m, const JointVec& q, double g) {
  JointVec G = JointVec::Zero(m.segments);
  // V = Σ m_k g z_k, so ∂V/∂q = Σ m_k g ∂z_k/∂q (the second row of the centre's Jacobian).
  for (int k = 0; k < m.segments; ++k) G += m.mass[k] * g * centre_jacobian(m, q, k).row(1).transpose();
  return G;
}

JointVec velocity_torque(const LimbModel& m, const JointVec& q, const JointVec& qd) {
  // dM[k] = ∂M/∂q_k; M is smooth and its entries are O(1) kg·m², so a step of 1e-6 rad leaves
  // a truncation error of O(1e-12) and a rounding error of O(1e-10).
  constexpr double kStep = 1e-6;
  const int n = m.segments;
  JointMatrix dM[kMaxSegments];
  for (int k = 0; k < n; ++k) {
    JointVec a = q, b = q;
    a[k] += kStep;
    b[k] -= kStep;
    dM[k] = (mass_matrix(m, a) - mass_matrix(m, b)) / (2 * kStep);
  }
  JointVec h = JointVec::Zero(n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) h[i] += 0.5 * (dM[k](i, j) + dM[j](i, k) - dM[i](j, k)) * qd[j] * qd[k];
  return h;
}

namespace {

// The constraints at one point of a path: −T ≤ a u + b x + g ≤ T per row (the joint torques and
// the limb points' accelerations), with x = ṡ² and u = s̈ = x'/2.
struct PathConstraint {
  // The joint torques, then x and z of every joint beyond the shoulder and of the tip.
  static constexpr int kRows = 3 * kMaxSegments;
  Eigen::Matrix<double, kRows, 1> a, b, g, T;  // a row with T = +inf does not count
  PathConstraint() { T.setConstant(std::numeric_limits<double>::infinity()); }
  // The range of u the rows allow at x (lo > hi: none).
  std::pair<double, double> u_range(double x) const {
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    for (int j = 0; j < kRows; ++j) {
      if (!(T[j] < std::numeric_limits<double>::infinity())) continue;
      const double rest = b[j] * x + g[j];
      if (std::abs(a[j]) < 1e-12) {
        if (std::abs(rest) > T[j]) return {1, 0};
        continue;
      }
      const double u1 = (T[j] - rest) / a[j], u2 = (-T[j] - rest) / a[j];
      lo = std::max(lo, std::min(u1, u2));
      hi = std::min(hi, std::max(u1, u2));
    }
    return {lo, hi};
  }
  bool feasible(double x) const {
    const auto [lo, hi] = u_range(x);
    return lo <= hi;
  }
};

// The largest x in [0, hi] for which pred holds, pred(0) assumed true and pred monotone; to a
// relative 1e-6 (x is a speed²: about 5e-7 of the speed).
template <class Pred>
double largest(double hi, Pred pred) {
  if (pred(hi)) return hi;
  double lo = 0;
  for (int it = 0; it < 24 && hi - lo > 1e-6 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (pred(mid) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

std::vector<double> dynamic_speeds(const LimbModel& m, const std::vector<double>& s, const std::vector<JointVec>& q,
                                          double speed_cap, double v0, double g, bool rigid_wrist, double point_acceleration) {
  const size_t n = s.size();
  if (n < 2 || q.size() != n) return std::vector<double>(n, speed_cap);
  // The positions of the joints beyond the shoulder and of the tip along the path, for their
  // accelerations p̈ = p' u + p'' x.
  const int N = m.segments;
  std::vector<std::array<Vec2, kMaxSegments + 1>> pts(n);  // LimbPose::point
  for (size_t k = 0; k < n; ++k) pts[k] = forward_kinematics(m, q[k]).point;
  // q' and q'' on the non-uniform grid (one-sided at the ends).
  std::vector<PathConstraint> pc(n);
  for (size_t k = 0; k < n; ++k) {
    const size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? n - 1 : k + 1;
    const double ha = s[k] - s[a], hb = s[b] - s[k];
    // First and second derivatives along s of anything sampled on the grid.
    const auto deriv = [&](const auto& fa, const auto& fk, const auto& fb, auto& d1, auto& d2) {
      d2.setZero();
      if (ha > 0 && hb > 0) {
        d1 = (fb - fa) / (ha + hb);
        d2 = 2 * ((fb - fk) / hb - (fk - fa) / ha) / (ha + hb);
      } else {
        d1 = ha > 0 ? (fk - fa) / ha : (fb - fk) / hb;
      }
    };
    JointVec d1 = JointVec::Zero(N), d2 = JointVec::Zero(N);
    deriv(q[a], q[k], q[b], d1, d2);
    if (rigid_wrist) d1[2] = d2[2] = 0;
    const JointMatrix M = mass_matrix(m, q[k]);
    PathConstraint& c = pc[k];
    c.a.head(N) = multiply(M, d1);
    c.b.head(N) = multiply(M, d2) + velocity_torque(m, q[k], d1);
    c.g.head(N) = gravity_torque(m, q[k], g);
    for (int j = 0; j < N; ++j) c.T[j] = m.torque_limit[j];
    if (rigid_wrist) c.T[2] = std::numeric_limits<double>::infinity();  // locked: the joint holds it
    // Each point's x and z acceleration within ±A/√2: its acceleration within a disc of about A.
    for (int p = 0; p < N; ++p) {
      Vec2 p1, p2;
      deriv(pts[a][p + 1], pts[k][p + 1], pts[b][p + 1], p1, p2);
      for (int xz = 0; xz < 2; ++xz) {
        const int r = N + 2 * p + xz;
        c.a[r] = p1[xz];
        c.b[r] = p2[xz];
        c.g[r] = 0;
        c.T[r] = point_acceleration / std::sqrt(2.0);
      }
    }
  }
  if (!pc[0].feasible(0)) return {};
  // The speed² cap at each point: eq. 17's c² and the largest x at which some u is allowed.
  const double cap = speed_cap * speed_cap;
  std::vector<double> X(n);
  for (size_t k = 0; k < n; ++k)
    X[k] = pc[k].feasible(0) ? largest(cap, [&](double x) { return pc[k].feasible(x); }) : 0.0;
  // Backward: the largest x at k from which the slowest allowed u still gets under X[k+1].
  for (size_t k = n - 1; k-- > 0;) {
    const double d = s[k + 1] - s[k];
    X[k] = largest(X[k], [&](double x) {
      const auto [lo, hi] = pc[k].u_range(x);
      return lo <= hi && x + 2 * d * lo <= X[k + 1];
    });
  }
  // Forward: from v0 as fast as allowed, under the backward caps.
  std::vector<double> v(n);
  double x = std::min(v0 * v0, X[0]);
  v[0] = std::sqrt(x);
  for (size_t k = 0; k + 1 < n; ++k) {
    const auto [lo, hi] = pc[k].u_range(x);
    const double up = lo <= hi ? hi : 0.0;
    x = std::clamp(x + 2 * (s[k + 1] - s[k]) * up, 0.0, X[k + 1]);
    v[k + 1] = std::sqrt(x);
  }
  return v;
}


}  // namespace limbwave
