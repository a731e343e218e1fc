// The oracle: the earliest collision-free hand–target contact the limb can achieve under the GCM's
// kinematic bounds (eq. 17, the same LimbModel, the same handspace lattice rules), with full
// knowledge of every object's future motion (limbwave::predict of the script, not observations).
// It is the ceiling catch rates are measured against and the answer to "was this trial feasible".
//
// Algorithm: safe-interval path planning (SIPP) on the time-expanded handspace lattice: H3 for a
// limb of 3 segments, H4 or H5 (the wrist × every distal angle, Lattice) for 4 or 5.
// - Time is discretised in ticks of `dt`; every pose the plan can occupy at a tick is classified
//   exactly (ExtendedObjects::classify, the fast 2-D narrowphase, margins of OracleParams) at that
//   tick's time.
// - For every open lattice cell the ticks at which its configuration is free (or a target
//   contact) are run-length encoded into safe intervals. Within a safe interval the limb can wait,
//   so the earliest arrival in each interval dominates every later one: labelling each
//   (cell, interval) with its earliest arrival tick is exact for the time-expanded graph "wait one
//   tick, or move" (SIPP, Phillips & Likhachev 2011). Intervals are expanded in order of arrival
//   (a bucket queue over ticks), each exactly once.
// - A move goes from a cell (or the start configuration, which need not be a cell centre) to any
//   cell of a stencil: every offset (di, dj, dk…) with gcd 1 whose eq.-17 length
//   d = √(‖Δx_h‖² + Σ_k γ0_k Δq_k²) (over the distal joints) is at most `move_radius`. It is a straight line in handspace at
//   constant speed lasting m = ⌈d / (c·dt)⌉ ticks, so it never exceeds c (nor, with more ticks
//   where needed, max_joint_speed at any joint). Its intermediate poses
//   (one per tick, i.e. at the checks' resolution) are solved by the same IK as Trajectory::sample
//   and must be within the joint limits, on open cells (never on a cut), with the shoulder angle
//   continuous, and not touching any obstacle at their tick. The stencil's many directions keep
//   the lattice's metric within a few per cent of the Euclidean one (8 neighbours alone would
//   overestimate travel at 22.5° by 8%).
// - Direct shots first: one straight move from the start (after a wait there) to every cell that is
//   ever a target contact, in order of the earliest contact it could make, at most 3000 — any
//   direction, one rounding. In free space the earliest contact is such a line; the best one found
//   bounds the search.
// - The search stops at the first tick at which a move (or a wait) ends with the hand touching a
//   target and nothing else touching anything (a move whose intermediate pose already touches
//   the target is a contact on the way, at that tick); backtracking the parent pointers gives a timed
//   handspace path with waits, returned as a limbwave::Trajectory.
// - States are expanded in order of a lower bound on the contact they can still lead to (A* on the
//   safe intervals): from wrist w at tick a, a contact at tick t needs the target's bounds at t
//   within c·(t − a)·dt + hand reach of w (the eq.-17 distance is at least the wrist distance, no
//   move is faster than c). The bound is consistent, so the first contact found is still the
//   earliest; arrivals from which no target can be met in time are dropped. This is what keeps
//   searches of crowded or infeasible scenes short. (survive: plain arrival order.)
// Resolution: the contact time is exact for this discrete model; against the continuous optimum
// it is late by at most about one tick plus the cost of reaching cell centres (≈ one cell of
// travel), and by the stencil's direction error (≲ 3% of the travel time). Measured on the figure
// scenes: the defaults give 0.2400 s (fig2) and 0.2825 s (fig4) in ≈ 0.1–0.3 s of one core; r = 80,
// K = 40, dt = 1 ms gives 0.2380 s and 0.2790 s in ≈ 9 s; r = 32, K = 16 gives 0.2450 s and 0.2850 s.
// H4 (assets/scenarios/finger4_cup.yaml, 4 segments, 2 mm margin): the defaults (K_distal = 16)
// give 0.3225 s in ≈ 3.5 s, most of it classifying ≈ 1 M cells over time. With the scenario's 10 mm
// margin the trial in Bullet catches at 0.349 s (4 s, 0.45 GB peak), at 0.320 s with 24 finger levels
// (9 s, 0.8 GB). The 3-segment search is the case of one distal axis, bit for bit.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "limbwave/extended.hpp"
#include "limbwave/gcm.hpp"
#include "limbwave/lattice.hpp"
#include "limbwave/limb.hpp"
#include "limbwave/prediction.hpp"

namespace limbwave {

struct OracleParams {
  /// Cells across the wrist radius ρ+1 (15 mm at the default limb): coarser than the GCM's 64 so a
  /// plan stays well under a second; the stencil, not the cell size, bounds the path's optimality.
  int r = 40;
  /// Levels across the wrist range J (6° at the default limb, ≈ 23 mm in the eq.-17 metric).
  int K = 20;
  /// H4, H5: levels across each further distal joint's range (the finger4 limb's 180° in 16 levels
  /// is 11.25°, ≈ 44 mm in the eq.-17 metric at γ0 = 0.05; one level must fit in move_radius).
  /// Unused for 3 segments.
  int K_distal = 16;
  /// Tick of the search and of every collision check, s. 2.5 ms: the limb moves ≤ 3.75 mm in the
  /// eq.-17 metric per tick and a falling ball ≈ 10 mm, so the check between two samples misses at
  /// most ≈ 0.5 mm of overlap (sagitta of the round capsules), which the default margin covers.
  double dt = 0.0025;
  /// Longest single straight move, m in the eq.-17 metric (≈ 3.3 cells, 2.1 wrist levels).
  double move_radius = 0.05;
  /// No joint turns faster than this, rad/s (0: no bound). Eq. 17 bounds the wrist, not the
  /// shoulder: with the wrist near the shoulder it would ask for turns the motors' torque cannot
  /// follow (25 rad/s measured, 14 mm behind the plan). 15 rad/s is the potential fields' bound too.
  double max_joint_speed = 15;
  /// Plan-relative time limit, s (also capped by the loss of the last target).
  double horizon = 1.0;
  /// Limb inflation against obstacles (and against targets for the upper arm and forearm), m.
  /// Reduced to half of the start's clearance when the start is closer (as the GCM does).
  double obstacle_margin = 0.002;
  /// Hand inflation against targets, m (0: a contact is a true touch).
  double target_margin = 0.0;
  /// How late the motors may reach the plan's poses, s (0: on time). A pose the plan occupies at
  /// tick n must then stay clear of obstacles over ticks n … n + lag/dt: a cell's safe intervals
  /// lose their last lag/dt ticks before an obstacle arrives (the limb must leave that much
  /// earlier), and a move's intermediate poses are also checked lag/2 and lag later. Torque-limited
  /// motors follow a fast plan late (up to ≈ 15 ms behind a 3 m/s plan, 20–40 mm), which no
  /// spatial margin of a few millimetres absorbs beside a falling ball.
  double lag = 0.0;
  /// Height of the ground plane, m (a limb below it is in collision).
  double ground_z = -std::numeric_limits<double>::infinity();
  /// Instead of a contact, search the earliest state from which the limb can stay where it is,
  /// clear of everything, until the end (the last target lost or the horizon): a dodge for a
  /// trial without a catch.
  bool survive = false;
  /// Effort cap: the search gives up (gave_up in the result) after checking this many moves
  /// (0 = no cap). Deterministic, unlike a wall-clock limit.
  size_t max_moves = 0;
};

struct OracleResult {
  bool feasible = false;          ///< a contact (or, with survive, a safe state) was found
  bool survival = false;          ///< set by the caller: the trajectory is a dodge, not a catch
  bool gave_up = false;           ///< the effort cap ended the search: "infeasible" is not proven
  std::string reason;             ///< why not feasible (empty when feasible)
  double contact_time = std::numeric_limits<double>::quiet_NaN();  ///< plan-relative, s
  int target_object = -1;         ///< index into the objects passed in
  /// Start (t = 0, q0) to the contact at contact_time, with waits, then (a moving contact) up to
  /// 15 mm more along its last direction, clear of obstacles, so a lagging hand still meets the
  /// target; empty if infeasible.
  Trajectory trajectory;
  double margin_used = 0;         ///< obstacle margin actually used, m
  int ticks = 0;                  ///< ticks of the time axis (0..ticks)
  size_t open_cells = 0;          ///< lattice cells the limb may occupy
  size_t intervals = 0;           ///< safe intervals over all cells
  size_t cells_expanded = 0;      ///< (cell, safe interval) states expanded
  size_t moves_checked = 0;       ///< moves whose intermediate poses were checked
  size_t poses_checked = 0;       ///< intermediate poses classified
  size_t pruned = 0;              ///< arrivals dropped: no target contact reachable from them in time
  double ms = 0;                  ///< total wall time, ms
  double classify_ms = 0;         ///< of which classifying the lattice over time, ms
};

/// The earliest contact from configuration q0 at plan time 0 against `objects` anchored at that
/// instant (see advance()); g in m/s². Throws std::invalid_argument for unusable parameters.
OracleResult oracle_search(const LimbModel& model, const std::vector<Object>& objects, double g, const JointVec& q0,
                           const OracleParams& params = {});

}  // namespace limbwave
