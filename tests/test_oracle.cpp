// The oracle: its plans checked kinematically at 0.25 ms, never later than the GCM, waiting for a
// late ball, a quick "infeasible", determinism, and the plugin through run_trial on every scenario.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "../plugin/controllers/oracle/oracle_search.hpp"
#include "gcm_fixtures.hpp"
#include "limbwave/gcm.hpp"
#include "limbwave/sim/rollout.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"

using namespace limbwave;
using namespace limbwave::fixtures;

namespace {

// One oracle cell of travel at the wrist speed bound, s.
double cell_s(const LimbModel& m, const OracleParams& p) { return (m.upper_arm() + m.forearm()) / p.r / m.c; }

void expect_valid_plan(const std::string& name, const LimbModel& m, const OracleResult& r, const std::vector<Object>& objs,
                       const OracleParams& p) {
  ASSERT_TRUE(r.feasible) << name << ": " << r.reason;
  const Trajectory& tr = r.trajectory;
  ASSERT_FALSE(tr.points.empty()) << name;
  EXPECT_DOUBLE_EQ(tr.contact_time, r.contact_time) << name;
  EXPECT_GE(tr.points.back().t, r.contact_time) << name;  // a moving contact continues 15 mm through (oracle_search.hpp)
  EXPECT_LE(tr.points.back().t, r.contact_time + 0.015 / m.c + p.dt + 1e-9) << name;
  for (size_t i = 1; i < tr.points.size(); ++i) EXPECT_GT(tr.points[i].t, tr.points[i - 1].t) << name << " point " << i;
  const Execution e = execute(m, tr, objs, r.contact_time + 0.05);
  EXPECT_EQ(e.forbidden, 0) << name << ": forbidden contacts along the way (true radius, no margin)";
  ASSERT_GE(e.first_target, 0) << name << ": the hand never touches the target";
  // Every tick of the plan before the contact was classified free, so the first touch comes within
  // the last tick; the brief's bound (one tick plus one cell of travel) holds a fortiori.
  const double tol = p.dt + cell_s(m, p);
  EXPECT_LE(e.first_target, r.contact_time + 1e-6) << name;
  EXPECT_GE(e.first_target, r.contact_time - tol) << name;
  EXPECT_GE(e.first_target, r.contact_time - p.dt - 5e-4) << name << " (within the last tick)";
  EXPECT_LE(e.vmax, 1.05 * m.c) << name << ": eq. (17) speed bound";
  std::printf("[ oracle   ] %-28s contact %.4f s (executed %.4f s), %6.1f ms (classify %5.1f), %zu states, %zu moves checked, "
              "vmax %.3f m/s\n",
              name.c_str(), r.contact_time, e.first_target, r.ms, r.classify_ms, r.cells_expanded, r.moves_checked, e.vmax);
}

// Σ of the durations of the path's segments along which the limb moves, s.
double moving_time(const Trajectory& tr) {
  double s = 0;
  for (size_t i = 1; i < tr.points.size(); ++i) {
    const PathPoint &a = tr.points[i - 1], &b = tr.points[i];
    if ((b.xh - a.xh).norm() > 1e-12 || std::abs(b.alpha - a.alpha) > 1e-12) s += b.t - a.t;
  }
  return s;
}

sim::LoadResult load(const std::string& path) {
  const sim::LoadResult r = sim::load_scenario_file(path);
  EXPECT_TRUE(r.ok()) << r.report();
  return r;
}

}  // namespace

TEST(Oracle, PlansPassKinematicValidation) {
  const LimbModel m;
  const OracleParams p;
  const Fig2 f2;
  const Fig4 f4;
  expect_valid_plan("fig2", m, oracle_search(m, f2.objects, 9.81, f2.q0, p), f2.objects, p);
  expect_valid_plan("fig4", m, oracle_search(m, f4.objects, 9.81, f4.q0, p), f4.objects, p);
  // Random scenes: a thrown ball and a bar sweeping and spinning through the workspace.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  int feasible = 0;
  for (int n = 0; n < 6; ++n) {
    Object ball = falling_ball(Vec2(0.3 + 0.3 * U(rng), 0.6 + 0.1 * U(rng)), -0.6);
    ball.motion.velocity = Vec2(0.5 * U(rng), 0.5 * U(rng));
    Object bar = box_obstacle(Vec2(0.25 * U(rng), 0.35 + 0.1 * U(rng)), Vec2(0.02, 0.3));
    bar.motion.type = MotionType::kinematic;
    bar.motion.velocity = Vec2(0.4 * U(rng), 0.0);
    bar.motion.angular_velocity = U(rng);
    const std::vector<Object> objs{ball, bar};
    const JointVec q0 = joints({deg2rad(-40), deg2rad(110), 0.2 * U(rng)});
    const OracleResult r = oracle_search(m, objs, 9.81, q0, p);
    if (!r.feasible) continue;
    ++feasible;
    expect_valid_plan("random " + std::to_string(n), m, r, objs, p);
  }
  EXPECT_GE(feasible, 3) << "random scenes that prove something";
}

TEST(Oracle, NeverLaterThanTheGcm) {
  // The GCM's first successful plan (gcm-h3 in closed loop: at t = 0 for fig2; for fig4 the map
  // of t = 0 has no target and the controller retries every 20 ms with the limb held still).
  // Both plan with the same obstacle margin. Allowance: the oracle's contact is rounded up to its
  // tick, and the GCM's contact time is the front's arrival at its target cell, known to one GCM
  // cell of front travel (an effective target freezes anywhere in the [0.4, 0.7] band, ≈ one cell
  // wide): so oracle ≤ GCM + one oracle tick + one GCM cell of travel.
  const LimbModel m;
  PlannerSettings ps;  // gcm-h3 defaults: H3, r = 64, K = 32, margin 10 mm
  GcmPlanner gcm(m, ps);
  const double gcm_cell_s = gcm.lattice().cell_m() / m.c;
  OracleParams p;
  p.obstacle_margin = ps.obstacle_margin;
  struct Fig {
    std::string name;
    std::vector<Object> objects;
    JointVec q0;
    double horizon;
    const Fig4* f4;
  };
  const Fig2 f2;
  const Fig4 f4;
  for (const Fig& f : {Fig{"fig2", f2.objects, f2.q0, f2.horizon, nullptr}, Fig{"fig4", f4.objects, f4.q0, f4.horizon, &f4}}) {
    double gcm_contact = NAN, t0 = 0;
    for (; t0 < 0.3; t0 += 0.02) {
      const Plan g = gcm.plan(f.q0, f.f4 ? f.f4->at(t0) : f.objects, 9.81, f.horizon - t0);
      if (g.ok()) {
        gcm_contact = t0 + g.trajectory.contact_time;
        break;
      }
    }
    ASSERT_TRUE(std::isfinite(gcm_contact)) << f.name << ": the GCM found no plan";
    const OracleResult o = oracle_search(m, f.objects, 9.81, f.q0, p);
    ASSERT_TRUE(o.feasible) << f.name << ": " << o.reason;
    const OracleResult o2 = oracle_search(m, f.objects, 9.81, f.q0, OracleParams{});
    ASSERT_TRUE(o2.feasible) << f.name << ": " << o2.reason;
    std::printf("[ oracle   ] %s: GCM contact %.4f s (plan of t = %.2f s); oracle %.4f s with the GCM's 10 mm margin (%.0f ms), "
                "%.4f s with its own 2 mm (%.0f ms)\n",
                f.name.c_str(), gcm_contact, t0, o.contact_time, o.ms, o2.contact_time, o2.ms);
    EXPECT_LE(o.contact_time, gcm_contact + p.dt + gcm_cell_s) << f.name;
    EXPECT_LE(o2.contact_time, o.contact_time + 1e-9) << f.name << ": a smaller margin can only help";
  }
}

TEST(Oracle, WaitsForALateBall) {
  // fig2 with the ball dropped from 2.0 m: it enters the reach (0.72 m + radii) only after ≈ 0.55 s,
  // while the limb needs ≈ 0.36 s to stretch up to where it meets the ball. The earliest contact
  // needs waiting.
  const LimbModel m;
  OracleParams p;
  p.horizon = 1.0;
  const std::vector<Object> objs{falling_ball({0.58, 2.0}, -0.05)};
  const JointVec q0 = joints({deg2rad(-60), deg2rad(100), 0.0});
  const OracleResult r = oracle_search(m, objs, 9.81, q0, p);
  expect_valid_plan("fig2 dropped from 2.0 m", m, r, objs, p);
  ASSERT_TRUE(r.feasible);
  EXPECT_GT(r.contact_time, 0.50);
  const double moving = moving_time(r.trajectory);
  EXPECT_LT(moving, r.contact_time - 0.1) << "the limb waits for the ball";
  // The same ball from the original height is caught much earlier: waiting is a choice, not a limit.
  const OracleResult early = oracle_search(m, {falling_ball({0.58, 0.60}, -0.05)}, 9.81, q0, p);
  ASSERT_TRUE(early.feasible);
  EXPECT_LT(early.contact_time, r.contact_time - 0.2);
  std::printf("[ oracle   ] late ball: contact %.4f s after %.4f s of motion\n", r.contact_time, moving);
}

TEST(Oracle, InfeasibleIsAQuickAnswer) {
  const LimbModel m;
  const JointVec q0 = joints({deg2rad(-60), deg2rad(100), 0.0});
  const OracleResult r = oracle_search(m, {falling_ball({2.0, 0.5}, -0.5)}, 9.81, q0, OracleParams{});
  EXPECT_FALSE(r.feasible);
  EXPECT_FALSE(r.reason.empty());
  EXPECT_TRUE(r.trajectory.points.empty());
  EXPECT_TRUE(std::isnan(r.contact_time));
  // Quick by its effort, not by a clock: the contact bound rules out every state of a ball that
  // never comes within reach, so nothing is expanded beyond the start.
  EXPECT_LE(r.cells_expanded, 1u);
  std::printf("[ oracle   ] infeasible answered in %.1f ms: %s\n", r.ms, r.reason.c_str());
  // A ball within reach but lost before the limb can get there: the search runs and says no.
  const OracleResult late = oracle_search(m, {falling_ball({-0.55, 0.1}, 0.0)}, 9.81, q0, OracleParams{});
  EXPECT_FALSE(late.feasible);
  EXPECT_GT(late.cells_expanded, 0u);
  // The bound also stops this search long before the lattice × time is exhausted (≈ 20 k cells ×
  // 60 ticks here); the count is deterministic.
  EXPECT_LT(late.cells_expanded, 5000u);
  std::printf("[ oracle   ] reachable but too late: searched %zu states in %.1f ms: %s\n", late.cells_expanded, late.ms,
              late.reason.c_str());
  // No target at all.
  EXPECT_FALSE(oracle_search(m, {box_obstacle({0.3, 0.3}, {0.02, 0.1})}, 9.81, q0, OracleParams{}).feasible);
}

TEST(Oracle, CatchesTheBallTheBarKnocksAside) {
  // A moving-obstacle draw (trial 9 of seed 1) in which the sliding bar knocks the falling ball at
  // ≈ 0.25 s: the ballistic script has it lost at 0.364 s, the physics keeps it in play until
  // 0.53 s. A plan against the script meets the ball where it no longer is; the oracle plans against
  // the physics rollout (LW_FLAG_PHYSICS_FUTURE) and catches.
  const std::filesystem::path dir = std::filesystem::path(LIMBWAVE_SOURCE_DIR) / "assets" / "scenarios";
  const sim::LoadResult l = sim::load_scenario_file(
      (dir / "moving_bar.yaml").string(),
      {"objects.ball.motion.position=[0.533018473, 0.538106264]", "objects.bar.motion.position=[0.208197971, 0.118276388]",
       "objects.bar.motion.velocity=[1.39096484, 0.0127383727]", "objects.bar.shape.size=[0.02, 0.244951603]",
       "limb.initial.shoulder=-68.6652538"});
  ASSERT_TRUE(l.ok()) << l.report();
  const Scenario& s = *l.scenario;
  OracleParams p;
  p.obstacle_margin = s.planner.obstacle_margin;
  p.ground_z = s.world.ground_z;
  const OracleResult script = oracle_search(s.limb, s.objects, s.world.gravity, s.initial, p);
  const Scenario future = sim::physics_future(s);
  ASSERT_TRUE(script.feasible) << "the script offers a catch (at 0.2775 s) that the knock takes away";
  const Execution e = execute(s.limb, script.trajectory, future.objects, script.contact_time + 0.01);
  EXPECT_LT(e.first_target, 0) << "the script's plan (contact " << script.contact_time << " s) touches the knocked ball";
  const OracleResult physics = oracle_search(s.limb, future.objects, s.world.gravity, s.initial, p);
  ASSERT_TRUE(physics.feasible) << physics.reason;
  expect_valid_plan("knocked ball", s.limb, physics, future.objects, p);
  const sim::TrialResult r = sim::run_trial(s, "oracle");
  EXPECT_EQ(r.outcome, sim::Outcome::caught) << r.reason;
  EXPECT_NEAR(r.contact_time, physics.contact_time, 0.01) << "the closed loop follows the plan";
}

TEST(Oracle, DodgesWhenNoCatchExists) {
  // The ball falls far out of reach (x = -2 m) and a stone drops onto the resting forearm at
  // ≈ 0.26 s. No catch exists; holding still is a collision; the oracle moves the limb to a pose
  // that stays clear until the end, and the trial is missed, not collided.
  const std::filesystem::path dir = std::filesystem::path(LIMBWAVE_SOURCE_DIR) / "assets" / "scenarios";
  const sim::LoadResult l = sim::load_scenario_file(
      (dir / "two_balls.yaml").string(),
      {"objects.ball.motion.position=[-2.0, 0.6]", "objects.other.motion.position=[0.32, 0.1]", "world.duration=0.6"});
  ASSERT_TRUE(l.ok()) << l.report();
  const sim::TrialResult hold = sim::run_trial(*l.scenario, "test-hold");
  ASSERT_EQ(hold.outcome, sim::Outcome::collided) << "the scene must threaten the resting limb: " << hold.reason;
  const sim::TrialResult r = sim::run_trial(*l.scenario, "oracle");
  EXPECT_EQ(r.outcome, sim::Outcome::missed) << r.reason;
  EXPECT_EQ(r.plans_ok, 0);
  ASSERT_FALSE(r.plan_notes.empty());
  EXPECT_NE(r.plan_notes.front().second.find("dodging"), std::string::npos) << r.plan_notes.front().second;
}

TEST(Oracle, SearchesH4AndCurlsTheFingerIntoTheCup) {
  // assets/scenarios/finger4_cup.yaml: a ball in a V between two posts that no pose of the
  // 3-segment limb of the same lengths touches without touching a post (Trial,
  // FourSegmentsReachIntoTheCupWhereThreeCannot). The oracle of the 4-segment limb searches H4
  // (the wrist, the wrist angle, the knuckle) and its plan passes the independent check of
  // expect_valid_plan (sampled at 0.25 ms, true radii, eq. 17 with both distal joints); the
  // oracle of the 3-segment limb finds no contact at all.
  const std::filesystem::path dir = std::filesystem::path(LIMBWAVE_SOURCE_DIR) / "assets" / "scenarios";
  const sim::LoadResult l4 = load((dir / "finger4_cup.yaml").string());
  const sim::LoadResult l3 =
      sim::load_scenario_file((dir / "finger4_cup.yaml").string(), {"limb.include=../limbs/default.yaml", "limb.initial.fingers=[]"});
  ASSERT_TRUE(l4.ok() && l3.ok());
  const Scenario &s4 = *l4.scenario, &s3 = *l3.scenario;
  ASSERT_EQ(s4.limb.segments, 4);
  ASSERT_EQ(s3.limb.segments, 3);
  OracleParams p;
  p.ground_z = s4.world.ground_z;
  const OracleResult r = oracle_search(s4.limb, s4.objects, s4.world.gravity, s4.initial, p);
  expect_valid_plan("finger4_cup H4", s4.limb, r, s4.objects, p);
  ASSERT_TRUE(r.feasible);
  EXPECT_EQ(r.trajectory.points.back().q.size(), 4);
  // The contact is the finger's: the pose at the contact touches the ball with the last segment.
  JointVec q, qd;
  r.trajectory.sample(r.contact_time, q, qd);
  ExtendedObjects ext(s4.limb, s4.objects, s4.world.gravity, {});
  bool finger = false;
  for (const SegmentTouch& st : ext.touches(forward_kinematics(s4.limb, q))) finger |= st.object == 0 && st.segment == Segment::finger;
  EXPECT_TRUE(finger) << "the ball is touched by the finger at the planned contact";
  // The knuckle moves: the plan is not a 3-segment plan with a rigid finger.
  double knuckle = 0;
  for (const PathPoint& pt : r.trajectory.points) knuckle = std::max(knuckle, std::abs(pt.q[3] - s4.initial[3]));
  EXPECT_GT(knuckle, deg2rad(10)) << "the finger bends";
  const OracleResult r3 = oracle_search(s3.limb, s3.objects, s3.world.gravity, s3.initial, p);
  EXPECT_FALSE(r3.feasible) << "the 3-segment limb cannot touch the ball without a post";
  // The same search twice gives the same plan; a distal lattice too coarse for one move is refused.
  const OracleResult again = oracle_search(s4.limb, s4.objects, s4.world.gravity, s4.initial, p);
  ASSERT_EQ(again.trajectory.points.size(), r.trajectory.points.size());
  for (size_t i = 0; i < r.trajectory.points.size(); ++i) EXPECT_EQ(again.trajectory.points[i].q, r.trajectory.points[i].q);
  OracleParams coarse = p;
  coarse.K_distal = 8;  // 22.5° of the finger's 180° = 50.3 mm in eq. 17's metric, > move_radius 50 mm
  EXPECT_THROW(oracle_search(s4.limb, s4.objects, s4.world.gravity, s4.initial, coarse), std::invalid_argument);
}

TEST(Oracle, SearchesH5ForALimbOfFiveSegments) {
  // default_limb(5): the hand split into a palm and two finger segments. A static ball in reach
  // on a coarse H5 lattice (the wrist's 120° and each finger joint's 180° in 10 levels, 47 and 70 mm
  // of eq. 17's metric, each within one move of 80 mm):
  // the plan passes the independent check, and its contact is no earlier than the eq.-17 bound
  // (the wrist must come within the distal chain's reach of the ball, at c at most).
  const LimbModel m = default_limb(5);
  Object ball = falling_ball(Vec2(0.45, 0.30), -1.0);
  ball.motion.type = MotionType::fixed;
  ball.motion.velocity = Vec2::Zero();
  const std::vector<Object> objs{ball};
  const JointVec q0 = joints({deg2rad(-60), deg2rad(100), 0, 0, 0});
  OracleParams p;
  p.r = 16;
  p.K = 10;
  p.K_distal = 10;
  p.move_radius = 0.08;
  p.horizon = 0.6;
  const OracleResult r = oracle_search(m, objs, 9.81, q0, p);
  expect_valid_plan("H5 static ball", m, r, objs, p);
  ASSERT_TRUE(r.feasible);
  EXPECT_EQ(r.trajectory.points.back().q.size(), 5);
  const double gap = (ball.motion.position - forward_kinematics(m, q0).wrist).norm() - m.distal_length() - m.radius - ball.shape.radius;
  EXPECT_GE(r.contact_time, gap / m.c - p.dt) << "no faster than c";
}

TEST(Oracle, IsDeterministicAndValidatesItsParameters) {
  const LimbModel m;
  const Fig4 f4;
  const OracleResult a = oracle_search(m, f4.objects, 9.81, f4.q0), b = oracle_search(m, f4.objects, 9.81, f4.q0);
  ASSERT_EQ(a.trajectory.points.size(), b.trajectory.points.size());
  for (size_t i = 0; i < a.trajectory.points.size(); ++i) {
    EXPECT_EQ(a.trajectory.points[i].t, b.trajectory.points[i].t);
    EXPECT_EQ(a.trajectory.points[i].q, b.trajectory.points[i].q);
  }
  OracleParams p;
  p.move_radius = 0.001;  // shorter than a cell: no move exists
  EXPECT_THROW(oracle_search(m, f4.objects, 9.81, f4.q0, p), std::invalid_argument);
  p = OracleParams{};
  p.dt = 0;
  EXPECT_THROW(oracle_search(m, f4.objects, 9.81, f4.q0, p), std::invalid_argument);
}

TEST(Oracle, PluginRunsEveryScenario) {
  const std::filesystem::path dir = std::filesystem::path(LIMBWAVE_SOURCE_DIR) / "assets" / "scenarios";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    const sim::LoadResult l = load(entry.path().string());
    if (!l.ok()) continue;
    if (l.scenario->limb.segments < 3) {
      // The oracle searches H3, H4 or H5: a limb without a wrist is refused before the trial.
      EXPECT_THROW(sim::run_trial(*l.scenario, "oracle"), sim::PluginError) << entry.path();
      continue;
    }
    const sim::TrialResult r = sim::run_trial(*l.scenario, "oracle");
    ++n;
    const std::string name = entry.path().filename().string();
    std::printf("[ oracle   ] %-28s %-9s plans %d (ok %d), plan %.0f ms, contact %.3f s, max tracking %.1f mm: %s\n", name.c_str(),
                sim::outcome_name(r.outcome), r.plans, r.plans_ok, r.plan_ms.empty() ? 0.0 : r.plan_ms[0], r.contact_time,
                1e3 * r.max_tracking_error, r.reason.c_str());
    EXPECT_TRUE(r.outcome == sim::Outcome::caught || r.outcome == sim::Outcome::collided || r.outcome == sim::Outcome::missed)
        << name << ": " << r.reason;
    EXPECT_GE(r.plans, 1) << name;
    if (name == "fig2_falling_ball.yaml" || name == "fig4_hidden_ball.yaml" || name == "finger4_cup.yaml") {
      EXPECT_EQ(r.outcome, sim::Outcome::caught) << name << ": " << r.reason;
    }
  }
  EXPECT_GE(n, 2);
  // An infeasible scene: the oracle holds still and says so (plan_ok = 0), and the trial is missed.
  sim::LoadResult far = sim::load_scenario_file((dir / "fig2_falling_ball.yaml").string(), {"objects.ball.motion.position=[-0.70, 0.1]"});
  ASSERT_TRUE(far.ok()) << far.report();
  const sim::TrialResult r = sim::run_trial(*far.scenario, "oracle");
  EXPECT_EQ(r.outcome, sim::Outcome::missed) << r.reason;
  EXPECT_EQ(r.plans, 1);
  EXPECT_EQ(r.plans_ok, 0);
  // Bad configuration is refused at create().
  for (const char* bad : {"{\"dt\": -1}", "{\"speed\": 2}", "{\"r\": 40.5}"}) {
    sim::TrialOptions opt;
    opt.config = bad;
    EXPECT_THROW(sim::run_trial(*far.scenario, "oracle", opt), sim::PluginError) << bad;
  }
}


TEST(Oracle, CatchesAtTheMotorsSpeedWhatIsOutOfReachAtTheWristSpeedC) {
  // A free-fall draw (trial 35 of seed 1) with the limb hanging down and the ball 0.3 m above the
  // shoulder line, lost at z = 0.06 m after ≈ 0.2 s: the example Python policy catches it at
  // 0.073 s by swinging the hand at ≈ 10 m/s (benchmarks/results/eval-seed1), which eq. 17's
  // c = 1.5 m/s does not allow.
  const std::filesystem::path dir = std::filesystem::path(LIMBWAVE_SOURCE_DIR) / "assets" / "scenarios";
  const sim::LoadResult l = sim::load_scenario_file(
      (dir / "fig2_falling_ball.yaml").string(),
      {"objects.ball.motion.position=[0.272180292, 0.297573783]", "limb.initial.shoulder=-82.4935073",
       "limb.initial.elbow=123.628229", "limb.initial.wrist=-20.7914532", "objects.ball.lost_below=0.0600478333",
       "world.duration=0.7"});
  ASSERT_TRUE(l.ok()) << l.report();
  const Scenario& s = *l.scenario;
  // The oracle limited to stages 1-3 (all at c) finds no catch; with stage 4 (6 m/s, 40 rad/s at
  // the joints) it catches in Bullet, through the same motors, and says the catch is narrow.
  const sim::TrialResult slow = sim::run_trial(s, "oracle", [] {
    sim::TrialOptions o;
    o.config = R"({"stages": 3})";
    return o;
  }());
  EXPECT_EQ(slow.outcome, sim::Outcome::missed) << slow.reason;
  EXPECT_EQ(slow.plans_ok, 0);
  const sim::TrialResult fast = sim::run_trial(s, "oracle");
  EXPECT_EQ(fast.outcome, sim::Outcome::caught) << fast.reason;
  ASSERT_FALSE(fast.plan_notes.empty());
  EXPECT_NE(fast.plan_notes.front().second.find("faster than the wrist speed c"), std::string::npos)
      << fast.plan_notes.front().second;
  EXPECT_LT(fast.contact_time, 0.25);
  EXPECT_GT(fast.peak_speed.maxCoeff(), 15.0) << "a joint beyond the 15 rad/s of stages 1-3";
}

TEST(Oracle, TakesOnlyTheCatchThePhysicsRolloutConfirms) {
  // A two-balls draw (trial 151 of seed 1) that the GCM caught and the oracle of the last campaign
  // did not: its earliest catch, at 3 m/s, swings the forearm past the falling second ball, and the
  // torque-limited motors, lagging and then overshooting that plan by 1–3 cm, touch it. The oracle
  // plays each catch it finds in the host's physics (LW_FLAG_PHYSICS_ROLLOUT) and takes the first
  // one that catches there.
  const std::filesystem::path dir = std::filesystem::path(LIMBWAVE_SOURCE_DIR) / "assets" / "scenarios";
  const sim::LoadResult l = sim::load_scenario_file(
      (dir / "two_balls.yaml").string(),
      {"objects.ball.motion.position=[0.577109044, 0.627163306]", "objects.other.motion.position=[0.311865504, 0.216693265]",
       "objects.other.motion.velocity=[-0.145355682, -0.0449085799]", "objects.other.shape.radius=0.05",
       "limb.initial.shoulder=-67.3593937"});
  ASSERT_TRUE(l.ok()) << l.report();
  const Scenario& s = *l.scenario;
  const sim::TrialResult r = sim::run_trial(s, "oracle");
  ASSERT_EQ(r.outcome, sim::Outcome::caught) << r.reason;
  ASSERT_FALSE(r.plan_notes.empty());
  const std::string& note = r.plan_notes.front().second;
  EXPECT_EQ(r.plans, 1) << "a confirmed catch is never planned again";
  // The rollout played the very commands the trial then gave: its catch instant is the trial's, to
  // the note's printed millisecond (both are whole physics steps of 1 ms).
  char at[64];
  std::snprintf(at, sizeof at, "the physics rollout confirms it: caught at t = %.3f s", r.contact_time);
  EXPECT_NE(note.find(at), std::string::npos) << note;
  EXPECT_NE(note.find("the motors would not follow, the first collided"), std::string::npos) << note;
  // Without the rollout the oracle follows the first catch it finds, and the trial shows what the
  // rollout said of it: the limb touches the second ball.
  const sim::TrialResult plain = sim::run_trial(s, "oracle", [] {
    sim::TrialOptions o;
    o.config = R"({"rollout": 0})";
    return o;
  }());
  EXPECT_EQ(plain.outcome, sim::Outcome::collided) << plain.reason;
  EXPECT_EQ(plain.contact_object, 1) << "the second ball";
}

TEST(Oracle, KeepsThePlannersMarginAtTheFasterSpeedsWhereTheMotorsLag) {
  // Dodge trial 2 of seed 1: a 3.5 cm stone lands on the resting forearm at ≈ 0.1 s and the target
  // is within reach from ≈ 0.35 s. No catch keeps c; at 3 m/s the hand passes under the falling
  // stone. Stage 4 used to search with the tight margin alone (1.5 mm), and its plan was followed
  // 4 mm behind by the motors (the trial's max tracking error): the hand hit the stone at 0.109 s
  // while gcm-h3, keeping its 10 mm margin, caught the ball — the "ceiling" lost to a controller.
  // Now each speed tries the scenario's margin first.
  const std::filesystem::path dir = std::filesystem::path(LIMBWAVE_SOURCE_DIR) / "assets" / "scenarios";
  const sim::LoadResult l = sim::load_scenario_file(
      (dir / "dodge.yaml").string(),
      {"objects.ball.motion.position=[0.63710418, 0.916567816]", "objects.stone.motion.position=[0.232138979, 0.0554180459]",
       "objects.stone.shape.radius=0.035", "objects.dart.motion.position=[0.971833647, 0.146129389]",
       "objects.dart.motion.velocity=[-1.87437542, 0.0851112071]", "limb.initial.shoulder=-55.6442344"});
  ASSERT_TRUE(l.ok()) << l.report();
  const Scenario& s = *l.scenario;
  const Scenario future = sim::physics_future(s);
  LimbModel fast = s.limb;
  fast.c = 2 * s.limb.c;
  OracleParams p;
  p.ground_z = s.world.ground_z;
  p.max_joint_speed = 40;
  p.horizon = s.world.duration;
  p.dt *= s.limb.c / fast.c;
  // Whether the plan's capsules, inflated by the 4 mm the motors lagged, touch an obstacle before
  // the contact (sampled every 0.25 ms, 10 times denser than the search's ticks).
  auto hit_when_lagging = [&](const OracleResult& r) {
    ExtendedOptions eo;
    eo.obstacle_margin = 0.004;
    ExtendedObjects ext(fast, future.objects, s.world.gravity, eo);
    for (int n = 0; n * 2.5e-4 < r.contact_time - 0.01; ++n) {
      JointVec q, qd;
      r.trajectory.sample(n * 2.5e-4, q, qd);
      ext.set_time(n * 2.5e-4);
      if (ext.classify(forward_kinematics(fast, q)).cls == CellClass::obstacle) return true;
    }
    return false;
  };
  p.obstacle_margin = 0.0015;
  const OracleResult tight = oracle_search(fast, future.objects, s.world.gravity, s.initial, p);
  ASSERT_TRUE(tight.feasible) << tight.reason;
  EXPECT_TRUE(hit_when_lagging(tight)) << "the tight plan passes the stone closer than the motors' lag";
  p.obstacle_margin = s.planner.obstacle_margin;
  const OracleResult kept = oracle_search(fast, future.objects, s.world.gravity, s.initial, p);
  ASSERT_TRUE(kept.feasible) << kept.reason;
  EXPECT_FALSE(hit_when_lagging(kept));
  const sim::TrialResult r = sim::run_trial(s, "oracle", [] {
    sim::TrialOptions o;
    o.seed = 13128936800150057726ull;
    return o;
  }());
  EXPECT_EQ(r.outcome, sim::Outcome::caught) << r.reason;
}
