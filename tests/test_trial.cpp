// Closed-loop trials: outcomes decided by Bullet's contacts (a scripted controller through the ABI),
// the plugin host's errors, determinism, the paper's figure outcomes, tracking, the result record.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/gcm.hpp"
#include "limbwave/prediction.hpp"
#include "limbwave/sim/trial.hpp"
#include "limbwave/sim/world.hpp"

using namespace limbwave;
using namespace limbwave::sim;

namespace {

Scenario load(const std::string& name, const std::vector<std::string>& sets = {}) {
  const LoadResult r = load_scenario_file(std::string(LIMBWAVE_SOURCE_DIR) + "/assets/scenarios/" + name, sets);
  EXPECT_TRUE(r.ok()) << r.report();
  return *r.scenario;
}

// One row of a trial's trace (TrialResult::trace_csv): its comma-separated numbers.
std::vector<double> trace_row(const std::string& line) {
  std::vector<double> v;
  std::stringstream ls(line);
  for (std::string f; std::getline(ls, f, ',');) v.push_back(std::stod(f));
  return v;
}

// fig2's limb holding its start pose (−60°, 100°, 0°): hand from (0.433, −0.157) to (0.545, −0.116),
// forearm from (0.150, −0.260) to the wrist. A ball dropped above a point falls onto it.
Scenario drop_at(double x) {
  Scenario s = load("fig2_falling_ball.yaml", {"objects.ball.motion.position=[" + std::to_string(x) + ", 0.2]",
                                               "objects.ball.lost_below=-2", "world.duration=0.6"});
  return s;
}

}  // namespace

TEST(Trial, ScriptedContactsDecideTheOutcome) {
  // On the hand → caught; on the forearm → collided; past the limb → missed (hits the ground).
  const TrialResult hand = run_trial(drop_at(0.49), "test-hold");
  EXPECT_EQ(hand.outcome, Outcome::caught) << hand.reason;
  EXPECT_EQ(hand.contact_link, 2);
  // Free fall from z = 0.2 to the hand's top surface (≈ −0.14 + radii) takes ≈ 0.24 s.
  EXPECT_NEAR(hand.contact_time, std::sqrt(2 * (0.2 - (-0.136 + 0.015 + 0.03)) / 9.81), 0.01);
  const TrialResult fore = run_trial(drop_at(0.29), "test-hold");
  EXPECT_EQ(fore.outcome, Outcome::collided) << fore.reason;
  EXPECT_EQ(fore.contact_link, 1);
  EXPECT_NE(fore.reason.find("forearm"), std::string::npos);
  const TrialResult past = run_trial(drop_at(-0.5), "test-hold");
  EXPECT_EQ(past.outcome, Outcome::missed) << past.reason;
  EXPECT_NE(past.reason.find("ground"), std::string::npos) << past.reason;
  // A bar swept into the still forearm → collided, with the bar named.
  Scenario s = drop_at(-0.5);
  Object bar;
  bar.name = "sweeper";
  bar.role = Role::obstacle;
  bar.shape.type = ShapeType::box;
  bar.shape.size = Vec2(0.02, 0.2);
  bar.motion.type = MotionType::kinematic;
  bar.motion.position = Vec2(0.29, 0.3);
  bar.motion.velocity = Vec2(0.0, -1.5);
  s.objects.push_back(bar);
  const TrialResult swept = run_trial(s, "test-hold");
  EXPECT_EQ(swept.outcome, Outcome::collided) << swept.reason;
  EXPECT_NE(swept.reason.find("sweeper"), std::string::npos) << swept.reason;
}

TEST(Trial, PluginHostErrorsAreClear) {
  try {
    ControllerPlugin::load("test-wrong-abi");
    FAIL() << "a plugin with a wrong ABI version was accepted";
  } catch (const PluginError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("ABI version 42"), std::string::npos) << m;
    EXPECT_NE(m.find("speaks versions 1 to 4"), std::string::npos) << m;
  }
  try {
    ControllerPlugin::load("no-such-controller");
    FAIL() << "a missing plugin was found";
  } catch (const PluginError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("not found"), std::string::npos) << m;
    EXPECT_NE(m.find("limbwave-no-such-controller.so"), std::string::npos) << m;  // lists where it looked
    EXPECT_NE(m.find("gcm-h3"), std::string::npos) << m;                          // and what exists
  }
  try {
    ControllerPlugin::load("/nonexistent/dir/limbwave-x.so");
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
  // A bad config is refused with the plugin's own reason.
  try {
    TrialOptions o;
    o.config = R"({"replan_periood": 1})";
    run_trial(load("fig2_falling_ball.yaml"), "gcm-h3", o);
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown config key 'replan_periood'"), std::string::npos) << e.what();
  }
}

TEST(Trial, AFourSegmentLimbCatchesWithItsFingerInBullet) {
  // assets/scenarios/finger4_falling_ball.yaml: the ball falls onto the level finger of the held
  // limb. Held still (test-hold), Bullet's contact is with the fourth link, and a target on a
  // finger is a catch like one on the hand. The potential fields drive all four joints
  // (lw_command::n_joints) and catch it too, and so do gcm-h4 and the oracle, which plan in H4.
  const Scenario s = load("finger4_falling_ball.yaml");
  ASSERT_EQ(s.limb.segments, 4);
  const TrialResult held = run_trial(s, "test-hold");
  EXPECT_EQ(held.outcome, Outcome::caught) << held.reason;
  EXPECT_EQ(held.contact_link, static_cast<int>(Segment::finger)) << held.reason;
  EXPECT_NE(held.reason.find("the finger touched 'ball'"), std::string::npos) << held.reason;
  // It falls 0.05 − (−0.133) − 0.015 − 0.015 = 0.153 m: √(2·0.153/9.81) = 0.177 s (to the step).
  EXPECT_NEAR(held.contact_time, 0.177, 0.0015);
  EXPECT_EQ(result_json(held, false)["peak_torque"].size(), 4u);
  for (const char* c : {"pf-khatib", "pf-intercept", "pf-dynamic", "gcm-h4", "oracle"}) {
    const TrialResult r = run_trial(s, c);
    EXPECT_EQ(r.outcome, Outcome::caught) << c << ": " << r.reason;
  }
  // gcm-h4 plans for 4 segments only, and says which planner a 3-segment limb wants.
  try {
    run_trial(drop_at(0.49), "gcm-h4");
    ADD_FAILURE() << "gcm-h4 ran a 3-segment limb";
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("gcm-h4 plans in the handspace H4 of a limb of 4 segments (upper arm, forearm, palm, finger); "
                                         "this limb has 3 (plan it with gcm-h3 or gcm-h2)"),
              std::string::npos)
        << e.what();
  }
  // Planners of the 3-segment handspace, and plugins built before limbs of n joints, say why not.
  for (const auto& [c, why] : std::vector<std::pair<std::string, std::string>>{
           {"gcm-h3", "this limb has 4 (plan it with gcm-h4)"},
           {"gcm-h2", "gcm-h2 plans in the handspace H2 of a limb of 3 segments"},
           {"test-abi3", "speaks controller ABI version 3, which commands 3-segment limbs only; this limb has 4 segments"}}) {
    try {
      run_trial(s, c);
      ADD_FAILURE() << c << " ran a 4-segment limb";
    } catch (const PluginError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  }
  // The oracle searches H3, H4 or H5: a limb of 2 segments has no wrist, and is refused with why.
  Scenario two = load("fig2_falling_ball.yaml");
  two.limb = default_limb(2);
  two.initial = joints({deg2rad(-60), deg2rad(100)});
  try {
    run_trial(two, "oracle");
    ADD_FAILURE() << "the oracle ran a 2-segment limb";
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("the oracle searches the handspace H3, H4 or H5 of a limb of 3 to 5 segments"), std::string::npos)
        << e.what();
  }
  // A version-3 plugin still drives the 3-segment limb it was built for: it holds its pose.
  const TrialResult old = run_trial(drop_at(0.49), "test-abi3"), now = run_trial(drop_at(0.49), "test-hold");
  EXPECT_EQ(old.outcome, Outcome::caught) << old.reason;
  EXPECT_EQ(old.contact_time, now.contact_time);
}

TEST(Trial, FourSegmentsReachIntoTheCupWhereThreeCannot) {
  // assets/scenarios/finger4_cup.yaml: a ball held in a V between two posts at the edge of reach.
  // Geometry first, on the lattices as judges: no configuration of the 3-segment limb of the same
  // lengths (its whole handspace H3, r = 64 × 32 levels, the hand inflated 5 mm towards the ball to
  // cover what lies between cells, no margin at the posts) touches the ball without touching a
  // post; H4 has tens of such cells even keeping 1 cm from the posts.
  const Scenario s4 = load("finger4_cup.yaml");
  const Scenario s3 = load("finger4_cup.yaml", {"limb.include=../limbs/default.yaml", "limb.initial.fingers=[]"});
  ASSERT_EQ(s4.limb.segments, 4);
  ASSERT_EQ(s3.limb.segments, 3);
  ASSERT_EQ(s3.limb.upper_arm() + s3.limb.forearm() + s3.limb.distal_length(), s4.limb.upper_arm() + s4.limb.forearm() + s4.limb.distal_length());
  const auto targets = [](const Scenario& s, const LatticeSpec& spec, double tm, double om) {
    const Lattice lat(s.limb, spec);
    ExtendedOptions eo;
    eo.target_margin = tm;
    eo.obstacle_margin = om;
    ExtendedObjects ext(s.limb, s.objects, s.world.gravity, eo);
    std::vector<uint8_t> cls;
    std::vector<int16_t> obj;
    rasterise(lat, ext, 0.0, cls, obj);
    return std::count(cls.begin(), cls.end(), static_cast<uint8_t>(CellClass::target));
  };
  LatticeSpec h4{Space::H4, 48, 12, 0.0};
  h4.K_distal = 12;
  EXPECT_EQ(targets(s3, {Space::H3, 64, 32, 0.0}, 0.005, 0.0), 0);
  EXPECT_GT(targets(s4, h4, 0.0, 0.01), 20);
  // Then Bullet: gcm-h4 plans in H4 and the finger touches the ball; the 3-segment limb's planners
  // find no target (every controller of it misses).
  const TrialResult r = run_trial(s4, "gcm-h4");
  EXPECT_EQ(r.outcome, Outcome::caught) << r.reason;
  EXPECT_EQ(r.contact_link, static_cast<int>(Segment::finger)) << r.reason;
  for (const char* c : {"gcm-h3", "oracle"}) {
    const TrialResult m = run_trial(s3, c);
    EXPECT_EQ(m.outcome, Outcome::missed) << c << ": " << m.reason;
  }
}

TEST(Trial, ControllerFailuresBecomeOutcomes) {
  TrialOptions o;
  o.config = R"({"mode": "error", "at": 0.05})";
  const TrialResult a = run_trial(load("fig2_falling_ball.yaml"), "test-faulty", o);
  EXPECT_EQ(a.outcome, Outcome::controller_error);
  EXPECT_NE(a.reason.find("failing on purpose"), std::string::npos) << a.reason;
  o.config = R"({"mode": "nan", "at": 0.05})";
  const TrialResult b = run_trial(load("fig2_falling_ball.yaml"), "test-faulty", o);
  EXPECT_EQ(b.outcome, Outcome::controller_error);
  EXPECT_NE(b.reason.find("non-finite"), std::string::npos) << b.reason;
  // Feed-forward torques were once documented as applied and silently dropped.
  o.config = R"({"mode": "tau", "at": 0.05})";
  const TrialResult c = run_trial(load("fig2_falling_ball.yaml"), "test-faulty", o);
  EXPECT_EQ(c.outcome, Outcome::controller_error);
  EXPECT_NE(c.reason.find("feed-forward torques (lw_command::use_tau), which this host does not apply"), std::string::npos)
      << c.reason;
}

TEST(Trial, DeterministicResultAndGoldenStateHash) {
  // Same scenario, controller, config and seed → the same bytes (timing aside).
  const Scenario s = load("fig2_falling_ball.yaml");
  const TrialResult a = run_trial(s, "gcm-h3"), b = run_trial(s, "gcm-h3");
  EXPECT_EQ(result_json(a, false).dump(), result_json(b, false).dump());
  EXPECT_EQ(a.final_hash, b.final_hash);
  // A golden hash of the final world state of a scripted trial: Bullet (Debian's 3.24 double
  // build) and this host's stepping must keep producing exactly these bytes. If a deliberate
  // change to the world alters it, update the constant and say why in the commit.
  const TrialResult h = run_trial(drop_at(0.49), "test-hold");
  EXPECT_EQ(h.final_hash, 0x92c6fa9e832b3580ull) << std::hex << "golden final_state_hash is 0x" << h.final_hash;
}

TEST(Trial, ClosedLoopReproducesThePaper) {
  const Scenario f2 = load("fig2_falling_ball.yaml"), f4 = load("fig4_hidden_ball.yaml");
  for (const char* c : {"gcm-h3", "gcm-h2"}) {
    const TrialResult r = run_trial(f2, c);
    EXPECT_EQ(r.outcome, Outcome::caught) << c << ": " << r.reason;
    EXPECT_GE(r.plans, 1);
    // Tracking: the wrist stays within 1 cm of where the command put it (one cell is 6–9 mm; the
    // motors lag the speed-c path by a few mm at most with the default gains and torque limits).
    EXPECT_LT(r.max_tracking_error, 0.01) << c;
  }
  const TrialResult h3 = run_trial(f4, "gcm-h3");
  EXPECT_EQ(h3.outcome, Outcome::caught) << h3.reason;
  EXPECT_LT(h3.max_tracking_error, 0.01);
  const TrialResult h2 = run_trial(f4, "gcm-h2");
  EXPECT_NE(h2.outcome, Outcome::caught) << h2.reason;
  EXPECT_EQ(h2.outcome, Outcome::missed) << h2.reason;
}

TEST(Trial, DynamicTimingIsWhatTheMotorsFollow) {
  // A ball thrown at 3.1 m/s across fig2's limb (thrown suite, trial 47 of seed 1): only the
  // second map, at 3 m/s, finds a catch, along a path that swings the folded arm. Timed by eq. 17
  // its joint speeds change faster than the torques and the 100 Hz commands allow, and the wrist
  // falls 38 mm behind its command (measured); timed by the limb's dynamics the motors keep it
  // within 7.6 mm, inside the 1 cm obstacle margin from which the point-acceleration bound is
  // derived (gcm_controller.cpp). Bullet's contacts decide both trials: a catch either way.
  const Scenario s = load("fig2_falling_ball.yaml", {"objects.ball.motion.position=[-0.709393136, 0.244500978]",
                                                     "objects.ball.motion.velocity=[3.13319305, 0.0139491203]",
                                                     "objects.ball.lost_below=-0.10", "limb.initial.shoulder=-98.7170203",
                                                     "limb.initial.elbow=66.2446977", "world.duration=1.2"});
  const TrialResult plain = run_trial(s, "gcm-h3");
  TrialOptions o;
  o.config = R"({"dynamic_timing": "second-map"})";
  const TrialResult dyn = run_trial(s, "gcm-h3", o);
  EXPECT_EQ(plain.outcome, Outcome::caught) << plain.reason;
  EXPECT_EQ(dyn.outcome, Outcome::caught) << dyn.reason;
  EXPECT_GT(plain.max_tracking_error, 0.025) << "eq. 17's plan was followed closely: the test tells nothing";
  EXPECT_LT(dyn.max_tracking_error, s.planner.obstacle_margin);
  // A bad value is refused with the values there are.
  o.config = R"({"dynamic_timing": "yes"})";
  EXPECT_THROW(run_trial(s, "gcm-h3", o), PluginError);
}

TEST(Trial, ResultRecordHasTheDesignFields) {
  TrialOptions o;
  o.seed = 7;
  const TrialResult r = run_trial(load("fig2_falling_ball.yaml"), "gcm-h2", o);
  const auto j = result_json(r);
  for (const char* k : {"outcome", "contact", "min_clearance", "plans", "peak_joint_speed", "peak_torque", "scenario",
                        "controller", "seed", "version", "timing", "final_state_hash"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["seed"], 7);
  EXPECT_TRUE(j["contact"]["hand_angle"].is_number());
  EXPECT_TRUE(j["timing"]["plan_ms"].is_array());
  EXPECT_FALSE(result_json(r, false).contains("timing"));
}

TEST(Trial, VideoIsWrittenAndReadable) {
  const std::string path = (std::filesystem::temp_directory_path() / "limbwave_test_trial.avi").string();
  TrialOptions o;
  o.video = path;
  const TrialResult r = run_trial(drop_at(0.49), "test-hold", o);
  EXPECT_GT(r.video_frames, 10);
  cv::VideoCapture cap(path);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), r.video_frames);
  // .avi is MJPG, and the record says so (OpenCV reads the FOURCC back from the file).
  const int avi_cc = static_cast<int>(cap.get(cv::CAP_PROP_FOURCC));
  EXPECT_EQ(result_json(r, false)["video"]["codec"],
            std::string({static_cast<char>(avi_cc & 255), static_cast<char>((avi_cc >> 8) & 255),
                         static_cast<char>((avi_cc >> 16) & 255), static_cast<char>((avi_cc >> 24) & 255)}));
  EXPECT_EQ(result_json(r, false)["video"]["plays_in_browsers"], false);
  std::filesystem::remove(path);
}

TEST(Trial, Mp4VideoIsH264ThatBrowsersPlay) {
  // mp4v (MPEG-4 part 2) plays in no browser; H.264 does. The codec is read back two ways: the
  // sample entry of the file's track ('avc1' in its stsd box) and the decoder's FOURCC.
  const std::string path = (std::filesystem::temp_directory_path() / "limbwave_test_trial_h264.mp4").string();
  TrialOptions o;
  o.video = path;
  const TrialResult r = run_trial(drop_at(0.49), "test-hold", o);
  EXPECT_GT(r.video_frames, 10);
  std::ifstream f(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t stsd = bytes.find("stsd");
  ASSERT_NE(stsd, std::string::npos) << "no sample description box";
  EXPECT_EQ(bytes.substr(stsd + 16, 4), "avc1") << "sample entry " << bytes.substr(stsd + 16, 4);
  cv::VideoCapture cap(path);
  ASSERT_TRUE(cap.isOpened());
  const int cc = static_cast<int>(cap.get(cv::CAP_PROP_FOURCC));
  const std::string fourcc{static_cast<char>(cc & 255), static_cast<char>((cc >> 8) & 255), static_cast<char>((cc >> 16) & 255),
                           static_cast<char>((cc >> 24) & 255)};
  EXPECT_TRUE(fourcc == "avc1" || fourcc == "h264" || fourcc == "H264") << fourcc;
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), r.video_frames);
  // The record says what was written: the file's own sample entry, not what was asked for.
  const nlohmann::ordered_json j = result_json(r, false);
  ASSERT_TRUE(j.contains("video"));
  EXPECT_EQ(j["video"]["codec"], bytes.substr(stsd + 16, 4));
  EXPECT_EQ(j["video"]["frames"], r.video_frames);
  EXPECT_EQ(j["video"]["plays_in_browsers"], true);
  EXPECT_FALSE(result_json(run_trial(drop_at(0.49), "test-hold"), false).contains("video")) << "no video, no member";
  std::filesystem::remove(path);
}

TEST(Trial, AVideoThatCannotBeWrittenSaysWhy) {
  // Checked before OpenCV opens the file: OpenCV only says that no backend could, and the message
  // used to blame the extension whatever the cause. Each cause is named.
  const std::string dir = (std::filesystem::temp_directory_path() / ("limbwave_video_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  const struct {
    std::string path, says;
  } cases[] = {
      {dir + "/no/such/x.mp4", "cannot write video '" + dir + "/no/such/x.mp4': the folder " + dir + "/no/such does not exist"},
      {dir + "/x.mkv", "cannot write video '" + dir + "/x.mkv': the name must end in .mp4 or .avi (not .mkv)"},
      {dir + "/x", "the name must end in .mp4 or .avi (it has none)"},
      {dir, "the name must end in .mp4 or .avi"},
  };
  for (const auto& c : cases) {
    TrialOptions o;
    o.video = c.path;
    try {
      run_trial(drop_at(0.49), "test-hold", o);
      ADD_FAILURE() << c.path << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
  std::filesystem::create_directories(dir + "/folder.mp4");
  TrialOptions o;
  o.video = dir + "/folder.mp4";
  EXPECT_THROW(run_trial(drop_at(0.49), "test-hold", o), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST(Trial, RunCommandExitCodes) {
  const std::string bin = std::string(LIMBWAVE_BINARY_DIR) + "/bin/limbwave";
  const std::string sc = std::string(LIMBWAVE_SOURCE_DIR) + "/assets/scenarios/fig2_falling_ball.yaml";
  auto rc = [](const std::string& cmd) {
    const int s = std::system((cmd + " > /dev/null 2>&1").c_str());
    return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  };
  EXPECT_EQ(rc(bin + " run --scenario " + sc + " --controller test-hold"), 0);
  EXPECT_EQ(rc(bin + " run --scenario " + sc + " --controller test-hold --expect caught"), 1);
  EXPECT_EQ(rc(bin + " run --scenario " + sc + " --controller nope"), 2);
  EXPECT_EQ(rc(bin + " run --scenario " + sc + " --controller gcm-h2 --set planner.r=1"), 2);
  // A 4-segment limb's map is H4's; a space of the 3-segment limb for it is bad input with the
  // reason, not an uncaught exception.
  const std::string f4 = std::string(LIMBWAVE_SOURCE_DIR) + "/assets/scenarios/finger4_falling_ball.yaml";
  const std::string out = std::filesystem::temp_directory_path() / "limbwave_map_f4";
  EXPECT_EQ(rc(bin + " map --scenario " + f4 + " --out " + out), 0);
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / "gcm_slices.png"));
  EXPECT_EQ(rc(bin + " map --scenario " + f4 + " --space H3 --out " + out), 2);
  EXPECT_EQ(rc(bin + " run --scenario " + f4 + " --controller gcm-h3"), 2);
  EXPECT_EQ(rc(bin + " run --scenario " + f4 + " --controller pf-intercept --expect caught"), 0);
}

TEST(Trial, PlannerPredictionMatchesBulletsFreeFall) {
  // limbwave::predict (the continuous closed form the planner uses) against Bullet's ball: the
  // semi-implicit Euler of Bullet leads the continuous parabola by exactly g·t·dt/2 (test_world),
  // so the planner's prediction is within that bound (1.5 mm at 0.3 s) of the simulated ball.
  const Scenario s = load("fig2_falling_ball.yaml", {"objects.ball.motion.position=[-0.6, 0.6]"});
  sim::World w(s);
  const double dt = 1.0 / s.world.physics_rate;
  for (int n = 1; n <= 300; ++n) {
    w.step();
    const double t = n * dt;
    const ObjectState p = predict(s.objects[0], t, s.world.gravity);
    const double bound = s.world.gravity * t * dt / 2 + 1e-12;
    ASSERT_NEAR(w.object(0).position.y(), p.position.y(), bound) << "t = " << t;
    ASSERT_NEAR(w.object(0).position.x(), p.position.x(), 1e-12);
  }
}

TEST(Trial, NoisyObservationsAreSeededAndDeterministic) {
  const Scenario s = load("fig2_falling_ball.yaml", {"observation.position_sigma=0.005", "observation.velocity_sigma=0.05",
                                                      "observation.drop_probability=0.2", "observation.latency=0.01"});
  TrialOptions a, b;
  a.seed = b.seed = 42;
  const auto ra = result_json(run_trial(s, "gcm-h2", a), false).dump();
  EXPECT_EQ(ra, result_json(run_trial(s, "gcm-h2", b), false).dump());
  b.seed = 43;  // another seed, other noise: the trial differs
  EXPECT_NE(ra, result_json(run_trial(s, "gcm-h2", b), false).dump());
  // A golden hash of a noisy trial: the noise comes from the project's own generator
  // (portable_rng.hpp: splitmix64, Box–Muller), not std::normal_distribution, whose numbers differ
  // between standard libraries, so this constant holds with libstdc++ and libc++ alike. pf-intercept
  // steers every tick by the tracker's estimate of the noisy positions and velocities, so any change
  // in the noise moves the limb and the hash. If a deliberate change alters it, update the constant
  // and say why. (2026-12-22: 0x16b96fee39e976cc → 0x55f01f0591124fc3, when the potential fields
  // began to see the objects through the same Kalman tracker as the GCM instead of raw.)
  TrialOptions c;
  c.seed = 7;
  const TrialResult n = run_trial(s, "pf-intercept", c);
  EXPECT_EQ(n.final_hash, 0x55f01f0591124fc3ull) << std::hex << "golden noisy final_state_hash is 0x" << n.final_hash;
}

TEST(Trial, AJointDrivenPastItsLimitIsHeldAtTheLimit) {
  // test-faulty "limit" commands the elbow 1 rad past its upper limit from t = 0.05 s: the joint
  // limit constraint holds it (within 1e-3 rad) and the trial ends with an ordinary outcome.
  TrialOptions o;
  o.config = R"({"mode": "limit", "at": 0.05})";
  Scenario s = load("fig2_falling_ball.yaml", {"limb.elbow_limits=[20, 150]"});
  const TrialResult r = run_trial(s, "test-faulty", o);
  EXPECT_TRUE(r.outcome == Outcome::caught || r.outcome == Outcome::collided || r.outcome == Outcome::missed)
      << outcome_name(r.outcome) << ": " << r.reason;
  sim::World w(s);
  w.set_joint_targets(joints({s.initial[0], deg2rad(150) + 1.0, 0.0}), JointVec::Zero(3));
  double worst = 0;
  for (int n = 0; n < 500; ++n) {
    w.step();
    worst = std::max(worst, w.q()[1] - deg2rad(150));
  }
  EXPECT_LT(worst, 1e-3) << "the elbow went " << worst << " rad past its limit";
}

TEST(Trial, ModelledPlanLatencyDelaysEveryPlan) {
  // gcm-h3 with plan_latency L follows a plan asked for at t only from t + L (the world does not
  // wait for the planner). Independent checks: the trial stays deterministic; on fig2 the catch
  // comes later than without latency (0.238 s) but still comes with L = 0.1 s; with L = 0.4 s the
  // first plan would start after the ball is out of play (lost at ≈ 0.31 s), so it is missed;
  // a negative latency is refused before the trial starts.
  const Scenario s = load("fig2_falling_ball.yaml");
  TrialOptions zero, late, too_late, bad;
  late.config = R"({"plan_latency": 0.1})";
  too_late.config = R"({"plan_latency": 0.4})";
  bad.config = R"({"plan_latency": -0.1})";
  const TrialResult r0 = run_trial(s, "gcm-h3", zero), r1 = run_trial(s, "gcm-h3", late);
  EXPECT_EQ(result_json(r1, false).dump(), result_json(run_trial(s, "gcm-h3", late), false).dump());
  ASSERT_EQ(r0.outcome, Outcome::caught) << r0.reason;
  ASSERT_EQ(r1.outcome, Outcome::caught) << r1.reason;
  EXPECT_GT(r1.contact_time, r0.contact_time + 0.01);
  const TrialResult r2 = run_trial(s, "gcm-h3", too_late);
  EXPECT_EQ(r2.outcome, Outcome::missed) << r2.reason;
  EXPECT_GE(r2.plans, 1);
  try {
    run_trial(s, "gcm-h3", bad);
    ADD_FAILURE() << "a negative plan_latency was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("plan_latency must be >= 0"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- issue 19: faults of `limbwave run`

namespace {

struct RunResult {
  int status = -1;
  std::string out, err;
  double seconds = 0;
};

// `limbwave run` on fig2 with `args`; stdout and stderr apart.
RunResult limbwave_run(const std::string& args) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("limbwave_trial_run_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "out.txt").string(), err = (dir / "err.txt").string();
  const std::string cmd = std::string(LIMBWAVE_BINARY_DIR) + "/bin/limbwave run --scenario " + LIMBWAVE_SOURCE_DIR +
                          "/assets/scenarios/fig2_falling_ball.yaml " + args + " >" + out + " 2>" + err;
  const auto t0 = std::chrono::steady_clock::now();
  const int raw = std::system(cmd.c_str());
  RunResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

std::string scratch(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("limbwave_trial_files_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(Trial, NonFiniteObjectStateIsAPhysicsError) {
  // A ball of 1e308 kg: Bullet's state of it turns non-finite; that is no ordinary miss.
  const TrialResult r = run_trial(load("fig2_falling_ball.yaml", {"objects.ball.mass=1e308"}), "test-hold");
  EXPECT_EQ(r.outcome, Outcome::physics_error) << outcome_name(r.outcome) << ": " << r.reason;
  EXPECT_NE(r.reason.find("'ball' became non-finite"), std::string::npos) << r.reason;
}

TEST(Trial, RunReportsAResultThatCannotBeWritten) {
  const RunResult full = limbwave_run("--controller test-hold --out /dev/full");
  EXPECT_EQ(full.status, 1) << full.out << full.err;
  EXPECT_NE(full.err.find("cannot write the result to /dev/full"), std::string::npos) << full.err;
  EXPECT_EQ(full.out.find("result:"), std::string::npos) << full.out;
  const RunResult missing = limbwave_run("--controller test-hold --out /no/such/folder/r.json");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("No such file or directory"), std::string::npos) << missing.err;
  // A good file is replaced whole, and no temporary is left beside it.
  const std::string path = scratch("good.json");
  ASSERT_EQ(limbwave_run("--controller test-hold --out " + path).status, 0);
  EXPECT_TRUE(read_json(path)["outcome"].is_string());
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path()))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  EXPECT_EQ(limbwave_run("--controller test-hold --out ''").status, 2);
}

TEST(Trial, RunIsolatesACrashingController) {
  // The plugin raises SIGSEGV in its first step: run itself survives, says so and writes the record.
  const std::string path = scratch("crash.json");
  const RunResult r = limbwave_run("--controller test-faulty --config '{\"mode\":\"crash\"}' --out " + path);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("controller-error"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(path);
  EXPECT_EQ(j["outcome"], "controller-error");
  EXPECT_NE(j["reason"].get<std::string>().find("SIGSEGV"), std::string::npos) << j.dump();
  EXPECT_EQ(j["controller"], "test-faulty");
  EXPECT_TRUE(j["final_state_hash"].is_null());
}

TEST(Trial, RunTimeoutEndsAControllerHungInsideAStep) {
  const std::string path = scratch("hang.json");
  const RunResult r = limbwave_run("--controller test-faulty --config '{\"mode\":\"hang\"}' --timeout 1 --out " + path);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_LT(r.seconds, 10.0);
  const nlohmann::json j = read_json(path);
  EXPECT_EQ(j["outcome"], "timeout");
  EXPECT_NE(j["reason"].get<std::string>().find("killed"), std::string::npos) << j.dump();
}

TEST(Trial, RunRecordsOverridesAndComparesWithoutTiming) {
  const std::string a = scratch("a.json"), b = scratch("b.json");
  const std::string args = "--controller gcm-h2 --set world.duration=0.5 --no-timing --out ";
  ASSERT_EQ(limbwave_run(args + a).status, 0);
  ASSERT_EQ(limbwave_run(args + b).status, 0);
  std::ifstream fa(a), fb(b);
  std::ostringstream ta, tb;
  ta << fa.rdbuf();
  tb << fb.rdbuf();
  EXPECT_EQ(ta.str(), tb.str());  // cmp-equal
  const nlohmann::json j = nlohmann::json::parse(ta.str());
  EXPECT_FALSE(j.contains("timing"));
  EXPECT_EQ(j["overrides"], nlohmann::json::array({"world.duration=0.5"}));
  EXPECT_EQ(j["config"], "{}");
  EXPECT_NE(limbwave_run("--help").out.find("--no-timing"), std::string::npos);
}

TEST(Trial, RunVideoErrorsAreOneLineWithoutOpenCVNoise) {
  // OpenCV tried every backend in turn (GStreamer, images) and each logged its failure before ours.
  for (const std::string& video : {std::string("/no/such/folder/x.mp4"), std::string("/proc/limbwave_x.avi")}) {
    const RunResult r = limbwave_run("--controller test-hold --video " + video);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("limbwave run: cannot write video '" + video + "': "), std::string::npos) << r.err;
    for (const char* noise : {"GStreamer", "OpenCV(", "[ WARN", "[ERROR"}) EXPECT_EQ(r.err.find(noise), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(Trial, RunTakesA64BitSeedAndRefusesAnyOther) {
  // CLI11 alone saturated 99999999999999999999999 to 2^64 - 1, wrapped -1 to it and read 010 as octal 8,
  // all with exit 0. The record's seed says what was used (an independent read of the value).
  for (const std::string bad : {"99999999999999999999999", "18446744073709551616", "-1", "0x10", "1e3", "''"}) {
    const RunResult r = limbwave_run("--controller test-hold --seed " + bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.out << r.err;
    EXPECT_NE(r.err.find("--seed: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("a seed is a decimal integer from 0 to 18446744073709551615"), std::string::npos) << r.err;
  }
  EXPECT_NE(limbwave_run("--controller test-hold --seed 18446744073709551616").err.find("is more than 64 bits"), std::string::npos);
  const std::string path = scratch("seed.json");
  ASSERT_EQ(limbwave_run("--controller test-hold --seed 18446744073709551615 --out " + path).status, 0);
  EXPECT_EQ(read_json(path)["seed"].get<uint64_t>(), 18446744073709551615ull);
  ASSERT_EQ(limbwave_run("--controller test-hold --seed 010 --out " + path).status, 0);
  EXPECT_EQ(read_json(path)["seed"].get<uint64_t>(), 10u);  // decimal, as written
}

TEST(Trial, RunRefusesAmbiguousInputAndSaysWhenNoStepRan) {
  const RunResult dup = limbwave_run("--controller gcm-h2 --config '{\"replan_period\": 0.1, \"replan_period\": 0.2}'");
  EXPECT_EQ(dup.status, 2);
  EXPECT_NE(dup.err.find("names the key 'replan_period' twice"), std::string::npos) << dup.err;
  // A controller failing in its first step: no clearance was measured, so none is printed.
  const RunResult err = limbwave_run("--controller test-faulty --config '{\"mode\":\"error\",\"at\":0}'");
  EXPECT_EQ(err.status, 0) << err.err;
  EXPECT_NE(err.out.find("min clearance n/a"), std::string::npos) << err.out;
  EXPECT_EQ(err.out.find("-1.0 mm"), std::string::npos) << err.out;
}

TEST(Trial, TraceHasARowPerControlTickThatAgreesWithPhysicsAndKinematics) {
  const LoadResult lr = load_scenario_file(LIMBWAVE_SOURCE_DIR "/assets/scenarios/fig2_falling_ball.yaml");
  ASSERT_TRUE(lr.ok()) << lr.report();
  TrialOptions opt;
  opt.trace = true;
  const TrialResult r = run_trial(*lr.scenario, "gcm-h2", opt);
  std::istringstream in(r.trace_csv);
  std::string header, line;
  std::getline(in, header);
  ASSERT_EQ(header.rfind("t,q0,q1,q2,qd0,qd1,qd2,cmd_q0,cmd_q1,cmd_q2,cmd_qd0,cmd_qd1,cmd_qd2,wrist_x,wrist_z,tip_x,tip_z,clearance,"
                         "plan_id,planned,plan_ok,plan_contact_time,ball_x", 0), 0u)
      << header;
  int last_plan = 0, planned_ticks = 0, ok_plans = 0;
  const Scenario& s = *lr.scenario;
  const double dt = 1.0 / s.world.physics_rate, g = s.world.gravity, z0 = s.objects[0].motion.position.y();
  int rows = 0;
  double last_t = -1;
  while (std::getline(in, line)) {
    const std::vector<double> v = trace_row(line);
    ASSERT_EQ(v.size(), 26u) << line;
    // One row per control tick (100 Hz), in order.
    EXPECT_NEAR(v[0], rows / s.world.control_rate, 1e-9);
    last_t = v[0];
    // The columns are the limb's own kinematics: wrist and tip from the measured joints.
    const LimbPose p = forward_kinematics(s.limb, joints({v[1], v[2], v[3]}));
    EXPECT_NEAR(v[13], p.wrist.x(), 1e-9);
    EXPECT_NEAR(v[16], p.tip.y(), 1e-9);
    // The ball falls from rest under Bullet's semi-implicit Euler (v += g dt, then x += v dt):
    // z after n steps is z0 − g dt² n(n+1)/2 exactly, to the 10 digits the trace prints.
    const double n = std::round(v[0] / dt);
    EXPECT_NEAR(v[23], z0 - g * dt * dt * n * (n + 1) / 2, 1e-8) << "t = " << v[0];
    EXPECT_NEAR(v[25], -g * dt * n, 1e-8);
    // The plan id counts the plans: it steps by one exactly in the ticks marked planned.
    EXPECT_EQ(v[18], last_plan + v[19]) << "t = " << v[0];
    last_plan = static_cast<int>(v[18]);
    planned_ticks += v[19] == 1;
    ok_plans += v[19] == 1 && v[20] == 1;
    // A plan that found a target has a planned contact time in the trial's future window.
    if (v[20] == 1) {
      EXPECT_TRUE(std::isfinite(v[21]) && v[21] > 0 && v[21] < s.world.duration) << "t = " << v[0];
    }
    ++rows;
  }
  // Until the catch ended the trial: the last tick at or before the contact.
  EXPECT_GT(rows, 20);
  // The same plans the record counts (every tick, the one of the catch included, has its row).
  EXPECT_EQ(last_plan, r.plans);
  EXPECT_EQ(planned_ticks, r.plans);
  EXPECT_EQ(ok_plans, r.plans_ok);
  EXPECT_GT(r.plans_ok, 0);
  EXPECT_LE(last_t, r.contact_time + 1e-9);
  EXPECT_GT(last_t, r.contact_time - 0.01 - 1e-9);
  EXPECT_TRUE(run_trial(s, "gcm-h2").trace_csv.empty()) << "no trace unless asked";
}

TEST(Trial, TheGcmCutsTheDetoursOfItsDescentAndCatchesInTime) {
  // Two-balls trial 9 of seed 1: the target falls past the ball to avoid, and the front meets it
  // before it is lost (0.368 s), but the descent of G wanders along the rim of the obstacle's
  // effective object: 0.83 m of path where 0.36 m is the straight line, which eq. 17 retimes to a
  // contact at 0.563 s — long after the target is gone (the limb then gave up: "plan-lost").
  const std::vector<std::string> nine = {"objects.ball.motion.position=[0.600143505, 0.614352882]",
                                         "objects.other.motion.position=[0.388224237, 0.36355686]",
                                         "objects.other.motion.velocity=[-0.0174539698, -0.3]",
                                         "objects.other.shape.radius=0.05", "limb.initial.shoulder=-63.6722473"};
  const Scenario s = load("two_balls.yaml", nine);
  GcmPlanner g(s.limb, s.planner);
  const Plan p = g.plan(s.initial, s.objects, s.world.gravity, s.world.duration, s.world.ground_z);
  ASSERT_TRUE(p.ok()) << p.reason;
  const Lattice& lat = g.lattice();
  const Vec2 xh0 = forward_kinematics(s.limb, s.initial).wrist;
  std::vector<double> front;
  const Trajectory raw = descend(lat, g.workspace(), p.info, p.trajectory.target_cell, xh0, s.initial[2], &front);
  ASSERT_FALSE(raw.points.empty());
  const Trajectory cut = shortcut(lat, g.workspace(), raw, front);
  // The cut keeps a subset of the descent's points, in order, from the exact start to the target cell.
  ASSERT_GE(cut.points.size(), 2u);
  size_t k = 0;
  for (const PathPoint& pt : cut.points) {
    while (k < raw.points.size() && (raw.points[k].xh - pt.xh).norm() > 1e-12) ++k;
    ASSERT_LT(k, raw.points.size()) << "a point of the cut that the descent does not have";
  }
  EXPECT_EQ((cut.points.back().xh - raw.points.back().xh).norm(), 0.0);
  // Earlier, but never before the front met the target there (the map's own contact time), and
  // never faster than c: measured on the executed path, 1 ms apart, in eq. 17's metric (5% for the
  // ±5 ms velocity window of Trajectory::sample at the corners).
  EXPECT_LT(cut.contact_time, raw.contact_time - 0.02);
  EXPECT_GE(cut.contact_time, front.back() - 1e-12);
  JointVec q, qd, qp, qdp;
  cut.sample(0, qp, qdp);
  for (double t = 1e-3; t <= cut.contact_time; t += 1e-3) {
    cut.sample(t, q, qd);
    const LimbPose a = forward_kinematics(s.limb, qp), b = forward_kinematics(s.limb, q);
    const double ds = std::sqrt((b.wrist - a.wrist).squaredNorm() + s.limb.wrist_gamma0() * std::pow(q[2] - qp[2], 2));
    EXPECT_LE(ds / 1e-3, 1.05 * s.limb.c) << "t = " << t;
    EXPECT_TRUE(within_limits(s.limb, q, 1e-6)) << "t = " << t;
    qp = q;
  }
  // The planner takes the cut where the moving objects allow it: its plan is earlier than the descent's.
  EXPECT_LT(p.trajectory.contact_time, raw.contact_time - 0.02);
  // In closed loop, trial 6 of the same campaign, which gcm-h3 missed before the cut (the oracle
  // caught it at 0.308 s), is caught.
  const Scenario six = load("two_balls.yaml", {"objects.ball.motion.position=[0.596056055, 0.596766259]",
                                               "objects.other.motion.position=[0.418733928, 0.226226526]",
                                               "objects.other.motion.velocity=[-0.152227266, 0.131246138]",
                                               "objects.other.shape.radius=0.03", "limb.initial.shoulder=-64.7314285"});
  TrialOptions o;
  o.seed = 12583807468764063347ull;
  const TrialResult r = run_trial(six, "gcm-h3", o);
  EXPECT_EQ(r.outcome, Outcome::caught) << r.reason;
}

TEST(Trial, Fig4AsThePaperDrawsItFromTheFirstMap) {
  // assets/scenarios/fig4_paper.yaml: the tossed ball is reachable over the bar's top for an
  // interval, then drops behind the bar (out of play at z = 0.23 m, 3 cm below the top).
  const Scenario s = load("fig4_paper.yaml");
  const Object& ball = s.objects[0];
  const Object& bar = s.objects[1];
  const double lost = lost_time(ball, s.world.gravity);
  const ObjectState at_loss = predict(ball, lost, s.world.gravity);
  const double bar_top = bar.motion.position.y() + 0.5 * bar.shape.size.y();
  // Hidden: when it is lost the ball is behind the bar (farther from the shoulder) and below its top.
  EXPECT_GT(at_loss.position.x(), bar.motion.position.x() + 0.5 * bar.shape.size.x() + ball.shape.radius);
  EXPECT_LT(at_loss.position.y(), bar_top);
  // The map of t = 0 in H3 has the effective target, and its path bends the wrist down: α falls
  // by more than 10° (monotonically, within one lattice level) and ends off the α* plane.
  GcmPlanner h3(s.limb, s.planner);
  const Plan p = h3.plan(s.initial, s.objects, s.world.gravity, s.world.duration, s.world.ground_z);
  ASSERT_TRUE(p.ok()) << p.reason;
  EXPECT_GT(p.info.n_target, 0);
  const auto& pts = p.trajectory.points;
  const double da = h3.lattice().dalpha();
  for (size_t i = 1; i < pts.size(); ++i) EXPECT_LE(pts[i].alpha, pts[i - 1].alpha + da) << "point " << i;
  EXPECT_LT(pts.back().alpha - pts.front().alpha, -10 * kPi / 180);
  EXPECT_GT(std::abs(pts.back().alpha - s.planner.alpha_star), 10 * kPi / 180);
  EXPECT_LT(p.trajectory.contact_time, lost) << "the catch is in the reachable interval";
  // H2 (the rigid wrist at α*): no effective target at all in the map of t = 0.
  PlannerSettings ps2 = s.planner;
  ps2.space = Space::H2;
  GcmPlanner h2(s.limb, ps2);
  JointVec q2 = s.initial;
  q2[2] = ps2.alpha_star;
  const Plan p2 = h2.plan(q2, s.objects, s.world.gravity, s.world.duration, s.world.ground_z);
  EXPECT_FALSE(p2.ok());
  EXPECT_EQ(p2.info.n_target, 0) << p2.reason;
  // Its closest path (Fig. 4C's blue one) stays in the α* plane and goes close to the ball, within
  // 5 cm (29 mm when this was written), without touching it: the hand's surface distance to the
  // ball at the instant the path ends, measured here from the pose and the ballistic ball.
  double gap = 0;
  const Trajectory near = closest_approach(h2.lattice(), h2.workspace(), p2.info, s.objects, s.world.gravity,
                                           forward_kinematics(s.limb, q2).wrist, ps2.alpha_star, gap);
  ASSERT_FALSE(near.points.empty());
  for (const PathPoint& pt : near.points) EXPECT_NEAR(pt.q[2], ps2.alpha_star, 1e-9);
  EXPECT_GT(gap, 0.0);
  EXPECT_LT(gap, 0.05);
  const LimbPose end = forward_kinematics(s.limb, near.points.back().q);
  const ObjectState b = predict(ball, near.points.back().t, s.world.gravity);
  const Vec2 d = end.tip - end.wrist;
  const double u = std::clamp((b.position - end.wrist).dot(d) / d.squaredNorm(), 0.0, 1.0);
  const double surface = (end.wrist + u * d - b.position).norm() - s.limb.radius - ball.shape.radius;
  EXPECT_NEAR(surface, gap, 0.5 * h2.lattice().cell_m()) << "the end pose is the cell's, within half a cell";
  // In Bullet: gcm-h3 catches where its first plan said (within a control tick), gcm-h2 misses
  // without touching anything.
  const TrialResult r3 = run_trial(s, "gcm-h3");
  ASSERT_EQ(r3.outcome, Outcome::caught) << r3.reason;
  EXPECT_NEAR(r3.contact_time, p.trajectory.contact_time, 0.01);
  const TrialResult r2 = run_trial(s, "gcm-h2");
  EXPECT_EQ(r2.outcome, Outcome::missed) << r2.reason;
}

TEST(Trial, FromEdgeStartsGcmH3CatchesWithinTensOfMsOfTheOracle) {
  // Starts at the edge of the workspace: the elbow 170–178° (180° is straight), the shoulder from
  // -40° to 50°, a ball 10 cm above the middle of the hand. gcm-h3 once made 17 plans without a
  // target here; now it moves to the ball and catches no later than the oracle's earliest contact
  // plus 30 ms (measured: at most 8 ms later over 22 such starts, often earlier: the oracle's
  // lattice is coarser).
  int n = 0;
  for (const double sh : {-40.0, 20.0, 50.0})
    for (const double el : {170.0, 178.0}) {
      const double a = deg2rad(sh), b = a + kPi - deg2rad(el);
      const Vec2 hand = Vec2(0.30 * std::cos(a) + 0.30 * std::cos(b) + 0.06 * std::cos(b),
                             0.30 * std::sin(a) + 0.30 * std::sin(b) + 0.06 * std::sin(b));
      char pos[96];
      std::snprintf(pos, sizeof pos, "objects.ball.motion.position=[%.4f, %.4f]", hand.x(), hand.y() + 0.10);
      const Scenario s = load("fig2_falling_ball.yaml", {"limb.initial.shoulder=" + std::to_string(sh),
                                                         "limb.initial.elbow=" + std::to_string(el), "limb.initial.wrist=0",
                                                         pos, "objects.ball.lost_below=-0.9"});
      const TrialResult g = run_trial(s, "gcm-h3"), o = run_trial(s, "oracle");
      ASSERT_EQ(o.outcome, Outcome::caught) << sh << "/" << el << ": " << o.reason;
      EXPECT_EQ(g.outcome, Outcome::caught) << sh << "/" << el << ": " << g.reason;
      EXPECT_LE(g.contact_time, o.contact_time + 0.03) << sh << "/" << el;
      ++n;
    }
  EXPECT_EQ(n, 6);
}

TEST(Trial, TheGcmPredictsTheBarKnockingTheBallAndCatchesIt) {
  // Moving-obstacle trial 1 of seed 1: the sliding bar (1.15 m/s) pushes the falling ball sideways
  // at 0.25 s. Flown on its own, the predicted ball falls straight on past the bar: the plan made
  // for it is lost at the knock, and 0.1 s before the ball is lost no map meets it at c (gcm-h3
  // missed it in the campaign, the oracle caught it at 0.258 s). With the objects' contacts in the
  // prediction (object_contacts.hpp) the first plan already goes where the knocked ball will be.
  const Scenario s = load("moving_bar.yaml", {"objects.ball.motion.position=[0.532620089, 0.653515512]",
                                              "objects.bar.motion.position=[0.214056577, 0.349008751]",
                                              "objects.bar.motion.velocity=[1.14928685, 0.0244966537]",
                                              "objects.bar.shape.size=[0.02, 0.226401584]", "limb.initial.shoulder=-62.3155732"});
  TrialOptions alone;
  alone.config = R"({"object_contacts": false, "fast_wrist_speed": 0})";
  const TrialResult a = run_trial(s, "gcm-h3", alone);
  EXPECT_EQ(a.outcome, Outcome::missed) << a.reason;
  TrialOptions with;
  with.config = R"({"fast_wrist_speed": 0})";  // the contacts alone, at c
  const TrialResult r = run_trial(s, "gcm-h3", with);
  EXPECT_EQ(r.outcome, Outcome::caught) << r.reason;
  // The knock is at ≈ 0.25 s; the catch comes after it, on the pushed ball.
  EXPECT_GT(r.contact_time, 0.25);
  EXPECT_LT(r.contact_time, 0.3);
}

TEST(Trial, TheGcmTriesASecondMapFasterThanCWhenTheFirstMeetsNoTarget) {
  // Free-fall trial 35 of seed 1 (the oracle's stage-4 test): the limb hangs down, the ball is lost
  // 0.3 m above the shoulder line after ≈ 0.2 s. No map at c = 1.5 m/s meets it before it is lost;
  // the map at 2c (fast_wrist_speed, default) does and the motors make the catch in Bullet.
  const Scenario s = load("fig2_falling_ball.yaml", {"objects.ball.motion.position=[0.272180292, 0.297573783]",
                                                     "limb.initial.shoulder=-82.4935073", "limb.initial.elbow=123.628229",
                                                     "limb.initial.wrist=-20.7914532", "objects.ball.lost_below=0.0600478333",
                                                     "world.duration=0.7"});
  TrialOptions slow;
  slow.config = R"({"fast_wrist_speed": 0})";
  const TrialResult a = run_trial(s, "gcm-h3", slow);
  EXPECT_EQ(a.outcome, Outcome::missed) << a.reason;
  EXPECT_EQ(a.plans_ok, 0) << "no map at c meets the ball";
  const TrialResult r = run_trial(s, "gcm-h3");
  EXPECT_EQ(r.outcome, Outcome::caught) << r.reason;
  ASSERT_FALSE(r.plan_notes.empty());
  bool fast = false;
  for (const auto& [t, note] : r.plan_notes) fast |= note.find("faster than the wrist speed c, at 3 m/s") != std::string::npos;
  EXPECT_TRUE(fast) << r.plan_notes.front().second;
}

TEST(Trial, AFasterMapTriedAfterTheOthersCatchesTheThrowOverTheRestingShoulder) {
  // Thrown trial 17 of seed 1: the ball flies 4 cm over the shoulder at 0.17 s, when no pose of
  // the limb is clear of it (the oracle: "every configuration touches an object at t = 0.170 s").
  // Only a catch before then avoids the hit. The maps at c and at 2c offer none the check passes,
  // so the default holds still and the ball hits the upper arm. With a third map at 4c = 6 m/s,
  // the plans beyond c timed by the limb's dynamics, the limb catches it first (the oracle catches
  // at 0.167 s).
  const Scenario s = load("fig2_falling_ball.yaml", {"objects.ball.motion.position=[-0.688732325, 0.246569473]",
                                                     "objects.ball.motion.velocity=[3.90411826, -0.324729638]",
                                                     "objects.ball.lost_below=-0.10", "limb.initial.shoulder=-62.2378527",
                                                     "limb.initial.elbow=117.094153", "world.duration=1.2"});
  const TrialResult d = run_trial(s, "gcm-h3");
  EXPECT_EQ(d.outcome, Outcome::collided) << d.reason;
  EXPECT_NE(d.reason.find("the upper_arm touched 'ball'"), std::string::npos) << d.reason;
  TrialOptions o;
  o.config = R"({"fast_wrist_speed": [3, 6], "dynamic_timing": "second-map"})";
  const TrialResult r = run_trial(s, "gcm-h3", o);
  EXPECT_EQ(r.outcome, Outcome::caught) << r.reason;
  EXPECT_LT(r.contact_time, 0.17) << "the catch comes before the ball reaches the shoulder";
  bool at6 = false;
  for (const auto& [t, note] : r.plan_notes) at6 |= note.find("faster than the wrist speed c, at 6 m/s") != std::string::npos;
  EXPECT_TRUE(at6);
  // The speeds must rise above c (1.5 m/s) and each above the one before; the error says so.
  for (const char* bad : {R"({"fast_wrist_speed": [6, 3]})", R"({"fast_wrist_speed": [1.5]})", R"({"fast_wrist_speed": "fast"})",
                          R"({"fast_wrist_speed": [3, "6"]})", R"({"fast_wrist_speed": -1})"}) {
    o.config = bad;
    try {
      run_trial(s, "gcm-h3", o);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const PluginError& e) {
      EXPECT_NE(std::string(e.what()).find("a list of increasing speeds above the wrist speed c = 1.5"), std::string::npos) << e.what();
    }
  }
}

TEST(Trial, AMovingPlanThatComesNearTheBallIsStillDroppedIfTheBallHitsTheArmFirst) {
  // Thrown trial 105 of seed 1 with the maps at c, 2c and 4c: the plan of t = 0.06 s brings the
  // hand within 5 mm of the ball early on, the ball then flies on and hits the upper arm at
  // 0.285 s before the hand ever touches it. A plan in motion is kept while it stays valid; when
  // "valid" counted a pass 5 mm from the ball (the end's tolerance) as the catch, that plan was
  // kept and the limb collided. Only a true touch ends the check, so the re-plans replace it and
  // the limb catches.
  const Scenario s = load("fig2_falling_ball.yaml", {"objects.ball.motion.position=[-0.790795906, 0.230938973]",
                                                     "objects.ball.motion.velocity=[2.65051387, 0.498302927]",
                                                     "objects.ball.lost_below=-0.10", "limb.initial.shoulder=-64.2156938",
                                                     "limb.initial.elbow=138.695699", "world.duration=1.2"});
  TrialOptions o;
  o.config = R"({"fast_wrist_speed": [3, 6], "dynamic_timing": "second-map"})";
  const TrialResult r = run_trial(s, "gcm-h3", o);
  EXPECT_EQ(r.outcome, Outcome::caught) << r.reason;
  EXPECT_EQ(r.reason.find("upper_arm"), std::string::npos) << r.reason;
}

TEST(Trial, APlanThatEndsBesideTheFallingBallReachesIntoIt) {
  // Two-balls trial 98 of seed 1: the re-plan of t = 0.2 s goes round the second ball and ends at
  // 0.30 s with the hand 4 mm beside the target, within the 5 mm reach the path check allows a
  // path that ends at a cell centre; the ball fell past and was lost. The end of a plan that does
  // not truly touch the ball is now moved towards it by the gap plus that reach and kept when it
  // then touches (retimed, and checked again against everything it must not touch): caught.
  const Scenario s = load("two_balls.yaml", {"objects.ball.motion.position=[0.545696247, 0.664801417]",
                                             "objects.other.motion.position=[0.40290766, 0.416570427]",
                                             "objects.other.motion.velocity=[0.206096635, 0.1588972]",
                                             "objects.other.shape.radius=0.05", "limb.initial.shoulder=-57.8580725"});
  TrialOptions o;
  o.seed = 14291999865095583825ull;
  const TrialResult r = run_trial(s, "gcm-h3", o);
  EXPECT_EQ(r.outcome, Outcome::caught) << r.reason;
}

TEST(Trial, ALimbOnItsWayToARefugeGoesOnRatherThanHoldStillHalfway) {
  // Thrown trial 46 of seed 1 with the maps at c, 2c and 4c: the ball flies over the resting
  // shoulder, and every pose of the limb is touched by 0.185 s (the oracle's search says so; only
  // its catch at 0.134 s, at 6 m/s, avoids the hit). At t = 0 the 4c map finds a refuge clear for
  // longer than the resting pose, and the limb sets off; at 0.04 s the new plans, made from halfway,
  // offer only to hold still there. Taking that would stop the limb where the ball hits it sooner;
  // going on stays clear longer under the same predictions, so the limb goes on: its commands keep
  // moving after 0.04 s (they stood still from 0.04 s on when every new refuge plan replaced the
  // old one). The ball still hits the arm, later.
  const Scenario s = load("fig2_falling_ball.yaml", {"objects.ball.motion.position=[-0.744143299, 0.220238329]",
                                                     "objects.ball.motion.velocity=[3.75235764, -0.360803453]",
                                                     "objects.ball.lost_below=-0.10", "limb.initial.shoulder=-71.5559514",
                                                     "limb.initial.elbow=127.445038", "world.duration=1.2"});
  TrialOptions o;
  o.config = R"({"fast_wrist_speed": [3, 6], "dynamic_timing": "second-map"})";
  o.trace = true;
  const TrialResult r = run_trial(s, "gcm-h3", o);
  bool held = false;
  for (const auto& [t, note] : r.plan_notes) held |= t > 0.03 && note.find("holding still is the safest") != std::string::npos;
  EXPECT_TRUE(held) << "the plans from halfway offer to hold still";
  std::istringstream in(r.trace_csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) rows.push_back(trace_row(line));
  ASSERT_GT(rows.size(), 11u);
  // Columns 7–9: the commanded joints, at t = 0.05 s and 0.10 s (rows 5 and 10 at 100 Hz). A
  // refuge 6 m/s away moves the elbow by tenths of a radian in 50 ms; holding still moves nothing.
  double moved = 0;
  for (int j = 7; j <= 9; ++j) moved = std::max(moved, std::abs(rows[10][j] - rows[5][j]));
  EXPECT_GT(moved, 0.05) << "the limb stopped halfway to its refuge";
  EXPECT_EQ(r.outcome, Outcome::collided) << r.reason;
}

TEST(Trial, ThePlanNoteSaysWhereARefusedPathIsHitAndThatItWasWaitingThere) {
  // Dodge trial 162 of seed 1, the map at its start: the wave meets hundreds of target cells, but
  // every path from them is refused. The descent is timed by the front (b of eq. 21); the front
  // stalled behind the falling stone, so each path dwells between two of its points, in a cell the
  // front tested only when it passed it (and which no effective obstacle borders, so the wave did
  // not close it: plugin/README.md), and the stone falls onto the arm there. The note says so.
  const Scenario s = load("dodge.yaml", {"objects.ball.motion.position=[0.467151175, 0.967616453]",
                                         "objects.stone.motion.position=[0.184235343, 0.0495515602]", "objects.stone.shape.radius=0.035",
                                         "objects.dart.motion.position=[1.35022211, 0.065790815]",
                                         "objects.dart.motion.velocity=[-2.33021376, 0.0295545351]", "limb.initial.shoulder=-47.9980681"});
  GcmPlanner planner(s.limb, s.planner);
  const Plan p = planner.plan(s.initial, s.objects, s.world.gravity, s.world.duration, s.world.ground_z);
  ASSERT_FALSE(p.ok()) << "no path from the targets is safe";
  const std::string& why = p.reason;
  double hit = 0, from = 0, to = 0;
  const size_t at = why.find("the first touches 'stone' with the arm at t = ");
  ASSERT_NE(at, std::string::npos) << why;
  ASSERT_EQ(std::sscanf(why.c_str() + at, "the first touches 'stone' with the arm at t = %lf s, while it waits from t = %lf to %lf s", &hit,
                        &from, &to),
            3)
      << why;
  EXPECT_LE(from, hit);
  EXPECT_LT(hit, to);
  EXPECT_GT(to - from, 0.005) << "a wait is a step of the path at least 5 ms slower than c";
  // Independently of the planner: the stone falls freely from rest (no contact before), so at the
  // reported instant its centre is y0 − g t²/2 — inside the reach of the arm (upper arm + forearm
  // and the stone's radius plus the arm's), and not yet on the ground.
  const Object& stone = s.objects[1];
  ASSERT_EQ(stone.name, "stone");
  const Vec2 c(stone.motion.position.x(), stone.motion.position.y() - 0.5 * s.world.gravity * hit * hit);
  EXPECT_LT(c.norm(), s.limb.upper_arm() + s.limb.forearm() + stone.shape.radius + 0.05);
  EXPECT_GT(c.y() - stone.shape.radius, s.world.ground_z);
}

TEST(Trial, TheGcmWaitsOnlyWhereNoObjectComesAndCatchesTheBallPastTheOther) {
  // Two-balls trial 49 of seed 1: the second ball drifts across the limb's way while the target
  // falls beyond it. The front waits behind the second ball's effective image and goes on when its
  // cells re-open; the cells it waits in are the ones the ball moves into next. When the wave let
  // those cells stay sources, every path from the target waited in them and was refused, and the
  // limb, with no plan, was hit on the forearm (the campaign's "collided"). Now a waiting cell that
  // an object enters closes, the front goes on only from cells that stay clear, and the plan that
  // waits in those catches the ball in Bullet.
  const Scenario s = load("two_balls.yaml", {"objects.ball.motion.position=[0.60959872, 0.78877145]",
                                             "objects.other.motion.position=[0.30700919, 0.320624226]",
                                             "objects.other.motion.velocity=[-0.140742457, -0.0682548675]", "objects.other.shape.radius=0.03",
                                             "limb.initial.shoulder=-49.7149569"});
  TrialOptions o;
  o.seed = 8320113654660494538ull;
  const TrialResult r = run_trial(s, "gcm-h3", o);
  EXPECT_EQ(r.outcome, Outcome::caught) << r.reason;
  EXPECT_EQ(r.contact_object, 0) << "the target, not the other ball";
}
