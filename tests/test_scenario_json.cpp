// Scenario JSON (the plugin ABI's scene): exact round trips field by field, byte-stable text,
// and errors that name the JSON path.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <random>

#include "limbwave/scenario_json.hpp"
#include "limbwave/sim/scenario_io.hpp"

using namespace limbwave;
namespace fs = std::filesystem;

namespace {

// Bit-exact double comparison: -0.0 differs from 0.0, and a NaN equals a NaN.
void same(double a, double b, const std::string& what) {
  if (std::isnan(a) && std::isnan(b)) return;
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a), std::bit_cast<std::uint64_t>(b)) << what << ": " << a << " vs " << b;
}
template <int N>
void same(const Eigen::Matrix<double, N, 1>& a, const Eigen::Matrix<double, N, 1>& b, const std::string& what) {
  for (int i = 0; i < N; ++i) same(a[i], b[i], what + "[" + std::to_string(i) + "]");
}
void same(const JointLimits& a, const JointLimits& b, const std::string& what) {
  same(a.lo, b.lo, what + ".lo");
  same(a.hi, b.hi, what + ".hi");
}
void same(const JointVec& a, const JointVec& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (Eigen::Index i = 0; i < a.size(); ++i) same(a[i], b[i], what + "[" + std::to_string(i) + "]");
}
// The first n entries of a per-segment array (the JSON carries only those).
template <class T>
void same(const std::array<T, kMaxSegments>& a, const std::array<T, kMaxSegments>& b, int n, const std::string& what) {
  for (int i = 0; i < n; ++i) same(a[static_cast<size_t>(i)], b[static_cast<size_t>(i)], what + "[" + std::to_string(i) + "]");
}

void same(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  const LimbModel &la = a.limb, &lb = b.limb;
  ASSERT_EQ(la.segments, lb.segments);
  const int n = la.segments;
  same(la.length, lb.length, n, "limb.length");
  same(la.radius, lb.radius, "limb.radius");
  same(la.limits, lb.limits, n, "limb.limits");
  EXPECT_EQ(la.shoulder_continuous, lb.shoulder_continuous);
  same(la.c, lb.c, "limb.c");
  for (int k = 2; k < n; ++k) same(la.gamma0[static_cast<size_t>(k)], lb.gamma0[static_cast<size_t>(k)], "limb.gamma0");
  same(a.limb.mass, b.limb.mass, n, "limb.mass");
  same(a.limb.torque_limit, b.limb.torque_limit, n, "limb.torque_limit");
  same(a.physics.joint_damping, b.physics.joint_damping, "physics.joint_damping");
  same(a.physics.kp, b.physics.kp, "physics.kp");
  same(a.physics.kd, b.physics.kd, "physics.kd");
  same(a.initial, b.initial, "initial");
  same(a.world.gravity, b.world.gravity, "world.gravity");
  same(a.world.ground_z, b.world.ground_z, "world.ground_z");
  same(a.world.duration, b.world.duration, "world.duration");
  same(a.world.physics_rate, b.world.physics_rate, "world.physics_rate");
  same(a.world.control_rate, b.world.control_rate, "world.control_rate");
  same(a.world.workspace_radius, b.world.workspace_radius, "world.workspace_radius");
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t i = 0; i < a.objects.size(); ++i) {
    const Object &oa = a.objects[i], &ob = b.objects[i];
    const std::string p = "objects[" + std::to_string(i) + "].";
    EXPECT_EQ(oa.name, ob.name);
    EXPECT_EQ(oa.role, ob.role);
    EXPECT_EQ(oa.shape.type, ob.shape.type);
    same(oa.shape.radius, ob.shape.radius, p + "shape.radius");
    same(oa.shape.size, ob.shape.size, p + "shape.size");
    same(oa.shape.length, ob.shape.length, p + "shape.length");
    ASSERT_EQ(oa.shape.vertices.size(), ob.shape.vertices.size());
    for (size_t k = 0; k < oa.shape.vertices.size(); ++k)
      same(oa.shape.vertices[k], ob.shape.vertices[k], p + "shape.vertices");
    same(oa.shape.depth, ob.shape.depth, p + "shape.depth");
    EXPECT_EQ(oa.motion.type, ob.motion.type);
    same(oa.motion.position, ob.motion.position, p + "motion.position");
    same(oa.motion.angle, ob.motion.angle, p + "motion.angle");
    same(oa.motion.velocity, ob.motion.velocity, p + "motion.velocity");
    same(oa.motion.angular_velocity, ob.motion.angular_velocity, p + "motion.angular_velocity");
    ASSERT_EQ(oa.motion.waypoints.size(), ob.motion.waypoints.size());
    for (size_t k = 0; k < oa.motion.waypoints.size(); ++k) {
      same(oa.motion.waypoints[k].t, ob.motion.waypoints[k].t, p + "waypoints.t");
      same(oa.motion.waypoints[k].position, ob.motion.waypoints[k].position, p + "waypoints.position");
      same(oa.motion.waypoints[k].angle, ob.motion.waypoints[k].angle, p + "waypoints.angle");
    }
    same(oa.mass, ob.mass, p + "mass");
    same(oa.restitution, ob.restitution, p + "restitution");
    same(oa.friction, ob.friction, p + "friction");
    same(oa.lost_below, ob.lost_below, p + "lost_below");
    same(oa.lost_at, ob.lost_at, p + "lost_at");
  }
  const PlannerSettings &pa = a.planner, &pb = b.planner;
  EXPECT_EQ(pa.space, pb.space);
  EXPECT_EQ(pa.r, pb.r);
  EXPECT_EQ(pa.K, pb.K);
  same(pa.alpha_star, pb.alpha_star, "planner.alpha_star");
  EXPECT_EQ(pa.stencil, pb.stencil);
  EXPECT_EQ(pa.mode, pb.mode);
  same(pa.d0, pb.d0, "planner.d0");
  same(pa.h, pb.h, "planner.h");
  same(pa.u_th, pb.u_th, "planner.u_th");
  same(pa.start_radius, pb.start_radius, "planner.start_radius");
  same(pa.horizon, pb.horizon, "planner.horizon");
  EXPECT_EQ(pa.policy, pb.policy);
  same(pa.kick_angle, pb.kick_angle, "planner.kick_angle");
  same(pa.effort_weights, pb.effort_weights, "planner.effort_weights");
  same(pa.obstacle_margin, pb.obstacle_margin, "planner.obstacle_margin");
  same(pa.target_margin, pb.target_margin, "planner.target_margin");
  same(pa.time_slack, pb.time_slack, "planner.time_slack");
  EXPECT_EQ(pa.threads, pb.threads);
  same(a.noise.position_sigma, b.noise.position_sigma, "noise.position_sigma");
  same(a.noise.velocity_sigma, b.noise.velocity_sigma, "noise.velocity_sigma");
  same(a.noise.drop_probability, b.noise.drop_probability, "noise.drop_probability");
  same(a.noise.latency, b.noise.latency, "noise.latency");
}

void round_trips(const Scenario& s) {
  const nlohmann::json j = to_json(s);
  same(s, scenario_from_json(j));
  const std::string text = scenario_to_json_text(s);
  EXPECT_EQ(text, scenario_to_json_text(s));  // deterministic
  const Scenario back = scenario_from_json_text(text);
  same(s, back);
  EXPECT_EQ(scenario_to_json_text(back), text);  // stable through a round trip
  EXPECT_EQ(text.find('\n'), std::string::npos);  // compact
}

// Every shape and motion type, with values that do not print short in decimal.
Scenario every_kind() {
  Scenario s;
  s.name = "every kind";
  s.description = "unicode: θ, α — and \"quotes\"";
  s.limb.length[0] = 0.1 + 0.2;
  s.limb.limits[2] = {deg2rad(-59.9), deg2rad(61.3)};
  s.limb.shoulder_continuous = true;
  s.initial = joints({-1.0 / 3, 2.0 / 3, -0.0});
  s.physics.kp = 1e-300;
  s.physics.joint_damping = std::numeric_limits<double>::denorm_min();
  s.limb.mass = {1.0 / 3, 1e-3, 7.25};
  s.limb.torque_limit = {80, 1.0 / 7, 1e6};
  s.world.ground_z = -std::numeric_limits<double>::max();
  s.planner = {Space::H2, 77, 5, deg2rad(12.5), StencilKind::compact, 0.7, 0.123456789012345678, 0.45, 3.25, 1.75,
               TargetPolicy::least_effort, PlanMode::paper, deg2rad(-33), Vec3(0.5, 2, 1e-9), 0.02, 0.003, 0.05, 4};
  s.noise = {0.001, 0.01, 0.1, 0.02};
  Object ball;
  ball.name = "ball";
  ball.role = Role::target;
  ball.motion.position = Vec2(0.58, 0.6);
  ball.motion.velocity = Vec2(-0.1, 1.0 / 7);
  ball.lost_below = -0.05;
  ball.lost_at = 0.6125;
  Object box;
  box.name = "box";
  box.shape.type = ShapeType::box;
  box.shape.size = Vec2(0.02, 0.3);
  box.shape.depth = 0.5;
  box.motion.type = MotionType::fixed;
  box.motion.position = Vec2(1.1, 0.2);
  box.motion.angle = deg2rad(15);
  box.friction = 0.9;  // lost_below stays -inf: written as "-inf"
  Object cap;
  cap.name = "cap";
  cap.shape.type = ShapeType::capsule;
  cap.shape.radius = 0.01;
  cap.shape.length = 0.25;
  cap.motion.type = MotionType::kinematic;
  cap.motion.position = Vec2(1.3, -0.2);
  cap.motion.velocity = Vec2(0, 0.3);
  cap.motion.angular_velocity = deg2rad(90);
  Object poly;
  poly.name = "poly";
  poly.shape.type = ShapeType::polygon;
  poly.shape.vertices = {Vec2(0, 0), Vec2(0.1, 0), Vec2(0.05, 0.1 / 3)};
  poly.motion.type = MotionType::kinematic;
  poly.motion.waypoints = {{0.0, Vec2(1.5, 0.5), 0.0}, {0.25, Vec2(1.4, 0.6), deg2rad(10)}, {1.0 / 3, Vec2(1.3, 0.7), 1.0}};
  poly.motion.position = poly.motion.waypoints.front().position;
  poly.restitution = 0.0;
  poly.mass = std::nextafter(0.05, 1.0);
  s.objects = {ball, box, cap, poly};
  return s;
}

}  // namespace

TEST(ScenarioJson, EveryAssetScenarioRoundTripsExactly) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(LIMBWAVE_SOURCE_DIR "/assets/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    const auto r = sim::load_scenario_file(e.path().string());
    ASSERT_TRUE(r.ok()) << r.report();
    SCOPED_TRACE(e.path().string());
    round_trips(*r.scenario);
    ++n;
  }
  EXPECT_GE(n, 1);
}

TEST(ScenarioJson, EveryShapeAndMotionTypeRoundTripsExactly) {
  const Scenario s = every_kind();
  EXPECT_TRUE(sim::validate_scenario(s).empty());  // a scene the loader would accept too
  round_trips(s);
  round_trips(Scenario{});
}

TEST(ScenarioJson, RandomDoublesRoundTripBitForBit) {
  std::mt19937_64 rng(12345);
  for (int trial = 0; trial < 50; ++trial) {
    Scenario s = every_kind();
    auto any = [&rng] {
      double d;
      do d = std::bit_cast<double>(rng());
      while (!std::isfinite(d));
      return d;
    };
    s.limb.radius = any();
    s.world.duration = any();
    s.planner.d0 = any();
    s.initial = joints({any(), any(), any()});
    s.objects[3].shape.vertices[1] = Vec2(any(), any());
    s.objects[3].motion.waypoints[2].t = any();
    round_trips(s);
  }
}

TEST(ScenarioJson, FieldNamesAreTheMemberNamesInSiAndRadians) {
  const nlohmann::json j = to_json(every_kind());
  EXPECT_EQ(j["limb"]["c"], 1.5);
  EXPECT_EQ(j["limb"]["segments"], 3);
  EXPECT_EQ(j["limb"]["limits"][2]["lo"], deg2rad(-59.9));  // one per joint: the wrist is the third
  EXPECT_EQ(j["limb"]["length"].size(), 3u);
  EXPECT_EQ(j["limb"]["gamma0"].size(), 1u);  // one per distal joint
  EXPECT_EQ(j["planner"]["space"], "H2");
  EXPECT_EQ(j["planner"]["policy"], "least_effort");
  EXPECT_EQ(j["objects"][1]["motion"]["type"], "static");
  EXPECT_EQ(j["objects"][1]["lost_below"], "-inf");
  EXPECT_EQ(j["objects"][3]["shape"]["vertices"].size(), 3u);
  EXPECT_EQ(j["noise"]["latency"], 0.02);
  EXPECT_TRUE(j["initial"].is_array());
}

TEST(ScenarioJson, AControllerSeesTheLimbButNotTheSimulatorsMotorSettings) {
  // The scene a plugin receives drops "physics" (damping, motor gains) and keeps everything else,
  // the limb's masses and torque limits among it: decoded, it is the scenario with the physics'
  // defaults, byte for byte once those are put back.
  const Scenario s = every_kind();
  const nlohmann::json j = nlohmann::json::parse(controller_scene_json_text(s));
  EXPECT_FALSE(j.contains("physics"));
  EXPECT_EQ(j["limb"]["mass"][2], 7.25);
  Scenario back = scenario_from_json(j);
  same(back.physics.kp, LimbPhysics{}.kp, "physics.kp");
  same(back.physics.joint_damping, LimbPhysics{}.joint_damping, "physics.joint_damping");
  back.physics = s.physics;
  EXPECT_EQ(scenario_to_json_text(back), scenario_to_json_text(s));
}

TEST(ScenarioJson, OmittedKeysKeepDefaults) {
  const Scenario s = scenario_from_json(nlohmann::json::parse(R"({"name": "x", "objects": [{"name": "b"}]})"));
  EXPECT_EQ(s.name, "x");
  ASSERT_EQ(s.objects.size(), 1u);
  same(s.objects[0].mass, Object{}.mass, "mass");
  EXPECT_EQ(s.planner.K, PlannerSettings{}.K);
}

TEST(ScenarioJson, BadInputNamesTheJsonPath) {
  const auto message = [](const std::string& text) -> std::string {
    try {
      scenario_from_json_text(text);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message(R"({"objects": [{"shape": {"radius": "big"}}]})").find("/objects/0/shape/radius"), std::string::npos);
  EXPECT_NE(message(R"({"planner": {"space": "H4"}})").find("/planner/space: expected one of H2, H3"), std::string::npos);
  EXPECT_NE(message(R"({"planner": {"r": 1.5}})").find("/planner/r: expected an integer"), std::string::npos);
  EXPECT_NE(message(R"({"limb": {"radiu": 1}})").find("/limb/radiu: unknown key"), std::string::npos);
  EXPECT_NE(message(R"({"initial": [1, 2]})").find("/initial: expected an array of 3 numbers"), std::string::npos);
  EXPECT_NE(message(R"([1])").find("at /: expected an object"), std::string::npos);
  EXPECT_NE(message("{").find("scenario JSON"), std::string::npos);
  // Found by fuzz_config: a number too big for a double escaped as nlohmann's out_of_range (not the
  // documented runtime_error, so "no error" here: the lambda lets it through).
  EXPECT_NE(message(R"({"world": {"duration": 1e400}})").find("scenario JSON: [json.exception.out_of_range.406] number overflow"),
            std::string::npos);
  // An integer past 2^63 read as int64 wrapped: 2^64 - 1 became r = -1 without a word.
  EXPECT_NE(message(R"({"planner": {"r": 18446744073709551615}})").find("/planner/r: integer out of range"), std::string::npos);
  EXPECT_NE(message(R"({"planner": {"r": 2147483648}})").find("/planner/r: integer out of range"), std::string::npos);
  EXPECT_EQ(scenario_from_json_text(R"({"planner": {"r": 2147483647}})").planner.r, 2147483647);
  // Per-segment arrays: one entry per segment (gamma0: per distal joint), the count first.
  EXPECT_NE(message(R"({"limb": {"segments": 6}})").find("/limb/segments: expected 2 to 5 segments, got 6"), std::string::npos);
  EXPECT_NE(message(R"({"limb": {"segments": 1}})").find("/limb/segments: expected 2 to 5 segments, got 1"), std::string::npos);
  EXPECT_NE(message(R"({"limb": {"length": [0.3, 0.3]}})").find("/limb/length: expected an array of 3 (one per segment), got array of 2"),
            std::string::npos);
  EXPECT_NE(message(R"({"limb": {"gamma0": [0.05, 0.05]}})").find("/limb/gamma0: expected an array of 1 (one per distal joint)"),
            std::string::npos);
  EXPECT_NE(message(R"({"limb": {"segments": 4, "length": [0.3, 0.3, 0.07, 0.05], "limits": [{}, {}, {}, {}], "gamma0": [0.05, 0.05],
                                 "mass": [1, 1, 1, 1], "torque_limit": [1, 1, 1, 1]}})")
                .find("/initial: expected an array of 4 numbers (one per joint of the limb), got 3"),
            std::string::npos);
}

TEST(ScenarioJson, LimbsOfTwoToFiveSegmentsRoundTripExactly) {
  // The JSON a controller gets for any limb: every per-segment value, and nothing past the count.
  for (int n = 2; n <= kMaxSegments; ++n) {
    Scenario s = every_kind();
    s.limb = default_limb(n);
    for (int k = 0; k < n; ++k) s.limb.length[static_cast<size_t>(k)] += 1e-3 * k / 3.0;  // values that do not print short
    s.initial = joints({-1.0 / 3, 2.0 / 3, 0.1, -0.2, 0.3}).head(n);
    round_trips(s);
    const nlohmann::json j = to_json(s);
    EXPECT_EQ(j["limb"]["segments"], n);
    EXPECT_EQ(j["limb"]["length"].size(), static_cast<size_t>(n));
    EXPECT_EQ(j["limb"]["limits"].size(), static_cast<size_t>(n));
    EXPECT_EQ(j["limb"]["mass"].size(), static_cast<size_t>(n));
    EXPECT_EQ(j["limb"]["torque_limit"].size(), static_cast<size_t>(n));
    EXPECT_EQ(j["limb"]["gamma0"].size(), static_cast<size_t>(n - 2));
    EXPECT_EQ(j["initial"].size(), static_cast<size_t>(n));
  }
}
