// The Bullet world: double precision (free fall against the exact discrete closed form), the joint
// sign convention (Bullet's link transforms against limbwave::forward_kinematics), motors against
// gravity and their torque limits, joint limits, velocity tracking, contact events, scripted
// (kinematic) motion, the rigid wrist, shapes at their true size, and determinism within and
// across processes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/world.hpp"

using namespace limbwave;
using namespace limbwave::sim;

namespace {

const std::string kFig2 = LIMBWAVE_SOURCE_DIR "/assets/scenarios/fig2_falling_ball.yaml";

Object ball(const Vec2& at, double radius = 0.03) {
  Object o;
  o.name = "ball";
  o.role = Role::target;
  o.shape.type = ShapeType::sphere;
  o.shape.radius = radius;
  o.motion.type = MotionType::dynamic;
  o.motion.position = at;
  o.mass = 0.05;
  return o;
}

Scenario limb_only(const JointVec& initial = joints({deg2rad(-60), deg2rad(100), 0})) {
  Scenario s;
  s.initial = initial;
  return s;
}

std::string vec(const Vec2& v) {
  std::ostringstream o;
  o << std::setprecision(10) << "(" << v.x() << ", " << v.y() << ")";
  return o.str();
}

// Everything a failing assertion should show about the world now.
std::string dump(const sim::World& w) {
  std::ostringstream o;
  o << std::setprecision(10) << "t=" << w.time() << " step " << w.steps() << "\n  q=" << w.q().transpose()
    << "\n  qd=" << w.qd().transpose() << "\n  torque=" << w.applied_torque().transpose();
  for (size_t i = 0; i < w.scenario().objects.size(); ++i) {
    const ObjectState st = w.object(static_cast<int>(i));
    o << "\n  object " << i << ": p=" << vec(st.position) << " angle=" << st.angle << " v=" << vec(st.velocity)
      << " w=" << st.angular_velocity;
  }
  for (const ContactEvent& c : w.contacts())
    o << "\n  contact link " << c.link << " object " << c.object << " target " << c.target << " impulse "
      << c.impulse << " distance " << c.distance << " at " << vec(c.point);
  return o.str();
}

// Steps until the first limb contact (or `max_steps`); returns it, link −1 if none.
ContactEvent first_limb_contact(sim::World& w, int max_steps) {
  for (int n = 0; n < max_steps; ++n) {
    w.step();
    for (const ContactEvent& c : w.contacts())
      if (c.link >= 0) return c;
  }
  return {};
}

double angle_diff(double a, double b) { return wrap_angle(a - b); }

}  // namespace

// ---- precision ------------------------------------------------------------------------------

TEST(WorldPrecision, FreeFallMatchesTheSemiImplicitEulerClosedForm) {
  Scenario s = limb_only();
  s.world.ground_z = -100;               // nothing to hit in 1 s (a 4.9 m fall)
  s.objects.push_back(ball({5.0, 0.0}));  // 4.3 m beyond the limb's reach
  sim::World w(s);
  const double g = s.world.gravity, dt = 1.0 / s.world.physics_rate, z0 = 0.0;
  for (int n = 1; n <= 1000; ++n) {
    w.step();
    ASSERT_TRUE(w.contacts().empty()) << dump(w);
    if (n != 300 && n != 1000) continue;
    const double t = n * dt;
    const ObjectState st = w.object(0);
    // Bullet integrates v_{n+1} = v_n − g dt, z_{n+1} = z_n + v_{n+1} dt, hence exactly
    // v_n = −g n dt and z_n = z0 − g dt² n(n+1)/2. Double rounding over n ≤ 1000 steps stays
    // below ~1e-13 relative; 1e-9 leaves margin yet a float build (float(1e-3) alone is off by
    // 5e-8, every sum by ~6e-8) fails by orders of magnitude.
    const double fall_discrete = g * dt * dt * n * (n + 1) / 2;
    const double v_discrete = -g * n * dt;
    EXPECT_NEAR(st.position.y(), z0 - fall_discrete, 1e-9 * fall_discrete) << "n=" << n << "\n" << dump(w);
    EXPECT_NEAR(st.velocity.y(), v_discrete, 1e-9 * std::abs(v_discrete)) << "n=" << n << "\n" << dump(w);
    EXPECT_EQ(st.position.x(), 5.0) << dump(w);  // no force along x, not one ulp of drift
    EXPECT_EQ(st.velocity.x(), 0.0) << dump(w);
    // Against the continuous motion: v is exact (constant acceleration), z lags by exactly the
    // first-order discretisation error g t dt / 2 (1.5 mm at 0.3 s, 4.9 mm at 1 s), and by no more.
    const double z_cont = z0 - g * t * t / 2, v_cont = -g * t, disc = g * t * dt / 2;
    EXPECT_NEAR(st.velocity.y(), v_cont, 1e-9 * std::abs(v_cont)) << dump(w);  // well inside 1e-6
    EXPECT_LE(std::abs(st.position.y() - z_cont), disc * (1 + 1e-9)) << dump(w);
    EXPECT_NEAR(z_cont - st.position.y(), disc, 1e-9 * (g * t * t / 2)) << dump(w);
    std::printf("free fall n=%d: z error vs discrete %.3g m (rel %.3g), v error %.3g m/s; z - continuous %.6g m\n",
                n, st.position.y() - (z0 - fall_discrete), (st.position.y() - (z0 - fall_discrete)) / fall_discrete,
                st.velocity.y() - v_discrete, st.position.y() - z_cont);
  }
  EXPECT_EQ(w.steps(), 1000);
  EXPECT_DOUBLE_EQ(w.time(), 1.0);
}

// ---- sign convention ------------------------------------------------------------------------

TEST(WorldKinematics, BulletLinkTransformsEqualForwardKinematics) {
  const std::vector<JointVec> poses = {
      joints({deg2rad(-60), deg2rad(100), 0}),           // the default start
      joints({0, kPi, 0}),                               // straight along +x
      joints({deg2rad(90), deg2rad(180), 0}),            // straight up: the elbow must be at +z
      joints({deg2rad(30), deg2rad(45), deg2rad(-50)}),  // elbow θ < 90°, negative wrist
      joints({deg2rad(-150), deg2rad(70), deg2rad(55)}),
      joints({deg2rad(170), deg2rad(10), deg2rad(-60)}),
  };
  for (const JointVec& q0 : poses) {
    Scenario s = limb_only(q0);
    sim::World w(s);
    for (int n = 0; n <= 50; ++n) {
      if (n > 0) w.step();  // also while moving (gravity, the motors pulling back)
      const JointVec q = w.q();
      if (n == 0) {
        EXPECT_LT((q - q0).norm(), 1e-12) << dump(w);  // q() reads back what was set
      }
      const LimbPose fk = forward_kinematics(s.limb, q), bt = w.link_pose();
      // Both are a few products of doubles of magnitude ≤ 1: 1e-9 m is ~1e6 ulps of slack, while a
      // flipped axis or an elbow read as θ instead of π − θ is off by centimetres.
      const double tol = 1e-9;
      EXPECT_LT((bt.shoulder - fk.shoulder).norm(), tol) << dump(w);
      EXPECT_LT((bt.elbow - fk.elbow).norm(), tol) << "pose " << q0.transpose() << "\n" << dump(w);
      EXPECT_LT((bt.wrist - fk.wrist).norm(), tol) << "pose " << q0.transpose() << "\n" << dump(w);
      EXPECT_LT((bt.tip - fk.tip).norm(), tol) << "pose " << q0.transpose() << "\n" << dump(w);
      EXPECT_LT(std::abs(angle_diff(bt.upper_angle, fk.upper_angle)), tol) << dump(w);
      EXPECT_LT(std::abs(angle_diff(bt.forearm_angle, fk.forearm_angle)), tol) << dump(w);
      EXPECT_LT(std::abs(angle_diff(bt.hand_angle, fk.hand_angle)), tol) << dump(w);
      if (n == 0) {
        // Against the requested pose itself, so a convention error shared by q() and the
        // transforms cannot cancel.
        const LimbPose want = forward_kinematics(s.limb, q0);
        EXPECT_LT((bt.tip - want.tip).norm(), tol) << "pose " << q0.transpose() << "\n" << dump(w);
        EXPECT_LT((bt.elbow - want.elbow).norm(), tol) << "pose " << q0.transpose() << "\n" << dump(w);
      }
    }
  }
  // A hand-checked point: straight up, the elbow is at (0, +0.30) and the tip at (0, +0.72).
  sim::World up(limb_only(joints({kPi / 2, kPi, 0})));
  EXPECT_LT((up.link_pose().elbow - Vec2(0, 0.30)).norm(), 1e-12);
  EXPECT_LT((up.link_pose().tip - Vec2(0, 0.72)).norm(), 1e-12);
}

TEST(WorldKinematics, LimbsOfTwoToFiveLinksAreTheirForwardKinematics) {
  // The world builds one link per segment: Bullet's link transforms against forward_kinematics,
  // at rest and while gravity and the motors move the links (tolerance as above), and the fingers
  // of a curled hand where the joints put them.
  for (int n = 2; n <= kMaxSegments; ++n) {
    Scenario s;
    s.limb = default_limb(n);
    s.initial = joints({deg2rad(-40), deg2rad(120), deg2rad(35), deg2rad(-50), deg2rad(60)}).head(n);
    sim::World w(s);
    for (int step = 0; step <= 50; ++step) {
      if (step > 0) w.step();
      const JointVec q = w.q();
      ASSERT_EQ(q.size(), n);
      ASSERT_EQ(w.qd().size(), n);
      ASSERT_EQ(w.applied_torque().size(), n);
      if (step == 0) {
        EXPECT_LT((q - s.initial).norm(), 1e-12) << dump(w);
      }
      const LimbPose fk = forward_kinematics(s.limb, q), bt = w.link_pose();
      ASSERT_EQ(bt.segments, n);
      for (int k = 0; k <= n; ++k) {
        EXPECT_LT((bt.point[k] - fk.point[k]).norm(), 1e-9) << n << " links, point " << k << "\n" << dump(w);
      }
      for (int k = 0; k < n; ++k) {
        EXPECT_LT(std::abs(angle_diff(bt.angle[k], fk.angle[k])), 1e-9) << n << " links, segment " << k;
      }
    }
    // The motors hold the pose: after 0.05 s no joint is more than 1 mrad from its target (the
    // holding error of HorizontalArmHoldsAgainstGravity's 3 links is ~1e-4 rad).
    EXPECT_LT((w.q() - s.initial).cwiseAbs().maxCoeff(), 1e-3) << dump(w);
  }
  // Joint targets of the wrong length are refused, naming both counts.
  Scenario s4;
  s4.limb = default_limb(4);
  s4.initial = joints({deg2rad(-60), deg2rad(100), 0, 0});
  sim::World w4(s4);
  try {
    w4.set_joint_targets(joints({0, 1, 0}), joints({0, 0, 0}));
    ADD_FAILURE() << "3 targets for 4 joints were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the limb has 4"), std::string::npos) << e.what();
  }
  Scenario bad = s4;
  bad.initial = joints({0, 1, 0});
  EXPECT_THROW(sim::World{bad}, std::invalid_argument);
}

// ---- motors ---------------------------------------------------------------------------------

TEST(WorldMotors, HorizontalArmHoldsAgainstGravity) {
  const JointVec q0 = joints({0, kPi, 0});
  sim::World w(limb_only(q0));
  double worst = 0;
  for (int n = 0; n < 1000; ++n) {
    w.step();
    worst = std::max(worst, (w.q() - q0).cwiseAbs().maxCoeff());
  }
  // The motor is a velocity constraint (target kp·error/dt) solved inside the step, so gravity is
  // cancelled in the same step it acts; what remains is the residual of the sequential-impulse
  // solver on three coupled joints (measured ~1e-10 rad with the world's 100 sweeps; Bullet's
  // default 10 left 6e-5 rad). 1e-5 rad (0.0006°, 7 µm at the tip) is far below anything the
  // planner resolves and still fails a motor that merely slows the fall.
  EXPECT_LT(worst, 1e-5) << dump(w);
  std::printf("horizontal hold: worst joint deviation %.3g rad over 1 s\n", worst);
  // The shoulder and wrist carry the outstretched arm's weight, g · Σ m · lever (1% covers the
  // solver residual). The elbow is not checked here: θ = π is its stop, which takes part of the load.
  const double g = 9.81;
  EXPECT_NEAR(w.applied_torque()[0], g * (1.2 * 0.15 + 0.8 * 0.45 + 0.25 * 0.66), 0.07) << dump(w);
  EXPECT_NEAR(w.applied_torque()[2], g * 0.25 * 0.06, 0.0015) << dump(w);
}

TEST(WorldMotors, HoldingTorquesEqualStatics) {
  // Upper arm straight up, forearm and hand pointing to −x: every joint carries a known load and
  // no joint is at a limit. Gravity turns the forearm and hand counter-clockwise about the
  // shoulder, elbow and wrist, so the motors push clockwise; on θ (the interior angle, θ = π − the
  // Bullet angle) the elbow's sign flips.
  const JointVec q0 = joints({kPi / 2, kPi / 2, 0});
  sim::World w(limb_only(q0));
  for (int n = 0; n < 200; ++n) w.step();
  const double g = 9.81, elbow = g * (0.8 * 0.15 + 0.25 * 0.36);
  const JointVec expect = joints({-elbow, elbow, -g * 0.25 * 0.06});
  const JointVec tau = w.applied_torque();
  for (int i = 0; i < 3; ++i)  // at rest the motor carries exactly the weight; 1% covers the residual
    EXPECT_NEAR(tau[i], expect[i], 0.01 * std::abs(expect[i])) << "joint " << i << "\n" << dump(w);
  EXPECT_LT((w.q() - q0).cwiseAbs().maxCoeff(), 1e-5) << dump(w);
}

TEST(WorldMotors, TooWeakMotorsSagAndNeverExceedTheirLimit) {
  Scenario s = limb_only(joints({0, kPi, 0}));
  s.limb.torque_limit = {0.1, 0.1, 0.1};  // the shoulder needs 6.9 N·m to hold
  sim::World w(s);
  double peak = 0;
  for (int n = 0; n < 1000; ++n) {
    w.step();
    peak = std::max(peak, w.applied_torque().cwiseAbs().maxCoeff());
  }
  // The arm falls: the shoulder goes well below horizontal (free swing would pass −90° in ~0.5 s).
  EXPECT_LT(w.q()[0], -0.5) << dump(w);
  // The clamp is the motor's max impulse, 0.1 N·m · dt; relative 1e-9 is rounding of impulse / dt.
  EXPECT_LE(peak, 0.1 * (1 + 1e-9)) << dump(w);
  EXPECT_GT(peak, 0.099) << dump(w);  // ...and it is used: the motor pushes at its limit
}

TEST(WorldMotors, ConstantVelocityShoulderSweepIsTracked) {
  const JointVec q0 = joints({deg2rad(-60), deg2rad(100), 0});
  Scenario s = limb_only(q0);
  sim::World w(s);
  const double omega = 2.0;  // rad/s, a brisk sweep (−60° to −3° in 0.5 s)
  const int per_control = s.steps_per_control();
  double worst = 0, worst_other = 0, worst_speed = 0;
  for (int n = 0; n < 500; ++n) {
    if (n % per_control == 0) {
      // What a controller does at 100 Hz: the pose wanted now, and the speed to keep.
      const double t = w.time();
      w.set_joint_targets(joints({q0[0] + omega * t, q0[1], q0[2]}), joints({omega, 0, 0}));
    }
    w.step();
    const double want = q0[0] + omega * w.time();
    // After the start-up transient: from rest to 2 rad/s at the 80 N·m limit takes ~8 ms, and the
    // lag left then decays by 1 − kp = 0.7 per step; 50 ms is ample.
    if (w.time() > 0.05) {
      worst = std::max(worst, std::abs(w.q()[0] - want));
      worst_speed = std::max(worst_speed, std::abs(w.qd()[0] - omega));
      worst_other = std::max(worst_other, std::max(std::abs(w.q()[1] - q0[1]), std::abs(w.q()[2] - q0[2])));
    }
  }
  // The position target moves on at the velocity target between commands (world.hpp), so a
  // sweep the torque can follow is tracked with no steady lag: the error left is the solver
  // residual (measured ~1e-9 rad). 1e-4 rad (0.006°) documents "no lag"; a held target (the
  // alternative) swung the shoulder ±0.013 rad at ±80 N·m every control period.
  EXPECT_LT(worst, 1e-4) << dump(w);
  EXPECT_LT(worst_speed, 1e-2) << dump(w);
  EXPECT_LT(worst_other, 1e-4) << dump(w);  // the other joints hold while the shoulder swings them
  std::printf("sweep at %.1f rad/s: worst shoulder error %.3g rad, speed error %.3g rad/s, other joints %.3g rad\n",
              omega, worst, worst_speed, worst_other);
}

TEST(WorldMotors, TargetsMoveOnAtTheirVelocityUntilTheNextCommand) {
  const JointVec q0 = joints({deg2rad(-60), deg2rad(100), 0});
  sim::World w(limb_only(q0));
  w.set_joint_targets(q0, joints({0, 0, 1.0}));  // once: the wrist keeps turning at 1 rad/s
  for (int n = 0; n < 300; ++n) w.step();
  // 0.3 s at 1 rad/s, minus the ~3 ms start-up lag of the 8 N·m wrist: within 0.01 rad.
  EXPECT_NEAR(w.q()[2], 0.3, 0.01) << dump(w);
  EXPECT_NEAR(w.qd()[2], 1.0, 1e-3) << dump(w);
}

TEST(WorldMotors, NoHiddenDampingAFreeShoulderSwingsBackToItsHeight) {
  // Shoulder motor off (torque limit 0), elbow and wrist held straight: a rigid pendulum released
  // horizontal swings through the bottom and up to the other horizontal, θ = −π. Semi-implicit
  // Euler at 1 kHz keeps the energy to ~1e-6 rad of amplitude (measured 2.6e-6); Bullet's default
  // damping of 0.04 falls 0.1 rad short. Tolerance 1e-4 rad: between the two.
  Scenario s = limb_only(joints({0, kPi, 0}));
  s.limb.torque_limit = {0, 50, 8};
  auto lowest = [](const Scenario& sc) {
    sim::World w(sc);
    double low = 0;
    for (int n = 0; n < 1500 && !(w.time() > 0.5 && w.qd()[0] > 0); ++n) {  // until it turns back
      w.step();
      low = std::min(low, w.q()[0]);
    }
    return low;
  };
  EXPECT_NEAR(lowest(s), -kPi, 1e-4);
  s.physics.joint_damping = 0.04;  // and the configured damping is the one applied
  EXPECT_GT(lowest(s), -kPi + 0.05);
}

// ---- joint limits ---------------------------------------------------------------------------

TEST(WorldLimits, ElbowCommandedPastItsLimitStopsThere) {
  Scenario s = limb_only(joints({0, deg2rad(120), 0}));
  s.limb.limits[1] = {deg2rad(20), deg2rad(160)};
  for (const double target : {deg2rad(200), deg2rad(-40)}) {
    sim::World w(s);
    w.set_joint_targets(joints({0, target, 0}), JointVec::Zero(3));
    const double bound = target > 1 ? s.limb.elbow().hi : s.limb.elbow().lo;
    double worst = 0;
    for (int n = 0; n < 1000; ++n) {
      w.step();
      worst = std::max(worst, target > 1 ? w.q()[1] - bound : bound - w.q()[1]);
    }
    // The joint arrives at ~45 rad/s (the full 50 N·m motor behind it). The world's limit is
    // speculative: it lets the joint close the gap within a step but not cross it, so what is
    // left is the solver residual (measured ~1e-11 rad). Bullet's own limit constraint, which
    // only acts once the limit is passed, overshot by 0.85° here. Tolerance 1e-6 rad.
    EXPECT_LT(worst, 1e-6) << "target " << rad2deg(target) << "°\n" << dump(w);
    EXPECT_NEAR(w.q()[1], bound, 1e-6) << dump(w);  // and it really went there
    std::printf("elbow limit %.0f deg: worst overshoot %.3g rad\n", rad2deg(bound), worst);
  }
}

TEST(WorldLimits, WristLimitHolds) {
  Scenario s = limb_only(joints({0, kPi, 0}));
  sim::World w(s);
  w.set_joint_targets(joints({0, kPi, deg2rad(120)}), JointVec::Zero(3));
  double worst = 0;
  for (int n = 0; n < 500; ++n) {
    w.step();
    worst = std::max(worst, w.q()[2] - s.limb.wrist().hi);
  }
  EXPECT_LT(worst, 1e-6) << dump(w);  // as for the elbow
  EXPECT_NEAR(w.q()[2], s.limb.wrist().hi, 1e-6) << dump(w);
}

// ---- contacts -------------------------------------------------------------------------------

TEST(WorldContacts, BallOnTheHandTouchesLinkTwo) {
  Scenario s = limb_only();
  const LimbPose p = forward_kinematics(s.limb, s.initial);
  const Vec2 hand_mid = (p.wrist + p.tip) / 2;  // (0.488, −0.137): only the hand is below it
  s.objects.push_back(ball(hand_mid + Vec2(0, 0.15)));
  sim::World w(s);
  const ContactEvent c = first_limb_contact(w, 400);
  EXPECT_EQ(c.link, 2) << dump(w);
  EXPECT_EQ(c.object, 0) << dump(w);
  EXPECT_EQ(c.target, -1);
  // It touches where it should: on the hand's upper surface, near its middle (the point is the
  // midpoint of the witness points; 1 cm covers the ball's 1 m/s × 1 ms travel and the hand's slope).
  EXPECT_LT((c.point - hand_mid).norm(), s.limb.radius + 0.01) << dump(w);
  EXPECT_LE(c.distance, kContactDistance) << dump(w);
  // Drop height 0.15 m minus the radii (0.045 m) over the hand's tilted surface: ~0.14 s.
  EXPECT_NEAR(w.time(), std::sqrt(2 * (0.15 - 0.045 / std::cos(deg2rad(20))) / 9.81), 0.01) << dump(w);
  // The solver pushes back within a few steps: an impulse shows up.
  double impulse = c.impulse;
  for (int n = 0; n < 5 && impulse == 0; ++n) {
    w.step();
    for (const ContactEvent& e : w.contacts())
      if (e.link == 2 && e.object == 0) impulse = std::max(impulse, e.impulse);
  }
  EXPECT_GT(impulse, 0) << dump(w);
}

TEST(WorldContacts, BallOnTheForearmTouchesLinkOne) {
  Scenario s = limb_only();
  const LimbPose p = forward_kinematics(s.limb, s.initial);
  const Vec2 fore_mid = (p.elbow + p.wrist) / 2;  // (0.291, −0.209): nothing else above it
  s.objects.push_back(ball(fore_mid + Vec2(0, 0.2)));
  sim::World w(s);
  const ContactEvent c = first_limb_contact(w, 400);
  EXPECT_EQ(c.link, 1) << dump(w);
  EXPECT_EQ(c.object, 0) << dump(w);
  EXPECT_LT((c.point - fore_mid).norm(), s.limb.radius + 0.01) << dump(w);
}

TEST(WorldContacts, BallFallingPastTouchesOnlyTheGround) {
  Scenario s = limb_only();
  s.objects.push_back(ball({1.0, 0.5}));  // beyond the reach (0.72 m + radius) of the limb
  sim::World w(s);
  const double g = s.world.gravity, fall = 0.5 - (s.world.ground_z + 0.03);
  bool ground = false;
  for (int n = 0; n < 1000 && !ground; ++n) {
    w.step();
    for (const ContactEvent& c : w.contacts()) {
      ASSERT_EQ(c.link, -1) << dump(w);  // never the limb
      EXPECT_EQ(c.object, kGroundObject) << dump(w);
      EXPECT_EQ(c.target, 0) << dump(w);
      EXPECT_NEAR(c.point.y(), s.world.ground_z, kContactDistance + 0.01) << dump(w);  // a step's travel
      ground = true;
    }
  }
  ASSERT_TRUE(ground) << dump(w);
  // Contact counts from 1 mm away; the fall takes sqrt(2 h / g) up to a step or two.
  EXPECT_NEAR(w.time(), std::sqrt(2 * fall / g), 0.003) << dump(w);
}

TEST(WorldContacts, LimbOnTheGroundIsAnEventOfTheGround) {
  Scenario s = limb_only(joints({-kPi / 2, kPi, 0}));  // hanging straight down, tip at z = −0.72
  s.world.ground_z = -0.70;                    // the hand is in the ground from the start
  sim::World w(s);
  w.step();
  ASSERT_EQ(w.contacts().size(), 1u) << dump(w);
  const ContactEvent& c = w.contacts()[0];
  EXPECT_EQ(c.link, 2) << dump(w);
  EXPECT_EQ(c.object, kGroundObject) << dump(w);
  EXPECT_LT(c.distance, 0) << dump(w);  // penetrating: the tip's cap is 3.5 cm below the plane
}

// ---- scripted motion ------------------------------------------------------------------------

TEST(WorldKinematic, ObstaclesFollowTheirScript) {
  Scenario s = limb_only();
  Object bar;
  bar.name = "bar";
  bar.shape.type = ShapeType::box;
  bar.shape.size = Vec2(0.01, 0.3);
  bar.motion.type = MotionType::kinematic;
  bar.motion.waypoints = {{0.0, {2.0, 0.0}, 0.0}, {0.3, {2.5, 0.5}, 0.0}, {0.6, {2.0, 1.0}, 0.5}};
  bar.motion.position = bar.motion.waypoints[0].position;
  Object spinner;
  spinner.name = "spinner";
  spinner.shape.type = ShapeType::capsule;
  spinner.motion.type = MotionType::kinematic;
  spinner.motion.position = Vec2(-2.0, 0.0);
  spinner.motion.velocity = Vec2(0.4, -0.3);
  spinner.motion.angular_velocity = 1.5;
  s.objects = {bar, spinner};
  sim::World w(s);
  const double g = s.world.gravity;
  for (const int at : {1, 100, 150, 299, 300, 301, 450, 600, 700}) {
    while (w.steps() < at) w.step();
    for (int i = 0; i < 2; ++i) {
      const ObjectState got = w.object(i), want = predict(s.objects[static_cast<size_t>(i)], w.time(), g);
      // The pose is set from predict() itself; only the quaternion round trip of the angle and
      // Bullet's transform storage round it (1e-15): 1e-9 m / rad.
      EXPECT_LT((got.position - want.position).norm(), 1e-9) << "object " << i << "\n" << dump(w);
      EXPECT_LT(std::abs(angle_diff(got.angle, want.angle)), 1e-9) << "object " << i << "\n" << dump(w);
      // Bullet derives the velocity from the step's two poses: on a straight stretch that is the
      // scripted velocity up to cancellation in (x_{n+1} − x_n)/dt, ~1e-16 m / 1e-3 s ≈ 1e-13 m/s.
      // At a waypoint (t = 0.3 s, 0.6 s) it is the mean velocity of the step ending there, while
      // predict() gives the next segment's, so skip those steps.
      if (at == 300 || at == 600) continue;
      EXPECT_LT((got.velocity - want.velocity).norm(), 1e-9) << "object " << i << "\n" << dump(w);
      EXPECT_NEAR(got.angular_velocity, want.angular_velocity, 1e-9) << "object " << i << "\n" << dump(w);
    }
  }
}

TEST(WorldKinematic, MovingBarPushesTheLimbAsAnObstacleEvent) {
  // A kinematic bar sweeping into the resting hand: the contact is an event with that object, and
  // the bar, being kinematic, is not deflected by the limb.
  Scenario s = limb_only(joints({0, kPi, 0}));
  Object bar;
  bar.name = "bar";
  bar.shape.type = ShapeType::box;
  bar.shape.size = Vec2(0.01, 0.2);
  bar.motion.type = MotionType::kinematic;
  bar.motion.position = Vec2(0.66, 0.2);  // above the hand's middle, moving down
  bar.motion.velocity = Vec2(0, -1.0);
  s.objects = {bar};
  sim::World w(s);
  const ContactEvent c = first_limb_contact(w, 200);
  EXPECT_EQ(c.link, 2) << dump(w);
  EXPECT_EQ(c.object, 0) << dump(w);
  // The bar's bottom (z = 0.1 − t) meets the hand's top (z = 0.015) at t = 0.085 s, give or
  // take the 1 mm contact distance (1 ms at 1 m/s) and a step.
  EXPECT_NEAR(w.time(), 0.085, 0.0025) << dump(w);
  for (int n = 0; n < 20; ++n) w.step();
  EXPECT_LT((w.object(0).position - predict(s.objects[0], w.time(), s.world.gravity).position).norm(), 1e-9)
      << dump(w);  // as in ObstaclesFollowTheirScript
}

// ---- shapes at their true size --------------------------------------------------------------

TEST(WorldShapes, BallRestsOnThinBoxAndPolygonAtTheTrueSurface) {
  // Bullet's default 4 cm margin would make a 1 cm plank several centimetres thick (and a hull
  // 4 cm fatter); the world shrinks margins to 1 mm, inside boxes and hulls.
  Scenario s = limb_only();
  Object plank;
  plank.name = "plank";
  plank.shape.type = ShapeType::box;
  plank.shape.size = Vec2(0.4, 0.01);  // top at z = 0.005 + 0.5
  plank.motion.type = MotionType::fixed;
  plank.motion.position = Vec2(2.0, 0.5);
  Object wedge;
  wedge.name = "wedge";
  wedge.shape.type = ShapeType::polygon;
  wedge.shape.vertices = {{-0.2, -0.05}, {0.2, -0.05}, {0.2, 0.05}, {-0.2, 0.05}};  // top at +0.05
  wedge.motion.type = MotionType::fixed;
  wedge.motion.position = Vec2(-2.0, 0.5);
  s.objects = {plank, wedge, ball({2.0, 0.6}), ball({-2.0, 0.65})};
  sim::World w(s);
  for (int n = 0; n < 1000; ++n) w.step();
  // At rest the contact sits inside the solver's allowed penetration, a fraction of a millimetre
  // (the tangent of a step's gravity impulse, split-impulse correction): 1 mm.
  EXPECT_NEAR(w.object(2).position.y(), 0.505 + 0.03, 1e-3) << dump(w);
  EXPECT_NEAR(w.object(3).position.y(), 0.55 + 0.03, 1e-3) << dump(w);
  EXPECT_LT(w.object(2).velocity.norm(), 1e-3) << dump(w);
  EXPECT_LT(w.object(3).velocity.norm(), 1e-3) << dump(w);
  EXPECT_TRUE(w.contacts().empty()) << dump(w);  // object–object contacts are not events
}

TEST(WorldShapes, DynamicBoxAndCapsuleRestOnTheGroundAtTheirTrueSize) {
  Scenario s = limb_only();
  Object box;
  box.name = "box";
  box.shape.type = ShapeType::box;
  box.shape.size = Vec2(0.10, 0.04);
  box.motion.position = Vec2(3.0, -0.95);
  Object cap;
  cap.name = "capsule";
  cap.shape.type = ShapeType::capsule;
  cap.shape.radius = 0.03;
  cap.shape.length = 0.1;
  cap.motion.position = Vec2(-3.0, -0.9);
  cap.motion.angle = kPi / 2;  // body z (the capsule's axis) turned to −x: lying on its side
  s.objects = {box, cap};
  sim::World w(s);
  for (int n = 0; n < 1000; ++n) w.step();
  // Resting heights, within the solver's sub-millimetre resting penetration (1 mm).
  EXPECT_NEAR(w.object(0).position.y(), s.world.ground_z + 0.02, 1e-3) << dump(w);
  EXPECT_NEAR(w.object(1).position.y(), s.world.ground_z + 0.03, 1e-3) << dump(w);
  EXPECT_NEAR(std::abs(angle_diff(w.object(1).angle, 0)), kPi / 2, 1e-3) << dump(w);  // still lying
  EXPECT_TRUE(w.contacts().empty()) << dump(w);  // obstacles on the ground are not events
}

TEST(WorldBuild, InvalidScenariosAreRefusedAndWorldsMove) {
  Scenario s = limb_only();
  s.world.physics_rate = 0;
  EXPECT_THROW(sim::World{s}, std::invalid_argument);
  s = limb_only();
  Object flat;
  flat.shape.type = ShapeType::polygon;
  flat.shape.vertices = {{0, 0}, {1, 0}};
  flat.motion.type = MotionType::fixed;
  s.objects = {flat};
  EXPECT_THROW(sim::World{s}, std::invalid_argument);
  // A moved world is the same world (the Bullet objects stay where they are).
  s = limb_only();
  s.objects = {ball({0.6, 0.3})};
  sim::World a(s);
  for (int n = 0; n < 10; ++n) a.step();
  const uint64_t h = a.state_hash();
  sim::World b(std::move(a));
  EXPECT_EQ(b.state_hash(), h);
  b.step();
  EXPECT_EQ(b.steps(), 11);
}

// ---- rigid wrist ----------------------------------------------------------------------------

TEST(WorldRigidWrist, WristStaysLockedWhileTheArmMovesAndIsHit) {
  const double alpha = 0.4;
  Scenario s = limb_only(joints({deg2rad(-60), deg2rad(100), alpha}));
  const LimbPose p = forward_kinematics(s.limb, s.initial);
  s.objects.push_back(ball((p.wrist + p.tip) / 2 + Vec2(0, 0.1), 0.03));
  sim::World w(s, true, alpha);
  bool hit = false;
  for (int n = 0; n < 600; ++n) {
    const double t = w.time();
    // The wrist targets are ignored by a rigid wrist: command something wild to prove it.
    w.set_joint_targets(joints({deg2rad(-60) + 0.5 * t, deg2rad(100) + 0.3 * t, -1.0}), joints({0.5, 0.3, -5}));
    w.step();
    for (const ContactEvent& c : w.contacts()) hit |= (c.link == 2 && c.object == 0 && c.impulse > 0);
    ASSERT_EQ(w.q()[2], alpha) << dump(w);
    ASSERT_EQ(w.qd()[2], 0.0) << dump(w);
    const LimbPose bt = w.link_pose();
    // From the transforms: the hand's angle to the forearm is the locked one. A fixed link has
    // no joint coordinate to drift; the tolerance 1e-6 rad is the brief's, the measured error is
    // quaternion rounding (~1e-15).
    ASSERT_LT(std::abs(angle_diff(bt.hand_angle - bt.forearm_angle, alpha)), 1e-6) << dump(w);
    const LimbPose fk = forward_kinematics(s.limb, w.q());
    ASSERT_LT((bt.tip - fk.tip).norm(), 1e-9) << dump(w);  // the locked hand is where FK puts it
  }
  EXPECT_TRUE(hit) << "the ball never pushed on the hand\n" << dump(w);
  EXPECT_GT(w.q()[0], deg2rad(-60) + 0.2) << dump(w);  // and the arm did move meanwhile
  EXPECT_EQ(w.applied_torque()[2], 0.0) << dump(w);
}

// ---- determinism ----------------------------------------------------------------------------

namespace {

// The hash after every one of 500 fig2 steps, with targets that bring the hand, level, under the
// falling ball within 0.2 s, so the ball lands on it and contacts and the solver take part.
std::vector<uint64_t> fig2_hashes(int* hand_contacts = nullptr) {
  const LoadResult r = load_scenario_file(kFig2);
  if (!r.ok()) {
    ADD_FAILURE() << r.report();
    return {};
  }
  const Scenario& s = *r.scenario;
  JointVec goal = inverse_kinematics(s.limb, Vec2(0.50, 0.0), 0.0).q;  // wrist 8 cm left of the ball
  goal[2] = std::clamp(wrap_angle(-forward_kinematics(s.limb, goal).forearm_angle), s.limb.wrist().lo, s.limb.wrist().hi);
  const JointVec speed = (goal - s.initial) / 0.2;
  sim::World w(s);
  std::vector<uint64_t> h;
  for (int n = 0; n < 500; ++n) {
    if (n % s.steps_per_control() == 0) {
      const double t = w.time();
      if (t < 0.2) w.set_joint_targets(s.initial + speed * t, speed);
      else w.set_joint_targets(goal, JointVec::Zero(3));
    }
    w.step();
    h.push_back(w.state_hash());
    if (hand_contacts)
      for (const ContactEvent& c : w.contacts()) *hand_contacts += (c.link == 2 && c.object == 0);
  }
  return h;
}

uint64_t digest(const std::vector<uint64_t>& h) {
  uint64_t d = 1469598103934665603ull;
  for (uint64_t x : h) d = (d ^ x) * 1099511628211ull;
  return d;
}

}  // namespace

TEST(WorldDeterminism, TwoFig2WorldsGiveIdenticalHashesAtEveryStep) {
  int hand_contacts = 0;
  const std::vector<uint64_t> a = fig2_hashes(&hand_contacts);
  EXPECT_GT(hand_contacts, 0) << "the run should exercise contacts";
  std::vector<std::vector<char>> churn;  // different heap layout for the second world
  for (int i = 0; i < 100; ++i) churn.emplace_back(static_cast<size_t>(37 * i + 1));
  const std::vector<uint64_t> b = fig2_hashes();
  ASSERT_EQ(a.size(), 500u);
  ASSERT_EQ(b.size(), 500u);
  for (size_t n = 0; n < a.size(); ++n) ASSERT_EQ(a[n], b[n]) << "first difference at step " << n + 1;
  // The hash sees the state: consecutive steps differ (time alone changes it).
  for (size_t n = 1; n < a.size(); ++n) ASSERT_NE(a[n], a[n - 1]);
  // Writes the digest when asked, for the cross-process check below.
  if (const char* out = std::getenv("LIMBWAVE_WORLD_DIGEST_OUT")) std::ofstream(out) << digest(a) << "\n";
}

TEST(WorldDeterminism, AnotherProcessGivesTheSameHashes) {
  if (std::getenv("LIMBWAVE_WORLD_DIGEST_OUT")) GTEST_SKIP() << "inside the child";
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("limbwave_world_digest_" + std::to_string(::getpid()));
  // Our own executable, run again with the digest requested (a fresh process, fresh heap layout).
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string run = "LIMBWAVE_WORLD_DIGEST_OUT='" + out.string() + "' '" + self +
                          "' --gtest_filter=WorldDeterminism.TwoFig2WorldsGiveIdenticalHashesAtEveryStep > /dev/null 2>&1";
  ASSERT_EQ(std::system(run.c_str()), 0) << run;
  uint64_t theirs = 0;
  std::ifstream(out) >> theirs;
  std::filesystem::remove(out);
  EXPECT_EQ(theirs, digest(fig2_hashes()));
}

// Stepping speed is measured by benchmarks/bench_gcm.cpp (BM_BulletStep), not here: a unit test
// cannot assert a speed on a shared machine, and one that only reports it cannot fail.
