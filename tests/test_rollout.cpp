// The physics future (sim/src/rollout.cpp): the objects' motion as the trial world plays it,
// against the world itself and against the ballistic prediction it replaces; and the rollout of
// commands (LW_FLAG_PHYSICS_ROLLOUT) against the trial that gives them.
#include <gtest/gtest.h>

#include <cmath>

#include "limbwave/prediction.hpp"
#include "limbwave/sim/rollout.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"
#include "limbwave/sim/world.hpp"

using namespace limbwave;

namespace {

// A moving-obstacle draw in which the sliding bar knocks the falling ball (moving-obstacle trial 9
// of seed 1): ballistically lost at 0.364 s, in Bullet still in play until 0.53 s.
const std::vector<std::string> kKnocked = {
    "objects.ball.motion.position=[0.533018473, 0.538106264]", "objects.bar.motion.position=[0.208197971, 0.118276388]",
    "objects.bar.motion.velocity=[1.39096484, 0.0127383727]", "objects.bar.shape.size=[0.02, 0.244951603]",
    "limb.initial.shoulder=-68.6652538"};

Scenario load(const std::string& file, const std::vector<std::string>& sets) {
  const sim::LoadResult r = sim::load_scenario_file(std::string(LIMBWAVE_SOURCE_DIR) + "/assets/scenarios/" + file, sets);
  EXPECT_TRUE(r.ok()) << r.report();
  return *r.scenario;
}

}  // namespace

TEST(Rollout, ReplaysTheWorldsObjectsAndDiffersFromTheBallisticScript) {
  const Scenario s = load("moving_bar.yaml", kKnocked);
  const Scenario f = sim::physics_future(s);
  ASSERT_EQ(f.objects.size(), s.objects.size());
  const Object& ball = f.objects[0];
  ASSERT_EQ(ball.motion.type, MotionType::kinematic) << "the dynamic ball becomes its rollout";
  EXPECT_EQ(f.objects[1].motion.type, MotionType::kinematic);
  EXPECT_TRUE(f.objects[1].motion.waypoints.empty()) << "the bar keeps its script";
  // One waypoint per physics step from t = 0 until the trial would end.
  ASSERT_GT(ball.motion.waypoints.size(), 400u);
  EXPECT_EQ(ball.motion.waypoints.front().t, 0.0);
  EXPECT_NEAR(ball.motion.waypoints[1].t, 1.0 / s.world.physics_rate, 1e-15);
  // The trial's world, limb and all, moves the ball the same way until the limb touches something
  // (here it never does: the limb holds its start pose below the bar). Tolerance: the limb's
  // presence only changes the order of Bullet's island solving, never a contact with the ball —
  // measured identical to the last bit; 1 nm allows for a different solver order.
  sim::World w(s);
  double deviation = 0, ballistic = 0;
  for (size_t k = 1; k < ball.motion.waypoints.size(); ++k) {
    w.step();
    for (const sim::ContactEvent& c : w.contacts()) ASSERT_LT(c.link, 0) << "the held limb touched something at step " << k;
    const Vec2 p = w.object(0).position;
    deviation = std::max(deviation, (p - ball.motion.waypoints[k].position).norm());
    ballistic = std::max(ballistic, (p - predict(s.objects[0], w.time(), s.world.gravity).position).norm());
    EXPECT_EQ(predict(ball, w.time(), s.world.gravity).position, ball.motion.waypoints[k].position);
  }
  EXPECT_LT(deviation, 1e-9);
  EXPECT_GT(ballistic, 0.05) << "the knock moves the ball by centimetres: the rollout is needed";
  // Lost when the trial says so: the ball's centre below lost_below (the last step recorded).
  EXPECT_NEAR(ball.lost_at, ball.motion.waypoints.back().t, 1e-12);
  EXPECT_LT(ball.motion.waypoints.back().position.y(), s.objects[0].lost_below);
  EXPECT_GT(lost_time(ball, s.world.gravity), lost_time(s.objects[0], s.world.gravity) + 0.1)
      << "ballistic loss " << lost_time(s.objects[0], s.world.gravity) << " s";
}

TEST(Rollout, GroundAndWorkspaceLossesSetLostAt) {
  // No loss height: the ball is lost when it touches the ground (z = -1 m): free fall from 0.6 m
  // with radius 0.03 m touches after √(2·1.57/g) = 0.566 s; the contact is reported within a step or
  // two (Bullet's contact threshold and the 1 ms step).
  Scenario s = load("fig2_falling_ball.yaml", {"objects.ball.lost_below=-.inf", "world.duration=1.0"});
  const Scenario f = sim::physics_future(s);
  const double expect = std::sqrt(2 * (0.6 + 1.0 - 0.03) / s.world.gravity);
  EXPECT_NEAR(f.objects[0].lost_at, expect, 0.003);
  EXPECT_NEAR(lost_time(f.objects[0], s.world.gravity), f.objects[0].lost_at, 1e-12);
  // advance() keeps lost_at on the same clock as the motion.
  EXPECT_NEAR(advance(f.objects[0], 0.25, s.world.gravity).lost_at, f.objects[0].lost_at - 0.25, 1e-12);
  // A ball thrown out of the workspace (radius 3 m) at 20 m/s is lost there, after ≈ (3 − 0.58)/20 s.
  s = load("fig2_falling_ball.yaml", {"objects.ball.lost_below=-.inf", "objects.ball.motion.velocity=[20, 0]"});
  const Scenario g = sim::physics_future(s);
  EXPECT_NEAR(g.objects[0].lost_at, (3.0 - 0.58) / 20.0, 0.01);
}

TEST(Rollout, PlaysCommandsExactlyAsTheTrialWould) {
  // The rollout rebuilds the world and replays the commands given so far, which must put it in the
  // trial's very state (steps are deterministic): the same future commands then give the same
  // outcome at the same step, whether played from t = 0 or after any prefix.
  const Scenario s = load("fig2_falling_ball.yaml", {});
  // A shoulder sweep at 3 rad/s up into the falling ball's way, then held: decided by contacts.
  sim::CommandLog all;
  const double tc = 1.0 / s.world.control_rate;
  for (int k = 0; k < 40; ++k) {
    all.q.push_back(s.initial + joints({3.0 * k * tc, 0, 0}));
    all.qd.push_back(joints({3.0, 0, 0}));
  }
  const lw_rollout_result whole = sim::play_commands(s, false, 0.0, {}, all);
  ASSERT_NE(whole.outcome, LW_ROLLOUT_NONE) << "the sweep meets the ball, or the ball is lost";
  for (const size_t k : {1u, 7u, 25u}) {
    sim::CommandLog past, future;
    past.q.assign(all.q.begin(), all.q.begin() + static_cast<long>(k));
    past.qd.assign(all.qd.begin(), all.qd.begin() + static_cast<long>(k));
    future.q.assign(all.q.begin() + static_cast<long>(k), all.q.end());
    future.qd.assign(all.qd.begin() + static_cast<long>(k), all.qd.end());
    const lw_rollout_result split = sim::play_commands(s, false, 0.0, past, future);
    EXPECT_EQ(split.outcome, whole.outcome) << "prefix " << k;
    EXPECT_EQ(split.time, whole.time) << "prefix " << k;
    EXPECT_EQ(split.link, whole.link) << "prefix " << k;
    EXPECT_EQ(split.object, whole.object) << "prefix " << k;
  }
  // Against the trial itself: test-hold commands the initial pose at rest at every tick, so its
  // trial and the rollout of that one command (then held) end the same way at the same instant.
  const sim::TrialResult hold = sim::run_trial(s, "test-hold");
  sim::CommandLog one;
  one.q.push_back(s.initial);
  one.qd.push_back(JointVec::Zero(3));
  const lw_rollout_result held = sim::play_commands(s, false, 0.0, {}, one);
  EXPECT_EQ(held.outcome, hold.outcome == sim::Outcome::missed ? LW_ROLLOUT_MISSED
                          : hold.outcome == sim::Outcome::caught ? LW_ROLLOUT_CAUGHT
                          : hold.outcome == sim::Outcome::collided ? LW_ROLLOUT_COLLIDED
                                                                   : LW_ROLLOUT_NONE)
      << hold.reason;
  EXPECT_EQ(held.time, hold.sim_time) << hold.reason;
}
