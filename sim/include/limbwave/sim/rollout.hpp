// What the objects will do: a physics rollout of the world without the limb, which is what
// happens until the limb touches something (and the first touch ends a trial either way), and the
// rule by which a trial calls a target lost. The oracle plans against this future
// (LW_FLAG_PHYSICS_FUTURE): a ball knocked by a bar, bouncing off the other ball or off the
// ground moves as Bullet moves it, not as a ballistic prediction says.
#pragma once

#include <string>
#include <vector>

#include "limbwave/controller_abi.h"
#include "limbwave/scenario.hpp"
#include "limbwave/sim/world.hpp"

namespace limbwave::sim {

/// What the world's last step decided, by the trial's rules: a forbidden contact (any object on the
/// upper arm or forearm, an obstacle or the ground on the hand) is `collided`, and wins over a
/// catch in the same step; the hand on a target alone is `caught`; else every target out of play
/// (target_out_of_play) is `missed`; else nothing yet.
struct StepVerdict {
  enum Kind { none, caught, collided, missed } kind = none;
  const ContactEvent* contact = nullptr;  ///< caught, collided: the decisive contact, in w.contacts()
  std::string lost_why;                   ///< missed: why the last target went out of play
};
StepVerdict judge_step(const Scenario& s, const World& w);

/// Joint commands, one per control tick (position and velocity targets, planner convention).
struct CommandLog {
  std::vector<JointVec> q, qd;
};

/// The physics rollout of LW_FLAG_PHYSICS_ROLLOUT: a fresh World of `s` (rigid wrist at
/// `wrist_angle` as the trial's), every command of `past` played for one control period each —
/// which puts it in exactly the trial's state at that tick, steps being deterministic — then every
/// command of `future`, then the last position held at velocity 0, until the first step with a
/// verdict or the trial's duration (LW_ROLLOUT_NONE). A non-finite physics state ends it as NONE.
lw_rollout_result play_commands(const Scenario& s, bool rigid, double wrist_angle, const CommandLog& past, const CommandLog& future);

/// Why target `i` of `s` is out of play after the world's last step, or "" if it is not: it hit
/// the ground (a target–ground contact of that step), its centre is below its lost_below height,
/// or it is farther than world.workspace_radius from the shoulder. The trial's own rule.
std::string target_out_of_play(const Scenario& s, const World& w, int i);

/// `s` with every dynamic object's motion replaced by its rollout: a kinematic waypoint path with
/// one waypoint per physics step (angles unwrapped), from t = 0 until every target is out of play
/// or the duration ends; each target's lost_at is the instant it went out of play (+inf if it
/// never did). Static and kinematic objects keep their script, which the world follows exactly.
/// Deterministic (a fresh world, fixed steps).
Scenario physics_future(const Scenario& s);

}  // namespace limbwave::sim
