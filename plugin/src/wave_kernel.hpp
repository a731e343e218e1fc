// The inner loop of eq. (19), in its own translation unit: an AVX2 version written with
// intrinsics and a portable version, chosen at run time; both compute bit-identical results (the
// same IEEE operations in the same order, no FMA contraction in ISO C++ mode).
#pragma once

#include <cstddef>
#include <cstdint>

namespace limbwave {

inline constexpr int kTile = 8;  ///< cells per tile (rows are padded to a multiple of it)

struct KernelParams {
  float h, d0, wa, wd, wz, snap, front_lo, front_hi, u_th;
};

/// What stepping the tiles of one 64-tile mask word did, one bit per tile: a value changed; its
/// first / last cell changed (so the tile to the left / right must be stepped next); a cell needs
/// attention: c ≥ front_lo and min(c, u) ≤ front_hi, which holds for every cell on the front band
/// after the step and every cell that crossed u_th upwards (u_th lies inside the band).
struct RowScan {
  uint64_t changed = 0, edge_lo = 0, edge_hi = 0, attention = 0;
  int tiles = 0;  ///< tiles stepped (the bits of the mask)
};

/// Steps every tile whose bit is set in `mask`; tile t covers cells [base + 8t, base + 8t + 8)
/// (base = first cell of the row + 512·word). Each cell goes from u into un:
///   lap = wa·Σ_axial u_J + wd·Σ_diagonal u_J + wz·Σ_α u_J − cs_I·u_I
///   un  = snap(u + h·(f(u) + d0·lap))         where cs_I ≥ 0 (the cell evolves, q_I = 1)
///   un  = u                                   where cs_I < 0 (q_I = 0: closed, L, or Ω)
/// Frozen and closed cells hold u = 0 and cs_I sums the weights of the conducting neighbours, so
/// Ω, the lattice edge, the hole and the cuts are zero-flux (Neumann) boundaries.
/// `lanes[t]` receives the attention bits of tile t's 8 cells (only for tiles with attention).
using StepFn = RowScan (*)(const float* u, float* un, const float* cs, size_t base, uint64_t mask, long sy, long sz,
                           const KernelParams& p, uint8_t* lanes);

/// The kernel for the stencil and space; `allow_simd` false forces the portable one (tests).
StepFn wave_step_fn(bool isotropic, bool h3, bool allow_simd = true);

}  // namespace limbwave
