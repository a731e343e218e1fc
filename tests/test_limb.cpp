// Limb model: FK∘IK identity, unreachable points, Jacobians vs finite differences, limbs of 2 to 5
// segments, and the joint vector's arithmetic against the fixed 3-vectors it replaced.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include "limbwave/limb.hpp"

using namespace limbwave;

namespace {
// A pose within the limits of every joint of m, drawn joint by joint.
JointVec random_pose(const LimbModel& m, std::mt19937_64& rng) {
  JointVec q(m.segments);
  for (int k = 0; k < m.segments; ++k) {
    const JointLimits& l = m.limits[static_cast<size_t>(k)];
    q[k] = std::uniform_real_distribution<double>(l.lo, l.hi)(rng);
  }
  return q;
}
double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

TEST(Limb, ForwardKinematicsOfKnownPoses) {
  const LimbModel m = default_limb(3);
  // Straight arm along +x: elbow θ = π, wrist 0.
  LimbPose p = forward_kinematics(m, joints({0, kPi, 0}));
  EXPECT_NEAR(p.elbow.x(), 0.30, 1e-15);
  EXPECT_NEAR(p.wrist.x(), 0.60, 1e-15);
  EXPECT_NEAR(p.tip.x(), 0.72, 1e-15);
  EXPECT_NEAR(p.tip.y(), 0.0, 1e-15);
  // Right-angle elbow: the forearm turns counter-clockwise (paper eq. 6: x_h = M(ρ − cos θ, sin θ)).
  p = forward_kinematics(m, joints({0, kPi / 2, 0}));
  EXPECT_NEAR(p.wrist.x(), 0.30, 1e-15);
  EXPECT_NEAR(p.wrist.y(), 0.30, 1e-15);
  // Wrist bent +90° from a straight arm points the hand up (+z).
  p = forward_kinematics(m, joints({0, kPi, kPi / 2}));
  EXPECT_NEAR(p.tip.x(), 0.60, 1e-15);
  EXPECT_NEAR(p.tip.y(), 0.12, 1e-15);
}

TEST(Limb, IkInvertsFkOnRandomConfigurations) {
  const LimbModel m = default_limb(3);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> sh(-kPi + 1e-6, kPi), el(1e-3, kPi - 1e-6), wr(m.wrist().lo, m.wrist().hi);
  for (int n = 0; n < 20000; ++n) {
    const JointVec q = joints({sh(rng), el(rng), wr(rng)});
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
  const LimbModel m = default_limb(3);
  for (const Vec2& x : {Vec2(0.61, 0.0), Vec2(0.0, -0.7), Vec2(NAN, 0.1), Vec2(INFINITY, 0)}) {
    const IkResult ik = inverse_kinematics(m, x, 0.0);
    EXPECT_EQ(ik.status, IkStatus::outside_annulus) << x.transpose();
    EXPECT_TRUE(ik.q.allFinite());
  }
  LimbModel narrow = m;
  narrow.limits[1] = {deg2rad(30), deg2rad(150)};
  EXPECT_EQ(inverse_kinematics(narrow, Vec2(0.59, 0), 0).status, IkStatus::elbow_limit);
  EXPECT_EQ(inverse_kinematics(m, Vec2(0.5, 0), deg2rad(70)).status, IkStatus::wrist_limit);
  narrow = m;
  narrow.limits[0] = {deg2rad(-90), deg2rad(90)};
  EXPECT_EQ(inverse_kinematics(narrow, Vec2(-0.5, 0.0), 0).status, IkStatus::shoulder_limit);
}

TEST(Limb, JacobiansMatchCentralDifferences) {
  const LimbModel m = default_limb(3);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  // Central differences with step 1e-6 have truncation error ~ |p'''| e²/6 ≈ 1e-13 (lengths < 1 m)
  // and rounding ~ ε/e ≈ 2e-10; 1e-8 bounds both with margin.
  const double e = 1e-6, tol = 1e-8;
  for (int n = 0; n < 200; ++n) {
    const JointVec q = joints({u(rng), std::abs(u(rng)), u(rng) / 3});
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
  m.limits[1] = {0, deg2rad(190)};
  EXPECT_NE(m.check().find("elbow"), std::string::npos);
}

TEST(LimbN, TheDefaultLimbsAreTheReferenceArmWithItsHandSplit) {
  // n = 3 is LimbModel{}; n = 2 drops the hand; 4 and 5 share the hand's 0.12 m and 0.25 kg.
  const LimbModel ref;
  for (int n = 2; n <= kMaxSegments; ++n) {
    const LimbModel m = default_limb(n);
    EXPECT_EQ(m.check(), "") << n;
    EXPECT_EQ(m.segments, n);
    EXPECT_EQ(m.upper_arm(), ref.upper_arm());
    EXPECT_EQ(m.forearm(), ref.forearm());
    double len = 0, mass = 0;
    for (int k = 2; k < n; ++k) {
      len += m.length[static_cast<size_t>(k)];
      mass += m.mass[static_cast<size_t>(k)];
    }
    EXPECT_NEAR(len, n == 2 ? 0.0 : 0.12, 1e-15) << n;
    EXPECT_NEAR(mass, n == 2 ? 0.0 : 0.25, 1e-15) << n;
    EXPECT_NEAR(m.workspace_radius(), n == 2 ? 0.6 : 0.72, 1e-15) << n;
  }
  EXPECT_EQ(default_limb(3).hand(), ref.hand());
  EXPECT_EQ(default_limb(2).hand(), 0.0);
}

TEST(LimbN, ForwardKinematicsChainsEverySegment) {
  // The definition of the joints, checked on the points FK returns: each segment is as long as the
  // model says, the elbow's interior angle is q1, and each distal joint k turns segment k by q_k
  // from the direction of segment k − 1. Tolerances: a few ulps of the 0.72 m arm.
  for (int n = 2; n <= kMaxSegments; ++n) {
    const LimbModel m = default_limb(n);
    std::mt19937_64 rng(static_cast<uint64_t>(n));
    for (int it = 0; it < 500; ++it) {
      const JointVec q = random_pose(m, rng);
      const LimbPose p = forward_kinematics(m, q);
      ASSERT_EQ(p.segments, n);
      EXPECT_EQ(p.point[0], Vec2::Zero());
      for (int k = 0; k < n; ++k) EXPECT_NEAR((p.point[k + 1] - p.point[k]).norm(), m.length[static_cast<size_t>(k)], 1e-15);
      const Vec2 to_shoulder = p.point[0] - p.point[1], to_wrist = p.point[2] - p.point[1];
      EXPECT_NEAR(std::atan2(std::abs(cross(to_shoulder, to_wrist)), to_shoulder.dot(to_wrist)), q[1], 1e-12);
      for (int k = 2; k < n; ++k) {
        const Vec2 a = p.point[k] - p.point[k - 1], b = p.point[k + 1] - p.point[k];
        EXPECT_NEAR(std::atan2(cross(a, b), a.dot(b)), q[k], 1e-12) << n << " segments, joint " << k;
      }
      EXPECT_EQ(p.wrist, p.point[2]);
      EXPECT_EQ(p.tip, p.point[static_cast<size_t>(n)]);
      EXPECT_EQ(p.elbow, p.point[1]);
    }
  }
}

TEST(LimbN, JacobiansAreTheDerivativesOfForwardKinematics) {
  // Every segment's midpoint and end, against central differences of FK (h = 1e-6 rad: truncation
  // ~1e-13 m/rad, rounding ~1e-10 m/rad, so 1e-8).
  for (int n = 2; n <= kMaxSegments; ++n) {
    const LimbModel m = default_limb(n);
    std::mt19937_64 rng(100 + static_cast<uint64_t>(n));
    for (int it = 0; it < 50; ++it) {
      const JointVec q = random_pose(m, rng);
      for (int k = 0; k < n; ++k) {
        for (const double frac : {0.5, 1.0}) {
          const double s = frac * m.length[static_cast<size_t>(k)];
          const PointJacobian J = jacobian_point(m, q, static_cast<Segment>(k), s);
          ASSERT_EQ(J.cols(), n);
          const auto point = [&](const JointVec& x) {
            const auto ab = forward_kinematics(m, x).segment(k);
            return Vec2(ab[0] + frac * (ab[1] - ab[0]));
          };
          for (int j = 0; j < n; ++j) {
            JointVec a = q, b = q;
            a[j] += 1e-6;
            b[j] -= 1e-6;
            const Vec2 d = (point(a) - point(b)) / 2e-6;
            EXPECT_NEAR((J.col(j) - d).norm(), 0.0, 1e-8) << n << " segments, segment " << k << ", joint " << j;
          }
        }
      }
      EXPECT_EQ(jacobian_tip(m, q), jacobian_point(m, q, static_cast<Segment>(n - 1), m.length[static_cast<size_t>(n - 1)]));
    }
  }
}

TEST(LimbN, InverseKinematicsOfTheWristAndTheDistalAngles) {
  // H_n's point (the wrist, the n − 2 distal angles) back to the joints FK came from (to 1e-9 rad:
  // the 3-segment IK's accuracy), and a distal angle past its limit says so.
  for (int n = 2; n <= kMaxSegments; ++n) {
    const LimbModel m = default_limb(n);
    std::mt19937_64 rng(200 + static_cast<uint64_t>(n));
    for (int it = 0; it < 500; ++it) {
      const JointVec q = random_pose(m, rng);
      const IkResult ik = inverse_kinematics(m, forward_kinematics(m, q).wrist, q.tail(n - 2));
      ASSERT_TRUE(ik.ok()) << ik_status_name(ik.status);
      ASSERT_EQ(ik.q.size(), n);
      EXPECT_NEAR(wrap_angle(ik.q[0] - q[0]), 0.0, 1e-9);
      for (int k = 1; k < n; ++k) EXPECT_NEAR(ik.q[k], q[k], 1e-9) << n << " segments, joint " << k;
    }
  }
  const LimbModel m4 = default_limb(4);
  EXPECT_EQ(inverse_kinematics(m4, Vec2(0.4, 0.1), joints({0.0, deg2rad(100)})).status, IkStatus::wrist_limit);
}

TEST(LimbN, ModelCheckNamesTheSegment) {
  LimbModel m = default_limb(4);
  m.segments = 6;
  EXPECT_NE(m.check().find("2 to 5 segments (got 6)"), std::string::npos) << m.check();
  m.segments = 1;
  EXPECT_NE(m.check().find("(got 1)"), std::string::npos) << m.check();
  m = default_limb(4);
  m.length[3] = 0;
  EXPECT_NE(m.check().find("finger length must be > 0"), std::string::npos) << m.check();
  m = default_limb(5);
  m.gamma0[4] = 0;
  EXPECT_NE(m.check().find("finger joint gamma0 must be > 0"), std::string::npos) << m.check();
  m = default_limb(2);
  m.length[2] = 0;  // no hand: its entries are not the limb's
  m.mass[2] = -1;
  EXPECT_EQ(m.check(), "");
}

TEST(LimbN, JointVectorsComputeLikeTheFixedVectorsTheyReplaced) {
  // limb.hpp's kJointCapacity: the planner's results for 3-segment limbs may not change by a bit
  // now that joint vectors have a run-time size. Sums, norms, dot products and the fixed 3×3 (and
  // 2×3) products by a joint vector, for vectors wherever they live (here at an 8-byte offset in
  // a struct, where an unaligned vector once summed in another order), against Vector3d.
  struct Holder {
    double pad;
    JointVec v, w;
  };
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3, 3);
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  for (int it = 0; it < 20000; ++it) {
    const Vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    Holder h{0.0, joints({a[0], a[1], a[2]}), joints({b[0], b[1], b[2]})};
    ASSERT_EQ(bits(h.v.sum()), bits(a.sum()));
    ASSERT_EQ(bits(h.v.norm()), bits(a.norm()));
    ASSERT_EQ(bits(h.v.squaredNorm()), bits(a.squaredNorm()));
    ASSERT_EQ(bits(h.v.dot(h.w)), bits(a.dot(b)));
    ASSERT_EQ(bits((h.v - h.w).norm()), bits((a - b).norm()));
    Eigen::Matrix3d M;
    Eigen::Matrix<double, 2, 3> J;
    for (int i = 0; i < 9; ++i) M(i) = u(rng);
    for (int i = 0; i < 6; ++i) J(i) = u(rng);
    const Vec3 Ma = M * a, Mv = M * h.v;
    const Vec2 Ja = J * a, Jv = PointJacobian(J) * h.v;
    for (int i = 0; i < 3; ++i) ASSERT_EQ(bits(Ma[i]), bits(Mv[i]));
    for (int i = 0; i < 2; ++i) ASSERT_EQ(bits(Ja[i]), bits(Jv[i]));
    const JointVec Mm = multiply(JointMatrix(M), h.v);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(bits(Ma[i]), bits(Mm[i]));
  }
}
