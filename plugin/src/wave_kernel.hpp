// The inner loop of eq. (19), in its own translation unit: an AVX2 version written with
// intrinsics and a portable version, chosen at run time; both compute bit-identical results (the
// same IEEE operations in the same order, no FMA contraction in ISO C++ mode).
#pragma once

#include <cstddef>
#include <cstdint>

#include "limbwave/gcm.hpp"

namespace limbwave {

inline constexpr int kTile = 8;  ///< cells per tile (rows are padded to a multiple of it)

struct KernelParams {
  float h, d0, wa, wd, wz, snap, front_lo, front_hi, u_th;
  float tau_prev;  ///< τ at the start of the step (for eq. 21)
  float wz2 = 0, wz3 = 0;  ///< H4, H5: the weights of the second and third distal axes
};

/// What stepping the tiles of one 64-tile mask word did, one bit per tile: a value changed; its
/// first / last cell changed (so the tile to the left / right must be stepped next); a cell lies on
/// the front band after the step (front_lo ≤ c ≤ front_hi).
struct RowScan {
  uint64_t changed = 0, edge_lo = 0, edge_hi = 0, front = 0;
  int tiles = 0;    ///< tiles stepped (the bits of the mask)
  int reached = 0;  ///< cells that received their b (eq. 21) in this call
};

/// Steps every tile whose bit is set in `mask`; tile t covers cells [base + 8t, base + 8t + 8)
/// (base = first cell of the row + 512·word). Each cell goes from u into un:
///   lap = wa·Σ_axial u_J + wd·Σ_diagonal u_J + wz·Σ_α u_J [+ wz2·Σ_α2 u_J + wz3·Σ_α3 u_J] − cs_I·u_I
///   un  = snap(u + h·(f(u) + d0·lap))         where cs_I ≥ 0 (the cell evolves, q_I = 1)
///   un  = u                                   where cs_I < 0 (q_I = 0: closed, L, or Ω)
/// Frozen and closed cells hold u = 0 and cs_I sums the weights of the conducting neighbours, so
/// Ω, the lattice edge, the hole and the cuts are zero-flux (Neumann) boundaries.
/// A cell whose u crosses u_th upwards (u < u_th ≤ un) and has no b yet gets
///   b = τ_prev + h·(u_th − u) / (un − u)      (eq. 21, interpolated within the step).
/// `lanes[t]` receives the front-band bits of tile t's 8 cells (only for tiles with a front bit).
/// `sz[a]`: the flat offset between neighbouring levels of distal axis a (a < the space's axes).
using StepFn = RowScan (*)(const float* u, float* un, const float* cs, float* b, size_t base, uint64_t mask, long sy,
                           const long* sz, const KernelParams& p, uint8_t* lanes);

/// The kernel for the stencil and the number of distal axes (0 in H2, 1 in H3, 2 in H4, 3 in H5;
/// WaveKernel in gcm.hpp: best = the widest the CPU has).
StepFn wave_step_fn(bool isotropic, int distal_axes, WaveKernel kernel);

}  // namespace limbwave
