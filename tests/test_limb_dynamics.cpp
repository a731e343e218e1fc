// The limb's rigid-body dynamics (limb_dynamics.hpp) against independent references: the kinetic
// and potential energy of the segments computed from forward kinematics alone, energy
// conservation of a free swing, the torques Bullet's motors need to hold the limb, and the closed
// form of a path along which only the wrist turns.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <Eigen/Cholesky>
#include <random>

#include "limbwave/gcm.hpp"
#include "limbwave/limb_dynamics.hpp"
#include "limbwave/sim/world.hpp"

using namespace limbwave;

namespace {

// The segments' centres and absolute angles at q, from forward kinematics alone.
struct Centres {
  std::array<Vec2, kMaxSegments> c;
  std::array<double, kMaxSegments> ang;
};
Centres centres(const LimbModel& m, const JointVec& q) {
  const LimbPose p = forward_kinematics(m, q);
  Centres out{};
  for (int k = 0; k < m.segments; ++k) {
    out.c[k] = (p.point[k] + p.point[k + 1]) / 2;
    out.ang[k] = p.angle[k];
  }
  return out;
}

// Σ ½ m v² + ½ I ω² with the velocities by central differences of the poses at q ± ε q̇.
double kinetic_energy(const LimbModel& m, const JointVec& q, const JointVec& qd) {
  constexpr double eps = 1e-6;
  const Centres a = centres(m, q - eps * qd), b = centres(m, q + eps * qd);
  double T = 0;
  for (int k = 0; k < m.segments; ++k) {
    const Vec2 v = (b.c[k] - a.c[k]) / (2 * eps);
    const double w = (b.ang[k] - a.ang[k]) / (2 * eps);
    const double L = m.length[k];
    const double I = m.mass[k] * (3 * m.radius * m.radius + L * L) / 12;  // solid cylinder about its centre
    T += 0.5 * m.mass[k] * v.squaredNorm() + 0.5 * I * w * w;
  }
  return T;
}

double potential_energy(const LimbModel& m, const JointVec& q, double g) {
  const Centres c = centres(m, q);
  double V = 0;
  for (int k = 0; k < m.segments; ++k) V += m.mass[k] * c.c[k].y();
  return g * V;
}

// Poses of a limb of n segments: shoulder, elbow, then the distal joints in (−1, 1) rad, drawn
// in that order (for n = 3 the poses these tests always used).
std::vector<JointVec> random_poses(int count, int n = 3) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> sh(-kPi, kPi), el(0.2, kPi - 0.2), wr(-1, 1);
  std::vector<JointVec> q;
  for (int i = 0; i < count; ++i) {
    JointVec x(n);
    x[0] = sh(rng);
    x[1] = el(rng);
    for (int k = 2; k < n; ++k) x[k] = wr(rng);
    q.push_back(x);
  }
  return q;
}

// Every limb size: 2 to 5 segments (default_limb: the reference arm, its hand split into fingers).
constexpr int kSizes[] = {2, 3, 4, 5};

}  // namespace

TEST(LimbDynamics, MassMatrixIsTheKineticEnergyOfTheSegments) {
  // ½ q̇ᵀ M q̇ against the energy of the segments' centre velocities and spins; the central
  // differences (ε = 1e-6) are exact to ~1e-10 relative, 1e-7 leaves room for rounding.
  for (const int N : kSizes) {
    const LimbModel m = default_limb(N);
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0, 5);
    for (const JointVec& q : random_poses(20, N)) {
      const JointMatrix M = mass_matrix(m, q);
      ASSERT_EQ(M.rows(), N);
      EXPECT_LT((M - M.transpose()).norm(), 1e-15);
      for (int t = 0; t < 5; ++t) {
        JointVec qd(N);
        for (int k = 0; k < N; ++k) qd[k] = n(rng);
        const double T = kinetic_energy(m, q, qd);
        EXPECT_NEAR(0.5 * qd.dot(M * qd), T, 1e-7 * T) << N << " segments, q = " << q.transpose();
      }
    }
  }
}

TEST(LimbDynamics, GravityTorqueIsTheGradientOfThePotential) {
  // ∂V/∂q by central differences of V from forward kinematics (h = 1e-6: error ~1e-10 N·m).
  for (const int N : kSizes) {
    const LimbModel m = default_limb(N);
    for (const JointVec& q : random_poses(20, N)) {
      const JointVec G = gravity_torque(m, q, 9.81);
      ASSERT_EQ(G.size(), N);
      for (int i = 0; i < N; ++i) {
        JointVec a = q, b = q;
        a[i] += 1e-6;
        b[i] -= 1e-6;
        EXPECT_NEAR(G[i], (potential_energy(m, a, 9.81) - potential_energy(m, b, 9.81)) / 2e-6, 1e-7)
            << N << " segments, joint " << i;
      }
    }
  }
}

TEST(LimbDynamics, AFreeSwingKeepsItsEnergy) {
  // M q̈ = −C q̇ − G integrated with RK4 (dt = 0.1 ms, 0.5 s of a fast tumbling swing): without
  // the velocity torques the same integration gains or loses energy by percents, so a wrong C
  // fails; the 1e-6 relative bound is RK4's error at this step (measured ~1e-9) with room.
  for (const int N : kSizes) {
    const LimbModel m = default_limb(N);
    const double g = 9.81;
    const auto energy = [&](const JointVec& q, const JointVec& qd) { return 0.5 * qd.dot(mass_matrix(m, q) * qd) + potential_energy(m, q, g); };
    const auto run = [&](bool with_c) {
      JointVec q = joints({0.3, 1.9, -0.4, 0.5, -0.3}).head(N), qd = joints({6, -9, 14, -10, 8}).head(N);
      const double e0 = energy(q, qd);
      const auto acc = [&](const JointVec& x, const JointVec& v) -> JointVec {
        JointVec rhs = -gravity_torque(m, x, g);
        if (with_c) rhs -= velocity_torque(m, x, v);
        return mass_matrix(m, x).ldlt().solve(rhs);
      };
      const double dt = 1e-4;
      double worst = 0;
      for (int k = 0; k < 5000; ++k) {
        const JointVec k1v = acc(q, qd), k1x = qd;
        const JointVec k2v = acc(q + dt / 2 * k1x, qd + dt / 2 * k1v), k2x = qd + dt / 2 * k1v;
        const JointVec k3v = acc(q + dt / 2 * k2x, qd + dt / 2 * k2v), k3x = qd + dt / 2 * k2v;
        const JointVec k4v = acc(q + dt * k3x, qd + dt * k3v), k4x = qd + dt * k3v;
        q += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
        qd += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
        worst = std::max(worst, std::abs(energy(q, qd) - e0) / std::abs(e0));
      }
      return worst;
    };
    EXPECT_LT(run(true), 1e-6) << N << " segments";
    EXPECT_GT(run(false), 1e-2) << N << " segments: the swing is too slow for the velocity torques to matter, the test tells nothing";
  }
}

TEST(LimbDynamics, BulletsMotorsHoldTheLimbWithTheGravityTorques) {
  // A pose with every joint loaded and none at a limit: after 0.2 s at rest the motors' torques are
  // what holds the limb, G(q). Bullet's elbow turns the other way (π − θ), so its torque is −G_θ;
  // 1% covers the solver residual (tests/test_world.cpp, HoldingTorquesEqualStatics).
  // Every limb size: Bullet builds the n links from the same LimbModel.
  for (const int N : kSizes) {
    Scenario s;
    s.limb = default_limb(N);
    s.initial = joints({deg2rad(-30), deg2rad(70), deg2rad(40), deg2rad(30), deg2rad(-20)}).head(N);
    sim::World w(s);
    for (int n = 0; n < 200; ++n) w.step();
    const JointVec G = gravity_torque(s.limb, s.initial, s.world.gravity);
    const JointVec tau = w.applied_torque();
    ASSERT_EQ(tau.size(), N);
    for (int i = 0; i < N; ++i) EXPECT_NEAR(tau[i], G[i], 0.01 * std::abs(G[i])) << N << " segments, joint " << i;
  }
}

TEST(LimbDynamics, TurningTheWristAloneFollowsTheClosedForm) {
  // The wrist turns from −0.8 to 0.8 rad with the wrist point still, without gravity: then q̈0 =
  // q̈1 = 0, the wrist torque is M22 α̈ (M22 = I_hand + m_h (L_h/2)², constant; its velocity term
  // ½ ∂M22/∂α α̇² is 0) and, in the eq.-17 metric s = √γ0 α, the fastest profile is
  // v = min(c, √(2 a s)) with a = √γ0 τ_wrist / M22 — as long as shoulder and elbow can hold the
  // reaction, which at 80 and 50 N·m they can. A weak wrist (0.01 N·m: a ≈ 1.8 m/s², v ≈ 1.15 m/s at
  // the end of the 0.36 m path) keeps v below c everywhere, so the torque decides every point.
  LimbModel m;
  m.torque_limit = {80, 50, 0.01};
  const JointVec q0 = joints({deg2rad(-60), deg2rad(100), -0.8});
  std::vector<double> s;
  std::vector<JointVec> q;
  for (int k = 0; k <= 400; ++k) {
    JointVec qk = q0;
    qk[2] = -0.8 + 1.6 * k / 400;
    q.push_back(qk);
    s.push_back(std::sqrt(m.wrist_gamma0()) * (qk[2] + 0.8));
  }
  const double M22 = m.mass[2] * (3 * m.radius * m.radius + m.hand() * m.hand()) / 12 + m.mass[2] * m.hand() * m.hand() / 4;
  const double a = std::sqrt(m.wrist_gamma0()) * m.torque_limit[2] / M22;
  const std::vector<double> v = dynamic_speeds(m, s, q, m.c, 0.0, 0.0, false);
  ASSERT_EQ(v.size(), s.size());
  // From rest at a all the way: the path may end at speed (a contact), so nothing slows it.
  for (size_t k = 0; k < s.size(); ++k) {
    const double expect = std::min(m.c, std::sqrt(2 * a * s[k]));
    // The grid's finite differences at the ends are one-sided; 1e-6 relative is the bisection.
    EXPECT_NEAR(v[k], expect, 1e-5 + 1e-6 * expect) << "point " << k << " of " << s.size();
  }
  EXPECT_LT(v.back(), m.c) << "the wrist reaches c: the torque does not limit this test";
}

TEST(LimbDynamics, APathSlowsDownInTimeForATightBend) {
  // The wrist runs 15 cm along +x, then turns 90° to +z. At the corner the grid's finite
  // differences make the wrist's p'' about (ẑ − x̂)/Δ for the grid step Δ, so its acceleration
  // p'' x within ±A/√2 caps the speed there at about √(A Δ/√2) ≈ 0.84 m/s (Δ = 5 mm, A = 200 m/s²),
  // below c; the backward pass must slow the wrist before it, never harder than A allows.
  const LimbModel m;
  const double A = 200, step = 0.005;
  std::vector<double> s;
  std::vector<JointVec> q;
  const Vec2 start(0.25, -0.25);
  for (int k = 0; k <= 60; ++k) {
    const double d = k * step;
    const Vec2 x = d <= 0.15 ? Vec2(start + Vec2(d, 0)) : Vec2(start + Vec2(0.15, d - 0.15));
    q.push_back(inverse_kinematics(m, x, 0.0).q);
    s.push_back(d);
  }
  const std::vector<double> v = dynamic_speeds(m, s, q, m.c, 0.0, 9.81, false, A);
  ASSERT_EQ(v.size(), s.size());
  const size_t corner = 30;
  EXPECT_LT(v[corner], 0.5 * m.c);
  EXPECT_GT(v[corner - 6], 1.5 * v[corner]) << "the wrist never went faster than at the corner: nothing to slow for";
  for (size_t k = corner - 8; k < corner; ++k) EXPECT_GE(v[k] + 1e-9, v[k + 1]) << "speeding up into the corner at " << k;
  // Slowing along a straight run: the wrist's own acceleration (v_{k+1}² − v_k²)/(2Δ) is at least −A
  // (the other points and the torques may allow less, never more; 1e-3 relative: the bisection).
  for (size_t k = corner - 8; k + 1 < corner; ++k)
    EXPECT_GE((v[k + 1] * v[k + 1] - v[k] * v[k]) / (2 * step), -A * (1 + 1e-3)) << "at " << k;
}
