// The GCM: the banded solver against a straightforward reference, obstacles, causality, timed
// trajectories checked kinematically, the paper's figure outcomes, determinism, no allocation.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <queue>
#include <random>

#include "gcm_fixtures.hpp"
#include "limbwave/gcm.hpp"

using namespace limbwave;
using namespace limbwave::fixtures;

// ---- allocation counting (for the no-allocation-in-the-step-loop test) ----
namespace {
std::atomic<bool> g_count{false};
std::atomic<long> g_allocs{0};
}  // namespace
// The replacements pair malloc with free, which GCC cannot see through: silence that one warning.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (g_count.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace {

// ---- the straightforward reference solver: every cell, every step, nothing skipped ----
struct Reference {
  std::vector<float> b;
  std::vector<uint8_t> frozen, cls;
  std::vector<int32_t> freeze_step;
  int steps = 0;
};

// `distal0`: H4, H5: the start's distal angles (alpha0 is then unused). Every distal axis a is a
// pair of taps ±stride_z(a) weighted by its γ_eff (the first: the calibration's; the others:
// effective_gamma of the axis's γ of eq. 20).
Reference reference_gcm(const Lattice& lat, const WaveConfig& cfg, const FrontCalibration& cal, const Vec2& xh0,
                        double alpha0, ExtendedObjects& ext, double horizon, int max_steps = 20000,
                        const JointVec& distal0 = JointVec::Zero(0)) {
  const size_t n = lat.size();
  const auto& open = lat.open();
  const bool h3 = lat.h3(), iso = cfg.stencil == StencilKind::isotropic;
  const int D = lat.distal_axes();
  const long sy = static_cast<long>(lat.stride_y()), sz = static_cast<long>(lat.stride_z());
  const float ge = h3 ? static_cast<float>(cal.gamma_eff) : 0.f;
  long szs[3] = {0, 0, 0};
  float ges[3] = {ge, 0.f, 0.f};
  for (int a = 0; a < D; ++a) {
    szs[a] = static_cast<long>(lat.stride_z(a));
    if (a > 0) ges[a] = static_cast<float>(effective_gamma(cfg, lat.gamma(a)));
  }
  const float wa = iso ? 2.f / 3.f : 1.f, wd = iso ? 1.f / 6.f : 0.f;
  const float h = static_cast<float>(cfg.h), d0 = static_cast<float>(cfg.d0), th = static_cast<float>(cfg.u_th);
  const float snap = static_cast<float>(cfg.snap), flo = static_cast<float>(cfg.front_lo), fhi = static_cast<float>(cfg.front_hi);
  Reference R;
  R.b.assign(n, INFINITY);
  R.frozen.assign(n, 0);
  R.cls.assign(n, 0);
  R.freeze_step.assign(n, -1);
  std::vector<float> u(n, 0.f), un(n, 0.f), q(n, 0.f), cs(n, 0.f);
  std::vector<uint8_t> src(n, 0);
  auto conducts = [&](size_t j) { return open[j] && !R.frozen[j]; };
  auto csum = [&](size_t j) {
    float c = wa * (float(conducts(j + 1)) + float(conducts(j - 1)) + float(conducts(j + sy)) + float(conducts(j - sy)));
    if (iso) c += wd * (float(conducts(j + 1 + sy)) + float(conducts(j + 1 - sy)) + float(conducts(j - 1 + sy)) + float(conducts(j - 1 - sy)));
    for (int a = 0; a < D; ++a) c += ges[a] * (float(conducts(j + szs[a])) + float(conducts(j - szs[a])));
    return c;
  };
  for (size_t i = 0; i < n; ++i) {
    q[i] = open[i] ? 1.f : 0.f;
    if (open[i]) cs[i] = csum(i);
  }
  // Start spheroid: cells of the open lattice within the ellipsoid, and the nearest cell.
  const double a0 = h3 ? alpha0 : lat.spec().alpha_star;
  const double R0 = cfg.start_radius;
  if (D <= 1) {
    const Vec3 g0 = lat.to_grid(xh0, a0);
    const double Ra = h3 ? std::max(R0 * std::sqrt(cal.gamma_model), 0.5) : 1.0;
    for (size_t i = 0; i < n; ++i) {
      if (!open[i]) continue;
      const size_t ps = lat.plane_size();
      const double gx = double(i % lat.nx()), gy = double((i % ps) / lat.nx()), gz = double(i / ps);
      const double dx = (gx - g0.x()) / R0, dy = (gy - g0.y()) / R0, dz = h3 ? (gz - g0.z()) / Ra : 0.0;
      if (dx * dx + dy * dy + dz * dz <= 1.0) src[i] = 1;
    }
    src[lat.nearest(xh0, a0)] = 1;
  } else {
    // The ellipsoid of eq. 17 in padded grid units: R cells in x and y, R·√γ_a levels along axis a,
    // R = start_radius or the least that makes it kHnMinStartLevels deep along every axis.
    const Lattice::GridN g0 = lat.to_grid_n(xh0, distal0);
    const size_t ps = lat.plane_size();
    double R = R0;
    for (int a = 0; a < D; ++a) R = std::max(R, kHnMinStartLevels / std::sqrt(lat.gamma(a)));
    for (size_t i = 0; i < n; ++i) {
      if (!open[i]) continue;
      const double dx = (double(i % lat.nx()) - g0[0]) / R, dy = (double((i % ps) / lat.nx()) - g0[1]) / R;
      double d = dx * dx + dy * dy;
      for (int a = 0; a < D; ++a) {
        const double Ra = R * std::sqrt(lat.gamma(a));
        const double dz = (double(lat.level_of(i / ps, a) + 1) - g0[2 + a]) / Ra;
        d += dz * dz;
      }
      if (d <= 1.0) src[i] = 1;
    }
    src[lat.nearest(xh0, distal0)] = 1;
  }
  for (size_t i = 0; i < n; ++i)
    if (src[i]) {
      u[i] = 1.f;
      q[i] = 0.f;
      R.b[i] = 0.f;
    }
  const TimeMap map{0.0, cal.tau_offset, cal.v_radial, lat.cell_m(), lat.model().c};
  std::vector<size_t> frozen_obstacles;
  double next_reopen = 0;
  for (int step = 1; step <= max_steps; ++step) {
    for (size_t i = 0; i < n; ++i) {
      if (!open[i]) {
        un[i] = u[i];
        continue;
      }
      const float ui = u[i];
      float lap = wa * (u[i + 1] + u[i - 1] + u[i + sy] + u[i - sy]);
      if (iso) lap += wd * (u[i + 1 + sy] + u[i + 1 - sy] + u[i - 1 + sy] + u[i - 1 - sy]);
      for (int a = 0; a < D; ++a) lap += ges[a] * (u[i + szs[a]] + u[i - szs[a]]);
      lap -= cs[i] * ui;
      const float v = ui + q[i] * (h * (wave_f(ui) + d0 * lap));
      un[i] = v < snap ? 0.f : (v > 1.f - snap ? 1.f : v);
    }
    const float tau_prev = h * float(step - 1);
    bool changed = false;  // the front has died out when no cell changes any more
    for (size_t i = 0; i < n; ++i) {
      if (q[i] == 0.f) continue;
      if (R.b[i] == INFINITY && un[i] >= th && u[i] < th) R.b[i] = tau_prev + h * (th - u[i]) / (un[i] - u[i]);
      changed |= un[i] != u[i];
      u[i] = un[i];
    }
    bool covered = true;
    std::vector<size_t> front;
    for (size_t i = 0; i < n; ++i) {
      if (q[i] == 0.f) continue;
      covered &= R.b[i] != INFINITY;
      if (u[i] >= flo && u[i] <= fhi) front.push_back(i);
    }
    const double tau = cfg.h * step, t = map.t(tau);
    ext.set_time(t);
    std::vector<size_t> now;
    for (size_t i : front) {
      const Touch tc = ext.classify(lat.pose(i));
      if (tc.cls == CellClass::free) continue;
      R.frozen[i] = 1;
      R.cls[i] = static_cast<uint8_t>(tc.cls);
      R.freeze_step[i] = step;
      u[i] = 0.f;
      q[i] = 0.f;
      now.push_back(i);
    }
    auto resum = [&](const std::vector<size_t>& cells) {
      for (size_t i : cells) {
        for (long dk = h3 ? -1 : 0; dk <= (h3 ? 1 : 0); ++dk)
          for (long dj = -1; dj <= 1; ++dj)
            for (long di = -1; di <= 1; ++di) {
              const size_t j = i + dk * sz + dj * sy + di;
              if (open[j] && !R.frozen[j]) cs[j] = csum(j);
            }
        for (int a = 1; a < D; ++a)
          for (const size_t j : {i + szs[a], i - szs[a]})
            if (open[j] && !R.frozen[j]) cs[j] = csum(j);
      }
    };
    // The face neighbours: ±x, ±y, ±1 level along every distal axis.
    auto faces = [&](size_t i) {
      std::vector<size_t> f{i + 1, i - 1, i + sy, i - sy};
      for (int a = 0; a < D; ++a) {
        f.push_back(i + szs[a]);
        f.push_back(i - szs[a]);
      }
      return f;
    };
    resum(now);
    for (size_t i : now)
      if (R.cls[i] == static_cast<uint8_t>(CellClass::obstacle)) frozen_obstacles.push_back(i);
    if (cfg.reopen_dt > 0 && t >= next_reopen) {
      // Extended mode, as WaveConfig::reopen_dt defines it: an effective-obstacle cell whose object
      // has left it, with an evolving face neighbour at or above u_th, evolves again, unreached.
      next_reopen = t + cfg.reopen_dt;
      // First, a reached cell waiting next to an effective obstacle (a face neighbour frozen as one)
      // that an object touches now closes: it joins Ω as an obstacle and may open again below.
      std::vector<size_t> closing;
      for (size_t j = 0; j < n; ++j) {
        if (!open[j] || R.frozen[j] || src[j] || u[j] < th) continue;
        bool next_to_omega = false;
        for (const size_t i : faces(j)) next_to_omega |= R.frozen[i] && R.cls[i] == static_cast<uint8_t>(CellClass::obstacle);
        if (next_to_omega && ext.classify(lat.pose(j)).cls == CellClass::obstacle) closing.push_back(j);
      }
      for (size_t j : closing) {
        R.frozen[j] = 1;
        R.cls[j] = static_cast<uint8_t>(CellClass::obstacle);
        R.freeze_step[j] = step;
        u[j] = 0.f;
        q[j] = 0.f;
        frozen_obstacles.push_back(j);
      }
      resum(closing);
      std::vector<size_t> reopened, keep;
      for (size_t i : frozen_obstacles) {
        bool waiting = false;
        for (const size_t j : faces(i)) waiting |= open[j] && !R.frozen[j] && !src[j] && u[j] >= th;
        if (waiting && ext.classify(lat.pose(i)).cls == CellClass::free) {
          R.frozen[i] = 0;
          R.cls[i] = static_cast<uint8_t>(CellClass::free);
          R.b[i] = INFINITY;
          q[i] = 1.f;
          reopened.push_back(i);
        } else {
          keep.push_back(i);
        }
      }
      frozen_obstacles = std::move(keep);
      resum(reopened);
    }
    R.steps = step;
    if (t >= horizon || !ext.target_ahead() || !changed || covered) break;
  }
  return R;
}

struct Case {
  std::string name;
  Space space;
  int r, K;
  std::vector<Object> objects;
  JointVec q0;
  double horizon;
  LimbModel limb = LimbModel{};
  int K_distal = 0;  ///< H4, H5
};

// Returns the effective-obstacle cells that opened again (extended mode, the default); adds the
// reached cells that closed again to *reclosed.
size_t expect_same_as_reference(const Case& c, size_t* reclosed = nullptr) {
  const LimbModel& m = c.limb;
  PlannerSettings ps;
  ps.space = c.space;
  ps.r = c.r;
  ps.K = c.K;
  LatticeSpec spec = lattice_spec(ps);
  spec.K_distal = c.K_distal;
  const Lattice lat(m, spec);
  const WaveConfig cfg = wave_config(ps, lat);
  const FrontCalibration& cal = calibrate_front(cfg, lat.h3(), lat.gamma());
  const LimbPose p0 = forward_kinematics(m, c.q0);
  ExtendedOptions eo;
  eo.obstacle_margin = 0.005;
  ExtendedObjects e1(m, c.objects, 9.81, eo), e2(m, c.objects, 9.81, eo);
  GcmData ws(lat);
  GcmInput in;
  in.xh0 = p0.wrist;
  in.alpha0 = c.q0[2];
  if (lat.distal_axes() > 1) in.distal0 = c.q0.tail(lat.distal_axes());
  in.horizon = c.horizon;
  const GcmInfo info = build_gcm(lat, cfg, cal, in, e1, ws);
  const Reference ref = reference_gcm(lat, cfg, cal, p0.wrist, c.q0[2], e2, c.horizon, 20000, in.distal0);
  // Every kernel this CPU runs (AVX2, portable) must agree bit for bit with the best one.
  for (WaveKernel k : {WaveKernel::avx2, WaveKernel::portable}) {
    if (!wave_kernel_available(k) || k == wave_kernel_chosen(WaveKernel::best)) continue;
    GcmOptions o;
    o.kernel = k;
    GcmData ws2(lat);
    ExtendedObjects e3(m, c.objects, 9.81, eo);
    const GcmInfo info2 = build_gcm(lat, cfg, cal, in, e3, ws2, o);
    EXPECT_EQ(info2.steps, info.steps) << c.name << ", " << wave_kernel_name(k);
    EXPECT_EQ(std::memcmp(ws.b.data(), ws2.b.data(), ws.b.size() * sizeof(float)), 0)
        << c.name << ": " << wave_kernel_name(wave_kernel_chosen(WaveKernel::best)) << " vs " << wave_kernel_name(k);
    EXPECT_EQ(ws.cls, ws2.cls) << c.name << ", " << wave_kernel_name(k);
  }
  EXPECT_EQ(info.steps, ref.steps) << c.name;
  if (info.steps != ref.steps) return 0;
  size_t bad_b = 0, bad_cls = 0;
  for (size_t i = 0; i < lat.size(); ++i) {
    if (!lat.open()[i]) continue;
    if (std::memcmp(&ws.b[i], &ref.b[i], sizeof(float)) != 0) ++bad_b;
    if (((ws.flag[i] & kCellFrozen) != 0) != (ref.frozen[i] != 0) || ws.cls[i] != ref.cls[i] ||
        ws.freeze_step[i] != ref.freeze_step[i])
      ++bad_cls;
  }
  EXPECT_EQ(bad_b, 0u) << c.name << ": cells whose b differs from the reference in any bit";
  EXPECT_EQ(bad_cls, 0u) << c.name << ": cells whose effective-object state differs";
  EXPECT_GT(info.n_target + info.n_obstacle + info.reopened, 0u) << c.name << " (a case that freezes nothing proves little)";
  if (reclosed) *reclosed += info.reclosed;
  return info.reopened;
}

}  // namespace

TEST(Gcm, BandedSolverIsBitIdenticalToTheStraightforwardReference) {
  const Fig2 f2;
  const Fig4 f4;
  size_t reopened = 0, reclosed = 0;
  for (const Case& c : {Case{"fig2 H2", Space::H2, 100, 1, f2.objects, f2.q0, f2.horizon},
                        Case{"fig4 H2", Space::H2, 60, 1, f4.objects, f4.q0, f4.horizon},
                        Case{"fig2 H3", Space::H3, 32, 16, f2.objects, f2.q0, f2.horizon},
                        Case{"fig4 H3", Space::H3, 32, 16, f4.objects, f4.q0, f4.horizon}})
    reopened += expect_same_as_reference(c, &reclosed);
  // Random scenes: a thrown ball and a moving bar.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int n = 0; n < 3; ++n) {
    Object ball = falling_ball(Vec2(0.3 + 0.3 * U(rng), 0.6 + 0.1 * U(rng)), -0.6);
    ball.motion.velocity = Vec2(0.5 * U(rng), 0.5 * U(rng));
    Object bar = box_obstacle(Vec2(0.25 * U(rng), 0.35 + 0.1 * U(rng)), Vec2(0.02, 0.3));
    bar.motion.type = MotionType::kinematic;
    bar.motion.velocity = Vec2(0.4 * U(rng), 0.0);
    bar.motion.angular_velocity = U(rng);
    reopened += expect_same_as_reference(Case{"random " + std::to_string(n), n % 2 ? Space::H3 : Space::H2, n % 2 ? 24 : 50,
                                  10, {ball, bar}, joints({deg2rad(-40), deg2rad(110), 0.2 * U(rng)}), 0.5}, &reclosed);
  }
  EXPECT_GT(reopened, 0u) << "no case re-opened an effective obstacle: the extended-mode rule went untested";
  EXPECT_GT(reclosed, 0u) << "no case closed a waiting cell an object entered: that extended-mode rule went untested";
  std::printf("[ banded   ] %zu effective-obstacle cells re-opened, %zu waiting cells closed again\n", reopened, reclosed);
}

TEST(Gcm, H4BandedSolverIsBitIdenticalToTheStraightforwardReference) {
  // The handspace of a 4-segment limb (palm and finger): the wrist × two distal angles, each axis
  // with its own pad levels, stride and γ. The fig2 ball and fig4's bar, and a bar sweeping
  // through the fingers' reach, against the reference that steps every cell every step.
  const LimbModel m4 = default_limb(4);
  const Fig2 f2;
  const Fig4 f4;
  const auto q4 = [](const JointVec& q3, double finger) {
    JointVec q(4);
    q << q3[0], q3[1], q3[2], finger;
    return q;
  };
  size_t reopened = 0, reclosed = 0;
  Object bar = box_obstacle(Vec2(0.2, 0.3), Vec2(0.02, 0.3));
  bar.motion.type = MotionType::kinematic;
  bar.motion.velocity = Vec2(0.3, 0.0);
  bar.motion.angular_velocity = 0.7;
  Object ball = falling_ball(Vec2(0.45, 0.62), -0.6);
  ball.motion.velocity = Vec2(-0.2, 0.1);
  for (const Case& c : {Case{"fig2 H4", Space::H4, 24, 8, f2.objects, q4(f2.q0, 0.3), f2.horizon, m4, 8},
                        Case{"fig4 H4", Space::H4, 24, 8, f4.objects, q4(f4.q0, -0.2), f4.horizon, m4, 6},
                        Case{"bar H4", Space::H4, 20, 6, {ball, bar}, q4(joints({deg2rad(-40), deg2rad(110), 0.2}), 0.4), 0.5, m4, 7}})
    reopened += expect_same_as_reference(c, &reclosed);
  std::printf("[ banded   ] H4: %zu effective-obstacle cells re-opened, %zu waiting cells closed again\n", reopened, reclosed);
}

TEST(Gcm, SameInputsGiveBitIdenticalG) {
  const LimbModel m;
  PlannerSettings ps;
  const Fig4 f;
  GcmPlanner a(m, ps), b(m, ps);
  const Plan pa = a.plan(f.q0, f.objects, 9.81, f.horizon), pb = b.plan(f.q0, f.objects, 9.81, f.horizon);
  ASSERT_EQ(a.workspace().b.size(), b.workspace().b.size());
  EXPECT_EQ(std::memcmp(a.workspace().b.data(), b.workspace().b.data(), a.workspace().b.size() * 4), 0);
  EXPECT_EQ(a.workspace().cls, b.workspace().cls);
  const Plan pc = a.plan(f.q0, f.objects, 9.81, f.horizon);  // the reused workspace gives the same too
  EXPECT_EQ(std::memcmp(a.workspace().b.data(), b.workspace().b.data(), a.workspace().b.size() * 4), 0);
  EXPECT_EQ(pc.trajectory.points.size(), pa.trajectory.points.size());
}

TEST(Gcm, TheWaveSlipsAroundAStaticObstacle) {
  // A wall the limb cannot cross: no cell behind it is reached before the shortest detour around
  // the effective obstacle allows. The detour is a Dijkstra distance on the 8-neighbour lattice
  // graph avoiding Ω, which is never shorter than the Euclidean detour by more than 8%.
  const LimbModel m;
  PlannerSettings ps;
  ps.space = Space::H2;
  ps.r = 80;
  GcmPlanner pl(m, ps);
  const std::vector<Object> objs{box_obstacle(Vec2(0.35, -0.05), Vec2(0.02, 0.30), "wall"), falling_ball({5, 5}, -1e9)};
  const Plan p = pl.plan(joints({deg2rad(-70), deg2rad(120), 0}), objs, 9.81, 1.0);
  const Lattice& lat = pl.lattice();
  const GcmData& ws = pl.workspace();
  ASSERT_GT(p.info.n_obstacle, 50u);
  std::vector<double> dist(lat.size(), INFINITY);
  using QE = std::pair<double, size_t>;
  std::priority_queue<QE, std::vector<QE>, std::greater<>> pq;
  for (size_t i = 0; i < lat.size(); ++i)
    if (ws.flag[i] & kCellSource) {
      dist[i] = 0;
      pq.push({0.0, i});
    }
  const long sy = static_cast<long>(lat.stride_y());
  while (!pq.empty()) {
    auto [d, i] = pq.top();
    pq.pop();
    if (d > dist[i]) continue;
    for (long dj = -1; dj <= 1; ++dj)
      for (long di = -1; di <= 1; ++di) {
        const size_t j = i + dj * sy + di;
        if (j == i || !lat.open()[j] || (ws.flag[j] & kCellFrozen)) continue;
        const double nd = d + std::sqrt(double(di * di + dj * dj));
        if (nd < dist[j]) {
          dist[j] = nd;
          pq.push({nd, j});
        }
      }
  }
  const double v = pl.calibration().v_radial;
  size_t checked = 0, behind = 0, pockets = 0;
  double straight_excess = 0;
  const Vec2 x0 = forward_kinematics(m, joints({deg2rad(-70), deg2rad(120), 0})).wrist;
  for (size_t i = 0; i < lat.size(); ++i) {
    if (!std::isfinite(ws.b[i]) || (ws.flag[i] & (kCellFrozen | kCellSource))) continue;
    if (!std::isfinite(dist[i])) {
      // A cell can be reached just before the Ω cells around it freeze (they conduct while their
      // u rises to 0.4): a one-cell pocket against Ω, never a region. Every such cell must touch Ω.
      ++pockets;
      bool touches = false;
      for (long dj = -1; dj <= 1; ++dj)
        for (long di = -1; di <= 1; ++di) touches |= (ws.flag[i + dj * sy + di] & kCellFrozen) != 0;
      EXPECT_TRUE(touches) << "reached cell " << i << " is cut off from the start but not next to Ω";
      continue;
    }
    ++checked;
    // b ≥ (detour − start radius)/v, with 8% for the 8-neighbour metric and 1 cell of front width.
    EXPECT_GE(ws.b[i] * v, (dist[i] / 1.08) - pl.settings().start_radius - 1.0) << i;
    const double straight = (lat.xh(i) - x0).norm() / lat.cell_m();
    if (dist[i] > straight * 1.2 + 3) {
      ++behind;
      straight_excess = std::max(straight_excess, ws.b[i] * v - straight);
    }
  }
  EXPECT_LT(pockets, checked / 1000 + 1);
  EXPECT_GT(checked, 1000u);
  EXPECT_GT(behind, 50u) << "the wall must actually shadow some cells";
  EXPECT_GT(straight_excess, 5.0) << "cells behind the wall are reached later than a straight line allows";
}

TEST(Gcm, EffectiveObjectsOnlyFormOnTheFront) {
  const LimbModel m;
  PlannerSettings ps;
  ps.space = Space::H2;
  ps.r = 60;
  ps.time_slack = 0;  // the principle itself, without the speed allowance of fast objects
  GcmPlanner pl(m, ps);
  const JointVec q0 = joints({deg2rad(-90), deg2rad(120), 0});  // wrist at (0.26, −0.45), far from the top
  // (a) A ball that sweeps through the top of the workspace before the front gets there and leaves.
  Object early = falling_ball({-0.6, 0.55}, -1e9);
  early.name = "early";
  early.role = Role::obstacle;
  early.motion.type = MotionType::kinematic;
  early.motion.waypoints = {{0.0, Vec2(-0.6, 0.55), 0}, {0.08, Vec2(0.6, 0.55), 0}, {0.09, Vec2(5, 5), 0}};
  // (b) A ball that arrives at the start region long after the front has passed, and stays.
  Object late = falling_ball({3.0, -0.45}, -1e9);
  late.name = "late";
  late.role = Role::obstacle;
  late.motion.type = MotionType::kinematic;
  late.motion.waypoints = {{0.0, Vec2(3.0, -0.40), 0}, {0.5, Vec2(3.0, -0.40), 0}, {0.55, Vec2(0.30, -0.40), 0}};
  const Object never = falling_ball({6, 6}, -1e9);  // keeps target_ahead() true so the wave runs on
  for (const Object& o : {early, late}) {
    const Plan p = pl.plan(q0, {o, never}, 0.0, 0.8);
    EXPECT_EQ(p.info.n_obstacle, 0u) << o.name;
    EXPECT_GT(p.info.steps, 100);
  }
  // Control: the same ball standing still at the top is met by the front and becomes effective.
  Object still = early;
  still.motion.waypoints = {{0.0, Vec2(0.0, 0.55), 0}, {1.0, Vec2(0.0, 0.55), 0}};
  EXPECT_GT(pl.plan(q0, {still, never}, 0.0, 0.8).info.n_obstacle, 0u);
}

TEST(Gcm, TrajectoriesPassKinematicValidation) {
  const LimbModel m;
  const Fig2 f2;
  const Fig4 f4;
  const std::vector<Object> f4_late = f4.at(0.06);
  struct K {
    std::string name;
    Space space;
    TargetPolicy pol;
    double kick;
    const std::vector<Object>* objs;
    JointVec q0;
  };
  for (const K& k : {K{"fig2 H2", Space::H2, TargetPolicy::earliest, 0, &f2.objects, f2.q0},
                     K{"fig2 H3", Space::H3, TargetPolicy::earliest, 0, &f2.objects, f2.q0},
                     K{"fig2 H3 kick up-left", Space::H3, TargetPolicy::kick_angle, deg2rad(120), &f2.objects, f2.q0},
                     K{"fig2 H3 kick right", Space::H3, TargetPolicy::kick_angle, deg2rad(10), &f2.objects, f2.q0},
                     K{"fig2 H3 least effort", Space::H3, TargetPolicy::least_effort, 0, &f2.objects, f2.q0},
                     K{"fig4 H3 (map of t = 0.06 s)", Space::H3, TargetPolicy::earliest, 0, &f4_late, f4.q0}}) {
    PlannerSettings ps;
    ps.space = k.space;
    ps.policy = k.pol;
    ps.kick_angle = k.kick;
    GcmPlanner pl(m, ps);
    const Plan p = pl.plan(k.q0, *k.objs, 9.81, 0.6);
    ASSERT_TRUE(p.ok()) << k.name << ": " << p.reason;
    const Trajectory& tr = p.trajectory;
    const Execution e = execute(m, tr, *k.objs, tr.contact_time + 0.05);
    // The hand touches the target at the trajectory's end time to within what the map resolves:
    // an effective target is known to one cell (a cell crosses the [0.4, 0.7] band over ≈ one cell
    // of front travel, cell/c in real time) plus one wave step. It may touch up to one cell more
    // *earlier*: the last cells of the path were passed by the front just before the ball's image
    // moved into them, so the ball can already be there when the limb passes (an earlier catch).
    const double step_s = pl.config().h * p.info.map.seconds_per_tau();
    const double cell_s = pl.lattice().cell_m() / m.c;
    EXPECT_GE(e.first_target, 0) << k.name;
    EXPECT_LE(e.first_target, tr.contact_time + cell_s + step_s) << k.name;
    EXPECT_GE(e.first_target, tr.contact_time - 2 * cell_s - step_s) << k.name;
    EXPECT_EQ(e.forbidden, 0) << k.name << ": forbidden contacts along the way (true radius, no margin)";
    EXPECT_LE(e.vmax, 1.05 * m.c) << k.name << ": eq. (17) speed bound";
    for (const PathPoint& pt : tr.points) {
      const size_t c = pl.lattice().nearest(pt.xh, pt.alpha);
      ASSERT_NE(c, Lattice::npos);
      EXPECT_FALSE((pl.workspace().flag[c] & kCellFrozen) && pl.workspace().cls[c] == uint8_t(CellClass::obstacle) &&
                   &pt != &tr.points.back())
          << k.name << ": the path enters an effective obstacle";
    }
  }
}

TEST(Gcm, ReproducesThePaperFigures) {
  const LimbModel m;
  const Fig2 f2;
  const Fig4 f4;
  PlannerSettings p2, p3;
  p2.space = Space::H2;
  GcmPlanner g2(m, p2), g3(m, p3);
  // Fig. 2/3: both find a trajectory; H3 offers hand angles at contact over a wider range (Fig. 3C).
  auto hand_angle_range = [](const GcmPlanner& g) {
    double lo = 1e9, hi = -1e9;
    const auto& ws = g.workspace();
    for (size_t i = 0; i < ws.cls.size(); ++i)
      if ((ws.flag[i] & kCellFrozen) && ws.cls[i] == uint8_t(CellClass::target)) {
        const double a = g.lattice().pose(i).hand_angle;
        lo = std::min(lo, a);
        hi = std::max(hi, a);
      }
    return hi - lo;
  };
  ASSERT_TRUE(g2.plan(f2.q0, f2.objects, 9.81, f2.horizon).ok());
  const double r2 = hand_angle_range(g2);
  ASSERT_TRUE(g3.plan(f2.q0, f2.objects, 9.81, f2.horizon).ok());
  const double r3 = hand_angle_range(g3);
  EXPECT_GT(r3, r2 + deg2rad(20)) << "H2 " << rad2deg(r2) << " deg, H3 " << rad2deg(r3) << " deg";
  // Fig. 4: H2 finds no trajectory to the target from any start time (the limb holding still until
  // then) — the contrast is geometric (extended mode: no late target either; a refuge at most);
  // H3's map of t = 0.06 s has one along which α changes by more than 10°. Its map of t = 0 has
  // none by the causality principle (paper mode: the front passes the hook region before the ball
  // arrives), and a late target in extended mode — the hand waits at the hook for the ball.
  for (double t0 = 0; t0 < 0.3; t0 += 0.02) {
    const Plan a = g2.plan(f4.q0, f4.at(t0), 9.81, f4.horizon - t0);
    EXPECT_FALSE(a.ok()) << "t0 = " << t0;
    EXPECT_TRUE(a.status == PlanStatus::no_target || a.status == PlanStatus::refuge) << plan_status_name(a.status);
    EXPECT_NE(a.reason.find("no target"), std::string::npos) << "t0 = " << t0 << ": " << a.reason;
  }
  PlannerSettings p3paper = p3;
  p3paper.mode = PlanMode::paper;
  GcmPlanner g3paper(m, p3paper);
  EXPECT_EQ(g3paper.plan(f4.q0, f4.objects, 9.81, f4.horizon).status, PlanStatus::no_target);
  const Plan late = g3.plan(f4.q0, f4.objects, 9.81, f4.horizon);
  ASSERT_TRUE(late.ok()) << late.reason;
  EXPECT_TRUE(late.late) << "the t = 0 map's target is one the front met? contact " << late.trajectory.contact_time;
  EXPECT_LT(late.wait_from, late.trajectory.contact_time);
  {
    // The wait is real: executed kinematically with the true radius, the path touches nothing it must
    // not, and the hand meets the ball within the last sample of the wait (2.5 ms, WaitOptions::dt).
    const Execution e = execute(m, late.trajectory, f4.objects, late.trajectory.contact_time + 0.01);
    EXPECT_EQ(e.forbidden, 0);
    EXPECT_GE(e.first_target, late.trajectory.contact_time - 0.0025 - 1e-9);
    EXPECT_LE(e.first_target, late.trajectory.contact_time + 1e-9);
  }
  const Plan b = g3.plan(f4.q0, f4.at(0.06), 9.81, f4.horizon - 0.06);
  ASSERT_TRUE(b.ok()) << b.reason;
  double amin = 1e9, amax = -1e9;
  for (const PathPoint& p : b.trajectory.points) {
    amin = std::min(amin, p.alpha);
    amax = std::max(amax, p.alpha);
  }
  EXPECT_GT(amax - amin, deg2rad(10));
}

TEST(Gcm, KickAnglePolicyChoosesTheHandAngle) {
  const LimbModel m;
  const Fig2 f;
  std::vector<double> got;
  for (double kick : {10.0, 60.0, 110.0}) {
    PlannerSettings ps;
    ps.policy = TargetPolicy::kick_angle;
    ps.kick_angle = deg2rad(kick);
    GcmPlanner g(m, ps);
    const Plan p = g.plan(f.q0, f.objects, 9.81, f.horizon);
    ASSERT_TRUE(p.ok());
    got.push_back(p.trajectory.hand_angle);
  }
  EXPECT_LT(got[0], got[1]);
  EXPECT_LT(got[1], got[2]);
}

TEST(Gcm, NoTargetIsAResultWithAReason) {
  const LimbModel m;
  PlannerSettings ps;
  ps.space = Space::H2;
  GcmPlanner g(m, ps);
  const Plan p = g.plan(joints({deg2rad(-60), deg2rad(100), 0}), {falling_ball({2.0, 0.5}, -0.5)}, 9.81, 0.5);
  // Extended mode: without a target the limb holds where it is (nothing threatens it): a refuge of
  // one point. Paper mode: no trajectory at all.
  EXPECT_EQ(p.status, PlanStatus::refuge);
  EXPECT_EQ(p.trajectory.points.size(), 1u);
  EXPECT_NE(p.reason.find("no target"), std::string::npos) << p.reason;
  ps.mode = PlanMode::paper;
  GcmPlanner gp(m, ps);
  const Plan q = gp.plan(joints({deg2rad(-60), deg2rad(100), 0}), {falling_ball({2.0, 0.5}, -0.5)}, 9.81, 0.5);
  EXPECT_EQ(q.status, PlanStatus::no_target);
  EXPECT_TRUE(q.trajectory.points.empty());
  EXPECT_NE(q.reason.find("no target"), std::string::npos) << q.reason;
}

TEST(Gcm, StepLoopDoesNotAllocateAndWorkspaceFits64MB) {
  const LimbModel m;
  PlannerSettings ps;  // H3, r = 64, K = 32
  GcmPlanner g(m, ps);
  EXPECT_LE(g.workspace().bytes(), 64u << 20) << g.workspace().bytes() / (1 << 20) << " MB";
  const Fig4 f;
  long during = -1;
  int calls = 0;
  GcmOptions opt;
  opt.on_step = [&](int, double, double, const float*, const GcmData&, const ExtendedObjects&) {
    if (calls++ == 0) {
      g_allocs = 0;
      g_count = true;  // count from the end of step 1 to the end of the last step
    } else {
      during = g_allocs.load();
    }
  };
  const Plan p = g.plan(f.q0, f.at(0.06), 9.81, f.horizon, -std::numeric_limits<double>::infinity(), opt);
  g_count = false;
  ASSERT_GT(calls, 100);
  EXPECT_EQ(during, 0) << "allocations inside the wave's step loop";
  EXPECT_TRUE(p.ok());
  // A bar that sweeps through the reached region: waiting cells close and re-open (extended mode),
  // and that bookkeeping too lives in the preallocated workspace.
  Object bar = box_obstacle(Vec2(-0.1, 0.35), Vec2(0.02, 0.3));
  bar.motion.type = MotionType::kinematic;
  bar.motion.velocity = Vec2(1.2, 0.0);
  calls = 0;
  during = -1;
  const Plan q = g.plan(f.q0, {falling_ball(), bar}, 9.81, 0.5, -std::numeric_limits<double>::infinity(), opt);
  g_count = false;
  ASSERT_GT(calls, 100);
  EXPECT_GT(q.info.reclosed, 0u) << "the sweeping bar closed no waiting cell: the case tests nothing new";
  EXPECT_EQ(during, 0) << "allocations inside the wave's step loop with cells closing and re-opening";
}

TEST(Gcm, OneAndTwoThreadsGiveBitIdenticalMaps) {
  // 2 and 3 threads: the tile words are split differently every step (by tile count), and each
  // thread queries and freezes the front cells of its own words. H2, H3 and H4.
  const Fig2 f2;
  const Fig4 f4;
  for (Space sp : {Space::H2, Space::H3, Space::H4}) {
    const LimbModel m = sp == Space::H4 ? default_limb(4) : LimbModel{};
    const auto start = [&](const JointVec& q3) {  // H4: the finger straight
      JointVec q = JointVec::Zero(m.segments);
      q.head(3) = q3;
      return q;
    };
    for (int threads : {2, 3}) {
      PlannerSettings p1, p2;
      p1.space = p2.space = sp;
      p2.threads = threads;
      if (sp == Space::H4) p1.K = p2.K = p1.K_distal = p2.K_distal = 8;  // a small H4: the split, not the size, is tested
      GcmPlanner a(m, p1), b(m, p2);
      for (const auto& [objs, q0] : {std::pair{f2.objects, start(f2.q0)}, std::pair{f4.at(0.06), start(f4.q0)}}) {
        const Plan pa = a.plan(q0, objs, 9.81, 0.5), pb = b.plan(q0, objs, 9.81, 0.5);
        EXPECT_EQ(pa.info.steps, pb.info.steps);
        EXPECT_EQ(pa.info.queries, pb.info.queries);
        EXPECT_EQ(pa.info.n_obstacle, pb.info.n_obstacle);
        EXPECT_EQ(std::memcmp(a.workspace().b.data(), b.workspace().b.data(), a.workspace().b.size() * 4), 0)
            << space_name(sp) << ": G differs between 1 and " << threads << " threads";
        EXPECT_EQ(a.workspace().cls, b.workspace().cls);
        EXPECT_EQ(a.workspace().freeze_step, b.workspace().freeze_step);
        EXPECT_EQ(pa.trajectory.points.size(), pb.trajectory.points.size());
      }
    }
  }
}

TEST(Gcm, PlansFromEveryStartWithinTheJointLimits) {
  // Every pose the joint limits allow, the elbow at its limits included (folded to 5°, near
  // straight 170–180°) and the wrist at its limits, must give a map whose start cell is open and
  // whose front leaves it. (At 0° exactly the wrist is on the shoulder, where every shoulder angle
  // maps: the handspace's singular point, refused with that reason — checked below.) Near the straight elbow the wrist lies within a cell of the outer reach
  // and its nearest cell centre beyond it: that start used to be "outside the lattice" (no map at
  // all) while H2, whose finer lattice rounds inward, planned. The same holds for H2.
  const LimbModel m;
  Object far;  // a target far away: the front only has to leave the start
  far.role = Role::target;
  far.motion.position = Vec2(1e6, 1e6);
  for (const Space space : {Space::H3, Space::H2}) {
    PlannerSettings ps;
    ps.space = space;
    GcmPlanner g(m, ps);
    int poses = 0;
    for (double sh : {-150.0, -90.0, -40.0, 0.0, 50.0, 120.0})
      for (double el : {5.0, 10.0, 30.0, 90.0, 150.0, 170.0, 175.0, 178.0, 179.5, 180.0})
        for (double wr : {-60.0, 0.0, 60.0}) {
          const JointVec q = joints({deg2rad(sh), deg2rad(el), deg2rad(wr)});
          const Plan p = g.plan(q, {far}, 9.81, 0.03);
          ++poses;
          EXPECT_NE(p.info.start_cell, Lattice::npos)
              << space_name(space) << " shoulder " << sh << " elbow " << el << " wrist " << wr << ": " << p.reason;
          if (p.info.start_cell == Lattice::npos) continue;
          EXPECT_GT(p.info.reached, p.info.source_cells)
              << space_name(space) << " shoulder " << sh << " elbow " << el << " wrist " << wr << ": the front never left the start";
          // The start cell is the pose's own neighbourhood: within the start spheroid's radius.
          EXPECT_LT((g.lattice().xh(p.info.start_cell) - forward_kinematics(m, q).wrist).norm(),
                    (ps.start_radius + 0.5) * g.lattice().cell_m());
        }
    EXPECT_EQ(poses, 180);
    const Plan flat = g.plan(joints({0.3, 0.0, 0.0}), {far}, 9.81, 0.03);
    EXPECT_EQ(flat.status, PlanStatus::start_invalid);
    EXPECT_NE(flat.reason.find("the wrist is on the shoulder"), std::string::npos) << flat.reason;
  }
}

TEST(Gcm, TheWristsShareOfTheMotionFallsAsGamma0Grows) {
  // The paper's effort bias (eq. 17: ‖ẋ‖² + γ0 α̇² = c²): a larger γ0 makes turning the wrist
  // dearer, so the first plan of Fig. 2 turns it less while the wrist point travels as far. The
  // turn saturates at the least the contact allows: 0.49, 0.098, 0.098 rad at 0.005, 0.05, 0.5
  // when this was written (the descent's detours cut; 0.69, 0.23, 0.10 before, wiggles included).
  // Values closer together can swap by a lattice level (Δα = 3.75° = 0.065 rad: the chosen target
  // cell moves by levels), so the test takes decades: never more turn for a dearer wrist (within
  // a level), and over the two decades less than half. h follows the wave's monotone bound,
  // which falls with γ0 (benchmarks/effort_bias.cpp does the same).
  const Fig2 f2;
  double prev_turn = 1e9, travel0 = -1, first_turn = -1, last_turn = -1;
  for (const double g0 : {0.005, 0.05, 0.5}) {
    LimbModel m;
    m.gamma0[2] = g0;
    PlannerSettings ps;
    const Lattice lat(m, {Space::H3, ps.r ? ps.r : 64, ps.K, ps.alpha_star});
    ps.h = std::min(ps.h, 0.98 * max_monotone_h(ps.stencil, ps.d0, lat.gamma(), true));
    GcmPlanner g(m, ps);
    const Plan p = g.plan(f2.q0, f2.objects, 9.81, f2.horizon);
    ASSERT_TRUE(p.ok()) << "gamma0 " << g0 << ": " << p.reason;
    double turn = 0, travel = 0;
    const auto& pts = p.trajectory.points;
    for (size_t i = 1; i < pts.size(); ++i) {
      turn += std::abs(pts[i].alpha - pts[i - 1].alpha);
      travel += (pts[i].xh - pts[i - 1].xh).norm();
    }
    EXPECT_LE(turn, prev_turn + 0.5 * lat.dalpha()) << "gamma0 " << g0 << ": the wrist turns " << turn << " rad";
    if (first_turn < 0) first_turn = turn;
    last_turn = turn;
    // The wrist point's travel is set by the ball, not by the bias: within 10% across the sweep
    // (it varied by 1% when this was written; a cell of detour is 3%).
    if (travel0 < 0) travel0 = travel;
    EXPECT_NEAR(travel / travel0, 1.0, 0.1) << "gamma0 " << g0;
    prev_turn = turn;
  }
  EXPECT_LT(last_turn, 0.5 * first_turn) << "over two decades of gamma0 the wrist turns " << first_turn << " -> " << last_turn << " rad";
}

TEST(GcmPlanner, RefusesSettingsItCannotPlanWithSayingWhatWasExpected) {
  // The core's own preconditions, for a planner built in code (the SDK, Python) as much as from a
  // scenario file: each refusal names the key, what was expected and what it got.
  const LimbModel m;
  EXPECT_EQ(check_planner_settings(m, PlannerSettings{}), "") << "the defaults plan";
  const auto refused = [&m](PlannerSettings ps) {
    try {
      GcmPlanner g(m, ps);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  PlannerSettings ps;
  ps.K = 1;
  EXPECT_NE(refused(ps).find("planner.K: expected >= 2 wrist levels in H3, got 1"), std::string::npos) << refused(ps);
  ps = {};
  ps.r = 1;
  EXPECT_NE(refused(ps).find("planner.r: expected 0 (the default) or >= 2 cells, got 1"), std::string::npos) << refused(ps);
  ps = {};
  ps.u_th = 1.0;
  EXPECT_NE(refused(ps).find("planner.u_th: expected a threshold in (0, 1), got 1"), std::string::npos) << refused(ps);
  // Coarseness: a cell is (upper_arm + forearm) / r and may be at most 8 limb radii; the message
  // gives the least r that is fine enough, computed here from the limb independently.
  ps = {};
  const int r_min = static_cast<int>(std::ceil((m.upper_arm() + m.forearm()) / (8 * m.radius) - 1e-9));
  ps.r = r_min - 1;
  EXPECT_NE(refused(ps).find("(r >= " + std::to_string(r_min) + ")"), std::string::npos) << refused(ps);
  ps.r = r_min;
  EXPECT_EQ(check_planner_settings(m, ps).find("planner.r"), std::string::npos)
      << "r_min itself is fine enough (so coarse a lattice needs a smaller h, which is said apart): " << check_planner_settings(m, ps);
  // h above the monotone bound of eq. 19's explicit step (wave.hpp): refused just above it,
  // accepted at it, for the bound as max_monotone_h gives it with the lattice's γ.
  ps = {};
  const Lattice lat(m, LatticeSpec{Space::H3, default_r(Space::H3), ps.K, 0.0});
  const double h_max = max_monotone_h(ps.stencil, ps.d0, lat.gamma(), true);
  ps.h = h_max * 1.001;
  EXPECT_NE(refused(ps).find("planner.h: expected at most the monotone bound"), std::string::npos) << refused(ps);
  ps.h = h_max;
  EXPECT_EQ(check_planner_settings(m, ps), "");
  // A limb that is not one: said first, as the limb's own check says it.
  LimbModel bad = m;
  bad.length[1] = -1;
  EXPECT_NE(check_planner_settings(bad, PlannerSettings{}).find("limb: forearm length must be > 0"), std::string::npos);
}

TEST(GcmPlanner, APathFromPastTheShouldersCutStaysOnTheStartsTurn) {
  // The motors can push the shoulder a little past its ±180° limit (a joint limit is not a wall in
  // Bullet). The path begins at the IK of the start wrist, whose shoulder lies in (−π, π]: without
  // re-anchoring it began 2π away from the joint, and the limb was commanded a whole turn the long
  // way round (dodge trial 84 of seed 1 swung 0.97 m off its path). Every point must stay on the
  // start's turn, so the first one is the start itself.
  PlannerSettings ps;
  GcmPlanner planner(LimbModel{}, ps);
  for (const double past : {0.0, 0.02, -0.02}) {
    const double s0 = past >= 0 ? -kPi - past : kPi - past;  // just past −π, at −π, just past +π
    const JointVec q0 = joints({s0, deg2rad(100), 0.0});
    // A ball falling in front of the limb, which points left: the plan moves (a path, not holding).
    const std::vector<Object> objects{falling_ball(Vec2(-0.45, 0.35))};
    const Plan p = planner.plan(q0, objects, 9.81, 0.6, -1.0);
    ASSERT_TRUE(p.ok()) << past << ": " << p.reason;
    ASSERT_GT(p.trajectory.points.size(), 2u);
    EXPECT_NEAR(p.trajectory.points.front().q[0], s0, 1e-6) << "start shoulder " << s0;
    // Consecutive points differ by what one straight handspace segment turns the shoulder (a cut
    // path's segments span tenths of a radian); a crossing of the cut would be a step of ≈ 2π.
    for (size_t i = 1; i < p.trajectory.points.size(); ++i)
      EXPECT_LT(std::abs(p.trajectory.points[i].q[0] - p.trajectory.points[i - 1].q[0]), 1.0) << "a jump at point " << i;
    JointVec q, qd;
    p.trajectory.sample(0.0, q, qd);
    EXPECT_NEAR(q[0], s0, 1e-6);
  }
}

TEST(Gcm, H4PlansATimedCollisionFreePathThatMeetsTheBall) {
  // The whole planner on the handspace H4 of a 4-segment limb (palm + finger): wave, effective
  // target, descent of G over the cells, eq.-17 timing with one γ0 per distal joint. Executed
  // against the predicted ball every 0.25 ms with the true limb radius and no margins.
  const LimbModel m = default_limb(4);
  PlannerSettings ps;
  ps.space = Space::H4;
  ps.K = 12;
  ps.K_distal = 12;
  GcmPlanner pl(m, ps);
  const Fig2 f2;
  JointVec q0(4);
  q0 << f2.q0[0], f2.q0[1], f2.q0[2], 0.3;
  const Plan p = pl.plan(q0, f2.objects, 9.81, f2.horizon);
  ASSERT_TRUE(p.ok()) << p.reason;
  const Trajectory& tr = p.trajectory;
  std::printf("[ H4       ] %zu cells, build %.0f ms, %d steps, contact at %.3f s, %zu points\n", pl.lattice().count_open(),
              p.info.build_ms, p.info.steps, tr.contact_time, tr.points.size());
  for (const PathPoint& pt : tr.points) ASSERT_TRUE(within_limits(m, pt.q, 1e-9));
  const Execution e = execute(m, tr, f2.objects, tr.contact_time + 0.05);
  EXPECT_EQ(e.forbidden, 0) << "forbidden contacts along the way (true radius, no margin)";
  // Within what the map resolves, as for H3 (Gcm.TrajectoriesPassKinematicValidation): one cell of
  // front travel plus a wave step late, two cells plus a step early.
  const double step_s = pl.config().h * p.info.map.seconds_per_tau(), cell_s = pl.lattice().cell_m() / m.c;
  ASSERT_GE(e.first_target, 0) << "the path never meets the ball";
  EXPECT_LE(e.first_target, tr.contact_time + cell_s + step_s);
  EXPECT_GE(e.first_target, tr.contact_time - 2 * cell_s - step_s);
  // Eq. (17) with both distal joints, ‖ẋ_h‖² + γ0_2 q̇_2² + γ0_3 q̇_3² ≤ c², sampled every ms
  // (5 %: the finite difference over a sample of the path's IK, as for H3).
  JointVec qa, qb, qd;
  double vmax = 0;
  for (int k = 1; k * 1e-3 <= tr.contact_time; ++k) {
    tr.sample((k - 1) * 1e-3, qa, qd);
    tr.sample(k * 1e-3, qb, qd);
    const LimbPose a = forward_kinematics(m, qa), b = forward_kinematics(m, qb);
    double s2 = (b.wrist - a.wrist).squaredNorm();
    for (int j = 2; j < 4; ++j) s2 += m.gamma0[static_cast<size_t>(j)] * (qb[j] - qa[j]) * (qb[j] - qa[j]);
    vmax = std::max(vmax, std::sqrt(s2) / 1e-3);
  }
  EXPECT_LE(vmax, 1.05 * m.c) << "eq. (17) speed bound";
  EXPECT_GT(vmax, 0.5 * m.c) << "a path that crawls proves little about the bound";
}
