// Waiting and dodging on a built map (an extension of paper §IV, plugin/README.md "Waiting").
//
// The wave of eq. (19) freezes effective objects only on its front (eqs. 22–23): a cell is tested
// against the objects at the one instant the front passes it, b_I. That is the causality
// principle — and it hides two things a limb in a time-evolving situation needs:
//   * a *late target*: a cell the front passed at b_I (so the limb can be there from t(b_I) on)
//     which the target reaches later, at t_c. If the cell stays clear of every obstacle over
//     [t(b_I), t_c], the limb can go there along the descent of G and wait: a catch that no front
//     ever meets, because the target arrives where the front has already been;
//   * a *refuge*: when the map holds no target at all, a reached cell that stays clear for the
//     longest after the limb can be there — where to wait for a later map instead of being hit
//     where it stands.
// Both read the map (G, Ω) and re-pose the same extended objects the wave used (same margins,
// same speed allowance), at samples of real time; nothing here changes G.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "limbwave/extended.hpp"
#include "limbwave/gcm.hpp"
#include "limbwave/lattice.hpp"

namespace limbwave {

/// Sampling of the waiting checks: every object is posed every `dt` s; a wait is clear when the
/// cell's configuration is not an obstacle contact at any sample (2.5 ms: a falling ball moves
/// ≈ 1 cm, which the planning margin covers, as for the closed loop's plan checks).
struct WaitOptions {
  double dt = 0.0025;          ///< s
  int max_verified = 400;      ///< late-target candidates whose wait is checked, at most
  int refuge_stride_x = 3;      ///< refuge candidates: every this many cells in x and z ...
  int refuge_stride_alpha = 6;  ///< ... and levels in α
  int max_refuge_checks = 6000; ///< refuge candidates checked, at most (nearest first)
};

/// A cell the front passed that a target reaches later.
struct LateTarget {
  size_t cell = Lattice::npos;
  double arrival = 0;  ///< t(b_I): when the limb can be there, plan-relative s
  double contact = 0;  ///< when the target touches the hand there, s
  int object = -1;
  int verified = 0;    ///< candidates whose wait was checked (cost)
};

/// The earliest late target with a contact before `t_limit` (plan-relative s): the first sample
/// time t at which a reached, unfrozen cell I with t(b_I) ≤ t is a target contact (hand only) and
/// stayed clear (no obstacle contact, no target on the arm) at every sample of [t(b_I), t).
/// `done` is scratch of lat.size() bytes. A candidate `accept` refuses (e.g. its descent fails)
/// is skipped and the search goes on. cell = npos when there is none.
LateTarget find_late_target(const Lattice& lat, const GcmData& ws, const GcmInfo& info, ExtendedObjects& ext,
                            double t_limit, const WaitOptions& opt, std::vector<uint8_t>& done,
                            const std::function<bool(const LateTarget&)>& accept = {});

/// The first sample time in [t_from, t_to) at which the configuration of `cell` is an obstacle
/// contact, or t_to if none (s; ext is re-posed, its time afterwards is unspecified).
double clear_until_contact(const Lattice& lat, size_t cell, ExtendedObjects& ext, double t_from, double t_to,
                           const WaitOptions& opt);

/// A reached cell to wait in.
struct Refuge {
  size_t cell = Lattice::npos;
  double arrival = 0;      ///< t(b_I), s
  double clear_until = 0;  ///< first obstacle contact there after arrival (t_end if none), s
};

/// Where to wait: among the reached, unfrozen cells (sampled with the strides of `opt`, plus the
/// start cell `start`, reached at 0) taken in order of arrival, the first whose configuration stays
/// clear from its arrival until t_end; if none does (within max_refuge_checks), the one clear for
/// the longest after its arrival; candidates `accept` refuses are skipped. cell = npos when none.
Refuge find_refuge(const Lattice& lat, const GcmData& ws, const GcmInfo& info, ExtendedObjects& ext, double t_end,
                   size_t start, const WaitOptions& opt, const std::function<bool(const Refuge&)>& accept = {});

/// What a limb following `tr` meets first, sampled every dt over trajectory times [t_from, t_to]
/// with the objects of `ext` posed at (trajectory time − ext_lag): the first forbidden contact (any
/// object on the upper arm or forearm, an obstacle or the ground on the hand) and the first hand
/// contact with a target, each +inf if none; sampling stops at whichever comes first.
struct PathCheck {
  double forbidden = std::numeric_limits<double>::infinity();
  double target = std::numeric_limits<double>::infinity();
  int object = -1;  ///< of the first contact
  bool catches() const { return target < forbidden; }
};
PathCheck check_path(const LimbModel& model, const Trajectory& tr, ExtendedObjects& ext, double t_from, double t_to,
                     double dt, double ext_lag = 0.0);

}  // namespace limbwave
