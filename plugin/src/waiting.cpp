#include "limbwave/waiting.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace limbwave {

namespace {

// A cell the limb can be in from t(b) on: reached, not in Ω, and (when marked) descendable.
bool reached(const GcmData& ws, size_t idx) {
  return (ws.flag[idx] & kCellOpen) && !(ws.flag[idx] & kCellFrozen) && std::isfinite(ws.b[idx]) &&
         (ws.descendable.empty() || (ws.descendable[idx] & kPassageNow));
}

// Levels whose hand may touch a sphere of contact radius rho centred at c from wrist w with
// forearm direction angle fa: the hand [w, w + h·u(φ)] reaches within rho of c iff |φ − ψ| ≤ δ*,
// ψ = arg(c − w), with δ* = asin(rho/d) when the tangent point lies on the hand (d² − rho² ≤ h²),
// else from the tip: |c − w − h·u|² ≤ rho² ⇔ cos δ ≥ (d² + h² − rho²)/(2dh). Widened by half a
// level, so the exact test that follows sees every touching level.
void touching_levels(const Lattice& lat, const Vec2& w, double fa, const Vec2& c, double rho, int& k_lo, int& k_hi) {
  const int K = lat.levels();
  k_lo = 0;
  k_hi = K - 1;
  if (!lat.h3()) return;
  const double h = lat.model().hand();
  const Vec2 v = c - w;
  const double d = v.norm();
  if (d <= rho) return;  // every angle
  double delta;
  if (d * d - rho * rho <= h * h) delta = std::asin(std::min(1.0, rho / d));
  else {
    const double ca = (d * d + h * h - rho * rho) / (2 * d * h);
    if (ca > 1) {
      k_lo = 1;
      k_hi = 0;  // out of reach
      return;
    }
    delta = std::acos(std::max(-1.0, ca));
  }
  const double centre = wrap_angle(std::atan2(v.y(), v.x()) - fa);  // α pointing the hand at c
  const double lo = lat.model().wrist().lo, da = lat.dalpha();
  const double a_lo = centre - delta - da, a_hi = centre + delta + da;
  // J is at most [−π, π]: the interval either lies in it or wraps; clamp the unwrapped one.
  if (a_hi - a_lo >= 2 * kPi) return;
  auto level = [&](double a) { return (a - lo) / da - 0.5; };
  const double f_lo = level(a_lo), f_hi = level(a_hi);
  k_lo = std::max(0, static_cast<int>(std::ceil(f_lo)));
  k_hi = std::min(K - 1, static_cast<int>(std::floor(f_hi)));
  // A wrapped interval (the centre near ±π with a wide J) falls back to every level.
  if (a_lo < -kPi || a_hi > kPi) {
    k_lo = 0;
    k_hi = K - 1;
  }
}

}  // namespace

double clear_until_contact(const Lattice& lat, size_t cell, ExtendedObjects& ext, double t_from, double t_to,
                           const WaitOptions& opt) {
  const LimbPose lp = lat.pose(cell);
  const Vec2 o(0, 0);
  const Aabb2 arm{o.cwiseMin(lp.elbow).cwiseMin(lp.wrist), o.cwiseMax(lp.elbow).cwiseMax(lp.wrist)};
  const long k0 = static_cast<long>(std::ceil(t_from / opt.dt - 1e-9));
  for (long k = k0; k * opt.dt < t_to; ++k) {
    const double t = k * opt.dt;
    ext.set_time(t);
    // Nothing can come near the arm or a hand of any angle before `skip`: jump over those samples.
    const double skip = ext.clear_until(arm);
    if (skip > t) {
      k = std::max(k, static_cast<long>(std::floor(skip / opt.dt - 1e-9)));
      continue;
    }
    if (ext.classify(lp).cls == CellClass::obstacle) return t;
  }
  return t_to;
}

LateTarget find_late_target(const Lattice& lat, const GcmData& ws, const GcmInfo& info, ExtendedObjects& ext,
                            double t_limit, const WaitOptions& opt, std::vector<uint8_t>& done,
                            const std::function<bool(const LateTarget&)>& accept) {
  LateTarget best;
  done.assign(lat.size(), 0);
  const LimbModel& m = lat.model();
  const int r = lat.r(), K = lat.levels();
  const double cell = lat.cell_m();
  const double rho_pad = m.radius + ext.options().target_margin;  // the hand's reach towards a target
  // H4, H5: every distal combination of a column is a candidate (touching_levels prunes the one
  // distal axis of H3), within the reach of the whole distal chain.
  const bool hn = lat.distal_axes() > 1;
  const std::vector<size_t> kps = hn ? lat.distal_levels() : std::vector<size_t>{};
  const double distal_reach = hn ? m.distal_length() : m.hand();
  const double t_end = t_limit;  // beyond the wave's last step too: reached cells stay reachable
  std::vector<int> targets;
  for (size_t i = 0; i < ext.objects().size(); ++i)
    if (ext.objects()[i].role == Role::target) targets.push_back(static_cast<int>(i));
  int verified = 0;
  for (long k = 1; k * opt.dt < t_end; ++k) {
    const double t = k * opt.dt;
    ext.set_time(t);
    if (!ext.target_ahead()) break;
    for (const int ti : targets) {
      if (!ext.present(ti)) continue;
      const PlacedShape& ps = ext.placed(ti);
      const bool sphere = ps.type == ShapeType::sphere;
      const Vec2 c = sphere ? ps.center : 0.5 * (ps.box.lo + ps.box.hi);
      const double R = sphere ? ps.radius : 0.5 * (ps.box.hi - ps.box.lo).norm();
      const double reach = distal_reach + R + rho_pad;
      const int i0 = static_cast<int>(std::floor((c.x() - reach) / cell)), i1 = static_cast<int>(std::ceil((c.x() + reach) / cell));
      const int j0 = static_cast<int>(std::floor((c.y() - reach) / cell)), j1 = static_cast<int>(std::ceil((c.y() + reach) / cell));
      for (int j = std::max(j0, -r); j <= std::min(j1, r); ++j)
        for (int i = std::max(i0, -r); i <= std::min(i1, r); ++i) {
          const size_t p = lat.plane_index(lat.index(i, j, 0));
          const Vec2& w = lat.wrist_at(p);
          if ((w - c).squaredNorm() > reach * reach) continue;
          int klo = 0, khi = hn ? static_cast<int>(kps.size()) - 1 : K - 1;
          if (sphere && !hn) {
            const Vec2 f = w - lat.elbow_at(p);
            touching_levels(lat, w, std::atan2(f.y(), f.x()), c, R + rho_pad, klo, khi);
          }
          for (int kk = klo; kk <= khi; ++kk) {
            const size_t idx = hn ? kps[static_cast<size_t>(kk)] * lat.plane_size() + p : lat.index(i, j, kk);
            if (done[idx] || !reached(ws, idx)) continue;
            const double arrival = info.map.t(ws.b[idx]);
            if (arrival > t) continue;  // the limb cannot be there yet
            const Touch tc = ext.classify(lat.pose(idx));
            if (tc.cls != CellClass::target) continue;
            done[idx] = 1;  // its first contact: a later one has a longer wait, blocked if this is
            if (verified >= opt.max_verified) continue;
            ++verified;
            // The wait [arrival, t) at this cell, with the objects re-posed (ext is restored after).
            const double hit = clear_until_contact(lat, idx, ext, arrival, t, opt);
            ext.set_time(t);
            if (hit < t) continue;
            best = {idx, arrival, t, tc.object, verified};
            if (!accept || accept(best)) return best;
            ext.set_time(t);  // accept() may re-pose the objects
          }
        }
    }
  }
  LateTarget none;
  none.verified = verified;
  return none;
}

Refuge find_refuge(const Lattice& lat, const GcmData& ws, const GcmInfo& info, ExtendedObjects& ext, double t_end,
                   size_t start, const WaitOptions& opt, const std::function<bool(const Refuge&)>& accept) {
  // Candidates in order of arrival (the start first: holding still), each checked from its arrival
  // on; the first that stays clear until t_end is the nearest safe refuge, else the longest clear.
  std::vector<std::pair<double, size_t>> cand;
  if (start != Lattice::npos) cand.emplace_back(0.0, start);
  const int r = lat.r(), K = lat.levels();
  const int sx = std::max(1, opt.refuge_stride_x), sa = std::max(1, opt.refuge_stride_alpha);
  if (lat.distal_axes() > 1) {
    // H4, H5: levels as many x cells apart in the metric of eq. 17 as H3's stride (a level of
    // gcm-h4's axes is 3–5 cells of travel: every other level).
    const int sd = std::max(1, sa / 3);
    for (const size_t kp : lat.distal_levels(sd))
      for (int j = -r; j <= r; j += sx)
        for (int i = -r; i <= r; i += sx) {
          const size_t idx = kp * lat.plane_size() + lat.plane_index(lat.index(i, j, 0));
          if (idx != start && reached(ws, idx)) cand.emplace_back(info.map.t(ws.b[idx]), idx);
        }
  } else {
    for (int k = 0; k < K; k += sa)
      for (int j = -r; j <= r; j += sx)
        for (int i = -r; i <= r; i += sx) {
          const size_t idx = lat.index(i, j, k);
          if (idx != start && reached(ws, idx)) cand.emplace_back(info.map.t(ws.b[idx]), idx);
        }
  }
  // Arrival order; ties as they were inserted (the start first, then by cell index, which is the
  // loop's order). std::sort with that total order, not stable_sort: GCC 12's stable_sort returns its
  // temporary buffer in a way AddressSanitizer reports as an alloc-dealloc mismatch.
  std::sort(cand.begin(), cand.end(), [start](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first < b.first;
    if ((a.second == start) != (b.second == start)) return a.second == start;
    return a.second < b.second;
  });
  Refuge out;
  int checked = 0;
  for (const auto& [arrival, idx] : cand) {
    if (arrival >= t_end || checked++ >= opt.max_refuge_checks) break;
    const double until = clear_until_contact(lat, idx, ext, arrival, t_end, opt);
    if (out.cell != Lattice::npos && !(until - arrival > out.clear_until - out.arrival)) continue;
    const Refuge r{idx, arrival, until};
    if (accept && !accept(r)) continue;
    out = r;
    if (until >= t_end) break;
  }
  return out;
}

PathCheck check_path(const LimbModel& model, const Trajectory& tr, ExtendedObjects& ext, double t_from, double t_to,
                     double dt, double ext_lag) {
  PathCheck out;
  JointVec q, qd;
  for (long k = 0; t_from + k * dt <= t_to + 1e-12; ++k) {
    const double t = t_from + k * dt;
    tr.sample(t, q, qd);
    ext.set_time(t - ext_lag);
    const Touch tc = ext.classify(forward_kinematics(model, q));
    if (tc.cls == CellClass::obstacle) {
      out.forbidden = t;
      out.object = tc.object;
      return out;
    }
    if (tc.cls == CellClass::target) {
      out.target = t;
      out.object = tc.object;
      return out;
    }
  }
  return out;
}

}  // namespace limbwave
