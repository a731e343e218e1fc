// The exploring wave of eq. (19) on the lattice of eq. (18):
//   du_I/dτ = q_I ( f(u_I) + d0 (Δx + γ Δα) u_I ),   f(u) = u (u − 0.1)(1 − u),
// explicit Euler steps of size h, Neumann (zero-flux) boundaries on the lattice edge, the hole,
// the cuts and every frozen (effective-object) cell, the start spheroid L held at u = 1.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "limbwave/lattice.hpp"
#include "limbwave/scenario.hpp"

namespace limbwave {

/// f(u) of eq. (19).
template <class T>
inline T wave_f(T u) {
  return u * (u - T(0.1)) * (T(1) - u);
}

struct WaveConfig {
  StencilKind stencil = StencilKind::isotropic;
  double d0 = 1.0;            ///< diffusion coefficient
  double h = 0.25;            ///< mental-time step
  double u_th = 0.5;          ///< b_I threshold (eq. 21)
  double gamma = 0.0;         ///< α-coupling actually used in Δα (0 in H2); see FrontCalibration
  double start_radius = 2.5;  ///< radius of L in x, cells; in α it is start_radius·√γ_model
  double front_lo = 0.4, front_hi = 0.7;  ///< the front band of eq. (22): cells queried against the objects
  /// Extended mode (> 0): every reopen_dt s of real time, effective-obstacle cells whose object has
  /// left them and behind which the front waits open again (GcmInfo::reopened); 0 = eqs. 22–23 as
  /// printed, Ω only grows.
  double reopen_dt = 0;
  /// After each step u < snap becomes 0 and u > 1 − snap becomes 1, so the resting and excited
  /// regions stop changing and the solver can skip them. The calibration uses the same rule; the
  /// effect on b is measured in tests/test_wave.cpp (0 = pure eq. 19).
  double snap = 1e-4;
  /// When > 0, the map τ → t uses this front speed (cells/τ) and offset instead of the radial
  /// calibration: H3 fits its own from a free-space run on its lattice (gcm.hpp, fit_time_map).
  double map_v = 0, map_tau0 = 0;
};

/// The snap rule of WaveConfig::snap.
template <class T>
inline T wave_snap(T u, T eps) {
  return u < eps ? T(0) : (u > T(1) - eps ? T(1) : u);
}

/// One neighbour of the stencil: flat-index offset and weight in d0·(Δx + γΔα).
struct StencilTap {
  long offset;
  double weight;
};
/// Taps of the stencil on a lattice (γ multiplies the α taps).
std::vector<StencilTap> stencil_taps(const Lattice& lat, StencilKind s, double gamma);
/// Largest stable h for (stencil, d0, γ): the scheme stays monotone (u ∈ [0, 1]) for h ≤ this.
double max_monotone_h(StencilKind s, double d0, double gamma, bool h3);
/// The same with one γ per distal axis (H4, H5: every axis adds its two taps).
double max_monotone_h(StencilKind s, double d0, const std::vector<double>& gammas);

/// Measured front speeds of the discrete wave (cells per unit τ) and the map τ → real time.
struct FrontCalibration {
  double v_axial = 0;      ///< planar front along a lattice axis (x)
  double v_diagonal = 0;   ///< planar front along the (1,1) diagonal, in cells of distance
  double v_radial = 0;     ///< slope of the radial fit b(R) = tau_offset + R / v_radial (x axis)
  double tau_offset = 0;   ///< intercept of that fit (start-region head start and curvature)
  double fit_residual = 0; ///< max |b − fit| over the fit window, τ
  double v_radial_diag = 0;  ///< same fit along the diagonal (anisotropy check)
  double gamma_model = 0;  ///< γ of eq. (20), corrected (Lattice::gamma())
  double gamma_eff = 0;    ///< γ used in the stencil so the planar α speed is √γ_model · v_axial
  double v_alpha = 0;      ///< planar front speed along α with gamma_eff, levels per τ
  std::string key;         ///< the parameter set this calibration belongs to
};

/// Front speeds for the configuration (d0, h, stencil, start radius, u_th) and lattice kind, γ of
/// eq. (20). Computed once per parameter set by numerical runs (1-D planar chains and a radial
/// quadrant run with mirror boundaries) and cached for the process. Thread-safe.
const FrontCalibration& calibrate_front(const WaveConfig& cfg, bool h3, double gamma_model);
/// γ_eff of FrontCalibration for one distal axis whose γ of eq. (20) is `gamma_model`: the weight
/// with which that axis's planar front runs √γ_model times as fast as the front along x (H4 and
/// H5 take one per axis; calibrate_front(cfg, true, γ).gamma_eff is the same number).
double effective_gamma(const WaveConfig& cfg, double gamma_model);

/// Real time of mental time τ for one plan: t = t0 + max(0, τ − τ_off) · v · cell / c. With the
/// measured v and τ_off, a cell at distance R (cells) from the start is reached at R·cell/c.
struct TimeMap {
  double t0 = 0;         ///< real time of τ = 0, s
  double tau_offset = 0; ///< τ
  double v = 1;          ///< cells per τ
  double cell_m = 1;     ///< m per cell
  double c = 1;          ///< m/s
  double seconds_per_tau() const { return v * cell_m / c; }
  double t(double tau) const { return t0 + std::max(0.0, tau - tau_offset) * seconds_per_tau(); }
  double tau(double t) const { return tau_offset + (t - t0) / seconds_per_tau(); }
};

}  // namespace limbwave
