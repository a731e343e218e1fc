// The potential-field baselines (pf-khatib, pf-intercept, pf-dynamic): the fields themselves as pure
// functions (plugin/controllers/pf/pf_field.hpp, no physics), and the plugins in closed-loop trials.
// Nothing here asserts that a baseline fails: a benchmark is only honest if they are as good as
// they can be.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <tuple>

#include "../plugin/controllers/pf/pf_field.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"

using namespace limbwave;
using namespace limbwave::sim;

namespace {

const pf::Kind kKinds[] = {pf::Kind::khatib, pf::Kind::intercept, pf::Kind::dynamic};
const char* const kPlugins[] = {"pf-khatib", "pf-intercept", "pf-dynamic"};

Scenario load(const std::string& path, const std::vector<std::string>& sets = {}) {
  const LoadResult r = load_scenario_file(path, sets);
  EXPECT_TRUE(r.ok()) << r.report();
  return *r.scenario;
}

std::string scenario_path(const std::string& name) { return std::string(LIMBWAVE_SOURCE_DIR) + "/assets/scenarios/" + name; }

// A configuration drawn uniformly inside the joint limits of the default limb.
JointVec random_q(const LimbModel& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  JointVec q = JointVec::Zero(m.segments);
  for (int k = 0; k < m.segments; ++k) q[k] = m.limits[static_cast<size_t>(k)].lo + u(rng) * m.limits[static_cast<size_t>(k)].width();
  return q;
}

// A random shape of every kind near `around`.
Object random_object(std::mt19937& rng, const Vec2& around, double spread) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Object o;
  o.role = Role::obstacle;
  const int kind = static_cast<int>((u(rng) + 1) * 2) % 4;
  o.shape.type = static_cast<ShapeType>(kind);
  o.shape.radius = 0.01 + 0.02 * (u(rng) + 1);
  o.shape.length = 0.05 + 0.1 * (u(rng) + 1);
  o.shape.size = Vec2(0.01 + 0.05 * (u(rng) + 1), 0.02 + 0.2 * (u(rng) + 1));
  o.shape.vertices = {Vec2(-0.03, -0.02), Vec2(0.04, -0.03), Vec2(0.05, 0.03), Vec2(-0.02, 0.05)};
  o.motion.position = around + spread * Vec2(u(rng), u(rng));
  o.motion.angle = kPi * u(rng);
  o.motion.velocity = Vec2(2 * u(rng), 2 * u(rng));
  return o;
}

pf::FieldObject field_object(const Object& o, bool target = false) {
  pf::FieldObject f;
  ObjectState st;
  st.position = o.motion.position;
  st.angle = o.motion.angle;
  st.velocity = o.motion.velocity;
  f.shape = place(o.shape, st);
  f.velocity = o.motion.velocity;
  f.target = target;
  return f;
}

// Only the attraction: no repulsion, no joint-limit potentials.
pf::Params attraction_only(pf::Kind k) {
  pf::Params p = pf::default_params(k);
  p.eta = p.eta_target = p.eta_limit = 0;
  p.ground = 0;
  return p;
}

}  // namespace

// ---- the fields, without physics ----

TEST(PfField, JacobianTransposeAttractionDescends) {
  // τ = J_hᵀ k_p (x_d − x): a small step along q̇ = K τ decreases ‖x − x_d‖ wherever τ ≠ 0, since
  // d/dt ½‖x − x_d‖² = −K k_p ‖J_hᵀ(x_d − x)‖² ≤ 0. pf-dynamic at rest with a resting goal is the
  // same field.
  const LimbModel m;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  int checked = 0;
  for (pf::Kind k : kKinds) {
    const pf::Params p = attraction_only(k);
    for (int i = 0; i < 400; ++i) {
      pf::FieldInput in;
      in.q = random_q(m, rng);
      in.has_goal = true;
      in.goal = Vec2(u(rng), u(rng));
      const pf::FieldOutput f = pf::evaluate(m, p, k, in);
      if (f.tau.norm() < 1e-6) continue;  // a critical point of the attraction (singular J_hᵀ Δx)
      const double d0 = (f.hand - in.goal).norm();
      const double eps = 1e-5 / f.qd.norm();  // a 10 µrad step
      pf::FieldInput next = in;
      next.q = in.q + eps * f.qd;
      const double d1 = (pf::evaluate(m, p, k, next).hand - in.goal).norm();
      EXPECT_LT(d1, d0) << "q = " << in.q.transpose() << ", goal = " << in.goal.transpose();
      // The rate matches −K k_p ‖J_hᵀ Δx‖² / ‖Δx‖ (first order).
      const double rate = -p.joint_gain * p.k_p * f.tau_att.squaredNorm() / (p.k_p * p.k_p) / d0;
      EXPECT_NEAR((d1 - d0) / eps, rate, 1e-2 * std::abs(rate) + 1e-6);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1100);
}

TEST(PfField, TheHandPointRunsAlongTheHandAndItsFingers) {
  // hand_point is a fraction of everything beyond the wrist: for the 4-segment limb (palm 0.07 m,
  // finger 0.05 m) 1 is the fingertip, 0.5 (0.06 m) lies on the palm, 0.75 (0.09 m) 0.02 m along
  // the finger; for 3 segments it is wrist + h·hand_point along the hand; without a hand, the tip.
  // Tolerance: a few ulps of a 0.72 m arm.
  pf::Params p = pf::default_params(pf::Kind::khatib);
  const LimbModel m4 = default_limb(4);
  const LimbPose pose4 = forward_kinematics(m4, joints({-0.9, 2.0, 0.4, -0.7}));
  const auto along = [&](int k, double s) {
    const auto ab = pose4.segment(k);
    return Vec2(ab[0] + s / m4.length[static_cast<size_t>(k)] * (ab[1] - ab[0]));
  };
  const std::vector<std::tuple<double, int, double>> cases = {{1.0, 3, 0.05}, {0.5, 2, 0.06}, {0.75, 3, 0.02}, {0.0, 2, 0.0}};
  for (const auto& [frac, seg, s] : cases) {
    p.hand_point = frac;
    const pf::HandPoint hp = pf::hand_point(m4, p, pose4);
    EXPECT_EQ(hp.segment, static_cast<Segment>(seg)) << frac;
    EXPECT_NEAR(hp.s, s, 1e-15) << frac;
    EXPECT_LT((hp.x - along(seg, s)).norm(), 1e-15) << frac;
  }
  const LimbModel m3;
  const LimbPose pose3 = forward_kinematics(m3, joints({-0.9, 2.0, 0.4}));
  p.hand_point = 0.5;
  const pf::HandPoint h3 = pf::hand_point(m3, p, pose3);
  EXPECT_EQ(h3.segment, Segment::hand);
  EXPECT_EQ(h3.x, Vec2(pose3.wrist + 0.06 * Vec2(std::cos(pose3.hand_angle), std::sin(pose3.hand_angle))));
  const LimbModel m2 = default_limb(2);
  const LimbPose pose2 = forward_kinematics(m2, joints({-0.9, 2.0}));
  EXPECT_EQ(pf::hand_point(m2, p, pose2).x, pose2.tip);
}

TEST(PfField, FirasRepulsionIsZeroBeyondRho0AndGrowsTowardsContact) {
  const double rho0 = 0.05, eta = 1e-3, rho_min = 0.002;
  for (double rho : {rho0, rho0 + 1e-9, 0.06, 0.5, 10.0}) {
    EXPECT_EQ(pf::firas_force(rho, rho0, eta, rho_min), 0.0) << rho;
    EXPECT_EQ(pf::firas_potential(rho, rho0, eta, rho_min), 0.0) << rho;
  }
  double prev_f = 0, prev_u = 0;
  for (double rho = rho0 - 1e-4; rho > rho_min; rho -= 1e-4) {
    const double f = pf::firas_force(rho, rho0, eta, rho_min), u = pf::firas_potential(rho, rho0, eta, rho_min);
    EXPECT_GT(f, prev_f) << rho;
    EXPECT_GT(u, prev_u) << rho;
    // The force is −dU/dρ.
    const double h = 1e-7;
    const double du = (pf::firas_potential(rho + h, rho0, eta, rho_min) - pf::firas_potential(rho - h, rho0, eta, rho_min)) / (2 * h);
    EXPECT_NEAR(f, -du, 1e-5 * f + 1e-9) << rho;
    prev_f = f;
    prev_u = u;
  }
  EXPECT_GT(pf::firas_force(0.005, rho0, eta, rho_min), 100 * pf::firas_force(0.04, rho0, eta, rho_min));

  // In the field: a ball above the resting hand's tip moved towards it along the same line (the
  // same closest point, so the same Jacobian) pushes harder the closer it is, and not at all
  // beyond ρ0; a step along the push opens the clearance.
  const LimbModel m;
  const pf::Params p = pf::default_params(pf::Kind::khatib);
  const JointVec q = joints({deg2rad(-60), deg2rad(100), 0.0});
  const LimbPose pose = forward_kinematics(m, q);
  const Vec2 out_dir(-std::sin(pose.hand_angle), std::cos(pose.hand_angle));  // normal to the hand, up
  const Vec2 mid = 0.5 * (pose.wrist + pose.tip);
  Object ball;
  ball.shape.radius = 0.03;
  double prev = -1;
  for (double clearance : {0.2, 0.06, 0.0501, 0.045, 0.04, 0.03, 0.02, 0.01, 0.005}) {
    ball.motion.position = mid + (clearance + m.radius + ball.shape.radius) * out_dir;
    pf::FieldInput in;
    in.q = q;
    in.objects = {field_object(ball)};
    const pf::FieldOutput f = pf::evaluate(m, p, pf::Kind::khatib, in);
    EXPECT_NEAR(f.min_clearance, clearance, 1e-9);
    const double push = f.tau_rep.norm();
    if (clearance >= p.rho0) {
      EXPECT_EQ(push, 0.0) << clearance;
    } else {
      EXPECT_GT(push, prev) << clearance;
      pf::FieldInput next = in;
      next.q = q + 1e-6 / f.qd.norm() * f.qd;
      EXPECT_GT(pf::evaluate(m, p, pf::Kind::khatib, next).min_clearance, clearance) << clearance;
    }
    prev = push;
  }
}

TEST(PfField, GeCuiRepulsionGrowsWithApproachSpeed) {
  const double rho0 = 0.05, eta = 0.02, a = 40, rho_min = 0.002;
  const Vec2 away(0, 1);  // the obstacle is below the limb point
  // At rest: zero beyond ρ0, η/ρ² inside.
  EXPECT_EQ(pf::ge_cui_force(0.06, away, Vec2::Zero(), rho0, eta, a, rho_min, true).norm(), 0.0);
  EXPECT_NEAR(pf::ge_cui_force(0.03, away, Vec2::Zero(), rho0, eta, a, rho_min, true).y(), eta / (0.03 * 0.03), 1e-9);
  // Approaching (the limb point moves towards the obstacle, −y): stronger, and felt from farther.
  double prev = 0;
  for (double v : {0.0, 0.3, 0.8, 1.5, 2.5}) {
    const Vec2 f = pf::ge_cui_force(0.04, away, Vec2(0, -v), rho0, eta, a, rho_min, true);
    EXPECT_GT(f.y(), prev) << v;
    EXPECT_NEAR(f.x(), 0.0, 1e-12);
    prev = f.y();
  }
  EXPECT_GT(pf::ge_cui_force(0.07, away, Vec2(0, -1.5), rho0, eta, a, rho_min, true).y(), 0.0);  // ρm = 2.8 cm
  // F_rep2 pushes on along the side the point already passes.
  EXPECT_GT(pf::ge_cui_force(0.04, away, Vec2(0.5, -1.0), rho0, eta, a, rho_min, true).x(), 0.0);
  // Receding: like at rest (default), or nothing (Ge & Cui's original).
  EXPECT_NEAR(pf::ge_cui_force(0.03, away, Vec2(0, 1), rho0, eta, a, rho_min, true).y(), eta / (0.03 * 0.03), 1e-9);
  EXPECT_EQ(pf::ge_cui_force(0.03, away, Vec2(0, 1), rho0, eta, a, rho_min, false).norm(), 0.0);
}

TEST(PfField, ClosestPairsAgreeWithGeometry2d) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int i = 0; i < 4000; ++i) {
    const Vec2 a(u(rng), u(rng)), b(u(rng), u(rng));
    const Object o = random_object(rng, Vec2::Zero(), 0.3);
    const pf::FieldObject f = field_object(o);
    const pf::Closest c = pf::segment_shape_closest(a, b, f.shape);
    const double d = segment_shape_distance(a, b, f.shape);
    ASSERT_NEAR(c.distance, d, 1e-9) << "shape " << shape_name(o.shape.type) << " case " << i;
    EXPECT_NEAR(point_segment_distance(c.on_limb, a, b), 0.0, 1e-9);
    EXPECT_NEAR(c.s, (c.on_limb - a).norm(), 1e-9);
    EXPECT_NEAR(c.normal.norm(), 1.0, 1e-9);
    if (d > 1e-6) {
      // The closest limb point is at that distance, and moving it along the normal opens it.
      EXPECT_NEAR(segment_shape_distance(c.on_limb, c.on_limb, f.shape), d, 1e-9);
      EXPECT_GT(segment_shape_distance(c.on_limb + 1e-4 * c.normal, c.on_limb + 1e-4 * c.normal, f.shape), d);
    }
  }
}

// Random states near obstacles, goals anywhere, joints anywhere in (and a little beyond) their
// limits, fast observed motions: the command of every baseline obeys the speed cap and the limits.
TEST(PfField, CommandsRespectTheSpeedBoundAndTheJointLimits) {
  const LimbModel m;
  const double dt = 0.01;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int n = 0;
  for (pf::Kind k : kKinds) {
    const pf::Params p = pf::default_params(k);
    for (int i = 0; i < 600; ++i) {
      pf::FieldInput in;
      in.q = random_q(m, rng);
      if (i % 5 == 0) in.q[1] = (i % 10 == 0) ? m.elbow().hi - 0.001 : m.elbow().lo + 0.001;  // at a stop
      if (i % 7 == 0) in.q[2] = m.wrist().hi + 0.01 * u(rng);
      in.qd = 8.0 * joints({u(rng), u(rng), u(rng)});
      in.has_goal = i % 9 != 0;
      in.goal = 0.8 * Vec2(u(rng), u(rng));
      in.goal_velocity = 3.0 * Vec2(u(rng), u(rng));
      in.ground_z = -0.6;
      const LimbPose pose = forward_kinematics(m, in.q);
      for (int j = 0; j < 3; ++j) in.objects.push_back(field_object(random_object(rng, pose.segment(Segment(j))[1], 0.06), j == 2));
      // The motors' target may lag or lead the observed pose, even past a limit.
      JointVec q_ref = in.q + 0.04 * joints({u(rng), u(rng), u(rng)});
      const pf::JointCommand c = pf::integrate_tick(m, p, k, in, q_ref, dt);
      ASSERT_TRUE(c.q.allFinite() && c.qd.allFinite());
      EXPECT_LE(pf::compound_speed(m, in.q, c.qd), 1.01 * m.c) << "kind " << static_cast<int>(k) << " case " << i;
      EXPECT_LE(c.qd.cwiseAbs().maxCoeff(), p.max_joint_speed + 1e-9);
      const auto& lim = m.limits;
      for (int j = 0; j < 3; ++j) {
        const double end = c.q[j] + c.qd[j] * dt;
        EXPECT_GE(c.q[j], lim[j].lo + p.limit_margin - 1e-9) << "joint " << j << " case " << i;
        EXPECT_LE(c.q[j], lim[j].hi - p.limit_margin + 1e-9) << "joint " << j << " case " << i;
        EXPECT_GE(end, lim[j].lo + p.limit_margin - 1e-9) << "joint " << j << " case " << i;
        EXPECT_LE(end, lim[j].hi - p.limit_margin + 1e-9) << "joint " << j << " case " << i;
      }
      ++n;
    }
  }
  EXPECT_EQ(n, 1800);
}

TEST(PfField, InterceptIsTheEarliestReachablePointOfThePath) {
  const LimbModel m;
  Object ball;
  ball.role = Role::target;
  ball.motion.position = Vec2(0.58, 0.60);
  ball.lost_below = -0.05;
  const double g = 9.81, contact = 0.045, reach = m.workspace_radius() + contact;
  const Vec2 hand(0.545, -0.116);
  const pf::Intercept ic = pf::earliest_intercept(ball, g, hand, m.c, contact, reach, 1.0, 0.005, -1.0);
  ASSERT_TRUE(ic.found);
  auto reachable = [&](double t) {
    const Vec2 p = predict(ball, t, g).position;
    return p.norm() <= reach && (p - hand).norm() - contact <= m.c * t;
  };
  EXPECT_TRUE(reachable(ic.t));
  for (double t = 0; t < ic.t - 2e-4; t += 1e-3) EXPECT_FALSE(reachable(t)) << t;
  EXPECT_NEAR((ic.point - predict(ball, ic.t, g).position).norm(), 0.0, 1e-12);
  EXPECT_GT(ic.t, 0.2);
  EXPECT_LT(ic.t, lost_time(ball, g));
  // Nothing reachable before the ball is lost: none (the plugin then falls back to the current centre).
  ball.lost_below = 0.5;
  EXPECT_FALSE(pf::earliest_intercept(ball, g, hand, m.c, contact, reach, 1.0, 0.005, -1.0).found);
  // A ball already at the hand is intercepted at once.
  ball.lost_below = -0.5;
  ball.motion.position = hand + Vec2(0, 0.04);
  const pf::Intercept now = pf::earliest_intercept(ball, g, hand, m.c, contact, reach, 1.0, 0.005, -1.0);
  ASSERT_TRUE(now.found);
  EXPECT_EQ(now.t, 0.0);
}

// ---- the plugins in closed loop ----

TEST(Baselines, EveryPluginRunsEveryScenario) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(LIMBWAVE_SOURCE_DIR) + "/assets/scenarios"))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty());
  for (const auto& f : files) {
    const Scenario s = load(f.string());
    for (const char* c : kPlugins) {
      const TrialResult r = run_trial(s, c);
      EXPECT_TRUE(r.outcome == Outcome::caught || r.outcome == Outcome::collided || r.outcome == Outcome::missed)
          << c << " on " << f.filename() << ": " << outcome_name(r.outcome) << " — " << r.reason;
      // A field computation every control tick, each reported as a successful plan.
      EXPECT_GE(r.plans, 1) << c;
      EXPECT_EQ(r.plans_ok, r.plans) << c;
      EXPECT_EQ(r.plan_ms.size(), static_cast<size_t>(r.plans)) << c;
      EXPECT_EQ(r.controller, c);
    }
  }
}

TEST(Baselines, KhatibAndInterceptCatchTheFallingBall) {
  // Fig. 2 has no obstacles: a potential field should manage.
  const Scenario s = load(scenario_path("fig2_falling_ball.yaml"));
  for (const char* c : {"pf-khatib", "pf-intercept"}) {
    const TrialResult r = run_trial(s, c);
    EXPECT_EQ(r.outcome, Outcome::caught) << c << ": " << r.reason;
    EXPECT_EQ(r.contact_link, static_cast<int>(Segment::hand)) << c;
  }
}

TEST(Baselines, TrialsAreDeterministic) {
  const Scenario s = load(scenario_path("fig2_falling_ball.yaml"));
  for (const char* c : kPlugins) {
    const TrialResult a = run_trial(s, c), b = run_trial(s, c);
    EXPECT_EQ(result_json(a, false).dump(), result_json(b, false).dump()) << c;
  }
}

TEST(Baselines, ConfigIsValidated) {
  const Scenario s = load(scenario_path("fig2_falling_ball.yaml"));
  auto error_of = [&](const char* c, const char* cfg) -> std::string {
    TrialOptions o;
    o.config = cfg;
    try {
      run_trial(s, c, o);
    } catch (const PluginError& e) {
      return e.what();
    }
    return "";
  };
  // Every parameter is a key; a key of another baseline, a typo, or a bad value is refused.
  EXPECT_NE(error_of("pf-khatib", R"({"k_vv": 1})").find("unknown config key 'k_vv'"), std::string::npos);
  EXPECT_NE(error_of("pf-khatib", R"({"k_v": 1})").find("unknown config key 'k_v'"), std::string::npos);
  EXPECT_NE(error_of("pf-dynamic", R"({"horizon": 1})").find("unknown config key 'horizon'"), std::string::npos);
  EXPECT_NE(error_of("pf-intercept", R"({"joint_gain": 0})").find("joint_gain"), std::string::npos);
  EXPECT_NE(error_of("pf-intercept", R"({"rho0": "far"})").find("'rho0' must be a number"), std::string::npos);
  EXPECT_EQ(error_of("pf-khatib", R"({"k_p": 120, "eta": 2e-3, "rho0": 0.06, "substeps": 5})"), "");
  EXPECT_EQ(error_of("pf-intercept", R"({"predict_step": 0.002, "horizon": 0.3, "hand_point": 0.5})"), "");
  EXPECT_EQ(error_of("pf-dynamic", R"({"k_v": 1, "a_max": 30, "static_repulsion": 0, "velocity_lag": 0.01})"), "");
}
