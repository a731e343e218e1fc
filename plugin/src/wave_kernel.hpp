// The inner loop of eq. (19), in its own translation unit: it is compiled with -O3
// -fno-trapping-math (vectorisable selects; no value-changing flags) and cloned for AVX2 and the
// baseline ISA, which compute bit-identical results (no FMA contraction in ISO C++ mode).
#pragma once

#include <cstddef>
#include <cstdint>

namespace limbwave {

inline constexpr int kTile = 8;  ///< cells per tile (rows are padded to a multiple of it)

struct KernelParams {
  float h, d0, wa, wd, wz, snap, front_lo, front_hi, u_th;
};

/// What stepping the tiles of one 64-tile mask word did, one bit per tile: a value changed; a
/// cell needs attention (landed on the front band, or crossed u_th upwards); and the change in
/// the number of cells in transition (0.02 < u < 0.98).
struct RowScan {
  uint64_t changed = 0, attention = 0;
  long transition = 0;
};

/// Steps every tile whose bit is set in `mask`; tile t covers cells [base + 8t, base + 8t + 8)
/// (base = first cell of the row + 512·word). Each cell goes from u into un:
///   lap = wa·Σ_axial u_J + wd·Σ_diagonal u_J + wz·Σ_α u_J − cs_I·u_I
///   un  = snap(u + q·h·(f(u) + d0·lap))
/// Frozen and closed cells hold u = 0 and cs_I sums the weights of the conducting neighbours, so
/// Ω, the lattice edge, the hole and the cuts are zero-flux (Neumann) boundaries.
using StepFn = RowScan (*)(const float* u, float* un, const float* cs, const float* q, size_t base, uint64_t mask,
                           long sy, long sz, const KernelParams& p);

StepFn wave_step_fn(bool isotropic, bool h3);

}  // namespace limbwave
