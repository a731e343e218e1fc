#include "gcm_internal.hpp"

#include "wave_kernel.hpp"
#include "limbwave/waiting.hpp"
#include "limbwave/geometry2d.hpp"
#include "limbwave/limb_dynamics.hpp"
#include "limbwave/prediction.hpp"
#include "limbwave/wave.hpp"

#include <algorithm>
#include <functional>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <map>
#include <mutex>
#include <tuple>
#include <stdexcept>
#include <atomic>
#include <thread>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace limbwave {

const char* stop_reason_name(StopReason s) {
  switch (s) {
    case StopReason::horizon: return "horizon";
    case StopReason::front_died: return "front died out";
    case StopReason::covered: return "lattice covered";
    case StopReason::step_limit: return "step limit";
  }
  return "?";
}

const char* plan_status_name(PlanStatus s) {
  switch (s) {
    case PlanStatus::ok: return "ok";
    case PlanStatus::no_target: return "no effective target";
    case PlanStatus::start_invalid: return "start outside the handspace";
    case PlanStatus::refuge: return "no target: waiting in a refuge";
  }
  return "?";
}

LatticeSpec lattice_spec(const PlannerSettings& ps) {
  return {ps.space, ps.r > 0 ? ps.r : default_r(ps.space), ps.K, ps.alpha_star, ps.K_distal};
}

// Extended mode re-opens cells of effective obstacles this often (s of the wave's real time) when
// the object has left them, so the front can follow a bar that sweeps past; one planning time
// step of the default h, so the front waits at most a step longer than the object stays.
constexpr double kReopenDt = 0.0025;

WaveConfig wave_config(const PlannerSettings& ps, const Lattice& lat) {
  WaveConfig c;
  c.stencil = ps.stencil;
  c.d0 = ps.d0;
  c.h = ps.h;
  c.u_th = ps.u_th;
  c.gamma = lat.gamma();
  c.start_radius = ps.start_radius;
  if (ps.mode == PlanMode::extended) c.reopen_dt = kReopenDt;
  return c;
}

namespace {

// fit_time_map's line fit on H4, H5: b against the metric distance in x cells (one level of axis a
// is 1/√γ_a cells of x travel) over 10..45 cells, of the cells whose straight line to the start
// stays open; {v, τ0}, or the radial calibration's with fewer than 100 such cells.
std::pair<double, double> fit_line_n(const Lattice& lat, const GcmData& ws, const FrontCalibration& cal, const Vec2& x0,
                                     const JointVec& d0) {
  const int nd = lat.distal_axes();
  const Lattice::GridN g0 = lat.to_grid_n(x0, d0);
  const size_t ps = lat.plane_size();
  double sd = 0, sb = 0, sdd = 0, sdb = 0, n = 0;
  for (size_t idx = 0; idx < lat.size(); idx += 3) {
    if (!lat.open()[idx] || !std::isfinite(ws.b[idx]) || (ws.flag[idx] & kCellSource)) continue;
    Lattice::GridN g = Lattice::GridN::Zero();
    g[0] = double(idx % lat.nx());
    g[1] = double((idx % ps) / lat.nx());
    for (int a = 0; a < nd; ++a) g[2 + a] = double(lat.level_of(idx / ps, a) + 1);
    const Lattice::GridN dg = g - g0;
    double d2 = dg[0] * dg[0] + dg[1] * dg[1];
    for (int a = 0; a < nd; ++a) d2 += dg[2 + a] * dg[2 + a] / lat.gamma(a);
    const double d = std::sqrt(d2);
    if (d < 10 || d > 45) continue;
    bool clear = true;
    for (double t = 0.05; t < 1.0 && clear; t += 0.5 / d) {
      const Lattice::GridN q = g0 + t * dg;
      size_t kp = 0;
      for (int a = 0; a < nd; ++a) kp += static_cast<size_t>(std::lround(q[2 + a])) * lat.level_stride(a);
      clear = lat.open()[(kp * lat.ny() + std::lround(q[1])) * lat.nx() + std::lround(q[0])] != 0;
    }
    if (!clear) continue;
    sd += d;
    sb += ws.b[idx];
    sdd += d * d;
    sdb += d * ws.b[idx];
    n += 1;
  }
  if (n <= 100) return {cal.v_radial, cal.tau_offset};
  const double slope = (n * sdb - sd * sb) / (n * sdd - sd * sd);
  return {1.0 / slope, (sb - slope * sd) / n};
}

}  // namespace

std::pair<double, double> fit_time_map(const Lattice& lat, const WaveConfig& cfg, const FrontCalibration& cal) {
  static std::mutex mu;
  static std::map<std::string, std::pair<double, double>> cache;
  const LimbModel& m = lat.model();
  std::ostringstream key;
  key.precision(17);
  key << cal.key << " r=" << lat.r() << " K=" << lat.levels() << " cell=" << lat.cell_m() << " da=" << lat.dalpha();
  for (int a = 1; a < lat.distal_axes(); ++a) key << " K" << a << "=" << lat.levels(a) << " da" << a << "=" << lat.dalpha(a) << " g" << a << "=" << lat.gamma(a);
  if (lat.distal_axes() > 1) key << " " << space_name(lat.spec().space);
  {
    std::lock_guard<std::mutex> lock(mu);
    if (auto it = cache.find(key.str()); it != cache.end()) return it->second;
  }
  // A reference start in the middle of J, half way out, where the most open cells surround it.
  const double a0 = lat.h3() ? 0.5 * (m.wrist().lo + m.wrist().hi) : lat.spec().alpha_star;
  const double rad = 0.5 * (m.reach_min() + m.reach_max());
  Vec2 best(rad, 0.0);
  size_t best_open = 0;
  for (int k = 0; k < 16; ++k) {
    const Vec2 x(rad * std::cos(k * kPi / 8), rad * std::sin(k * kPi / 8));
    const size_t c = lat.nearest(x, a0);
    if (c == Lattice::npos || !lat.open()[c]) continue;
    size_t n = 0;
    for (int dj = -12; dj <= 12; dj += 3)
      for (int di = -12; di <= 12; di += 3) n += lat.open()[c + static_cast<long>(dj) * lat.stride_y() + di];
    if (n > best_open) {
      best_open = n;
      best = x;
    }
  }
  const int nd = lat.distal_axes();
  JointVec dmid = JointVec::Zero(nd > 1 ? nd : 0);  // H4, H5: every distal joint mid-range
  for (int a = 0; a < (nd > 1 ? nd : 0); ++a) dmid[a] = 0.5 * (m.limits[static_cast<size_t>(a + 2)].lo + m.limits[static_cast<size_t>(a + 2)].hi);
  GcmData ws(lat, 1);
  Object far;
  far.role = Role::target;
  far.motion.position = Vec2(1e6, 1e6);  // never touched, never lost: keeps the wave running
  ExtendedObjects ext(m, {far}, 0.0, {});
  WaveConfig c = cfg;
  c.map_v = 0;
  GcmInput in;
  in.xh0 = best;
  in.alpha0 = a0;
  in.distal0 = dmid;
  in.horizon = 1e9;
  in.max_steps = static_cast<int>(60.0 / (cal.v_radial * cfg.h)) + 50;  // the front past 45 cells
  build_gcm(lat, c, cal, in, ext, ws);
  if (nd > 1) {
    const std::pair<double, double> fit = fit_line_n(lat, ws, cal, best, dmid);
    std::lock_guard<std::mutex> lock(mu);
    return cache.emplace(key.str(), fit).first->second;
  }
  const Vec3 g0 = lat.to_grid(best, a0);
  const double ge = lat.h3() ? cal.gamma_model : 0.0;
  std::vector<double> D, B;
  const size_t ps = lat.plane_size();
  for (size_t idx = 0; idx < lat.size(); idx += 3) {  // a third of the cells is plenty for a line fit
    if (!lat.open()[idx] || !std::isfinite(ws.b[idx]) || (ws.flag[idx] & kCellSource)) continue;
    const Vec3 g(double(idx % lat.nx()), double((idx % ps) / lat.nx()), double(idx / ps));
    const Vec3 dg = g - g0;
    // Metric distance in x cells: one α level is 1/√γ cells of x travel (eq. 17 with eq. 20).
    const double d = std::sqrt(dg.x() * dg.x() + dg.y() * dg.y() + (ge > 0 ? dg.z() * dg.z() / ge : 0.0));
    if (d < 10 || d > 45) continue;
    bool clear = true;
    for (double s = 0.05; s < 1.0 && clear; s += 0.5 / d) {
      const Vec3 p = g0 + s * dg;
      const size_t n = (static_cast<size_t>(std::lround(p.z())) * lat.ny() + std::lround(p.y())) * lat.nx() + std::lround(p.x());
      clear = lat.open()[n] != 0;
    }
    if (!clear) continue;
    D.push_back(d);
    B.push_back(ws.b[idx]);
  }
  std::pair<double, double> fit{cal.v_radial, cal.tau_offset};
  if (D.size() > 100) {
    double sd = 0, sb = 0, sdd = 0, sdb = 0;
    const double n = static_cast<double>(D.size());
    for (size_t i = 0; i < D.size(); ++i) {
      sd += D[i];
      sb += B[i];
      sdd += D[i] * D[i];
      sdb += D[i] * B[i];
    }
    const double slope = (n * sdb - sd * sb) / (n * sdd - sd * sd);
    fit = {1.0 / slope, (sb - slope * sd) / n};
  }
  std::lock_guard<std::mutex> lock(mu);
  return cache.emplace(key.str(), fit).first->second;
}

std::string check_planner_settings(const LimbModel& model, const PlannerSettings& ps) {
  std::ostringstream o;
  const auto bad = [&o](const char* key, const std::string& expected, double got) {
    o << (o.tellp() > 0 ? "; " : "") << "planner." << key << ": expected " << expected << ", got " << got;
  };
  if (const std::string why = model.check(); !why.empty()) {
    o << "limb: " << why;
    return o.str();  // nothing below is meaningful without a limb
  }
  const int nd = space_distal_axes(ps.space);
  const bool h3 = nd >= 1;  // H3 and up: the wrist angle is a lattice axis
  if (model.segments != space_segments(ps.space)) {
    o << (o.tellp() > 0 ? "; " : "") << "planner.space: expected " << (model.segments == 3 ? "H2 or H3" : model.segments == 4 ? "H4" : model.segments == 5 ? "H5" : "a handspace")
      << " for a limb of " << model.segments << " segments, got " << space_name(ps.space);
    return o.str();
  }
  if (!(ps.r == 0 || ps.r >= 2)) bad("r", "0 (the default) or >= 2 cells", ps.r);
  if (nd > 1 && !(ps.K_distal == 0 || ps.K_distal >= 2)) bad("K_distal", "0 (= K) or >= 2 levels per distal joint", ps.K_distal);
  if (h3 && ps.K < 2) bad("K", ">= 2 wrist levels in H3", ps.K);
  if (h3 && !(model.wrist().width() > 0)) bad("space", "H2 for a limb whose wrist range has no width (its width)", model.wrist().width());
  if (!h3 && !model.wrist().contains(ps.alpha_star, 1e-12))
    bad("alpha_star", "a rigid-wrist angle within the wrist limits [" + std::to_string(model.wrist().lo) + ", " +
                          std::to_string(model.wrist().hi) + "] rad",
        ps.alpha_star);
  if (!(ps.d0 > 0)) bad("d0", "> 0", ps.d0);
  if (!(ps.u_th > 0 && ps.u_th < 1)) bad("u_th", "a threshold in (0, 1)", ps.u_th);
  if (!(ps.start_radius > 0)) bad("start_radius", "> 0 cells", ps.start_radius);
  if (!(ps.threads >= 1 && ps.threads <= kMaxPlannerThreads)) bad("threads", "1 to " + std::to_string(kMaxPlannerThreads), ps.threads);
  if (!(ps.obstacle_margin >= 0)) bad("obstacle_margin", ">= 0 m", ps.obstacle_margin);
  if (!(ps.target_margin >= 0)) bad("target_margin", ">= 0 m", ps.target_margin);
  if (!(ps.time_slack >= 0)) bad("time_slack", ">= 0 s", ps.time_slack);
  if (ps.r == 0 || ps.r >= 2) {
    const int r = ps.r ? ps.r : default_r(ps.space);
    const double cell = (model.upper_arm() + model.forearm()) / r;
    if (!(cell <= 8 * model.radius * (1 + 1e-12)))
      bad("r", "a lattice fine enough for the limb, a cell of at most 8 limb radii (r >= " +
                   std::to_string(static_cast<int>(std::ceil((model.upper_arm() + model.forearm()) / (8 * model.radius) - 1e-9))) + ")",
          ps.r);
    if (!(ps.h > 0)) {
      bad("h", "> 0", ps.h);
    } else if (ps.d0 > 0 && (!h3 || (ps.K >= 2 && model.wrist().width() > 0))) {
      const double dalpha = h3 ? model.wrist().width() / ps.K : 0.0;
      const double gamma = h3 ? cell * cell / (model.wrist_gamma0() * dalpha * dalpha) : 0.0;  // Lattice::gamma()
      double h_max = max_monotone_h(ps.stencil, ps.d0, gamma, h3);
      if (nd > 1) {  // one γ per distal axis (Lattice::gamma(a))
        std::vector<double> gs{gamma};
        const int Kd = ps.K_distal > 0 ? ps.K_distal : ps.K;
        for (int a = 1; a < nd; ++a) {
          const double da = model.limits[static_cast<size_t>(a + 2)].width() / Kd;
          gs.push_back(da > 0 ? cell * cell / (model.gamma0[static_cast<size_t>(a + 2)] * da * da) : 0.0);
        }
        h_max = max_monotone_h(ps.stencil, ps.d0, gs);
      }
      if (!(ps.h <= h_max * (1 + 1e-12)))
        bad("h", "at most the monotone bound " + std::to_string(h_max) + " (above it u leaves [0, 1] and the fronts arrive at the wrong times)",
            ps.h);
    }
  }
  return o.str();
}

namespace {
const PlannerSettings& usable(const LimbModel& model, const PlannerSettings& ps) {
  if (const std::string why = check_planner_settings(model, ps); !why.empty()) throw std::invalid_argument("GcmPlanner: " + why);
  return ps;
}
}  // namespace

GcmModel::GcmModel(const LimbModel& limb, const PlannerSettings& ps)
    : limb_(limb), ps_(usable(limb, ps)), lat_(limb, lattice_spec(ps)), cfg_(wave_config(ps, lat_)),
      cal_(&calibrate_front(cfg_, lat_.h3(), lat_.gamma())) {
  if (lat_.h3()) {
    std::tie(cfg_.map_v, cfg_.map_tau0) = fit_time_map(lat_, cfg_, *cal_);
  } else {
    cfg_.map_v = cal_->v_radial;
    cfg_.map_tau0 = cal_->tau_offset;
  }
}

GcmData::GcmData(const GcmModel& model) : GcmData(model.lattice(), model.settings().threads) {}

namespace {

// The stages of plan_gcm after the wave: descents from the targets the front met, a late
// target to wait for, and the reason and refuge when there is none.
constexpr size_t kTargetTries = 64;       // effective targets an extended plan tries, best first
constexpr double kReachTolerance = 0.005;  // m: a checked path's reach towards the target
constexpr double kContactSlack = 0.01;     // s: a checked path may meet the target this much late
constexpr double kMaxReachIn = 0.02;       // m: the farthest reach_into_target() moves a path's end

struct PlanStages {
  const LimbModel& model;
  const Lattice& lat;
  GcmData& ws;
  const PlannerSettings& ps;
  Plan& p;
  const JointVec& q0;
  const LimbPose& pose0;
  const double alpha0;
  ExtendedObjects& ext;   // the objects as the front checked them
  ExtendedObjects& vext;  // the path check's objects (see make_path_check)
  std::vector<uint8_t>& wait_done;
  const PathTiming timing;       // how every path is timed
  std::string first_rejection;  // describe_rejection() of the first refused path
  static constexpr double kDwell = 0.005;  // s: a step of the path this much slower than c is a wait

  using Clock = std::chrono::steady_clock;
  static double ms_since(Clock::time_point a) { return std::chrono::duration<double, std::milli>(Clock::now() - a).count(); }

  // The path as it will be executed: its first forbidden contact and its first target contact,
  // until its planned contact time plus kContactSlack.
  PathCheck check(const Trajectory& t) const {
    return check_path(model, t, vext, 0.0, t.contact_time + kContactSlack, WaitOptions{}.dt);
  }
  // Safe: nothing it must not touch before the target (or at all, when it never meets it).
  static bool safe(const PathCheck& c) { return !(c.forbidden < c.target); }
  // Whether the path, as it will be executed, touches the target before anything it must not.
  bool catches(const Trajectory& t) const { return safe(check(t)); }

  // What the first refused path touches, when, and whether the path was waiting there: the descent
  // is timed by the front (b of eq. 21), so where the front stalled behind an effective obstacle
  // the path dwells between two of its points, in cells the front tested only at the instant it
  // passed them.
  std::string describe_rejection(const Trajectory& t, const PathCheck& pc) const {
    JointVec q, qd;
    t.sample(pc.forbidden, q, qd);
    vext.set_time(pc.forbidden);
    const LimbPose lp = forward_kinematics(model, q);
    const bool arm = vext.arm_touch(lp.elbow, lp.wrist) != -1;
    const std::vector<Object>& objs = vext.objects();
    const std::string what = pc.object >= 0 && pc.object < static_cast<int>(objs.size()) ? "'" + objs[pc.object].name + "'" : "the ground";
    std::ostringstream o;
    o.precision(3);
    o << std::fixed << "the first touches " << what << (arm ? " with the arm" : " with the hand") << " at t = " << pc.forbidden << " s";
    size_t k = 0;
    while (k + 2 < t.points.size() && t.points[k + 1].t <= pc.forbidden) ++k;
    const PathPoint &a = t.points[k], &b = t.points[k + 1];
    const double run = eq17_length(model, a, b, lat.h3()) / model.c;
    if (b.t - a.t > std::max(kDwell, 2 * run))
      o << ", while it waits from t = " << a.t << " to " << b.t << " s where the front stalled";
    return o.str();
  }

  // The targets the front met, best first; a descent can fail from one (a local minimum of G next
  // to Ω), so the next ones are tried. `rejected`: descents whose path the check refused. A path
  // timed by the limb's dynamics is slower than the front that found it and may reach its cell
  // after the target has left: the first safe one that does not meet the target is kept, and the
  // next targets are tried for one that does; the kept one is taken when none does (it still goes
  // towards the ball, and is re-planned on the way).
  Trajectory descend_targets(bool extended, int& rejected) {
    Trajectory tr, late;
    std::vector<double> front_t;
    const auto take = [&](Trajectory& t, const PathCheck& c) {  // a safe path: whether to stop looking
      if (!timing.dynamic || c.catches()) return true;
      if (late.points.empty()) late = std::move(t);
      return false;
    };
    for (const size_t c : rank_targets(lat, ws, ps, q0, extended ? kTargetTries : 1)) {
      tr = descend(lat, ws, p.info, c, pose0.wrist, alpha0, extended ? &front_t : nullptr, timing);
      if (tr.points.empty()) continue;
      if (!extended) break;
      // The descent can wander along the rim of Ω and take longer than the front did (eq. 17
      // retiming then makes the contact late): its detours cut, when the cut path is safe too.
      const auto free_at = [&](const JointVec& q, double t) {
        vext.set_time(t);
        return vext.classify(forward_kinematics(model, q)).cls != CellClass::obstacle;
      };
      Trajectory cut = shortcut(lat, ws, tr, front_t, free_at);
      // shortcut() times the cut path by eq. 17 alone; the dynamics apply to it too.
      if (timing.dynamic) retime(cut, model, lat.h3(), timing);
      if (cut.contact_time < tr.contact_time - 1e-9) {
        const PathCheck cc = check(cut);
        if (safe(cc) && take(cut, cc)) {
          tr = std::move(cut);
          break;
        }
      }
      const PathCheck pc = check(tr);
      if (safe(pc)) {
        if (take(tr, pc)) break;
        tr = Trajectory{};
        continue;
      }
      if (rejected == 0) first_rejection = describe_rejection(tr, pc);
      tr = Trajectory{};
      ++rejected;
    }
    if (tr.points.empty() && !late.points.empty()) tr = std::move(late);
    return tr;
  }

  // The path's check meets the target within kReachTolerance (the path ends at a cell centre, and
  // retiming delays it past the instant the front met the ball there), so the hand may pass a few
  // mm from the ball and never touch it. `exact` poses the objects with the planner's own target
  // margin: when the hand does not truly touch the target before anything forbidden, the end of
  // the path (with its wait there) is moved towards the ball by the gap plus kReachTolerance, aimed
  // at where the ball is when the hand arrives and a few ms later (a falling ball moves on while
  // the hand reaches in), retimed, and taken when it then truly touches the target first. H2, H3.
  void reach_into_target(Trajectory& tr, ExtendedObjects& exact) const {
    if (tr.points.size() < 2 || tr.target_object < 0) return;
    const auto check_exact = [&](const Trajectory& t) {
      return check_path(model, t, exact, 0.0, t.contact_time + kContactSlack, WaitOptions{}.dt);
    };
    if (check_exact(tr).catches()) return;
    const PathPoint end = tr.points.back();
    size_t first = tr.points.size() - 1;  // the end and its wait: the points where the path stays
    while (first > 0 && (tr.points[first - 1].xh - end.xh).norm() < 1e-9 && tr.points[first - 1].alpha == end.alpha) --first;
    const IkResult ik = inverse_kinematics(model, end.xh, end.alpha);
    if (!ik.ok()) return;
    const LimbPose lp = forward_kinematics(model, ik.q);
    const double reach = model.radius + exact.options().target_margin;
    for (const double lead : {0.0, 0.005, 0.01, 0.02}) {
      exact.set_time(tr.points[first].t + lead);
      if (!exact.present(tr.target_object)) break;
      const PlacedShape& ball = exact.placed(tr.target_object);
      const double gap = segment_shape_distance(lp.wrist, lp.tip, ball) - reach;
      const Vec2 to = ball.center - closest_on_segment(ball.center, lp.wrist, lp.tip);
      const double shift = std::max(gap, 0.0) + kReachTolerance;
      if (!(to.norm() > 1e-9) || shift > kMaxReachIn) continue;
      Trajectory moved = tr;
      bool ok = true;
      for (size_t i = first; i < moved.points.size() && ok; ++i) {
        PathPoint& pt = moved.points[i];
        pt.xh += shift * to.normalized();
        const IkResult r = inverse_kinematics(model, pt.xh, pt.alpha);
        ok = r.ok();
        pt.q = r.q;
      }
      if (!ok) continue;
      retime(moved, model, lat.h3(), timing);
      if (check_exact(moved).catches() && safe(check(moved))) {
        tr = std::move(moved);
        return;
      }
    }
  }

  // A target that comes, earlier than any the front met, to a cell the front already passed: the
  // limb goes there along the descent of G and waits. Replaces tr when one is found.
  void late_target(Trajectory& tr, double t_stop) {
    const double limit = tr.points.empty() ? t_stop : tr.contact_time;
    Trajectory wait;
    const auto accept = [&](const LateTarget& lt) {
      Trajectory w = descend(lat, ws, p.info, lt.cell, pose0.wrist, alpha0, nullptr, timing);
      if (w.points.empty() || !(w.points.back().t < lt.contact)) return false;
      PathPoint hold = w.points.back();
      hold.t = lt.contact;
      w.points.push_back(hold);
      w.contact_time = lt.contact;
      w.target_object = lt.object;
      if (!catches(w)) return false;
      wait = std::move(w);
      return true;
    };
    const auto w0 = Clock::now();
    const LateTarget lt = find_late_target(lat, ws, p.info, ext, limit, WaitOptions{}, wait_done, accept);
    p.late_ms = ms_since(w0);
    p.late_checked = lt.verified;
    if (lt.cell != Lattice::npos) {
      tr = std::move(wait);
      p.late = true;
      p.wait_from = lt.arrival;
    }
  }

  std::string no_target_reason(int rejected) const {
    std::ostringstream why;
    why << "the wave met no target before it stopped (" << stop_reason_name(p.info.stop) << " at t = " << p.info.map.t(p.info.tau_end)
        << " s; " << p.info.n_target << " effective-target and " << p.info.n_obstacle << " effective-obstacle cells)";
    if (p.info.n_target > 0)
      why << (rejected > 0 ? "; every path from its targets, played at its real times, touches an obstacle or a ball on the arm before the "
                             "target (" + std::to_string(rejected) + " checked)"
                           : std::string("; no descent of G from its targets reached the start"));
    if (rejected > 0 && !first_rejection.empty()) {
      std::string r = why.str();
      r.insert(r.size() - 1, "; " + first_rejection);  // inside the closing parenthesis
      return r;
    }
    return why.str();
  }

  // No target: where to wait. The start cell counts (holding still), reached at 0; a refuge's path
  // must be clear until it gets there (its stay there is checked by find_refuge).
  void refuge(double t_stop) {
    Trajectory to_refuge;
    const auto accept = [&](const Refuge& rf) {
      Trajectory w;
      if (rf.cell == p.info.start_cell) {
        w.model = model;
        PathPoint p0;
        p0.xh = pose0.wrist;
        p0.alpha = alpha0;
        p0.q = q0;
        w.points.push_back(p0);
      } else {
        w = descend(lat, ws, p.info, rf.cell, pose0.wrist, alpha0, nullptr, timing);
        if (w.points.empty()) return false;
        if (check_path(model, w, vext, 0.0, w.duration(), WaitOptions{}.dt).forbidden < w.duration() + 1e-9) return false;
      }
      w.target_object = -1;
      to_refuge = std::move(w);
      return true;
    };
    const auto w0 = Clock::now();
    const Refuge rf = find_refuge(lat, ws, p.info, ext, t_stop, p.info.start_cell, WaitOptions{}, accept);
    p.refuge_ms = ms_since(w0);
    if (rf.cell == Lattice::npos) return;
    p.trajectory = std::move(to_refuge);
    p.clear_until = rf.clear_until;
    p.status = PlanStatus::refuge;
    p.reason += rf.cell == p.info.start_cell ? "; holding still is the safest" : "; moving to a refuge";
    if (rf.clear_until < t_stop) p.reason += " (clear until t = " + std::to_string(rf.clear_until) + " s only)";
  }
};

// The path's shoulder angles on the same turn as the start's: the path begins at the IK of the
// start wrist, with the shoulder in (−π, π], and a limb that the motors pushed a little past the
// ±π cut (a joint limit is not a wall in Bullet) would otherwise be commanded to the other side of
// the cut — a swing of a whole turn the long way round. Every point moves by the same 2πk.
void same_turn_as(const JointVec& q0, Trajectory& tr) {
  if (tr.points.empty()) return;
  const double k = std::round((q0[0] - tr.points.front().q[0]) / (2 * kPi));
  if (k == 0) return;
  for (PathPoint& pt : tr.points) pt.q[0] += 2 * kPi * k;
}

}  // namespace

Plan plan_gcm(const GcmModel& gm, GcmData& data, const JointVec& q0, const std::vector<Object>& objects, double gravity,
              double horizon, double ground_z, const GcmOptions& opt) {
  const LimbModel& model = gm.limb();
  const PlannerSettings& ps = gm.settings();
  const Lattice& lat = gm.lattice();
  Plan p;
  const LimbPose pose0 = forward_kinematics(model, q0);
  const double alpha0 = lat.h3() ? q0[2] : ps.alpha_star;
  ExtendedOptions eo;
  eo.obstacle_margin = 0.0;
  eo.target_margin = ps.target_margin;
  eo.ground_z = ground_z;
  eo.time_slack = ps.time_slack;
  // A limb that starts closer to an obstacle than the planning margin would find every cell
  // around the start frozen and could not move at all: keep half of the clearance it has instead.
  ExtendedObjects probe(model, objects, gravity, eo);
  const double clear = probe.clearance(pose0);
  eo.obstacle_margin = std::min(ps.obstacle_margin, 0.5 * clear);
  if (clear <= 0.0) eo.time_slack = 0.0;  // already inside a fast object's allowance: plan without it
  ExtendedObjects ext(model, objects, gravity, eo);
  p.margin_used = eo.obstacle_margin;
  GcmInput in;
  in.xh0 = pose0.wrist;
  in.alpha0 = alpha0;
  if (lat.distal_axes() > 1) in.distal0 = q0.tail(lat.distal_axes());
  in.horizon = horizon;
  GcmOptions o = opt;
  o.threads = std::max(o.threads, ps.threads);
  p.info = build_gcm(lat, gm.config(), gm.calibration(), in, ext, data, o);
  if (p.info.start_cell == Lattice::npos) {
    p.status = PlanStatus::start_invalid;
    p.reason = "the start configuration is not an open lattice cell: " + lat.why_closed(pose0.wrist, alpha0);
    return p;
  }
  const bool extended = ps.mode == PlanMode::extended;
  // Extended mode descends only through cells with a path of ever earlier b to the start: next to
  // cells that froze in the band before crossing u_th, a cell can excite itself (f > 0 above 0.1)
  // and cross earlier than every open neighbour — a pit the descent cannot leave.
  if (extended) mark_descendable(lat, data);
  // Extended mode checks every candidate path as it will be executed, at its retimed times (eq. 17
  // retiming can only delay a path), and rejects one that touches an obstacle or a non-target ball
  // before it touches the target: a front that leaked through a thin band of Ω (cells freeze in
  // [0.4, 0.7] after exciting their neighbours) gives targets behind it arrival times that the
  // path around the band cannot keep. Only safety is checked — a path that is merely late still
  // goes towards the ball and is re-planned on the way (rejecting late paths too lost more catches
  // than it saved in the measurements of plugin/README.md). The check uses half the planning
  // margin and speed allowance (the front checked the cells with them) and a 5 mm reach towards
  // the target (the path ends at a cell centre, a few mm short).
  ExtendedOptions vo = eo;
  vo.obstacle_margin = 0.5 * eo.obstacle_margin;
  vo.time_slack = 0.5 * eo.time_slack;
  vo.target_margin = eo.target_margin + kReachTolerance;
  ExtendedObjects vext(model, objects, gravity, vo);
  PathTiming timing = opt.timing;
  timing.gravity = gravity;
  PlanStages st{model, lat, data, ps, p, q0, pose0, alpha0, ext, vext, GcmDataAccess::solver(data).wait_done, timing, {}};
  const auto w0 = PlanStages::Clock::now();
  int rejected = 0;
  Trajectory tr = st.descend_targets(extended, rejected);
  p.descend_ms = PlanStages::ms_since(w0);
  const double t_stop = horizon;
  if (extended && (tr.points.empty() || ps.policy == TargetPolicy::earliest)) st.late_target(tr, t_stop);
  if (extended && !tr.points.empty() && lat.distal_axes() <= 1) {  // H2, H3 (reach_into_target moves x_h at fixed α)
    ExtendedOptions xo = vo;  // the path check's objects with the planner's own reach to the target
    xo.target_margin = eo.target_margin;
    ExtendedObjects exact(model, objects, gravity, xo);
    st.reach_into_target(tr, exact);
  }
  if (!tr.points.empty()) {
    p.trajectory = std::move(tr);
    p.status = PlanStatus::ok;
    same_turn_as(q0, p.trajectory);
    return p;
  }
  p.status = PlanStatus::no_target;
  p.reason = st.no_target_reason(rejected);
  if (extended) st.refuge(t_stop);
  same_turn_as(q0, p.trajectory);
  return p;
}

}  // namespace limbwave
