// The wave of eq. (19) in free space: calibration, linear arrival times, isotropy, the ellipsoid of
// eq. (17), the snap rule and float32 against a float64 reference.
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "gcm_fixtures.hpp"
#include "limbwave/gcm.hpp"

using namespace limbwave;

namespace {

struct FreeRun {
  Lattice lat;
  WaveConfig cfg;
  const FrontCalibration* cal;
  GcmData ws;
  GcmInfo info;
  FreeRun(const LimbModel& m, const PlannerSettings& ps, Vec2 xh0, double alpha0, double horizon = 10.0)
      : lat(m, lattice_spec(ps)), cfg(wave_config(ps, lat)), cal(&calibrate_front(cfg, lat.h3(), lat.gamma())),
        ws(lat) {
    ExtendedObjects none(m, {}, 9.81, {});
    GcmInput in;
    in.xh0 = xh0;
    in.alpha0 = alpha0;
    in.horizon = horizon;
    // No target ever: the wave runs until it covers the lattice (target_ahead() is false at once,
    // so give it a dummy far-away target that is never touched).
    Object far = fixtures::falling_ball({50.0, 50.0}, -1e9);
    ExtendedObjects ext(m, {far}, 0.0, {});
    info = build_gcm(lat, cfg, *cal, in, ext, ws);
  }
  double b(int i, int j, int k = 0) const { return ws.b[lat.index(i, j, k)]; }
};

// A limb whose handspace is a full disk with no cut and no hole near the test rays.
LimbModel open_limb() {
  LimbModel m;
  m.shoulder_continuous = true;
  return m;
}

}  // namespace

TEST(Wave, CalibrationIsMeasuredAndCached) {
  WaveConfig c;
  c.d0 = 0.3;
  c.h = 0.4;
  const FrontCalibration& a = calibrate_front(c, false, 0.0);
  const FrontCalibration& b = calibrate_front(c, false, 0.0);
  EXPECT_EQ(&a, &b);
  // The continuum speed of f(u) = u(u − 0.1)(1 − u) is √(2D)(½ − 0.1) ≈ 0.310 at D = 0.3; the lattice
  // is slower by a few per cent (the front spans ~2 cells). The measured value must be close, not equal.
  const double continuum = std::sqrt(2 * c.d0) * 0.4;
  EXPECT_GT(a.v_axial, 0.9 * continuum);
  EXPECT_LT(a.v_axial, continuum);
  EXPECT_GT(a.v_radial, 0.95 * a.v_axial);  // curvature slows a circular front a little
  EXPECT_LT(a.v_radial, a.v_axial);
  c.d0 = 0.6;
  c.h = 0.2;
  EXPECT_GT(calibrate_front(c, false, 0.0).v_axial, a.v_axial * 1.3);  // a new parameter set is measured anew
}

TEST(Wave, FreeSpaceArrivalGrowsLinearlyWithDistance) {
  const LimbModel m = open_limb();
  PlannerSettings ps;
  ps.space = Space::H2;
  ps.r = 100;
  const FreeRun run(m, ps, Vec2(0.0, 0.3), 0.0);
  const int j0 = 50;  // x_h = (0, 0.3): cell (0, 50)
  // Along +x from the start the arrival time is affine in distance. What is left after a line fit
  // over 10..45 cells is the curvature term of a circular front, b ≈ R/v + (D/v²)·ln R (eikonal
  // with v(κ) = v − Dκ): with D/v² ≈ 3.6 τ it bends the line by ≈ 0.7 τ over this window, i.e.
  // under 1% of the 120 τ the window spans.
  std::vector<double> R, B;
  for (int d = 10; d <= 45; ++d) {
    R.push_back(d);
    B.push_back(run.b(d, j0));
  }
  double sr = 0, sb = 0, srr = 0, srb = 0;
  const double n = static_cast<double>(R.size());
  for (size_t i = 0; i < R.size(); ++i) {
    sr += R[i];
    sb += B[i];
    srr += R[i] * R[i];
    srb += R[i] * B[i];
  }
  const double slope = (n * srb - sr * sb) / (n * srr - sr * sr), off = (sb - slope * sr) / n;
  double res = 0;
  for (size_t i = 0; i < R.size(); ++i) res = std::max(res, std::abs(B[i] - off - slope * R[i]));
  EXPECT_LT(res, 0.01 * (B.back() - B.front()));
  EXPECT_NEAR(1.0 / slope, run.cal->v_radial, 0.03 * run.cal->v_radial);
  // The time map turns b into the time to move there at c: within 4% beyond 10 cells.
  for (int d : {15, 30, 45}) {
    const double t = run.info.map.t(run.b(d, j0)), want = d * run.lat.cell_m() / m.c;
    EXPECT_NEAR(t, want, 0.04 * want) << "d = " << d;
  }
}

TEST(Wave, IsotropicStencilIsIsotropicWithin2Percent) {
  const LimbModel m = open_limb();
  for (StencilKind st : {StencilKind::isotropic, StencilKind::compact}) {
    PlannerSettings ps;
    ps.space = Space::H2;
    ps.r = 100;
    ps.stencil = st;
    if (st == StencilKind::compact) ps.h = 0.35;  // its own monotone bound is 1/(0.3·4 + 1) ≈ 0.45
    const FreeRun run(m, ps, Vec2(0.0, 0.3), 0.0);
    double worst = 0;
    for (int d : {20, 30, 40}) {
      // Diagonal cell at the same Euclidean distance d: (d/√2, d/√2) interpolated bilinearly.
      const double s = d / std::sqrt(2.0);
      const int a = static_cast<int>(std::floor(s));
      const double f = s - a;
      auto bd = [&](int i, int j) { return run.b(i, 50 + j); };
      const double diag = (1 - f) * (1 - f) * bd(a, a) + f * (1 - f) * (bd(a + 1, a) + bd(a, a + 1)) + f * f * bd(a + 1, a + 1);
      const double axial = run.b(d, 50);
      worst = std::max(worst, std::abs(diag / axial - 1));
    }
    if (st == StencilKind::isotropic) {
      EXPECT_LT(worst, 0.02);
    } else {
      // The 5-point stencil is measurably anisotropic (its diagonal front is faster); recorded.
      EXPECT_GT(worst, 0.003);
      RecordProperty("compact_anisotropy", std::to_string(worst));
    }
  }
}

TEST(Wave, H3FrontIsTheEllipsoidOfEq17Within3Percent) {
  const LimbModel m = open_limb();
  PlannerSettings ps;  // H3, r = 64, K = 32; γ0 = 0.05 m²/rad² ≠ 1
  const double a0 = deg2rad(-30);  // far from both α walls along the rays used below
  const FreeRun run(m, ps, Vec2(0.0, 0.3), a0);
  const Lattice& lat = run.lat;
  int i0, j0, k0;
  lat.decompose(lat.nearest(Vec2(0.0, 0.3), a0), i0, j0, k0);
  // Eq. (17): a move of Δx and Δα takes √(‖Δx‖² + γ0Δα²)/c at best.
  auto t_of = [&](int di, int dk) { return run.info.map.t(run.b(i0 + di, j0, k0 + dk)); };
  auto want = [&](int di, int dk) {
    const double dx = di * lat.cell_m(), da = lat.alpha_of_level(k0 + dk) - a0;
    return std::sqrt(dx * dx + m.wrist_gamma0() * da * da) / m.c;
  };
  // Each ray's ratio (mental-time arrival / eq. 17) against the x axis at the same distance: the
  // common calibration error cancels and what is left is the shape of the front.
  for (int dk : {8, 11, 14}) {
    const double metric = std::sqrt(m.wrist_gamma0()) * (lat.alpha_of_level(k0 + dk) - a0) / lat.cell_m();  // in x cells
    const int di = static_cast<int>(std::lround(metric));
    const double ratio = (t_of(0, dk) / want(0, dk)) / (t_of(di, 0) / want(di, 0));
    EXPECT_NEAR(ratio, 1.0, 0.03) << "dk = " << dk << " (x-equivalent " << metric << " cells)";
  }
  for (auto [di, dk] : {std::pair{10, 8}, std::pair{16, 12}}) {
    const double metric = want(di, dk) * m.c / lat.cell_m();
    const int dx = static_cast<int>(std::lround(metric));
    const double ratio = (t_of(di, dk) / want(di, dk)) / (t_of(dx, 0) / want(dx, 0));
    EXPECT_NEAR(ratio, 1.0, 0.03) << "di = " << di << " dk = " << dk;
  }
}

TEST(Wave, SnapRuleChangesArrivalTimesByLittle) {
  // The solver snaps u < 1e-4 to 0 and u > 1 − 1e-4 to 1 so resting regions stop changing. Against
  // the pure eq. (19) (snap = 0) the arrival times at 10–45 cells move by less than 1 τ (a third
  // of a cell of front travel); the calibration uses the same rule, so real times agree closer.
  const LimbModel m = open_limb();
  PlannerSettings ps;
  ps.space = Space::H2;
  ps.r = 60;
  Lattice lat(m, lattice_spec(ps));
  WaveConfig a = wave_config(ps, lat), b = a;
  b.snap = 0.0;
  Object far = fixtures::falling_ball({50.0, 50.0}, -1e9);
  GcmInput in;
  in.xh0 = Vec2(0.0, 0.2);
  in.horizon = 10;
  GcmData wa(lat), wb(lat);
  ExtendedObjects e1(m, {far}, 0.0, {}), e2(m, {far}, 0.0, {});
  const GcmInfo ia = build_gcm(lat, a, calibrate_front(a, false, 0), in, e1, wa);
  const GcmInfo ib = build_gcm(lat, b, calibrate_front(b, false, 0), in, e2, wb);
  double dtau = 0, dt = 0;
  for (int d = 10; d <= 45; ++d) {
    const size_t idx = lat.index(d, 20, 0);
    dtau = std::max(dtau, std::abs(double(wa.b[idx]) - wb.b[idx]));
    dt = std::max(dt, std::abs(ia.map.t(wa.b[idx]) - ib.map.t(wb.b[idx])));
  }
  EXPECT_LT(dtau, 1.0);
  EXPECT_LT(dt, 0.002);  // s
  RecordProperty("snap_max_dtau", std::to_string(dtau));
}

TEST(Wave, H4FrontIsTheEllipsoidOfEq17AlongEachDistalAxis) {
  // Eq. (17) generalised to a 4-segment limb: ‖ẋ‖² + γ0_2 α̇_2² + γ0_3 α̇_3² ≤ c². The free-space
  // front of H4 must reach a cell Δα_a away along distal axis a when the x front reaches the cell
  // √γ0_a·Δα_a away, for each axis with its own γ0 (0.05 and 0.02 here) and level spacing.
  LimbModel m = default_limb(4);
  m.shoulder_continuous = true;
  m.gamma0[3] = 0.02;
  PlannerSettings ps;
  ps.space = Space::H4;
  ps.r = 48;
  ps.K = 24;
  LatticeSpec spec = lattice_spec(ps);
  spec.K_distal = 16;
  const Lattice lat(m, spec);
  const WaveConfig cfg = wave_config(ps, lat);
  const FrontCalibration& cal = calibrate_front(cfg, true, lat.gamma());
  GcmData ws(lat);
  const Object far = fixtures::falling_ball({50.0, 50.0}, -1e9);
  ExtendedObjects ext(m, {far}, 0.0, {});
  GcmInput in;
  in.xh0 = Vec2(0.0, 0.3);
  in.distal0 = JointVec::Zero(2);
  in.distal0 << deg2rad(-40), deg2rad(-40);
  in.horizon = 10.0;
  const GcmInfo info = build_gcm(lat, cfg, cal, in, ext, ws);
  ASSERT_EQ(info.stop, StopReason::covered);
  const size_t s0 = lat.nearest(in.xh0, in.distal0);
  const long sx = 1;
  const auto t_at = [&](long di, int dk0, int dk1) {
    const size_t idx = s0 + di * sx + dk0 * lat.stride_z(0) + dk1 * lat.stride_z(1);
    return info.map.t(ws.b[idx]);
  };
  // Eq. (17) time of a move, and each ray's ratio to the x ray of the same metric length (the
  // common calibration error cancels; what is left is the front's shape).
  const auto want = [&](long di, int dk0, int dk1) {
    const double dx = di * lat.cell_m(), d0 = dk0 * lat.dalpha(0), d1 = dk1 * lat.dalpha(1);
    return std::sqrt(dx * dx + m.gamma0[2] * d0 * d0 + m.gamma0[3] * d1 * d1) / m.c;
  };
  const auto ratio = [&](long di, int dk0, int dk1) {
    const long dx = std::lround(want(di, dk0, dk1) * m.c / lat.cell_m());
    return (t_at(di, dk0, dk1) / want(di, dk0, dk1)) / (t_at(dx, 0, 0) / want(dx, 0, 0));
  };
  // Measured 1.02–1.05 (r = 48, K = 24 × 16). The tolerance is 6 %: the discrete front is a few
  // percent slow along the distal axes at this resolution in H3 as well (3.6–3.9 % at r = 32,
  // within 3 % at H3's default r = 64, Wave.H3FrontIsTheEllipsoidOfEq17Within3Percent), while
  // one γ for both axes (0.41 instead of 0.20 on the finger's) would be 40 % off on the finger's
  // rays, and no γ at all would leave the finger's levels unreached.
  for (const auto& [di, dk0, dk1] : {std::tuple{0L, 8, 0}, std::tuple{0L, 12, 0}, std::tuple{0L, 0, 6}, std::tuple{0L, 0, 9},
                                     std::tuple{0L, 6, 5}, std::tuple{8L, 6, 4}, std::tuple{-8L, 8, 6}})
    EXPECT_NEAR(ratio(di, dk0, dk1), 1.0, 0.06) << "ray (" << di << ", " << dk0 << ", " << dk1 << "): x-equivalent "
                                                << want(di, dk0, dk1) * m.c / lat.cell_m() << " cells";
}
