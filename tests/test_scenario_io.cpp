// Scenario YAML loading: every asset loads, values and units of fig2, a table of broken inputs
// (each must fail at the right line with the right words), --set overrides, and the
// `limbwave validate` command's exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <sys/stat.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "test_files.hpp"
#include "limbwave/sim/scenario_io.hpp"

using namespace limbwave;
using namespace limbwave::sim;
namespace fs = std::filesystem;

namespace {

const std::string kScenarios = LIMBWAVE_SOURCE_DIR "/assets/scenarios";
const std::string kFig2 = kScenarios + "/fig2_falling_ball.yaml";

// Whether some diagnostic is at `line` and contains `fragment`.
bool has(const LoadResult& r, int line, const std::string& fragment, const std::string& file = "case.yaml") {
  for (const Diagnostic& d : r.diagnostics)
    if (d.file == file && d.line == line && d.message.find(fragment) != std::string::npos) return true;
  return false;
}

using limbwave::testing_files::slurp;

}  // namespace

TEST(ScenarioIo, EveryAssetScenarioLoadsWithoutDiagnostics) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kScenarios)) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    const LoadResult r = load_scenario_file(e.path().string());
    EXPECT_TRUE(r.ok()) << e.path() << ":\n" << r.report();
    EXPECT_TRUE(r.diagnostics.empty());
  }
  EXPECT_GE(n, 1);
}

TEST(ScenarioIo, Fig2ValuesIncludingTheIncludedLimb) {
  const LoadResult r = load_scenario_file(kFig2);
  ASSERT_TRUE(r.ok()) << r.report();
  const Scenario& s = *r.scenario;
  EXPECT_EQ(s.name, "fig2_falling_ball");
  EXPECT_NE(s.description.find("3 cm ball"), std::string::npos);
  // From ../limbs/default.yaml, degrees converted to radians.
  EXPECT_DOUBLE_EQ(s.limb.upper_arm(), 0.30);
  EXPECT_DOUBLE_EQ(s.limb.forearm(), 0.30);
  EXPECT_DOUBLE_EQ(s.limb.hand(), 0.12);
  EXPECT_DOUBLE_EQ(s.limb.radius, 0.015);
  EXPECT_DOUBLE_EQ(s.limb.shoulder().lo, -kPi);
  EXPECT_DOUBLE_EQ(s.limb.shoulder().hi, kPi);
  EXPECT_DOUBLE_EQ(s.limb.elbow().lo, 0.0);
  EXPECT_DOUBLE_EQ(s.limb.elbow().hi, kPi);
  EXPECT_DOUBLE_EQ(s.limb.wrist().lo, -kPi / 3);
  EXPECT_DOUBLE_EQ(s.limb.wrist().hi, kPi / 3);
  EXPECT_FALSE(s.limb.shoulder_continuous);
  EXPECT_DOUBLE_EQ(s.initial[0], deg2rad(-60));
  EXPECT_DOUBLE_EQ(s.initial[1], deg2rad(100));
  EXPECT_DOUBLE_EQ(s.initial[2], 0.0);
  EXPECT_DOUBLE_EQ(s.limb.c, 1.5);
  EXPECT_DOUBLE_EQ(s.limb.wrist_gamma0(), 0.05);
  EXPECT_EQ(s.limb.segments, 3);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(s.limb.mass[k], (std::array{1.2, 0.8, 0.25}[k]));
    EXPECT_EQ(s.limb.torque_limit[k], (std::array{80.0, 50.0, 8.0}[k]));
  }
  EXPECT_DOUBLE_EQ(s.physics.kp, 0.3);
  EXPECT_DOUBLE_EQ(s.physics.kd, 1.0);
  // The scenario's own sections.
  EXPECT_DOUBLE_EQ(s.world.gravity, 9.81);
  EXPECT_DOUBLE_EQ(s.world.ground_z, -1.0);
  EXPECT_DOUBLE_EQ(s.world.duration, 0.6);
  EXPECT_DOUBLE_EQ(s.world.physics_rate, 1000);
  EXPECT_DOUBLE_EQ(s.world.control_rate, 100);
  EXPECT_EQ(s.steps_per_control(), 10);
  ASSERT_EQ(s.objects.size(), 1u);
  const Object& b = s.objects[0];
  EXPECT_EQ(b.name, "ball");
  EXPECT_EQ(b.role, Role::target);
  EXPECT_EQ(b.shape.type, ShapeType::sphere);
  EXPECT_DOUBLE_EQ(b.shape.radius, 0.03);
  EXPECT_EQ(b.motion.type, MotionType::dynamic);
  EXPECT_EQ(b.motion.position, Vec2(0.58, 0.60));
  EXPECT_EQ(b.motion.velocity, Vec2(0, 0));
  EXPECT_DOUBLE_EQ(b.mass, 0.05);
  EXPECT_DOUBLE_EQ(b.restitution, 0.3);
  EXPECT_DOUBLE_EQ(b.lost_below, -0.05);
  EXPECT_EQ(s.planner.space, Space::H3);
  EXPECT_EQ(s.planner.r, 0);  // omitted: the struct default (0 = default_r)
  EXPECT_EQ(s.planner.K, PlannerSettings{}.K);
  EXPECT_EQ(s.noise.position_sigma, 0.0);
}

TEST(ScenarioIo, LimbFilesOfTwoAndFourSegments) {
  // assets/limbs: the arm without a hand and the hand split into palm and finger, each with every
  // per-segment value where the file put it.
  const std::string limbs = LIMBWAVE_SOURCE_DIR "/assets/limbs/";
  const std::string ball = "objects:\n  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}\n";
  const LoadResult four = load_scenario_text("limb: {include: " + limbs + "finger4.yaml}\n" + ball, "case.yaml");
  ASSERT_TRUE(four.ok()) << four.report();
  const LimbModel& m = four.scenario->limb;
  EXPECT_EQ(m.segments, 4);
  EXPECT_DOUBLE_EQ(m.length[2], 0.07);
  EXPECT_DOUBLE_EQ(m.length[3], 0.05);
  EXPECT_DOUBLE_EQ(m.limits[3].lo, deg2rad(-90));
  EXPECT_DOUBLE_EQ(m.limits[3].hi, deg2rad(90));
  EXPECT_DOUBLE_EQ(m.mass[2], 0.15);
  EXPECT_DOUBLE_EQ(m.mass[3], 0.1);
  EXPECT_DOUBLE_EQ(m.torque_limit[3], 4);
  EXPECT_DOUBLE_EQ(m.gamma0[3], 0.05);
  EXPECT_DOUBLE_EQ(m.workspace_radius(), 0.72);
  ASSERT_EQ(four.scenario->initial.size(), 4);
  EXPECT_DOUBLE_EQ(four.scenario->initial[3], 0.0);
  const LoadResult bent = load_scenario_text("limb: {include: " + limbs + "finger4.yaml, initial: {fingers: [-25]}}\n" + ball, "case.yaml");
  ASSERT_TRUE(bent.ok()) << bent.report();
  EXPECT_DOUBLE_EQ(bent.scenario->initial[3], deg2rad(-25));
  const LoadResult two = load_scenario_text("limb: {include: " + limbs + "arm2.yaml}\n" + ball, "case.yaml");
  ASSERT_TRUE(two.ok()) << two.report();
  EXPECT_EQ(two.scenario->limb.segments, 2);
  EXPECT_EQ(two.scenario->limb.hand(), 0.0);
  EXPECT_EQ(two.scenario->initial.size(), 2);
  EXPECT_DOUBLE_EQ(two.scenario->limb.workspace_radius(), 0.6);
}

TEST(ScenarioIo, AnglesEverywhereAreDegreesInTheFile) {
  const LoadResult r = load_scenario_text(R"(limb: {initial: {shoulder: -45, elbow: 90, wrist: 30}}
objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.58, 0.6], angle: 90}
  - name: paddle
    role: obstacle
    shape: {type: box, size: [0.02, 0.2]}
    motion: {type: kinematic, position: [1.5, 0.5], angle: 10, angular_velocity: 180}
  - name: slider
    role: obstacle
    shape: {type: capsule, radius: 0.01, length: 0.1}
    motion: {type: kinematic, waypoints: [{t: 0, position: [1.2, 0.2], angle: 45}, {t: 1, position: [1.2, 0.8]}]}
planner: {space: H2, alpha_star: 30, policy: kick_angle, kick_angle: -90}
)", "case.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  const Scenario& s = *r.scenario;
  EXPECT_DOUBLE_EQ(s.initial[0], deg2rad(-45));
  EXPECT_DOUBLE_EQ(s.initial[2], deg2rad(30));
  EXPECT_DOUBLE_EQ(s.objects[0].motion.angle, kPi / 2);
  EXPECT_DOUBLE_EQ(s.objects[1].motion.angular_velocity, kPi);
  EXPECT_DOUBLE_EQ(s.objects[2].motion.waypoints[0].angle, kPi / 4);
  EXPECT_DOUBLE_EQ(s.objects[2].motion.waypoints[1].angle, 0.0);
  EXPECT_EQ(s.objects[2].motion.position, Vec2(1.2, 0.2));  // a waypoint path starts at its first waypoint
  EXPECT_DOUBLE_EQ(s.objects[2].motion.angle, kPi / 4);
  EXPECT_DOUBLE_EQ(s.planner.alpha_star, kPi / 6);
  EXPECT_DOUBLE_EQ(s.planner.kick_angle, -kPi / 2);
}

// ---------------------------------------------------------------- broken inputs

struct Broken {
  const char* what;
  const char* yaml;
  int line;              // 1-based line of the expected diagnostic
  const char* fragment;  // part of its message
};

// Every case but the one under test is valid: one target ball, clear of the default limb.
const Broken kBroken[] = {
    {"missing required field", R"(objects:
  - name: ball
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.58, 0.6]}
)", 2, "missing required key 'role'"},
    {"missing shape type", R"(objects:
  - name: ball
    role: target
    shape: {radius: 0.03}
    motion: {type: dynamic, position: [0.58, 0.6]}
)", 4, "missing required key 'type' (one of sphere, box, capsule, polygon)"},
    {"wrong type", R"(name: t
limb:
  radius: abc
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "limb.radius: expected a number in metres, got 'abc'"},
    {"quoted number is a string", R"(world: {duration: "0.5"}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 1, "expected a number in seconds, got the string '0.5'"},
    {"wrong list length", R"(objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.58, 0.6, 1]}
)", 5, "expected a list [x, z] in metres, got [0.58, 0.6, 1]"},
    {"negative radius", R"(objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: -0.03}
    motion: {type: dynamic, position: [0.58, 0.6]}
)", 4, "objects.ball.shape.radius must be > 0 m"},
    {"unknown top-level key", R"(name: t
colour: red
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "unknown key 'colour' at the top level (expected one of name, description, limb, world, objects, planner, observation)"},
    {"unknown nested key", R"(world:
  gravity: 9.81
  gravty: 9.81
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "unknown key 'gravty' in world (expected one of gravity, ground_z,"},
    {"unknown key deep in an object", R"(objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.58, 0.6], velocty: [0, 1]}
)", 5, "unknown key 'velocty' in objects.ball.motion"},
    {"field the shape type does not use", R"(objects:
  - name: ball
    role: target
    shape: {type: box, radius: 0.03}
    motion: {type: dynamic, position: [0.58, 0.6]}
)", 4, "'radius' is not used by a box shape (only by sphere or capsule)"},
    {"duplicate key", R"(planner:
  r: 50
  r: 60
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "duplicate key 'r' in planner (first at line 2)"},
    {"elbow limits outside [0, 180]", R"(limb:
  elbow_limits: [0, 200]
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "limb.elbow_limits must lie inside [0, 180] deg with lo < hi (got [0, 200])"},
    {"wrist limits reversed", R"(limb:
  wrist_limits: [30, -30]
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "limb.wrist_limits must lie inside (-180, 180) deg with lo <= hi"},
    {"continuous shoulder with limits", R"(limb:
  shoulder_limits: [-90, 90]
  shoulder_continuous: true
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "limb.shoulder_continuous needs limb.shoulder_limits [-180, 180]"},
    {"initial pose outside the limits", R"(limb:
  elbow_limits: [0, 180]
  initial: {shoulder: -60, elbow: 190, wrist: 0}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "limb.initial.elbow = 190 deg is outside limb.elbow_limits [0, 180]"},
    {"object starting inside the limb", R"(objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
  - name: post
    role: obstacle
    shape: {type: sphere, radius: 0.03}
    motion: {type: static, position: [0.49, -0.137]}
)", 6, "objects.post starts inside the limb: at the initial pose it touches the hand"},
    {"object starting below the ground", R"(world: {ground_z: -0.5}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
  - {name: rock, role: obstacle, shape: {type: box, size: [0.2, 0.2]}, motion: {type: static, position: [1.0, -0.45]}}
)", 4, "objects.rock starts below the ground"},
    {"control rate not dividing physics rate", R"(world:
  physics_rate: 1000
  control_rate: 300
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "world.control_rate = 300 Hz must divide world.physics_rate = 1000 Hz"},
    {"bad enum", R"(planner:
  space: H4
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "planner.space: expected one of H2, H3, got 'H4'"},
    {"bad motion type", R"(objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: flying, position: [0.58, 0.6]}
)", 5, "expected one of dynamic, static, kinematic, got 'flying'"},
    {"YAML syntax error", R"(name: t
world:
  gravity: [9.81
objects: []
)", 4, "YAML syntax error"},
    {"non-convex polygon", R"(objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
  - name: dart
    role: obstacle
    shape:
      type: polygon
      vertices: [[0, 0], [0.1, 0], [0.02, 0.02], [0, 0.1]]
    motion: {type: static, position: [1.5, 0.5]}
)", 7, "the polygon must be convex and counter-clockwise, but turns clockwise at vertex 2"},
    {"clockwise polygon", R"(objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
  - {name: tri, role: obstacle, shape: {type: polygon, vertices: [[0, 0], [0, 0.1], [0.1, 0]]}, motion: {type: static, position: [1.5, 0.5]}}
)", 3, "convex and counter-clockwise"},
    {"duplicate object name", R"(objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
  - name: ball
    role: obstacle
    shape: {type: sphere, radius: 0.03}
    motion: {type: static, position: [1.5, 0.5]}
)", 3, "duplicate object name 'ball' (also object 0, line 2)"},
    {"no target", R"(name: t
objects:
  - {name: wall, role: obstacle, shape: {type: sphere, radius: 0.03}, motion: {type: static, position: [1.5, 0.5]}}
)", 3, "no object has role target"},
    {"waypoint times not increasing", R"(objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
  - name: slider
    role: obstacle
    shape: {type: sphere, radius: 0.03}
    motion:
      type: kinematic
      waypoints:
        - {t: 0, position: [1.5, 0.5]}
        - {t: 0, position: [1.5, 0.7]}
)", 10, "times must increase strictly"},
    {"velocity on a static body", R"(objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
  - {name: wall, role: obstacle, shape: {type: sphere, radius: 0.03}, motion: {type: static, position: [1.5, 0.5], velocity: [1, 0]}}
)", 3, "'velocity' is not used by a static motion (only by dynamic or kinematic)"},
    {"lattice too coarse", R"(planner: {r: 3}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 1, "the lattice is too coarse for the limb"},
    {"H3 needs a wrist range", R"(limb: {wrist_limits: [0, 0], initial: {wrist: 0}}
planner: {space: H3}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "the H3 space needs a wrist range of positive width"},
    {"u_th outside (0, 1)", R"(planner: {u_th: 1.5}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 1, "planner.u_th must lie in (0, 1)"},
    {"negative noise", R"(observation:
  position_sigma: -0.01
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "observation.position_sigma must be >= 0 m"},
    {"drop probability 1", R"(observation: {drop_probability: 1}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 1, "observation.drop_probability must lie in [0, 1)"},
    {"missing include", R"(limb: {include: no_such_limb.yaml}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 1, "limb.include: cannot read limb file"},
    {"integer expected", R"(planner: {r: 64.5}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 1, "planner.r: expected an integer"},
    {"three fingers", R"(limb:
  fingers:
    - {length: 0.02, mass: 0.01, torque_limit: 1}
    - {length: 0.02, mass: 0.01, torque_limit: 1}
    - {length: 0.02, mass: 0.01, torque_limit: 1}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "limb.fingers: at most 2 fingers (a limb has at most 5 segments), got 3"},
    {"fingers without a hand", R"(limb:
  hand: 0
  mass: [1.2, 0.8]
  torque_limit: [80, 50]
  fingers: [{length: 0.05, mass: 0.1, torque_limit: 4}]
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 5, "limb: fingers need a hand (limb.hand is 0: a 2-segment limb)"},
    {"a finger without its mass", R"(limb:
  fingers: [{length: 0.05, torque_limit: 4}]
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "limb.fingers.0: missing required key 'mass'"},
    {"a finger of no length", R"(limb:
  fingers: [{length: 0, mass: 0.1, torque_limit: 4}]
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "limb.fingers.0.length must be > 0 m (got 0)"},
    {"initial angles for fingers the limb lacks", R"(limb:
  fingers: [{length: 0.05, mass: 0.1, torque_limit: 4}]
  initial: {shoulder: -60, elbow: 100, wrist: 0, fingers: [10, 20]}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "limb.initial.fingers: expected one angle per finger joint (1), got 2"},
    {"a finger bent past its limit", R"(limb:
  fingers: [{length: 0.05, limits: [-30, 30], mass: 0.1, torque_limit: 4}]
  initial: {shoulder: -60, elbow: 100, wrist: 0, fingers: [45]}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "limb.initial.fingers.0 = 45 deg is outside limb.fingers.0.limits [-30, 30]"},
    {"a wrist angle without a hand", R"(limb:
  hand: 0
  mass: [1.2, 0.8]
  torque_limit: [80, 50]
  initial: {shoulder: -60, elbow: 100, wrist: 10}
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 5, "limb.initial: a limb without a hand has no wrist angle"},
    {"a hand's mass without a hand", R"(limb:
  hand: 0
  mass: [1.2, 0.8, 0.25]
  torque_limit: [80, 50]
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 3, "limb.mass: 3 entries, but the limb has no hand (limb.hand is 0): give 2"},
    {"a list of masses one short", R"(limb:
  mass: [1.2, 0.8]
objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", 2, "limb.mass needs 3 entries: upper arm, forearm, hand"},
};

void PrintTo(const Broken& b, std::ostream* os) { *os << b.what; }

class BrokenInput : public ::testing::TestWithParam<Broken> {};

TEST_P(BrokenInput, FailsAtTheRightLineWithTheRightWords) {
  const Broken& b = GetParam();
  const LoadResult r = load_scenario_text(b.yaml, "case.yaml");
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.scenario.has_value());
  EXPECT_TRUE(has(r, b.line, b.fragment)) << b.what << ": expected line " << b.line << " with '" << b.fragment
                                          << "', got:\n" << r.report();
  for (const Diagnostic& d : r.diagnostics) {
    EXPECT_GE(d.line, 1) << d.str();
    EXPECT_GE(d.col, 1) << d.str();
    EXPECT_EQ(d.str().rfind("case.yaml:" + std::to_string(d.line) + ":" + std::to_string(d.col) + ": ", 0), 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(Table, BrokenInput, ::testing::ValuesIn(kBroken),
                         [](const ::testing::TestParamInfo<Broken>& i) {
                           std::string n = i.param.what;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(ScenarioIo, ReportsEveryProblemWithItsColumn) {
  const LoadResult r = load_scenario_text(R"(name: t
limb: {radius: -1, hand: x}
world: {duration: 0}
objects:
  - {name: ball, role: goal, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
)", "case.yaml");
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 2, "limb.radius must be > 0")) << r.report();
  EXPECT_TRUE(has(r, 2, "limb.hand: expected a number in metres (0: no hand, a 2-segment limb), got 'x'")) << r.report();
  EXPECT_TRUE(has(r, 3, "world.duration must be > 0")) << r.report();
  EXPECT_TRUE(has(r, 5, "objects.ball.role: expected one of target, obstacle, got 'goal'")) << r.report();
  // An undecodable role says so once; no echo about the missing target.
  EXPECT_EQ(r.diagnostics.size(), 4u) << r.report();
  for (const Diagnostic& d : r.diagnostics)
    if (d.message.find("limb.hand") != std::string::npos) {
      EXPECT_EQ(d.col, 26);  // the value 'x'
    }
}

// ---------------------------------------------------------------- --set overrides

TEST(ScenarioIo, OverridesChangeValues) {
  const LoadResult r = load_scenario_file(
      kFig2, {"planner.r=100", "planner.space=H2", "objects.ball.motion.position=[0.5, 0.65]", "objects.0.mass=0.1",
              "limb.radius=0.02", "limb.initial.wrist=10", "world.workspace_radius=2"});
  ASSERT_TRUE(r.ok()) << r.report();
  const Scenario& s = *r.scenario;
  EXPECT_EQ(s.planner.r, 100);
  EXPECT_EQ(s.planner.space, Space::H2);
  EXPECT_EQ(s.objects[0].motion.position, Vec2(0.5, 0.65));
  EXPECT_DOUBLE_EQ(s.objects[0].mass, 0.1);
  // Keys of the included limb file are overridden, and maps merge: the included shoulder and elbow stay.
  EXPECT_DOUBLE_EQ(s.limb.radius, 0.02);
  EXPECT_DOUBLE_EQ(s.initial[2], deg2rad(10));
  EXPECT_DOUBLE_EQ(s.initial[0], deg2rad(-60));
  EXPECT_DOUBLE_EQ(s.initial[1], deg2rad(100));
  EXPECT_DOUBLE_EQ(s.limb.hand(), 0.12);
  EXPECT_DOUBLE_EQ(s.world.workspace_radius, 2.0);
  EXPECT_DOUBLE_EQ(s.world.duration, 0.6);
}

TEST(ScenarioIo, OverrideCanAddASection) {
  const LoadResult r = load_scenario_file(kFig2, {"observation.latency=0.02"});
  ASSERT_TRUE(r.ok()) << r.report();
  EXPECT_DOUBLE_EQ(r.scenario->noise.latency, 0.02);
}

struct BadSet {
  std::vector<std::string> sets;
  int line, col;
  const char* fragment;
};

TEST(ScenarioIo, BadOverridesPointIntoTheOverride) {
  const BadSet cases[] = {
      {{"planner.rr=5"}, 1, 9, "unknown key 'rr' in planner (expected one of space, r, K"},
      {{"planner.r=abc"}, 1, 11, "planner.r: expected an integer"},
      {{"objects.bal.mass=1"}, 1, 9, "no element 'bal' in objects"},
      {{"objects.7.mass=1"}, 1, 9, "no element '7' in objects"},
      {{"planner.r"}, 1, 1, "expected key.path=value"},
      {{"planner..r=1"}, 1, 9, "empty element in key path"},
      {{"world.duration.x=1"}, 1, 16, "'world.duration' is a single value"},
      {{"planner.r=100", "world.duration=-1"}, 2, 16, "world.duration must be > 0 s"},
      {{"limb.radius=-0.01"}, 1, 13, "limb.radius must be > 0 m"},
      {{"objects.ball.motion.position=[0.5, "}, 1, 30, "YAML syntax error"},
      {{"planner.space=H5"}, 1, 15, "expected one of H2, H3, got 'H5'"},
      // yaml-cpp put an escape cut off by the end of the text two columns past it (found by fuzz_set).
      {{"world.duration=\"\\u12\""}, 1, 22, "YAML syntax error: bad character found while scanning hex number"},
      {{"world.duration=\"\\x4\""}, 1, 21, "YAML syntax error: bad character found while scanning hex number"},
  };
  for (const BadSet& c : cases) {
    const LoadResult r = load_scenario_file(kFig2, c.sets);
    EXPECT_FALSE(r.ok());
    EXPECT_TRUE(has(r, c.line, c.fragment, "--set")) << c.sets.back() << ": expected --set:" << c.line << ":" << c.col
                                                     << " '" << c.fragment << "', got:\n" << r.report();
    bool at_col = false;
    for (const Diagnostic& d : r.diagnostics) at_col |= d.file == "--set" && d.line == c.line && d.col == c.col;
    EXPECT_TRUE(at_col) << c.sets.back() << ": expected column " << c.col << ", got:\n" << r.report();
  }
  const LoadResult r = load_scenario_file(kFig2, {"planner.rr=5"});
  ASSERT_FALSE(r.diagnostics.empty());
  EXPECT_EQ(r.diagnostics[0].str().rfind("--set:1:9: unknown key 'rr' in planner (expected one of ", 0), 0u)
      << r.report();
}

TEST(ScenarioIo, IncludeErrorsNameTheIncludedFile) {
  // The elbow limit written here makes the included initial elbow (line 11 of default.yaml) illegal.
  const LoadResult r = load_scenario_file(kFig2, {"limb.elbow_limits=[10, 90]"});
  ASSERT_FALSE(r.ok());
  const std::string limb_file = (fs::path(kScenarios) / "../limbs/default.yaml").lexically_normal().string();
  EXPECT_TRUE(has(r, 11, "limb.initial.elbow = 100 deg is outside limb.elbow_limits [10, 90]", limb_file))
      << r.report();
}

TEST(ScenarioIo, UnreadableFile) {
  const LoadResult r = load_scenario_file("/no/such/file.yaml");
  ASSERT_EQ(r.diagnostics.size(), 1u);
  EXPECT_EQ(r.diagnostics[0].str(), "/no/such/file.yaml: cannot read the file");
}

TEST(ScenarioIo, ValidateScenarioChecksCodeBuiltScenarios) {
  Scenario s;
  EXPECT_FALSE(validate_scenario(s).empty());  // no target
  Object ball;
  ball.name = "ball";
  ball.role = Role::target;
  ball.motion.position = Vec2(0.58, 0.6);
  s.objects.push_back(ball);
  EXPECT_TRUE(validate_scenario(s).empty());
  s.world.control_rate = 300;
  ASSERT_EQ(validate_scenario(s).size(), 1u);
  EXPECT_NE(validate_scenario(s)[0].str().find("must divide"), std::string::npos);
}

// ---------------------------------------------------------------- limits (issue 19)

TEST(ScenarioIo, StepCountBeyondAnIntIsRefusedNamingTheKey) {
  // 3e6 s at 1000 Hz is 3e9 steps: run_trial's int would wrap to a trial of no steps, "missed".
  const LoadResult r = load_scenario_file(kFig2, {"world.duration=3e6"});
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 1, "world.duration x world.physics_rate = 3e+09 physics steps, more than the", "--set")) << r.report();
  EXPECT_TRUE(load_scenario_file(kFig2, {"world.duration=1e6"}).ok());  // 1e9 steps still count
}

TEST(ScenarioIo, ARetiredPlannerKeySaysWhereItsSettingWent) {
  // planner.replan_period / replan_tolerance were scenario keys until 2026-12-22; a file that still
  // has one is told that the re-plan cadence is the controller's config now, at the key's line.
  const LoadResult r = load_scenario_text("name: t\nplanner:\n  replan_period: 0.05\n", "old.yaml");
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 3, "'planner.replan_period' is no longer a scenario key", "old.yaml")) << r.report();
  EXPECT_NE(r.report().find("--config '{\"replan_period\": 0.1}'"), std::string::npos) << r.report();
  EXPECT_TRUE(has(load_scenario_file(kFig2, {"planner.replan_tolerance=0.01"}), 1, "'planner.replan_tolerance' is no longer", "--set"));
  // planner.start_acceleration (opt-in, 2026-12-22) gave way to timing by the limb's dynamics.
  const LoadResult sa = load_scenario_file(kFig2, {"planner.start_acceleration=80"});
  EXPECT_TRUE(has(sa, 1, "'planner.start_acceleration' is no longer a scenario key", "--set")) << sa.report();
  EXPECT_NE(sa.report().find("\"dynamic_timing\": \"all\""), std::string::npos) << sa.report();
  // Any other unknown planner key still gets the list of the keys there are.
  EXPECT_NE(load_scenario_file(kFig2, {"planner.replan_perod=1"}).report().find("unknown key 'replan_perod' in planner (expected one of"),
            std::string::npos);
}

TEST(ScenarioIo, PlannerHAboveTheMonotoneBoundIsRefused) {
  // fig2 (H3, isotropic, d0 = 0.3, r = 64, K = 32 over 120 deg): gamma ≈ 0.41, bound ≈ 0.445.
  const LoadResult r = load_scenario_file(kFig2, {"planner.h=2"});
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 1, "planner.h = 2 is above the monotone bound", "--set")) << r.report();
  EXPECT_NE(r.report().find("use planner.h <= 0.445"), std::string::npos) << r.report();
  EXPECT_FALSE(load_scenario_file(kFig2, {"planner.h=100"}).ok());
  // In H2 the isotropic stencil's bound is 1/(0.3 · 10/3 + 1) = 0.5, the compact one's 1/2.2.
  EXPECT_TRUE(load_scenario_file(kFig2, {"planner.space=H2", "planner.stencil=isotropic", "planner.h=0.5"}).ok());
  EXPECT_FALSE(load_scenario_file(kFig2, {"planner.space=H2", "planner.stencil=compact", "planner.h=0.5"}).ok());
  EXPECT_TRUE(load_scenario_file(kFig2, {"planner.space=H2", "planner.stencil=compact", "planner.h=0.45"}).ok());
}

TEST(ScenarioIo, LatticeMemoryAndThreadsAreCapped) {
  const LoadResult r = load_scenario_file(kFig2, {"planner.r=100000"});
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 1, "GB of memory, the limit is 4.0 GB (lower planner.r or planner.K)", "--set")) << r.report();
  EXPECT_TRUE(load_scenario_file(kFig2, {"planner.r=200"}).ok()) << load_scenario_file(kFig2, {"planner.r=200"}).report();
  const LoadResult t = load_scenario_file(kFig2, {"planner.threads=1000"});
  EXPECT_TRUE(has(t, 1, "planner.threads must lie in [1, 64] (got 1000", "--set")) << t.report();
}

TEST(ScenarioIo, AliasBombIsRefusedNamingTheLimit) {
  // 1.5 KB standing for 10^9 nodes; the loader must say so instead of copying them (the count stops
  // at the limit, so the refusal costs at most 10^6 node visits whatever the file stands for).
  std::ostringstream yaml;  // (a stream: GCC 12's -Wrestrict misfires on chains of string +)
  yaml << "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 9; ++i) {
    yaml << 'a' << i << ": &a" << i << " [*a" << i - 1;
    for (int k = 1; k < 10; ++k) yaml << ", *a" << i - 1;
    yaml << "]\n";
  }
  const LoadResult r = load_scenario_text(yaml.str(), "case.yaml");
  EXPECT_TRUE(has(r, 1, "the YAML expands to more than 1000000 nodes")) << r.report();
}

TEST(ScenarioIo, IncludeOfADirectoryOrFifoIsRefusedAndNeverEchoed) {
  const LoadResult dir = load_scenario_file(kFig2, {"limb.include=."});
  EXPECT_FALSE(dir.ok());  // used to give the default limb silently
  EXPECT_TRUE(has(dir, 1, "is a directory, not a file", "--set")) << dir.report();
  const fs::path fifo = limbwave::testing_files::temp_dir() / "limb.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const LoadResult f = load_scenario_file(kFig2, {"limb.include=" + fifo.string()});  // used to block forever
  EXPECT_TRUE(has(f, 1, "is not a regular file", "--set")) << f.report();
  EXPECT_TRUE(has(load_scenario_file(kFig2, {"limb.include=/dev/zero"}), 1, "is not a regular file", "--set"));
  // Any readable file that is not a limb file (/etc/passwd, say): its text stays out of the message.
  const fs::path secret = limbwave::testing_files::temp_dir() / "accounts.txt";
  std::ofstream(secret) << "alice:x:1000:1000:secret-one\nbob:x:1001:1001:secret-two\n";
  const LoadResult e = load_scenario_file(kFig2, {"limb.include=" + secret.string()});
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.report().find("a limb file must be a map of limb fields, got a single value"), std::string::npos) << e.report();
  EXPECT_EQ(e.report().find("secret-"), std::string::npos) << e.report();
  EXPECT_EQ(e.report().find("alice"), std::string::npos) << e.report();
  // A scenario path that is a directory says so too.
  const LoadResult d = load_scenario_file(kScenarios);
  ASSERT_EQ(d.diagnostics.size(), 1u);
  EXPECT_EQ(d.diagnostics[0].message, "is a directory, not a file");
}

TEST(ScenarioIo, ObjectsOverlappingAtTheStartAreRefusedNamingBoth) {
  // The fig4 ball moved into the bar (x = 0.45, 1 cm wide): Bullet would let it fall through.
  const std::string fig4 = kScenarios + "/fig4_hidden_ball.yaml";
  const LoadResult r = load_scenario_file(fig4, {"objects.ball.motion.position=[0.45,0.5]"});
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 1, "objects.ball starts inside objects.bar", "--set")) << r.report();
  // Two balls half inside each other; and a touching-free pair is fine.
  const std::string two = kScenarios + "/two_balls.yaml";
  EXPECT_TRUE(has(load_scenario_file(two, {"objects.other.motion.position=[0.58, 0.55]"}), 1,
                  "objects.other starts inside objects.ball", "--set"));
  EXPECT_TRUE(load_scenario_file(two, {"objects.other.motion.position=[0.58, 0.52]"}).ok());
  // Static and kinematic bodies are never pushed: two overlapping walls are a wall.
  const LoadResult walls = load_scenario_text(R"(objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}
  - {name: w1, role: obstacle, shape: {type: box, size: [0.1, 0.1]}, motion: {type: static, position: [1.5, 0.5]}}
  - {name: w2, role: obstacle, shape: {type: box, size: [0.1, 0.1]}, motion: {type: static, position: [1.55, 0.5]}}
)", "case.yaml");
  EXPECT_TRUE(walls.ok()) << walls.report();
}

TEST(ScenarioIo, ManyFaultyObjectsGiveEveryDiagnosticOnceInFileOrder) {
  // Correctness of the near-linear validation (its time: benchmarks/validate_scaling.sh). N dynamic
  // balls piled at one point inside fig2's upper arm (shoulder (0, 0) to elbow (0.15, -0.26)): each
  // is inside the limb (N diagnostics) and each but the first inside an earlier one, o1 being the
  // first (N - 1 more, not one per pair: N²/2 of them took 13 s for N = 2000). Then N balls whose
  // radius does not decode: one diagnostic each, at its own line.
  constexpr int kN = 300;
  std::string piled = "name: x\nlimb: {include: ../limbs/default.yaml}\nobjects:\n"
                      "  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [0.58, 0.6]}}\n";
  std::string undecodable = piled;
  for (int i = 1; i <= kN; ++i) {
    piled += "  - {name: o" + std::to_string(i) + ", role: obstacle, shape: {type: sphere, radius: 0.01}, "
             "motion: {type: dynamic, position: [0.075, -0.13]}}\n";
    undecodable += "  - {name: o" + std::to_string(i) + ", role: obstacle, shape: {type: sphere, radius: big}, "
                   "motion: {type: dynamic, position: [" + std::to_string(i) + ", 0.5]}}\n";
  }
  const LoadResult r = load_scenario_text(piled, "case.yaml", {}, kScenarios);
  ASSERT_EQ(r.diagnostics.size(), 2u * kN - 1) << r.report().substr(0, 2000);
  for (int i = 1; i <= kN; ++i) {
    const std::string o = "objects.o" + std::to_string(i);
    const size_t first = i == 1 ? 0 : 2 * i - 3;  // o1 has one diagnostic, every later one two
    SCOPED_TRACE(o);
    EXPECT_EQ(r.diagnostics[first].line, 4 + i);
    EXPECT_EQ(r.diagnostics[first].message.rfind(o + " starts inside the limb", 0), 0u) << r.diagnostics[first].message;
    if (i > 1) {
      EXPECT_EQ(r.diagnostics[first + 1].line, 4 + i);
      EXPECT_EQ(r.diagnostics[first + 1].message.rfind(o + " starts inside objects.o1 (overlap 20 mm)", 0), 0u)
          << r.diagnostics[first + 1].message;
    }
  }
  const LoadResult u = load_scenario_text(undecodable, "case.yaml", {}, kScenarios);
  ASSERT_EQ(u.diagnostics.size(), static_cast<size_t>(kN)) << u.report().substr(0, 2000);
  for (int i = 1; i <= kN; ++i) {
    EXPECT_EQ(u.diagnostics[i - 1].line, 4 + i);
    EXPECT_NE(u.diagnostics[i - 1].message.find("objects.o" + std::to_string(i) + ".shape.radius: expected a number"),
              std::string::npos) << u.diagnostics[i - 1].message;
  }
  // A ball inside two boxes is one mistake, said once.
  const LoadResult two = load_scenario_text(R"(objects:
  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, motion: {type: dynamic, position: [1.5, 0.5]}}
  - {name: w1, role: obstacle, shape: {type: box, size: [0.1, 0.1]}, motion: {type: static, position: [1.5, 0.5]}}
  - {name: w2, role: obstacle, shape: {type: box, size: [0.1, 0.1]}, motion: {type: static, position: [1.52, 0.5]}}
)", "case.yaml");
  ASSERT_EQ(two.diagnostics.size(), 1u) << two.report();
  EXPECT_EQ(two.diagnostics[0].message.rfind("objects.ball starts inside objects.w", 0), 0u) << two.report();
}

TEST(ScenarioIo, TabsAndEmptyFilesAreNamed) {
  const LoadResult tab = load_scenario_text("world:\n\tduration: 1\n", "case.yaml");
  EXPECT_FALSE(tab.ok());
  EXPECT_NE(tab.report().find("line 2 has a tab at column 1: YAML indents with spaces only"), std::string::npos)
      << tab.report();
  for (const char* empty : {"", "# only a comment\n"}) {
    const LoadResult e = load_scenario_text(empty, "case.yaml");
    ASSERT_EQ(e.diagnostics.size(), 1u) << e.report();
    EXPECT_EQ(e.diagnostics[0].str(), "case.yaml:1:1: the file is empty (a scenario needs at least an object with role target)");
  }
}

TEST(ScenarioIo, TextThatIsNotUtf8OrHasControlBytesIsRefusedWhereItIs) {
  // A Latin-1 'é' used to load (yaml-cpp does not check), and `run` then failed with nlohmann's
  // "invalid UTF-8 byte" when the scene was written as JSON for the controller (found by fuzz_scenario).
  const std::string fig2 = slurp(kFig2);
  const std::string tail = fig2.substr(fig2.find("\nlimb:"));  // after the description line
  const LoadResult latin1 = load_scenario_text("name: x\ndescription: caf\xe9 au lait" + tail, "case.yaml", {}, kScenarios);
  ASSERT_EQ(latin1.diagnostics.size(), 1u) << latin1.report();
  EXPECT_EQ(latin1.diagnostics[0].str().rfind("case.yaml:2:17: the text is not UTF-8 (byte 0xE9 ", 0), 0u) << latin1.report();
  const LoadResult nul = load_scenario_text(std::string("name: x\0y", 9) + tail, "case.yaml", {}, kScenarios);
  EXPECT_TRUE(has(nul, 1, "a control character (byte 0x00) (YAML text holds no control characters but tab, LF and CR)")) << nul.report();
  EXPECT_EQ(nul.diagnostics.at(0).col, 8);
  // Overlong forms and surrogates are not UTF-8 either; valid text in any script is.
  for (const char* bad : {"\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xe2\x82"})
    EXPECT_FALSE(load_scenario_text(std::string("name: x\ndescription: ") + bad + tail, "case.yaml", {}, kScenarios).ok()) << bad;
  const LoadResult utf8 = load_scenario_text("name: x\ndescription: café, 30 m²/s², ∂u/∂t, 🎾" + tail, "case.yaml", {}, kScenarios);
  EXPECT_TRUE(utf8.ok()) << utf8.report();
  // In an override, the column counts into the --set text.
  const LoadResult set = load_scenario_file(kFig2, {"world.duration=0.5", "description=caf\xe9"});
  ASSERT_EQ(set.diagnostics.size(), 1u) << set.report();
  EXPECT_EQ(set.diagnostics[0].file, "--set");
  EXPECT_EQ(set.diagnostics[0].line, 2);
  EXPECT_EQ(set.diagnostics[0].col, 16);  // the byte 0xE9 is the 16th of "description=caf\xe9"
}

// ---------------------------------------------------------------- the command

namespace {

struct CommandResult {
  int status;
  std::string out, err;
};

CommandResult run_limbwave(const std::string& args) {
  const fs::path dir = fs::temp_directory_path() / ("limbwave_validate_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string out = (dir / "out.txt").string(), err = (dir / "err.txt").string();
  const std::string cmd = std::string(LIMBWAVE_BINARY_DIR "/bin/limbwave ") + args + " >" + out + " 2>" + err;
  const int raw = std::system(cmd.c_str());
  CommandResult r{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
  fs::remove_all(dir);
  return r;
}

}  // namespace

TEST(ValidateCommand, ValidFileExitsZeroWithASummary) {
  const CommandResult r = run_limbwave("validate " + kFig2);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("fig2_falling_ball"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ball: target"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("lost at t = 0.36"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("H3, r = 64 (default), K = 32"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(ValidateCommand, BrokenFileExitsTwoWithFileLineCol) {
  const fs::path tmp = fs::temp_directory_path() / ("limbwave_broken_" + std::to_string(::getpid()) + ".yaml");
  std::string text = slurp(kFig2);
  // Break the ball's radius on its own line, and point the include at the real limb file.
  const size_t at = text.find("radius: 0.03}");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 13, "radius: -0.03}");
  const size_t inc = text.find("../limbs/default.yaml");
  ASSERT_NE(inc, std::string::npos);
  text.replace(inc, 21, LIMBWAVE_SOURCE_DIR "/assets/limbs/default.yaml");
  std::ofstream(tmp) << text;
  int line = 1;
  for (size_t i = 0; i < at; ++i) line += text[i] == '\n';

  const CommandResult r = run_limbwave("validate " + tmp.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(tmp.string() + ":" + std::to_string(line) + ":"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("objects.ball.shape.radius must be > 0 m"), std::string::npos) << r.err;

  // --set repairs it, and a valid and an invalid file together still exit 2.
  EXPECT_EQ(run_limbwave("validate -q " + tmp.string() + " --set objects.ball.shape.radius=0.03").status, 0);
  const CommandResult both = run_limbwave("validate -q " + kFig2 + " " + tmp.string());
  EXPECT_EQ(both.status, 2);
  EXPECT_TRUE(both.out.empty()) << both.out;
  fs::remove(tmp);
}

TEST(ValidateCommand, BadOverrideAndHelp) {
  const CommandResult r = run_limbwave("validate " + kFig2 + " --set planner.rr=5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--set:1:9: unknown key 'rr' in planner"), std::string::npos) << r.err;
  const CommandResult h = run_limbwave("validate --help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("--set"), std::string::npos);
  EXPECT_NE(h.out.find("--quiet"), std::string::npos);
  EXPECT_NE(h.out.find("Exit status"), std::string::npos);
}
