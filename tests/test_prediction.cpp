// The prediction module's tracker (prediction.hpp): what every controller knows of the objects
// from its observations. Checked against the closed forms of the motions it is fed (ballistic
// flight, constant velocity) and against a Kalman filter run by hand on the same measurements.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "limbwave/prediction.hpp"

using namespace limbwave;

namespace {

constexpr double g = 9.81;

// A ball thrown from (0.2, 0.6) at (0.5, 1.0) m/s at t = 0, and where it is at time t.
Vec2 ball_at(double t) { return {0.2 + 0.5 * t, 0.6 + 1.0 * t - 0.5 * g * t * t}; }
Vec2 ball_v(double t) { return {0.5, 1.0 - g * t}; }

Scenario scene() {
  Scenario s;
  s.world.gravity = g;
  Object ball;
  ball.name = "ball";
  ball.role = Role::target;
  ball.motion.type = MotionType::dynamic;
  ball.motion.position = ball_at(0);
  ball.motion.velocity = ball_v(0);
  Object bar;
  bar.name = "bar";
  bar.shape.type = ShapeType::box;
  bar.motion.type = MotionType::kinematic;
  bar.motion.position = Vec2(0.5, 0.1);
  bar.motion.velocity = Vec2(-0.4, 0.0);
  bar.motion.angular_velocity = 0.7;
  Object wall;
  wall.name = "wall";
  wall.shape.type = ShapeType::box;
  wall.motion.type = MotionType::fixed;
  wall.motion.position = Vec2(-0.4, 0.3);
  s.objects = {ball, bar, wall};
  return s;
}

ObjectObservation seen_ball(double t_state) { return {0, true, ball_at(t_state), ball_v(t_state), 0.0, 0.0}; }

}  // namespace

// Noise-free observations are the truth: flown forward they give the ballistic closed form
// (to rounding: the flight is one closed-form step from the observed state, 1e-12 m).
TEST(ObjectTracker, AnExactObservationFliesOnInClosedForm) {
  ObjectTracker tr(scene());
  tr.observe(0.10, seen_ball(0.10));
  for (double t : {0.10, 0.17, 0.42}) {
    const Object o = tr.objects(t)[0];
    EXPECT_NEAR((predict(o, 0.0, g).position - ball_at(t)).norm(), 0.0, 1e-12) << t;
    EXPECT_NEAR((predict(o, 0.0, g).velocity - ball_v(t)).norm(), 0.0, 1e-12) << t;
  }
}

// An observation delivered at t describes the world of t − latency; the tracker moves it to t.
TEST(ObjectTracker, TheLatencyIsTakenOutOfTheObservation) {
  Scenario s = scene();
  s.noise.latency = 0.03;
  ObjectTracker tr(s);
  tr.observe(0.13, seen_ball(0.10));
  const Object o = tr.objects(0.13)[0];
  EXPECT_NEAR((predict(o, 0.0, g).position - ball_at(0.13)).norm(), 0.0, 1e-12);
  // Without the latency taken out the ball would be where it was 30 ms earlier: more than 1 cm
  // away, so the test tells the two apart.
  EXPECT_GT((ball_at(0.13) - ball_at(0.10)).norm(), 0.01);
}

// A dropped observation (not visible) keeps the last estimate flown forward; an object never
// seen keeps the scene's own initial motion; a kinematic body keeps its observed velocity and
// spin, a fixed one stays where it was seen.
TEST(ObjectTracker, DroppedAndUnseenObjectsArePredictedKinematicAndFixedOnesKeepTheirModel) {
  ObjectTracker tr(scene());
  tr.observe(0.10, seen_ball(0.10));
  tr.observe(0.11, {0, false, Vec2(9, 9), Vec2(9, 9), 0, 0});  // dropped: ignored
  tr.observe(0.11, {1, true, Vec2(0.45, 0.1), Vec2(-0.3, 0.05), 0.2, 0.9});
  tr.observe(0.11, {2, true, Vec2(-0.41, 0.31), Vec2(1, 1), 0.1, 5.0});
  const std::vector<Object> at = tr.objects(0.21);
  ASSERT_EQ(at.size(), 3u);
  EXPECT_NEAR((predict(at[0], 0.0, g).position - ball_at(0.21)).norm(), 0.0, 1e-12);
  const ObjectState bar = predict(at[1], 0.0, g);
  EXPECT_NEAR((bar.position - Vec2(0.45 - 0.3 * 0.1, 0.1 + 0.05 * 0.1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(bar.angle, 0.2 + 0.9 * 0.1, 1e-12);
  const ObjectState wall = predict(at[2], 0.5, g);
  EXPECT_EQ(wall.position, Vec2(-0.41, 0.31));
  EXPECT_EQ(wall.velocity, Vec2::Zero());

  ObjectTracker fresh(scene());
  const Object never = fresh.objects(0.2)[0];
  EXPECT_NEAR((predict(never, 0.0, g).position - ball_at(0.2)).norm(), 0.0, 1e-12);
}

// With noise, every controller gets the filter's estimate: the same numbers as an ObjectFilter fed
// the same measurements by hand (that the filter beats the raw observations is test_kalman's).
TEST(ObjectTracker, NoisyObservationsGoThroughTheKalmanFilter) {
  Scenario s = scene();
  s.noise.position_sigma = 0.004;
  s.noise.velocity_sigma = 0.05;
  ObjectTracker tr(s);
  KalmanParams kp;
  kp.gravity = g;
  kp.position_sigma = s.noise.position_sigma;
  kp.velocity_sigma = s.noise.velocity_sigma;
  ObjectFilter f(kp);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> np(0.0, s.noise.position_sigma), nv(0.0, s.noise.velocity_sigma);
  for (int k = 0; k <= 30; ++k) {
    const double t = 0.01 * k;
    const Vec2 p = ball_at(t) + Vec2(np(rng), np(rng)), v = ball_v(t) + Vec2(nv(rng), nv(rng));
    tr.observe(t, {0, true, p, v, 0, 0});
    f.update(t, p, v);
    const Object o = tr.objects(t)[0];
    EXPECT_EQ(predict(o, 0.0, g).position, f.position()) << t;
    EXPECT_EQ(predict(o, 0.0, g).velocity, f.velocity()) << t;
    if (k > 0) {
      EXPECT_NE(f.position(), p) << "after its first measurement the filter still passed the raw one through, t = " << t;
    }
  }
}
