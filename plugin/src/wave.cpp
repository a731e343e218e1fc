#include "limbwave/wave.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace limbwave {

std::vector<StencilTap> stencil_taps(const Lattice& lat, StencilKind s, double gamma) {
  const long sx = 1, sy = static_cast<long>(lat.stride_y()), sz = static_cast<long>(lat.stride_z());
  std::vector<StencilTap> t;
  if (s == StencilKind::compact) {
    for (long o : {sx, -sx, sy, -sy}) t.push_back({o, 1.0});
  } else {
    // Isotropic 9-point Laplacian (1/6)[4·axial + diagonal − 20u]: its truncation error is
    // (Δx²/12)∇⁴u, the same in every direction, so circular fronts stay circular.
    for (long o : {sx, -sx, sy, -sy}) t.push_back({o, 2.0 / 3.0});
    for (long o : {sx + sy, sx - sy, -sx + sy, -sx - sy}) t.push_back({o, 1.0 / 6.0});
  }
  if (lat.h3() && gamma > 0)
    for (long o : {sz, -sz}) t.push_back({o, gamma});
  return t;
}

static double tap_sum(StencilKind s, double gamma, bool h3) {
  const double x = s == StencilKind::compact ? 4.0 : 10.0 / 3.0;
  return x + (h3 ? 2.0 * gamma : 0.0);
}

double max_monotone_h(StencilKind s, double d0, const std::vector<double>& gammas) {
  double sum = 0;
  for (const double g : gammas) sum += g;
  return max_monotone_h(s, d0, sum, !gammas.empty());
}

double max_monotone_h(StencilKind s, double d0, double gamma, bool h3) {
  // u_new = u(1 − h d0 Σw) + h(f(u) + d0 Σ w u_J) is increasing in u and in every u_J (so the
  // comparison principle and u ∈ [0, 1] hold) iff 1 − h d0 Σw + h min f' ≥ 0, min f' = −1 on [0,1].
  return 1.0 / (d0 * tap_sum(s, gamma, h3) + 1.0);
}

namespace {

// Planar front on a 1-D chain whose Laplacian is Σ_m c_m (u[n+m] + u[n−m] − 2u[n]); returns the
// speed in chain sites per τ measured between two sites far from either end.
double chain_speed(const std::vector<double>& coef, double h, double snap) {
  const int N = 700, src = 8, s1 = 200, s2 = 600;
  const int M = static_cast<int>(coef.size());
  std::vector<double> u(N, 0.0), un(N, 0.0);
  for (int i = 0; i < src; ++i) u[i] = 1.0;
  double t1 = -1, t2 = -1;
  const double th = 0.5;
  // Only the band around the front is stepped: sites 100 behind it are 1 to within e^-100, and
  // sites ahead below 1e-30 cannot move the front by a representable amount.
  int front = src, lead = src;
  for (long n = 1; n < 4000000 && t2 < 0; ++n) {
    const int lo = std::max(src, front - 100), hi = std::min(N - M, lead + M + 1);
    for (int i = lo; i < hi; ++i) {
      double lap = 0;
      for (int m = 1; m <= M; ++m) lap += coef[m - 1] * (u[i + m] + u[std::max(i - m, 0)] - 2 * u[i]);
      un[i] = wave_snap(u[i] + h * (wave_f(u[i]) + lap), snap);
    }
    for (int i = lo; i < hi; ++i) {
      const double a = u[i], b = un[i];
      if ((i == s1 || i == s2) && a < th && b >= th) {
        const double tc = h * (n - 1) + h * (th - a) / (b - a);
        (i == s1 ? t1 : t2) = tc;
      }
      u[i] = b;
    }
    while (front < N - M - 1 && u[front] >= th) ++front;
    while (lead < N - M - 1 && u[lead] > 1e-30) ++lead;
    if (n > 400000 && t1 < 0) break;  // propagation failure
  }
  if (t1 < 0 || t2 < 0) return 0.0;
  return (s2 - s1) / (t2 - t1);
}

// Radial run in one quadrant (2-D) with mirror symmetry through the start cell: b along the x
// axis and the diagonal, fitted by b = τ0 + R/v over a window away from the start and the edge.
struct RadialFit {
  double v_axis = 0, off_axis = 0, res_axis = 0, v_diag = 0, off_diag = 0;
};

void fit_line(const std::vector<double>& R, const std::vector<double>& b, double& v, double& off, double& res) {
  const size_t n = R.size();
  double sr = 0, sb = 0, srr = 0, srb = 0;
  for (size_t i = 0; i < n; ++i) {
    sr += R[i];
    sb += b[i];
    srr += R[i] * R[i];
    srb += R[i] * b[i];
  }
  const double slope = (n * srb - sr * sb) / (n * srr - sr * sr);
  off = (sb - slope * sr) / n;
  v = 1.0 / slope;
  res = 0;
  for (size_t i = 0; i < n; ++i) res = std::max(res, std::abs(b[i] - (off + R[i] / v)));
}

RadialFit radial_quadrant(const WaveConfig& cfg) {
  const int W = 150, fit_lo = 15, fit_hi = 110;
  const double R0 = cfg.start_radius;
  std::vector<double> u(static_cast<size_t>(W) * W, 0.0), un = u, b(u.size(), -1.0);
  std::vector<uint8_t> src(u.size(), 0);
  auto at = [W](int i, int j) { return static_cast<size_t>(j) * W + i; };
  for (int j = 0; j < W; ++j)
    for (int i = 0; i < W; ++i)
      if (i * i + j * j <= R0 * R0) {
        u[at(i, j)] = 1.0;
        src[at(i, j)] = 1;
        b[at(i, j)] = 0.0;
      }
  // Mirror through row/column 0 (u[−1] = u[1]); the far edge is never reached inside the window.
  auto U = [&](int i, int j) { return u[at(std::abs(i), std::abs(j))]; };
  const bool iso = cfg.stencil == StencilKind::isotropic;
  const double wa = iso ? 2.0 / 3.0 : 1.0, wd = iso ? 1.0 / 6.0 : 0.0;
  const double h = cfg.h, d0 = cfg.d0, th = cfg.u_th;
  // Step only the annulus around the front: 40 cells behind it u = 1 to float precision's
  // square, and 8 cells ahead of the reached radius the field is below 1e-30.
  double reached = R0;
  for (long n = 1; n < 200000; ++n) {
    const double rin = std::max(0.0, reached - 40), rout = std::min(W - 2.0, reached + 8);
    auto row = [&](int j, int& ilo, int& ihi) {
      ilo = rin > j ? static_cast<int>(std::sqrt(std::max(0.0, rin * rin - double(j) * j))) : 0;
      ihi = rout > j ? std::min(W - 2, static_cast<int>(std::sqrt(rout * rout - double(j) * j)) + 1) : -1;
    };
    const int jmax = std::min(W - 2, static_cast<int>(rout) + 1);
    for (int j = 0; j <= jmax; ++j) {
      int ilo, ihi;
      row(j, ilo, ihi);
      for (int i = ilo; i <= ihi; ++i) {
        const size_t k = at(i, j);
        if (src[k]) continue;
        const double c = u[k];
        double lap = wa * (U(i + 1, j) + U(i - 1, j) + U(i, j + 1) + U(i, j - 1) - 4 * c);
        if (iso) lap += wd * (U(i + 1, j + 1) + U(i - 1, j + 1) + U(i + 1, j - 1) + U(i - 1, j - 1) - 4 * c);
        un[k] = wave_snap(c + h * (wave_f(c) + d0 * lap), cfg.snap);
      }
    }
    for (int j = 0; j <= jmax; ++j) {
      int ilo, ihi;
      row(j, ilo, ihi);
      for (int i = ilo; i <= ihi; ++i) {
        const size_t k = at(i, j);
        if (src[k]) continue;
        if (b[k] < 0 && u[k] < th && un[k] >= th) {
          b[k] = h * (n - 1) + h * (th - u[k]) / (un[k] - u[k]);
          reached = std::max(reached, std::sqrt(double(i) * i + double(j) * j));
        }
        u[k] = un[k];
      }
    }
    const int far = static_cast<int>(fit_hi / std::sqrt(2.0)) + 2;
    if (b[at(fit_hi + 1, 0)] >= 0 && b[at(far, far)] >= 0) break;
    if (n == 100000) throw std::runtime_error("wave calibration: the front does not propagate (d0, h, start radius too small?)");
  }
  RadialFit f;
  std::vector<double> R, B;
  for (int i = fit_lo; i <= fit_hi; ++i) {
    R.push_back(i);
    B.push_back(b[at(i, 0)]);
  }
  fit_line(R, B, f.v_axis, f.off_axis, f.res_axis);
  R.clear();
  B.clear();
  for (int i = static_cast<int>(fit_lo / std::sqrt(2.0)) + 1; i * std::sqrt(2.0) <= fit_hi; ++i) {
    R.push_back(i * std::sqrt(2.0));
    B.push_back(b[at(i, i)]);
  }
  double res;
  fit_line(R, B, f.v_diag, f.off_diag, res);
  return f;
}

// A distal axis is a 1-D chain with coefficient d0·γ. The discrete speed is not exactly ∝ √D,
// so pick γ_eff with v(d0 γ_eff) = √γ · v(d0) (v_axial): the front then is the ellipsoid of eq. (17).
double effective_gamma_of(const WaveConfig& cfg, double v_axial, double gamma_model) {
  const double want = std::sqrt(gamma_model) * v_axial;
  double lo = 0.5 * gamma_model, hi = 2.0 * gamma_model;
  for (int it2 = 0; it2 < 40; ++it2) {
    const double mid = 0.5 * (lo + hi);
    (chain_speed({cfg.d0 * mid}, cfg.h, cfg.snap) < want ? lo : hi) = mid;
    if (hi - lo < 1e-6 * gamma_model) break;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

const FrontCalibration& calibrate_front(const WaveConfig& cfg, bool h3, double gamma_model) {
  static std::mutex mu;
  static std::map<std::string, std::unique_ptr<FrontCalibration>> cache;
  std::ostringstream key;
  key.precision(17);
  key << stencil_name(cfg.stencil) << " d0=" << cfg.d0 << " h=" << cfg.h << " u_th=" << cfg.u_th
      << " R0=" << cfg.start_radius << " snap=" << cfg.snap << " " << (h3 ? "H3" : "H2") << " gamma=" << (h3 ? gamma_model : 0.0);
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(key.str());
  if (it != cache.end()) return *it->second;

  auto cal = std::make_unique<FrontCalibration>();
  cal->key = key.str();
  const double d0 = cfg.d0, h = cfg.h;
  const bool iso = cfg.stencil == StencilKind::isotropic;
  // A planar front along x sees the 1-D Laplacian (both stencils reduce to u[n±1] − 2u[n]).
  cal->v_axial = chain_speed({d0}, h, cfg.snap);
  // Along the diagonal, sites n = i + j are 1/√2 cells apart. Compact: 2(u[n±1] − 2u) ;
  // isotropic: (4/3)(u[n±1] − 2u) + (1/6)(u[n±2] − 2u).
  const double vd = iso ? chain_speed({d0 * 4.0 / 3.0, d0 / 6.0}, h, cfg.snap) : chain_speed({2 * d0}, h, cfg.snap);
  cal->v_diagonal = vd / std::sqrt(2.0);
  const RadialFit rf = radial_quadrant(cfg);
  cal->v_radial = rf.v_axis;
  cal->tau_offset = rf.off_axis;
  cal->fit_residual = rf.res_axis;
  cal->v_radial_diag = rf.v_diag;
  cal->gamma_model = h3 ? gamma_model : 0.0;
  cal->gamma_eff = cal->gamma_model;
  if (h3 && gamma_model > 0) {
    cal->gamma_eff = effective_gamma_of(cfg, cal->v_axial, gamma_model);
    cal->v_alpha = chain_speed({d0 * cal->gamma_eff}, h, cfg.snap);
  }
  return *cache.emplace(key.str(), std::move(cal)).first->second;
}

double effective_gamma(const WaveConfig& cfg, double gamma_model) {
  if (!(gamma_model > 0)) return gamma_model;
  // Cached per parameter set, as calibrate_front: the bisection runs the 1-D chain some 40 times
  // (about 50 ms), and every H4 build asks for its axes' values.
  static std::mutex mu;
  static std::map<std::string, double> cache;
  std::ostringstream key;
  key.precision(17);
  key << cfg.d0 << " " << cfg.h << " " << cfg.snap << " " << gamma_model;
  {
    std::lock_guard<std::mutex> lock(mu);
    if (auto it = cache.find(key.str()); it != cache.end()) return it->second;
  }
  const double g = effective_gamma_of(cfg, chain_speed({cfg.d0}, cfg.h, cfg.snap), gamma_model);
  std::lock_guard<std::mutex> lock(mu);
  return cache.emplace(key.str(), g).first->second;
}

}  // namespace limbwave
