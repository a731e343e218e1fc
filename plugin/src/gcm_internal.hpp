// Internal to plugin/src: the wave solver's state inside GcmData (the build's per-thread parts,
// tile bitsets and scratch, see GcmData in gcm.hpp) and what the build (wave_build.cpp), the descent
// (descent.cpp) and the plan (gcm.cpp) share about a cell: whether the limb may pass it, and from
// when. Not installed.
#pragma once

#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "limbwave/gcm.hpp"

namespace limbwave {

inline constexpr float kInf = std::numeric_limits<float>::infinity();

// What one thread of the solver collects during a step (merged by the calling thread). Aligned to
// a cache line: the threads update their parts tile word by tile word, and parts sharing a line
// made two threads slower than one.
struct alignas(64) ThreadPart {
  std::vector<uint32_t> frozen;  // cells frozen this step, in tile-word order
  // Ranges of tile-mask words with a changed tile / a front tile (empty: lo = max, hi = −1).
  long chg_lo = std::numeric_limits<long>::max(), chg_hi = -1;
  long keep_lo = std::numeric_limits<long>::max(), keep_hi = -1;
  // `reached`: cells that crossed u_th; `frozen_unreached`: cells frozen before they did;
  // `queries`: front cells queried.
  size_t cell_updates = 0, reached = 0, frozen_unreached = 0, n_target = 0, n_obstacle = 0, queries = 0;
  void clear_step();
};

// The solver's state inside GcmData: per-cell arrays only the build uses, per-thread parts and
// caches, the tile bitsets and the scratch lists.
struct GcmData::Solver {
  std::vector<float> un;               // the other ping-pong buffer of u
  std::vector<float> cs;               // Σ_taps w_J over the conducting neighbours J (Neumann) where the
                                       // cell evolves; −1 where q_I = 0 of eq. (19) (closed, L, Ω)
  std::vector<float> cs_open;          // cs of the open lattice before any plan (cached)
  float cs_key = -1;                   // which (stencil, γ) cs_open belongs to
  std::vector<uint32_t> plane_stamp;   // per thread × plane cell (ny × nx): step of the cached arm query
  std::vector<int16_t> plane_arm;      // cached arm touch: object, −1 (hand may touch) or −3 (nothing near)
  std::vector<double> plane_clear;     // per thread × plane cell: real time until which nothing can be near
  std::vector<ThreadPart> parts;       // per thread
  // Tiles: 8 cells along x (one AVX2 register); rows are padded to a multiple of 8 cells, so
  // tile T holds cells [8T, 8T + 8) and flat bitsets hold one bit per tile (64 per word).
  int ntx = 0;                  // tiles per row
  size_t tile_words = 0;        // words of a tile bitset
  long tile_guard = 0;          // zero words before and after the guarded bitsets (shifts stay in bounds)
  std::vector<uint64_t> tile_chg, tile_elo, tile_ehi;   // guarded: changed tiles, changed first / last cell
  std::vector<uint64_t> tile_keep;                      // guarded: tiles with a front cell (stepped again)
  std::vector<uint64_t> tile_tmp1, tile_tmp2;           // guarded scratch of the dilation, kept zero
  std::vector<uint64_t> tile_active;                    // tiles to step in this step
  std::vector<uint64_t> tile_steppable;                 // tiles with an open cell, off the padding rows
  std::vector<uint32_t> active_words;                   // words of tile_active that are not zero
  std::vector<uint32_t> frozen_now;           // cells frozen in the current step
  std::vector<uint32_t> frozen_obstacles;     // effective obstacles that may open again (extended mode)
  std::vector<uint32_t> reopened_now;         // of those, opened again in the current step
  std::vector<uint32_t> reclosed;             // kCellReclosed cells, which open again as the others do
  std::vector<uint8_t> omega_waits;           // per cell of frozen_obstacles then reclosed: waiting neighbours
  std::vector<uint32_t> close_stamp;          // step at which a cell was last a closing candidate
  std::vector<uint64_t> order, order_tmp;     // mark_descendable's passages in order of b
  std::vector<uint8_t> wait_done;             // scratch of find_late_target
};

// The one door to GcmData's solver state (a friend of GcmData).
struct GcmDataAccess {
  static GcmData::Solver& solver(GcmData& d) { return *d.solver_; }
  static const GcmData::Solver& solver(const GcmData& d) { return *d.solver_; }
};

// The ended passages of a cell (sorted by b), empty for most.
inline std::pair<const Passage*, const Passage*> passages_of(const GcmData& ws, size_t idx) {
  if (ws.descendable.empty() || !(ws.descendable[idx] & kHasPassages)) return {nullptr, nullptr};
  const Passage* const lo = ws.passages.data() + ws.passage_at[idx];
  const Passage* const end = ws.passages.data() + ws.passages.size();
  const Passage* hi = lo;
  while (hi != end && hi->cell == idx) ++hi;
  return {lo, hi};
}

// Until when (τ) the current passage of a reached cell lasts: until an object entered it if it is
// closed now (kCellReclosed), else for good.
inline double now_end(const GcmData& ws, size_t idx) {
  return (ws.flag[idx] & kCellFrozen) ? double(ws.close_tau[idx]) : std::numeric_limits<double>::infinity();
}

// The τ from which the limb can be in cell idx and stay there until τ = `leave`, +inf if it
// cannot: the cell's b (reached, descendable) unless an object entered it before `leave`
// (kCellReclosed), or an earlier passage of it that lasted until then (extended mode, where
// waiting cells close when an object enters them: WaveBuild::close_entered_waiters).
inline double b_at(const GcmData& ws, size_t idx, double leave = std::numeric_limits<double>::infinity()) {
  const uint8_t f = ws.flag[idx];
  if (!(f & kCellOpen)) return kInf;
  double v = kInf;
  const bool now_ok = (!(f & kCellFrozen) || (f & kCellReclosed)) && now_end(ws, idx) >= leave;
  if (now_ok && ws.b[idx] != kInf && (ws.descendable.empty() || (ws.descendable[idx] & kPassageNow))) v = ws.b[idx];
  const auto [p0, p1] = passages_of(ws, idx);
  for (const Passage* p = p0; p != p1 && p->b < v; ++p)
    if (p->descendable && p->end >= leave) v = p->b;
  return v;
}

// A reached cell the descent may pass (held until `leave`, +inf: for good).
inline bool valid_cell(const GcmData& ws, size_t idx, double leave = std::numeric_limits<double>::infinity()) {
  return b_at(ws, idx, leave) != kInf;
}

/// The length of the handspace segment a → b in the eq.-17 metric (descent.cpp).
double eq17_length(const LimbModel& m, const PathPoint& a, const PathPoint& b, bool h3);
/// The IK of a wrist and angle, the wrist pulled into the annulus first (descent.cpp).
JointVec ik_clamped(const LimbModel& m, const Vec2& xh, double alpha);

}  // namespace limbwave
