// Contacts between objects in the prediction (plugin/src/object_contacts.cpp): against closed forms
// of an impulse, and against Bullet playing the same scene (sim::physics_future).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "limbwave/prediction.hpp"
#include "limbwave/object_contacts.hpp"
#include "limbwave/sim/rollout.hpp"
#include "limbwave/sim/scenario_io.hpp"

using namespace limbwave;

namespace {

Object ball(const Vec2& p, const Vec2& v, double restitution = 0.3, double radius = 0.03) {
  Object o;
  o.name = "ball";
  o.role = Role::target;
  o.shape.type = ShapeType::sphere;
  o.shape.radius = radius;
  o.motion.type = MotionType::dynamic;
  o.motion.position = p;
  o.motion.velocity = v;
  o.restitution = restitution;
  return o;
}

Object bar(const Vec2& p, const Vec2& size, MotionType type, const Vec2& v = Vec2::Zero(), double restitution = 0.3) {
  Object o;
  o.name = "bar";
  o.shape.type = ShapeType::box;
  o.shape.size = size;
  o.motion.type = type;
  o.motion.position = p;
  o.motion.velocity = v;
  o.restitution = restitution;
  return o;
}

Scenario load(const std::string& file, const std::vector<std::string>& sets) {
  const sim::LoadResult r = sim::load_scenario_file(std::string(LIMBWAVE_SOURCE_DIR) + "/assets/scenarios/" + file, sets);
  EXPECT_TRUE(r.ok()) << r.report();
  return *r.scenario;
}

// Largest distance between the predicted and Bullet's ball centre, from t = 0 to `until`.
double deviation(const Object& predicted, const Object& bullet, double g, double until) {
  double d = 0;
  for (double t = 0; t <= until; t += 0.001) d = std::max(d, (predict(predicted, t, g).position - predict(bullet, t, g).position).norm());
  return d;
}

}  // namespace

TEST(ObjectContacts, ABallMeetingNothingKeepsItsParabola) {
  const std::vector<Object> in = {ball({0.5, 0.6}, {0.2, 0}), bar({-0.5, 0.3}, {0.02, 0.3}, MotionType::kinematic, {-1, 0})};
  const PredictedContacts p = predict_object_contacts(in, 9.81);
  EXPECT_EQ(p.contacts, 0);
  EXPECT_EQ(p.first, -1);
  ASSERT_EQ(p.objects.size(), 2u);
  EXPECT_EQ(p.objects[0].motion.type, MotionType::dynamic) << "the exact closed form, not a sampled copy";
  EXPECT_TRUE(p.objects[0].motion.waypoints.empty());
  EXPECT_EQ(p.objects[0].motion.position, in[0].motion.position);
}

TEST(ObjectContacts, ABallBouncesOffAFixedBarAsTheImpulseSays) {
  // Dropped from rest with its centre h = 0.2 m above a fixed horizontal slab's top face: it meets
  // the face after √(2 h / g) at v = −√(2 g h), leaves at e·√(2 g h) with e = 0.5 · 0.8 (the product,
  // as Bullet combines restitutions), and rises to e² h above the contact height.
  const double g = 9.81, h = 0.2, e = 0.5 * 0.8;
  const std::vector<Object> in = {ball({0.0, 0.03 + h}, {0, 0}, 0.5), bar({0.0, -0.01}, {0.4, 0.02}, MotionType::fixed, {0, 0}, 0.8)};
  const PredictedContacts p = predict_object_contacts(in, g);
  ASSERT_GE(p.contacts, 1);
  const double tc = std::sqrt(2 * h / g);
  // Bisection to 1 µs.
  EXPECT_NEAR(p.first, tc, 2e-6);
  const Object& b = p.objects[0];
  ASSERT_EQ(b.motion.type, MotionType::kinematic);
  const double vc = e * std::sqrt(2 * g * h), t_top = tc + vc / g;
  // Tolerance: the path is sampled every 2 ms and linear between samples; the chord of the parabola
  // over 2 ms is g·dt²/8 = 5 µm from it (the contact instant itself is a waypoint).
  EXPECT_NEAR(predict(b, t_top, g).position.y(), 0.03 + e * e * h, 1e-5);
  EXPECT_NEAR(predict(b, tc, g).position.y(), 0.03, 1e-5);
  EXPECT_NEAR(predict(b, t_top, g).position.x(), 0.0, 1e-12) << "a normal impact: no sideways velocity";
  // It bounces again and again: every bounce is a contact, each e times the last.
  EXPECT_GE(p.contacts, 2);
}

TEST(ObjectContacts, EqualBallsMeetingHeadOnExchangeTheirVelocities) {
  // Elastic (e = 1·1), equal masses, along the line of centres: the velocities swap (momentum and
  // energy conservation). Gravity off, so the closed form is exact.
  std::vector<Object> in = {ball({-0.2, 0.5}, {1, 0}, 1.0), ball({0.2, 0.5}, {-1, 0}, 1.0)};
  const PredictedContacts p = predict_object_contacts(in, 0.0);
  ASSERT_EQ(p.contacts, 1);
  // They touch when the gap 0.4 − 2·0.03 closes at 2 m/s: after 0.17 s.
  EXPECT_NEAR(p.first, 0.17, 2e-6);
  EXPECT_NEAR(predict(p.objects[0], 0.5, 0.0).position.x(), -0.03 - 1.0 * (0.5 - 0.17), 1e-9);
  EXPECT_NEAR(predict(p.objects[1], 0.5, 0.0).position.x(), 0.03 + 1.0 * (0.5 - 0.17), 1e-9);
}

TEST(ObjectContacts, TheSlidingBarKnocksTheBallAsBulletDoes) {
  // A moving-obstacle draw (trial 9 of seed 1) in which the kinematic bar (1.39 m/s) knocks the
  // falling ball at ≈ 0.25 s. Ballistically the ball is lost at 0.364 s, in Bullet at 0.53 s.
  const Scenario s = load("moving_bar.yaml", {"objects.ball.motion.position=[0.533018473, 0.538106264]",
                                              "objects.bar.motion.position=[0.208197971, 0.118276388]",
                                              "objects.bar.motion.velocity=[1.39096484, 0.0127383727]",
                                              "objects.bar.shape.size=[0.02, 0.244951603]", "limb.initial.shoulder=-68.6652538"});
  const Scenario bullet = sim::physics_future(s);
  const double g = s.world.gravity, until = bullet.objects[0].lost_at;
  ContactPrediction opt;
  opt.horizon = s.world.duration;
  const PredictedContacts p = predict_object_contacts(s.objects, g, opt);
  ASSERT_GE(p.contacts, 1);
  EXPECT_NEAR(p.first, 0.25, 0.02);
  const double ballistic = deviation(s.objects[0], bullet.objects[0], g, until);
  const double knocked = deviation(p.objects[0], bullet.objects[0], g, until);
  EXPECT_GT(ballistic, 0.05) << "the knock moves the ball by centimetres";
  // Tolerances: the ball lands on the bar's top corner; the knock's sideways velocity (2/7 of the
  // bar's 1.39 m/s: the ball starts rolling) is Bullet's to 1 mm/s, but Bullet also pushes the
  // ball out of the ≈ 1 mm it penetrates in its 1 ms step (Baumgarte recovery), which adds
  // ≈ 0.16 m/s along the normal that no impulse law has. That grows to 15 mm 0.1 s after the knock
  // (how long a plan leans on the prediction before the next observations correct it) and to
  // 4.5 cm by the loss 0.3 s later — against 0.8 m for the ballistic prediction.
  const double t0 = p.first;
  EXPECT_LT(deviation(p.objects[0], bullet.objects[0], g, t0 + 0.1), 0.02);
  EXPECT_LT(knocked, 0.06) << "the ballistic prediction is " << ballistic << " m off";
  EXPECT_NEAR(lost_time(p.objects[0], g), lost_time(bullet.objects[0], g), 0.025);
}
