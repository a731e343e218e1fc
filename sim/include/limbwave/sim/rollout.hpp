// What the objects will do: a physics rollout of the world without the limb, which is what
// happens until the limb touches something (and the first touch ends a trial either way), and the
// rule by which a trial calls a target lost. The oracle plans against this future
// (LW_FLAG_PHYSICS_FUTURE): a ball knocked by a bar, bouncing off the other ball or off the
// ground moves as Bullet moves it, not as a ballistic prediction says.
#pragma once

#include <string>

#include "limbwave/scenario.hpp"
#include "limbwave/sim/world.hpp"

namespace limbwave::sim {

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
