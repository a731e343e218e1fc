// One headless closed-loop trial: the Bullet world, a controller plugin at the control rate, the
// outcome decided by Bullet's contacts (never by the planner), and the result record.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "limbwave/scenario.hpp"
#include "limbwave/sim/plugin_host.hpp"

namespace limbwave::sim {

/// Outcomes of a trial (README.md, "Conventions and outcomes"): caught, collided, missed; and the faults that end a trial.
enum class Outcome { caught, collided, missed, controller_error, physics_error, timeout };
const char* outcome_name(Outcome o);

struct TrialOptions {
  uint64_t seed = 0;            ///< seeds the observation noise (and nothing else)
  std::string config = "{}";    ///< controller config (JSON object text)
  std::string video;            ///< write the workspace over time here (.mp4 or .avi); empty = none. A path that
                                ///< cannot be written (its folder missing or read-only, another extension)
                                ///< makes run_trial throw std::invalid_argument naming the cause
  double video_fps = 25;        ///< frames per second of the file
  double video_slowdown = 4;    ///< simulated seconds play this many times slower
  double wall_timeout = 0;      ///< end the trial as `timeout` after this many wall seconds (0 = never)
  /// Record a per-control-tick trace (TrialResult::trace_csv): joints, commands, wrist and tip,
  /// clearance and every object's true state.
  bool trace = false;
  /// The --set overrides the scenario was loaded with: recorded in the result, not applied here.
  std::vector<std::string> overrides;
};

struct TrialResult {
  Outcome outcome = Outcome::missed;
  std::string reason;                 ///< one sentence: which contact, which loss, which fault
  /// Why a missed or collided trial was lost (empty otherwise): hit-while-holding, hit-while-moving;
  /// out-of-reach, never-planned, late, plan-lost, missed-contact, no-approach (trial.cpp,
  /// failure_class), with a detail sentence.
  std::string failure, failure_detail;
  double contact_time = std::nan(""); ///< s, the deciding contact
  double hand_angle = std::nan("");   ///< absolute hand direction at that contact, rad
  int contact_link = -1;              ///< the segment (limbwave::Segment): 0 upper arm, 1 forearm, 2 hand, 3… fingers
  int contact_object = -1;            ///< object index or kGroundObject
  double min_clearance = std::numeric_limits<double>::infinity();  ///< limb surface to obstacles, m
  int plans = 0, plans_ok = 0;
  std::vector<double> plan_times;     ///< sim time of each plan, s
  /// What the plans said (lw_command::plan_note): (sim time, note) whenever it changed, s.
  std::vector<std::pair<double, std::string>> plan_notes;
  std::vector<double> plan_ms;        ///< wall time of each plan, ms (timing, not compared)
  JointVec peak_speed = JointVec::Zero(3);   ///< max |q̇| per joint, rad/s
  JointVec peak_torque = JointVec::Zero(3);  ///< max |τ| per joint, N·m
  double max_tracking_error = 0;      ///< max distance of the wrist from its commanded position, m
  double rms_tracking_error = 0;
  int steps = 0;
  double sim_time = 0;
  uint64_t final_hash = 0;            ///< World::state_hash() at the end
  double wall_ms = 0;                 ///< timing, not compared
  int video_frames = 0;
  std::string video;        ///< TrialOptions::video ("" = none)
  std::string video_codec;  ///< FOURCC written: "avc1" (H.264), "mp4v" (the fallback when H.264 cannot open), "MJPG" (.avi)
  std::string scenario, controller, controller_path, config;
  std::vector<std::string> overrides;  ///< TrialOptions::overrides
  /// With TrialOptions::trace: one CSV row per control tick (header first), SI units and radians:
  /// t, q0..q2, qd0..qd2 (measured), cmd_q0..cmd_q2, cmd_qd0..cmd_qd2 (what the controller then
  /// commanded), wrist_x, wrist_z, tip_x, tip_z, clearance (m, to what the limb must not touch),
  /// plan_id (how many plans the controller has made so far: the id of the latest, 0 = none yet),
  /// planned (1 if it planned in this tick), plan_ok (1 if the latest plan found a way to a target),
  /// plan_contact_time (s, of the plan being followed; nan if none),
  /// then NAME_x, NAME_z, NAME_vx, NAME_vz of every object (true state, not the noisy observation).
  std::string trace_csv;
  uint64_t seed = 0;
};

/// Runs one trial. Never throws for faults inside the trial (they become outcomes); throws
/// PluginError / std::invalid_argument when the controller or scenario cannot be set up at all.
TrialResult run_trial(const Scenario& s, const std::string& controller, const TrialOptions& opt = {});

/// The result record of a trial (README.md, "Conventions and outcomes"). Everything but the "timing" member is a pure function of
/// (scenario, controller, config, seed): compare results without it.
nlohmann::ordered_json result_json(const TrialResult& r, bool with_timing = true);

}  // namespace limbwave::sim
