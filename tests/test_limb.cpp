// Limb model: FK∘IK identity, unreachable points, Jacobians vs finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "limbwave/limb.hpp"

using namespace limbwave;

namespace {
LimbModel default_limb() { return LimbModel{}; }
}  // namespace

TEST(Limb, ForwardKinematicsOfKnownPoses) {
  const LimbModel m = default_limb();
  // Straight arm along +x: elbow θ = π, wrist 0.
  LimbPose p = forward_kinematics(m, JointVec(0, kPi, 0));
  EXPECT_NEAR(p.elbow.x(), 0.30, 1e-15);
  EXPECT_NEAR(p.wrist.x(), 0.60, 1e-15);
  EXPECT_NEAR(p.tip.x(), 0.72, 1e-15);
  EXPECT_NEAR(p.tip.y(), 0.0, 1e-15);
  // Right-angle elbow: the forearm turns counter-clockwise (paper eq. 6: x_h = M(ρ − cos θ, sin θ)).
  p = forward_kinematics(m, JointVec(0, kPi / 2, 0));
  EXPECT_NEAR(p.wrist.x(), 0.30, 1e-15);
  EXPECT_NEAR(p.wrist.y(), 0.30, 1e-15);
  // Wrist bent +90° from a straight arm points the hand up (+z).
  p = forward_kinematics(m, JointVec(0, kPi, kPi / 2));
  EXPECT_NEAR(p.tip.x(), 0.60, 1e-15);
  EXPECT_NEAR(p.tip.y(), 0.12, 1e-15);
}

TEST(Limb, IkInvertsFkOnRandomConfigurations) {
  const LimbModel m = default_limb();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> sh(-kPi + 1e-6, kPi), el(1e-3, kPi - 1e-6), wr(m.wrist.lo, m.wrist.hi);
  for (int n = 0; n < 20000; ++n) {
    const JointVec q(sh(rng), el(rng), wr(rng));
    const LimbPose p = forward_kinematics(m, q);
    const IkResult ik = inverse_kinematics(m, p.wrist, q[2]);
    ASSERT_TRUE(ik.ok()) << ik_status_name(ik.status) << " q=" << q.transpose();
    // 1e-9 rad: acos near θ = π loses half the digits (√ε ≈ 1.5e-8 at worst); we stay 1e-3 away.
    EXPECT_NEAR(wrap_angle(ik.q[0] - q[0]), 0.0, 1e-9);
    EXPECT_NEAR(ik.q[1], q[1], 1e-9);
    EXPECT_EQ(ik.q[2], q[2]);
  }
}

TEST(Limb, UnreachablePointsAreStatusNotNaN) {
  const LimbModel m = default_limb();
  for (const Vec2& x : {Vec2(0.61, 0.0), Vec2(0.0, -0.7), Vec2(NAN, 0.1), Vec2(INFINITY, 0)}) {
    const IkResult ik = inverse_kinematics(m, x, 0.0);
    EXPECT_EQ(ik.status, IkStatus::outside_annulus) << x.transpose();
    EXPECT_TRUE(ik.q.allFinite());
  }
  LimbModel narrow = m;
  narrow.elbow = {deg2rad(30), deg2rad(150)};
  EXPECT_EQ(inverse_kinematics(narrow, Vec2(0.59, 0), 0).status, IkStatus::elbow_limit);
  EXPECT_EQ(inverse_kinematics(m, Vec2(0.5, 0), deg2rad(70)).status, IkStatus::wrist_limit);
  narrow = m;
  narrow.shoulder = {deg2rad(-90), deg2rad(90)};
  EXPECT_EQ(inverse_kinematics(narrow, Vec2(-0.5, 0.0), 0).status, IkStatus::shoulder_limit);
}

TEST(Limb, JacobiansMatchCentralDifferences) {
  const LimbModel m = default_limb();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  // Central differences with step 1e-6 have truncation error ~ |p'''| e²/6 ≈ 1e-13 (lengths < 1 m)
  // and rounding ~ ε/e ≈ 2e-10; 1e-8 bounds both with margin.
  const double e = 1e-6, tol = 1e-8;
  for (int n = 0; n < 200; ++n) {
    const JointVec q(u(rng), std::abs(u(rng)), u(rng) / 3);
    const Eigen::Matrix3d Jh = jacobian_handspace(m, q);
    const Eigen::Matrix<double, 2, 3> Jt = jacobian_tip(m, q);
    for (int j = 0; j < 3; ++j) {
      JointVec qp = q, qm = q;
      qp[j] += e;
      qm[j] -= e;
      const LimbPose a = forward_kinematics(m, qp), b = forward_kinematics(m, qm);
      const Vec2 dw = (a.wrist - b.wrist) / (2 * e), dt = (a.tip - b.tip) / (2 * e);
      EXPECT_NEAR(Jh(0, j), dw.x(), tol);
      EXPECT_NEAR(Jh(1, j), dw.y(), tol);
      EXPECT_NEAR(Jh(2, j), j == 2 ? 1.0 : 0.0, 0.0);
      EXPECT_NEAR(Jt(0, j), dt.x(), tol);
      EXPECT_NEAR(Jt(1, j), dt.y(), tol);
      // A point half-way along the forearm.
      const Eigen::Matrix<double, 2, 3> Jm = jacobian_point(m, q, Segment::forearm, 0.15);
      const Vec2 pa = a.elbow + 0.5 * (a.wrist - a.elbow), pb = b.elbow + 0.5 * (b.wrist - b.elbow);
      EXPECT_NEAR(Jm(0, j), (pa - pb).x() / (2 * e), tol);
      EXPECT_NEAR(Jm(1, j), (pa - pb).y() / (2 * e), tol);
    }
  }
}

TEST(Limb, WrapAngle) {
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(wrap_angle(-5.0), -5.0 + 2 * kPi, 1e-15);
}

TEST(Limb, ModelCheckNamesTheProblem) {
  LimbModel m;
  EXPECT_EQ(m.check(), "");
  m.radius = -1;
  EXPECT_NE(m.check().find("radius"), std::string::npos);
  m = LimbModel{};
  m.elbow = {0, deg2rad(190)};
  EXPECT_NE(m.check().find("elbow"), std::string::npos);
}
