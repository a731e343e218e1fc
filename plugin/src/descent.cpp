// G → timed trajectory: which cells the descent may use (mark_descendable), the targets in the
// policy's order, the descent of G (an interpolated gradient step in H2/H3, cell to cell in H4/H5),
// the shortcut of its detours, and its timing by eq. 17 or by the limb's dynamics.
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

// The length of the handspace segment a → b in the eq.-17 metric √(‖Δx‖² + γ0 Δα²) (Δα = 0 in H2).
// For a limb of 4 or 5 segments planned in H4, H5: √(‖Δx‖² + Σ_k γ0_k Δq_k²) over its distal joints.
double eq17_length(const LimbModel& m, const PathPoint& a, const PathPoint& b, bool h3) {
  if (h3 && m.segments > 3) {
    double s2 = (b.xh - a.xh).squaredNorm();
    for (int k = 2; k < m.segments; ++k) {
      const double d = b.q[k] - a.q[k];
      s2 += m.gamma0[static_cast<size_t>(k)] * d * d;
    }
    return std::sqrt(s2);
  }
  const double da = h3 ? b.alpha - a.alpha : 0.0;
  return std::sqrt((b.xh - a.xh).squaredNorm() + m.wrist_gamma0() * da * da);
}

namespace {

// Multi-linear interpolation of b over the valid corners of the cell box around g (weights
// renormalised over the valid ones), each held until `leave` (b_at); +inf if none is valid.
double field_at(const Lattice& lat, const GcmData& ws, const Vec3& g, double leave) {
  const int dims = lat.h3() ? 3 : 2;
  const int lim[3] = {lat.nx() - 2, lat.ny() - 2, std::max(lat.nz() - 2, 0)};
  int base[3];
  double fr[3];
  for (int a = 0; a < dims; ++a) {
    const double fl = std::floor(g[a]);
    base[a] = std::clamp(static_cast<int>(fl), 0, lim[a]);
    fr[a] = std::clamp(g[a] - base[a], 0.0, 1.0);
  }
  if (dims == 2) { base[2] = 0; fr[2] = 0; }
  double sw = 0, sb = 0;
  for (int c = 0; c < (1 << dims); ++c) {
    const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
    const double w = (di ? fr[0] : 1 - fr[0]) * (dj ? fr[1] : 1 - fr[1]) * (dims == 3 ? (dk ? fr[2] : 1 - fr[2]) : 1.0);
    if (w <= 0) continue;
    const size_t idx = (static_cast<size_t>(base[2] + dk) * lat.ny() + base[1] + dj) * lat.nx() + base[0] + di;
    const double bi = b_at(ws, idx, leave);
    if (bi == kInf) continue;
    sw += w;
    sb += w * bi;
  }
  return sw > 1e-9 ? sb / sw : std::numeric_limits<double>::infinity();
}

size_t grid_nearest(const Lattice& lat, const Vec3& g) {
  const long i = std::lround(g.x()), j = std::lround(g.y()), k = lat.h3() ? std::lround(g.z()) : 0;
  if (i < 0 || j < 0 || k < 0 || i >= lat.nx() || j >= lat.ny() || k >= lat.nz()) return Lattice::npos;
  return (static_cast<size_t>(k) * lat.ny() + j) * lat.nx() + i;
}

Vec3 grid_of(const Lattice& lat, size_t idx) {
  const size_t ps = lat.plane_size();
  return Vec3(static_cast<double>(idx % lat.nx()), static_cast<double>((idx % ps) / lat.nx()),
              static_cast<double>(idx / ps));
}

// The valid neighbour (26- or 8-neighbourhood) with the smallest b below `below` (held until
// `leave`, b_at), or npos; its b in *b_out.
size_t best_neighbour(const Lattice& lat, const GcmData& ws, size_t idx, double below, double leave, double* b_out = nullptr) {
  const long sx = 1, sy = static_cast<long>(lat.stride_y()), sz = static_cast<long>(lat.stride_z());
  const int kr = lat.h3() ? 1 : 0;
  size_t best = Lattice::npos;
  double bb = below;
  for (int dk = -kr; dk <= kr; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if (!di && !dj && !dk) continue;
        const long o = di * sx + dj * sy + dk * sz;
        const long j = static_cast<long>(idx) + o;
        if (j < 0 || static_cast<size_t>(j) >= lat.size()) continue;
        const double bj = b_at(ws, static_cast<size_t>(j), leave);
        if (!(bj < bb)) continue;
        bb = bj;
        best = static_cast<size_t>(j);
      }
  if (b_out) *b_out = bb;
  return best;
}

Vec2 clamp_to_annulus(const LimbModel& m, const Vec2& xh) {
  Vec2 x = xh;
  const double d = x.norm(), lo = std::abs(m.upper_arm() - m.forearm()), hi = m.upper_arm() + m.forearm();
  if (d > hi) x *= hi / d;
  if (d < lo && d > 0) x *= lo / d;
  return x;
}


// H4, H5: ik_clamped for a wrist and its distal angles.
JointVec ik_clamped(const LimbModel& m, const Vec2& xh, const JointVec& distal) {
  return inverse_kinematics(m, clamp_to_annulus(m, xh), distal, 1e-9).q;
}

// H4, H5: the flat offsets of a cell's 3^(2 + D) − 1 neighbours (every combination of −1, 0, 1
// along x, y and each distal axis): the face neighbours first, then those two axes away, and so
// on (x fastest within each group). mark_descendable stops at the first neighbour that qualifies,
// and nearly always one of the faces does: in this order it checks a few, not 80. `lengths`
// (optional) receives each offset's eq.-17 length in cells of x travel (one level of distal axis
// a is 1/√γ_a cells, eq. 20).
std::vector<long> neighbour_offsets(const Lattice& lat, std::vector<double>* lengths = nullptr) {
  const int dims = 2 + lat.distal_axes();
  long stride[5] = {1, static_cast<long>(lat.stride_y()), 0, 0, 0};
  double w[5] = {1, 1, 0, 0, 0};
  for (int a = 0; a < lat.distal_axes(); ++a) {
    stride[2 + a] = static_cast<long>(lat.stride_z(a));
    w[2 + a] = 1.0 / lat.gamma(a);
  }
  std::vector<long> out;
  if (lengths) lengths->clear();
  int total = 1;
  for (int d = 0; d < dims; ++d) total *= 3;
  for (int axes = 1; axes <= dims; ++axes)
    for (int c = 0; c < total; ++c) {
      long o = 0;
      double l2 = 0;
      int moved = 0;
      for (int d = 0, r = c; d < dims; ++d, r /= 3) {
        const int k = r % 3 - 1;
        o += k * stride[d];
        l2 += k * k * w[d];
        moved += k != 0;
      }
      if (moved != axes) continue;
      out.push_back(o);
      if (lengths) lengths->push_back(std::sqrt(l2));
    }
  return out;
}

// H4, H5: best_neighbour over neighbour_offsets `offs` (the cells of an open cell's neighbourhood
// are all inside the box: its pad levels and ring are never open, and never valid), skipping the
// cells in `skip`.
size_t best_neighbour_n(const Lattice& lat, const GcmData& ws, const std::vector<long>& offs, size_t idx, double below, double leave,
                        double* b_out = nullptr, const std::vector<size_t>* skip = nullptr) {
  size_t best = Lattice::npos;
  double bb = below;
  for (const long o : offs) {
    const long j = static_cast<long>(idx) + o;
    if (j < 0 || static_cast<size_t>(j) >= lat.size()) continue;
    const double bj = b_at(ws, static_cast<size_t>(j), leave);
    if (!(bj < bb)) continue;
    if (skip && std::find(skip->begin(), skip->end(), static_cast<size_t>(j)) != skip->end()) continue;
    bb = bj;
    best = static_cast<size_t>(j);
  }
  if (b_out) *b_out = bb;
  return best;
}

// H4, H5: the neighbour (held until `leave`) whose b lies below `below` and falls fastest per unit
// of eq.-17 length from `B` (the descent's own b): the discrete steepest descent in the metric of
// eq. 17, i.e. along the characteristic of the front (−D∇b of H3's gradient step). The neighbour
// with the lowest b would prefer long moves along a distal axis where b barely falls — a level
// is several cells of travel — and make paths far slower than the front that found them.
size_t steepest_neighbour_n(const GcmData& ws, const std::vector<long>& offs, const std::vector<double>& lens, size_t idx, double B,
                            double below, double leave, double* b_out) {
  size_t best = Lattice::npos;
  double best_slope = 0, bb = below;
  for (size_t k = 0; k < offs.size(); ++k) {
    const size_t j = static_cast<size_t>(static_cast<long>(idx) + offs[k]);
    const double bj = b_at(ws, j, leave);
    if (!(bj < below)) continue;
    const double slope = (B - bj) / lens[k];
    if (best != Lattice::npos && !(slope > best_slope)) continue;
    best_slope = slope;
    bb = bj;
    best = j;
  }
  if (b_out) *b_out = bb;
  return best;
}

}  // namespace

JointVec ik_clamped(const LimbModel& m, const Vec2& xh, double alpha) {
  return inverse_kinematics(m, clamp_to_annulus(m, xh), alpha, 1e-9).q;
}

namespace {
// Sorts v by its upper 32 bits, stably (LSD radix, 11-bit digits; a digit all keys share is
// skipped). tmp is scratch.
void radix_sort_high32(std::vector<uint64_t>& v, std::vector<uint64_t>& tmp) {
  tmp.resize(v.size());
  for (int shift = 32; shift < 64; shift += 11) {
    uint32_t count[2049] = {};
    for (const uint64_t x : v) ++count[((x >> shift) & 2047u) + 1];
    if (std::find(count + 1, count + 2049, static_cast<uint32_t>(v.size())) != count + 2049) continue;
    for (int d = 1; d <= 2048; ++d) count[d] += count[d - 1];
    for (const uint64_t x : v) tmp[count[(x >> shift) & 2047u]++] = x;
    v.swap(tmp);
  }
}
}  // namespace

void mark_descendable(const Lattice& lat, GcmData& ws) {
  // Passages in order of b: every reached cell's current one, and the ended ones of cells an object
  // entered after the front had passed them (ws.passages). A passage is descendable when its cell is
  // a source, or a neighbour has a descendable passage that began before it and was still open then
  // (the limb can wait there and move on). Without re-closed cells this is: a descendable neighbour
  // reached before it. Every test compares b strictly (a neighbour's b < this b), so passages of
  // equal b never decide each other and their order among themselves does not change the result.
  const size_t n = lat.size();
  ws.descendable.assign(n, 0);
  for (size_t k = ws.passages.size(); k-- > 0;) {  // sorted by cell: the first of each cell's passages
    ws.descendable[ws.passages[k].cell] |= kHasPassages;
    ws.passage_at[ws.passages[k].cell] = static_cast<uint32_t>(k);
  }
  // Sort keys: b's bits made to order as unsigned integers (above), the passage's id (below): the
  // cell for its current passage, n + k for ws.passages[k].
  const auto key = [](float b) {
    uint32_t u;
    std::memcpy(&u, &b, sizeof u);
    return static_cast<uint64_t>((u & 0x80000000u) ? ~u : (u | 0x80000000u)) << 32;
  };
  GcmData::Solver& sv = GcmDataAccess::solver(ws);
  std::vector<uint64_t>& order = sv.order;
  order.clear();
  for (size_t i = 0; i < n; ++i) {
    const uint8_t f = ws.flag[i];
    if ((f & kCellOpen) && (!(f & kCellFrozen) || (f & kCellReclosed)) && ws.b[i] != kInf) order.push_back(key(ws.b[i]) | i);
  }
  for (size_t k = 0; k < ws.passages.size(); ++k) order.push_back(key(ws.passages[k].b) | (n + k));
  radix_sort_high32(order, sv.order_tmp);
  const long sy = static_cast<long>(lat.stride_y()), sz = static_cast<long>(lat.stride_z());
  const int kr = lat.h3() ? 1 : 0;
  const std::vector<long> offs = lat.distal_axes() > 1 ? neighbour_offsets(lat) : std::vector<long>{};
  for (const uint64_t o : order) {
    const size_t id = static_cast<uint32_t>(o);
    const bool current = id < n;
    const uint32_t cell = current ? static_cast<uint32_t>(id) : ws.passages[id - n].cell;
    const float b = current ? ws.b[cell] : ws.passages[id - n].b;
    bool ok = (ws.flag[cell] & kCellSource) != 0;
    const auto from = [&](long o) {
      const size_t j = static_cast<size_t>(static_cast<long>(cell) + o);
      ok = (ws.descendable[j] & kPassageNow) && ws.b[j] < b && now_end(ws, j) >= b;
      const auto [p0, p1] = passages_of(ws, j);
      for (const Passage* p = p0; p != p1 && !ok && p->b < b; ++p) ok = p->descendable && p->end >= b;
    };
    if (!offs.empty()) {  // H4, H5: the whole neighbourhood, as the descent walks it
      if (!ok) from(0);  // its own earlier passage, as the 3 × 3 × 3 loop includes
      for (size_t k = 0; k < offs.size() && !ok; ++k) from(offs[k]);
    } else {
      for (int dk = -kr; dk <= kr && !ok; ++dk)
        for (int dj = -1; dj <= 1 && !ok; ++dj)
          for (int di = -1; di <= 1 && !ok; ++di) from(di + dj * sy + dk * sz);
    }
    if (!ok) continue;
    if (current) ws.descendable[cell] |= kPassageNow;
    else ws.passages[id - n].descendable = 1;
  }
}

size_t choose_target(const Lattice& lat, const GcmData& ws, const PlannerSettings& ps, const JointVec& q0) {
  const std::vector<size_t> r = rank_targets(lat, ws, ps, q0, 1);
  return r.empty() ? Lattice::npos : r.front();
}

std::vector<size_t> rank_targets(const Lattice& lat, const GcmData& ws, const PlannerSettings& ps, const JointVec& q0,
                                 size_t n) {
  struct Key {
    double k1, k2;
    size_t idx;
  };
  std::vector<Key> keys;
  const std::vector<long> offs = lat.distal_axes() > 1 ? neighbour_offsets(lat) : std::vector<long>{};
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!(ws.flag[idx] & kCellFrozen) || ws.cls[idx] != static_cast<uint8_t>(CellClass::target)) continue;
    double b = 0;  // the limb waits in the neighbour until the contact
    const double inf = std::numeric_limits<double>::infinity(), leave = ws.freeze_step[idx] * ps.h;
    const size_t nb = offs.empty() ? best_neighbour(lat, ws, idx, inf, leave, &b) : best_neighbour_n(lat, ws, offs, idx, inf, leave, &b);
    if (nb == Lattice::npos) continue;  // nothing to descend from
    double a = ws.freeze_step[idx];
    if (ps.policy == TargetPolicy::kick_angle) {
      b = a;
      a = std::abs(wrap_angle(lat.pose(idx).hand_angle - ps.kick_angle));
    } else if (ps.policy == TargetPolicy::least_effort) {
      const JointVec q = lat.joints(idx);
      b = a;
      a = ps.effort_weights[0] * std::abs(wrap_angle(q[0] - q0[0])) + ps.effort_weights[1] * std::abs(q[1] - q0[1]) +
          ps.effort_weights[2] * std::abs(q[2] - q0[2]);
    }
    keys.push_back({a, b, idx});
  }
  // Policy key, then the tie-break, then the index (the scan order): the same order for any n.
  const auto less = [](const Key& x, const Key& y) {
    return x.k1 < y.k1 || (x.k1 == y.k1 && (x.k2 < y.k2 || (x.k2 == y.k2 && x.idx < y.idx)));
  };
  const size_t m = std::min(n, keys.size());
  std::partial_sort(keys.begin(), keys.begin() + static_cast<long>(m), keys.end(), less);
  std::vector<size_t> out;
  for (size_t i = 0; i < m; ++i) out.push_back(keys[i].idx);
  return out;
}

namespace {

// One step of the descent along the characteristic direction of the anisotropic eikonal, −D∇b
// with D = diag(1, 1, γ_eff), of at most 0.35 cells, halved until b decreases; false when no such
// step exists (g, B unchanged).
bool gradient_step(const Lattice& lat, const GcmData& ws, double ge, Vec3& g, double& B) {
  const bool h3 = lat.h3();
  const double delta = 0.5;
  Vec3 grad = Vec3::Zero();
  for (int a = 0; a < (h3 ? 3 : 2); ++a) {
    Vec3 e = Vec3::Zero();
    e[a] = delta;
    const double bp = field_at(lat, ws, g + e, B), bm = field_at(lat, ws, g - e, B);
    if (std::isfinite(bp) && std::isfinite(bm)) grad[a] = (bp - bm) / (2 * delta);
    else if (std::isfinite(bp)) grad[a] = (bp - B) / delta;
    else if (std::isfinite(bm)) grad[a] = (B - bm) / delta;
  }
  const Vec3 d(-grad.x(), -grad.y(), -ge * grad.z());
  const double dn = std::sqrt(d.x() * d.x() + d.y() * d.y() + (h3 ? d.z() * d.z() / ge : 0.0));
  if (!(dn > 1e-12)) return false;
  for (double s = 0.35; s > 0.04; s *= 0.5) {
    const Vec3 gn = g + (s / dn) * d;
    const double Bn = field_at(lat, ws, gn, B);
    const size_t nn = grid_nearest(lat, gn);
    if (nn == Lattice::npos || !valid_cell(ws, nn, B)) continue;
    if (std::isfinite(Bn) && Bn < B - 1e-7) {
      g = gn;
      B = Bn;
      return true;
    }
  }
  return false;
}

// Out of a local minimum of G: the sub-step interpolation of b and re-opened or frozen neighbours
// leave plateaus and shallow pits (a cell a hundredth of a step earlier than all its open
// neighbours, at the rim or at Ω). The lowest neighbour of `from` not yet visited if it is at most
// `escape` later than B, or npos; the checked timing of the path (the plan's validation) decides
// whether the result is usable.
size_t escape_pit(const Lattice& lat, const GcmData& ws, size_t from, double B, double escape, std::vector<size_t>& visited) {
  visited.push_back(from);
  size_t next = Lattice::npos;
  double bb = B + escape;
  const long sy = static_cast<long>(lat.stride_y()), sz = static_cast<long>(lat.stride_z());
  const int kr = lat.h3() ? 1 : 0;
  for (int dk = -kr; dk <= kr; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const long j = static_cast<long>(from) + di + dj * sy + dk * sz;
        if (!di && !dj && !dk) continue;
        const double bj = b_at(ws, static_cast<size_t>(j), B);
        if (!(bj < bb)) continue;
        if (std::find(visited.begin(), visited.end(), static_cast<size_t>(j)) != visited.end()) continue;
        bb = bj;
        next = static_cast<size_t>(j);
      }
  return next;
}

// Appends a descended point at its front time t (no earlier than the point before), its shoulder
// angle on the path's turn (no wrap jumps when the shoulder is continuous).
void push_front_timed(Trajectory& tr, PathPoint p, double t) {
  p.t = std::max(t, tr.points.back().t + 1e-9);
  p.q[0] = tr.points.back().q[0] + wrap_angle(p.q[0] - tr.points.back().q[0]);
  tr.points.push_back(std::move(p));
}

// The descended path's front times into `front_times` (optional), then its timing: inside the
// start region b is 0 (it is held at u = 1), so the map gives the first points too early; near a
// frozen target the last step may be short in τ.
void close_timed_path(Trajectory& tr, const LimbModel& m, bool h3, std::vector<double>* front_times, const PathTiming& timing) {
  if (front_times) {
    front_times->clear();
    for (const PathPoint& p : tr.points) front_times->push_back(p.t);
  }
  retime(tr, m, h3, timing);
}

// The descent's points (target first, grid coordinates, with their τ) reversed into start → target
// order with real times, the exact start closing the path at t = 0, and retimed to eq. (17).
void timed_path(const Lattice& lat, const GcmInfo& info, const std::vector<Vec3>& pts, const std::vector<double>& taus, const Vec2& xh0,
                double alpha0, std::vector<double>* front_times, const PathTiming& timing, Trajectory& tr) {
  const LimbModel& m = lat.model();
  const bool h3 = lat.h3();
  tr.points.reserve(pts.size() + 1);
  PathPoint p0;
  p0.t = 0;
  p0.xh = xh0;
  p0.alpha = h3 ? alpha0 : lat.spec().alpha_star;
  p0.q = ik_clamped(m, p0.xh, p0.alpha);
  tr.points.push_back(p0);
  for (size_t i = pts.size(); i-- > 0;) {
    PathPoint p;
    lat.from_grid(pts[i], p.xh, p.alpha);
    p.q = ik_clamped(m, p.xh, p.alpha);
    push_front_timed(tr, std::move(p), info.map.t(taus[i]));
  }
  close_timed_path(tr, m, h3, front_times, timing);
}

}  // namespace

namespace {


// The limb's speed along the path now (eq.-17 metric), towards the path's first direction: the
// chord to its first point a centimetre away (or its end). Never negative.
double start_speed(const Trajectory& tr, const LimbModel& m, bool h3, const JointVec& qd0) {
  constexpr double kDirectionRun = 0.01;  // m: a few cells, past the grid's first sub-cell steps
  const PathPoint& p0 = tr.points.front();
  size_t k = 1;
  while (k + 1 < tr.points.size() && eq17_length(m, p0, tr.points[k], h3) < kDirectionRun) ++k;
  const Vec3 d(tr.points[k].xh.x() - p0.xh.x(), tr.points[k].xh.y() - p0.xh.y(), h3 ? tr.points[k].alpha - p0.alpha : 0.0);
  const double dn = eq17_length(m, p0, tr.points[k], h3);
  if (!(dn > 0)) return 0.0;
  const Vec3 w = jacobian_handspace(m, p0.q) * qd0;  // (ẋ, ż, α̇) now
  return std::max(0.0, (w[0] * d[0] + w[1] * d[1] + (h3 ? m.wrist_gamma0() * w[2] * d[2] : 0.0)) / dn);
}

// The duration of each segment of the path at the fastest speeds the limb's dynamics allow from v0
// (dynamic_speeds on a grid of about kGrid), or empty when the limb cannot hold its start.
std::vector<double> dynamic_durations(const Trajectory& tr, const LimbModel& m, bool h3, double v0, double g, double pa) {
  constexpr double kGrid = 0.005;     // m: a corner counts as a bend of about this radius
  constexpr double kMinSpeed = 0.01;  // m/s: where the torques allow no speed at all, a crawl
  std::vector<double> s{0.0};
  std::vector<JointVec> q{tr.points.front().q};
  std::vector<size_t> at{0};  // grid index of each path point
  for (size_t i = 1; i < tr.points.size(); ++i) {
    const PathPoint &a = tr.points[i - 1], &b = tr.points[i];
    const double ds = eq17_length(m, a, b, h3);
    const int pieces = std::max(1, static_cast<int>(std::ceil(ds / kGrid)));
    for (int k = 1; k <= pieces; ++k) {
      const double f = static_cast<double>(k) / pieces;
      JointVec qq = k == pieces         ? b.q
                    : m.segments > 3 ? ik_clamped(m, a.xh + f * (b.xh - a.xh), JointVec(a.q.tail(m.segments - 2) + f * (b.q.tail(m.segments - 2) - a.q.tail(m.segments - 2))))
                                     : ik_clamped(m, a.xh + f * (b.xh - a.xh), a.alpha + f * (b.alpha - a.alpha));
      qq[0] = q.back()[0] + wrap_angle(qq[0] - q.back()[0]);
      if (ds > 0) {
        s.push_back(s.back() + ds / pieces);
        q.push_back(qq);
      }
    }
    at.push_back(s.size() - 1);
  }
  const std::vector<double> v = dynamic_speeds(m, s, q, m.c, v0, g, !h3, pa);
  if (v.empty()) return {};
  std::vector<double> dur(tr.points.size(), 0.0);
  for (size_t i = 1; i < tr.points.size(); ++i)
    for (size_t k = at[i - 1]; k < at[i]; ++k)
      dur[i] += 2 * (s[k + 1] - s[k]) / (std::max(v[k], kMinSpeed) + std::max(v[k + 1], kMinSpeed));
  return dur;
}

}  // namespace

void retime(Trajectory& tr, const LimbModel& m, bool h3, const PathTiming& timing) {
  std::vector<double> dur;  // the dynamics' segment durations
  if (timing.dynamic && tr.points.size() >= 2)
    dur = dynamic_durations(tr, m, h3, start_speed(tr, m, h3, timing.qd0), timing.gravity, timing.point_acceleration);
  for (size_t i = 1; i < tr.points.size(); ++i) {
    PathPoint& p = tr.points[i];
    const PathPoint& a = tr.points[i - 1];
    p.t = std::max(p.t, a.t + eq17_length(m, a, p, h3) / m.c);
    if (!dur.empty()) p.t = std::max(p.t, a.t + dur[i]);
  }
  if (!tr.points.empty()) tr.contact_time = tr.points.back().t;
}

namespace {

// An empty path to the target cell: its limb, target cell and object, the hand angle at contact.
Trajectory path_to(const Lattice& lat, const GcmData& ws, size_t target) {
  Trajectory tr;
  tr.model = lat.model();
  tr.target_cell = target;
  tr.target_object = ws.obj[target];
  tr.hand_angle = lat.pose(target).hand_angle;
  return tr;
}

// H4, H5: descend() on the cells, by discrete steepest descent of G over the 3^(2 + D) − 1
// neighbours (the interpolated gradient step of H3 in four or five dimensions is left for later),
// with the same escapes from shallow pits; the points are cell centres, their joints the cells'.
Trajectory descend_n(const Lattice& lat, const GcmData& ws, const GcmInfo& info, size_t target, const Vec2& xh0,
                     std::vector<double>* front_times, const PathTiming& timing) {
  Trajectory tr = path_to(lat, ws, target);
  std::vector<double> lens;
  const std::vector<long> offs = neighbour_offsets(lat, &lens);
  std::vector<size_t> cells;
  std::vector<double> taus;
  size_t cur = target;
  double B = 0;
  if (!valid_cell(ws, target)) {
    const double tau_c = static_cast<double>(ws.freeze_step[target]) * info.h;
    tr.contact_time = info.map.t(tau_c);
    cells.push_back(target);
    taus.push_back(tau_c);
    cur = best_neighbour_n(lat, ws, offs, target, std::numeric_limits<double>::infinity(), tau_c, &B);
    if (cur == Lattice::npos) return tr;
  } else {
    B = ws.b[cur];
  }
  cells.push_back(cur);
  taus.push_back(B);
  constexpr int kMaxEscapes = 32;
  const double kEscape = 2.0 * info.h;
  int escapes = 0;
  std::vector<size_t> visited;
  const int max_iter = 20 * (lat.nx() + lat.nz());
  for (int it = 0; !(ws.flag[cur] & kCellSource); ++it) {
    if (it == max_iter) return Trajectory{};
    double Bn = B;
    size_t next = steepest_neighbour_n(ws, offs, lens, cur, B, std::min(B, b_at(ws, cur, B)), B, &Bn);
    if (next == Lattice::npos && escapes < kMaxEscapes) {
      ++escapes;
      visited.push_back(cur);
      next = best_neighbour_n(lat, ws, offs, cur, B + kEscape, B, &Bn, &visited);
    }
    if (next == Lattice::npos) return Trajectory{};
    cur = next;
    B = Bn;
    cells.push_back(cur);
    taus.push_back(B);
  }
  const LimbModel& m = lat.model();
  PathPoint p0;
  p0.xh = xh0;
  p0.q = ik_clamped(m, xh0, info.start_distal);
  p0.alpha = p0.q[2];
  tr.points.push_back(p0);
  for (size_t i = cells.size(); i-- > 0;) {
    PathPoint p;
    p.xh = lat.xh(cells[i]);
    p.q = lat.joints(cells[i]);
    p.alpha = p.q[2];
    push_front_timed(tr, std::move(p), info.map.t(taus[i]));
  }
  close_timed_path(tr, m, true, front_times, timing);
  return tr;
}

}  // namespace

Trajectory descend(const Lattice& lat, const GcmData& ws, const GcmInfo& info, size_t target, const Vec2& xh0,
                   double alpha0, std::vector<double>* front_times, const PathTiming& timing) {
  Trajectory tr;
  if (target == Lattice::npos) return tr;
  if (lat.distal_axes() > 1) return descend_n(lat, ws, info, target, xh0, front_times, timing);
  const double ge = lat.h3() ? info.gamma_eff : 1.0;
  tr = path_to(lat, ws, target);
  std::vector<Vec3> pts;
  std::vector<double> taus;
  size_t cur = target;
  double B = 0;
  if (!valid_cell(ws, target)) {
    // An effective target: frozen, b undefined there; the contact is at its freezing step, and the
    // first move is to its best reached neighbour.
    const double tau_c = static_cast<double>(ws.freeze_step[target]) * info.h;
    tr.contact_time = info.map.t(tau_c);
    pts.push_back(grid_of(lat, target));
    taus.push_back(tau_c);
    cur = best_neighbour(lat, ws, target, std::numeric_limits<double>::infinity(), tau_c, &B);
    if (cur == Lattice::npos) return tr;
  } else {
    B = ws.b[cur];  // a reached cell — a late target or a refuge — is where the descent starts
  }
  Vec3 g = grid_of(lat, cur);
  pts.push_back(g);
  taus.push_back(B);
  const int max_iter = 20 * (lat.nx() + lat.nz());
  // Escapes from local minima of G (escape_pit): at most this many per descent, each at most this
  // much later in τ (two steps of the default h).
  constexpr int kMaxEscapes = 32;
  const double kEscape = 2.0 * info.h;
  int escapes = 0;
  std::vector<size_t> visited;
  for (int it = 0; it < max_iter; ++it) {
    const size_t near = grid_nearest(lat, g);
    if (near != Lattice::npos && (ws.flag[near] & kCellSource)) break;
    if (!gradient_step(lat, ws, ge, g, B)) {
      // Discrete steepest descent from the nearest cell when the interpolated field stalls
      // (corners of effective objects, the rim).
      const size_t from = near != Lattice::npos ? near : cur;
      double Bn = B;
      size_t next = best_neighbour(lat, ws, from, std::min(B, b_at(ws, from, B)), B, &Bn);
      if (next == Lattice::npos && escapes < kMaxEscapes) {
        ++escapes;
        next = escape_pit(lat, ws, from, B, kEscape, visited);
        if (next != Lattice::npos) Bn = b_at(ws, next, B);
      }
      if (next == Lattice::npos) return Trajectory{};
      g = grid_of(lat, next);
      B = Bn;
      cur = next;
    }
    pts.push_back(g);
    taus.push_back(B);
    if (it == max_iter - 1) return Trajectory{};
  }
  timed_path(lat, info, pts, taus, xh0, alpha0, front_times, timing, tr);
  return tr;
}

Trajectory shortcut(const Lattice& lat, const GcmData& ws, const Trajectory& tr, const std::vector<double>& front_times,
                    const std::function<bool(const JointVec&, double)>& free_at) {
  const size_t n = tr.points.size();
  if (n < 3 || front_times.size() != n) return tr;
  const LimbModel& m = lat.model();
  const bool h3 = lat.h3();
  // The time the new path reaches point b from point a (left at ta).
  const auto arrive = [&](const PathPoint& A, double ta, size_t b) {
    return std::max(front_times[b], ta + eq17_length(m, A, tr.points[b], h3) / m.c);
  };
  // Whether the straight segment from point a (left at ta) to point b passes only where the map
  // allows, and (free_at) clear of the moving objects at the times it passes.
  const auto clear = [&](size_t a, double ta, size_t b) {
    const PathPoint &A = tr.points[a], &B = tr.points[b];
    const double tb = arrive(A, ta, b);
    const double da = h3 ? B.alpha - A.alpha : 0.0;
    const int nd = lat.distal_axes();  // H4, H5: every distal angle is interpolated
    double cells = std::max((B.xh - A.xh).norm() / lat.cell_m(), h3 && lat.dalpha() > 0 ? std::abs(da) / lat.dalpha() : 0.0);
    for (int a = 1; a < nd; ++a) cells = std::max(cells, std::abs(B.q[2 + a] - A.q[2 + a]) / lat.dalpha(a));
    const int steps = std::max(1, static_cast<int>(std::ceil(3 * cells)));
    double q0 = A.q[0];
    for (int k = 1; k <= steps; ++k) {
      const double u = static_cast<double>(k) / steps;
      const Vec2 x = A.xh + u * (B.xh - A.xh);
      const double al = A.alpha + u * da;
      const JointVec dist = nd > 1 ? JointVec(A.q.tail(nd) + u * (B.q.tail(nd) - A.q.tail(nd))) : JointVec::Zero(0);
      const IkResult ik = nd > 1 ? inverse_kinematics(m, x, dist, 1e-9) : inverse_kinematics(m, x, al, 1e-9);
      if (!ik.ok() || !within_limits(m, ik.q, 1e-9)) return false;
      if (std::abs(wrap_angle(ik.q[0] - q0)) > 0.3) return false;  // a shoulder jump (the cut)
      q0 = q0 + wrap_angle(ik.q[0] - q0);
      const size_t c = nd > 1 ? lat.nearest(x, dist) : grid_nearest(lat, lat.to_grid(x, al));
      if (c == Lattice::npos) return false;
      const bool end_cell = b == n - 1 && c == tr.target_cell;
      if (!end_cell && !valid_cell(ws, c)) return false;
      if (free_at && !free_at(ik.q, ta + u * (tb - ta))) return false;
    }
    return true;
  };
  std::vector<size_t> keep{0};
  double ti = 0;
  for (size_t i = 0; i + 1 < n;) {
    size_t best = i + 1;
    for (size_t step = 2;; step *= 2) {
      const size_t j = std::min(n - 1, i + step);
      if (!clear(i, ti, j)) break;
      best = j;
      if (j == n - 1) break;
    }
    ti = arrive(tr.points[i], ti, best);
    keep.push_back(best);
    i = best;
  }
  if (keep.size() == n) return tr;
  Trajectory out = tr;
  out.points.clear();
  for (const size_t k : keep) {
    PathPoint p = tr.points[k];
    if (!out.points.empty()) {
      const PathPoint& a = out.points.back();
      p.t = std::max(front_times[k], a.t + eq17_length(m, a, p, h3) / m.c);
      p.q[0] = a.q[0] + wrap_angle(p.q[0] - a.q[0]);
    }
    out.points.push_back(p);
  }
  out.contact_time = out.points.back().t;
  return out;
}

Trajectory closest_approach(const Lattice& lat, const GcmData& ws, const GcmInfo& info, const std::vector<Object>& objects,
                            double g, const Vec2& xh0, double alpha0, double& gap) {
  gap = std::numeric_limits<double>::infinity();
  const LimbModel& m = lat.model();
  struct Cand {
    double d;
    size_t idx;
  };
  std::vector<Cand> cands;
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!valid_cell(ws, idx)) continue;
    const double t = info.map.t(ws.b[idx]);
    const LimbPose pose = lat.pose(idx);
    double best = std::numeric_limits<double>::infinity();
    for (const Object& o : objects) {
      if (o.role != Role::target || !(t < lost_time(o, g))) continue;
      const double d = segment_shape_distance(pose.wrist, pose.tip, place(o.shape, predict(o, t, g))) - m.radius;
      best = std::min(best, d);
    }
    if (std::isfinite(best)) cands.push_back({best, idx});
  }
  // Nearest first (index as the tie-break: the same answer for any thread count); a descent can
  // fail from a cell next to Ω, so a few are tried.
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.d < b.d || (a.d == b.d && a.idx < b.idx); });
  for (size_t k = 0; k < std::min<size_t>(cands.size(), 16); ++k) {
    Trajectory tr = descend(lat, ws, info, cands[k].idx, xh0, alpha0);
    if (tr.points.empty()) continue;
    gap = cands[k].d;
    return tr;
  }
  return Trajectory{};
}

void Trajectory::sample(double t, JointVec& q, JointVec& qd) const {
  qd = JointVec::Zero(model.segments);  // sized here: the caller's vectors may be empty
  if (points.empty()) {
    q = JointVec::Zero(model.segments);
    return;
  }
  // Interpolate in handspace, where the path and its speed bound live, then solve the IK: linear
  // interpolation of joint angles would bow the wrist off the path near the straight-arm singularity.
  auto at = [this](double tt) -> JointVec {
    if (tt <= points.front().t) return points.front().q;
    if (tt >= points.back().t) return points.back().q;
    const auto it = std::upper_bound(points.begin(), points.end(), tt, [](double v, const PathPoint& p) { return v < p.t; });
    const PathPoint& b = *it;
    const PathPoint& a = *(it - 1);
    const double s = (tt - a.t) / (b.t - a.t);
    const int nd = model.segments - 2;  // H4, H5: the distal angles are interpolated as the wrist is
    JointVec qq = nd > 1 ? ik_clamped(model, a.xh + s * (b.xh - a.xh), JointVec(a.q.tail(nd) + s * (b.q.tail(nd) - a.q.tail(nd))))
                         : ik_clamped(model, a.xh + s * (b.xh - a.xh), a.alpha + s * (b.alpha - a.alpha));
    qq[0] = a.q[0] + wrap_angle(qq[0] - a.q[0]);  // same branch of the shoulder angle as the path
    return qq;
  };
  q = at(t);
  if (t < points.front().t || t >= points.back().t) return;
  // Velocity over a ±5 ms window: the path's points are a few ms apart and a finite difference
  // between neighbours would pass their jitter to the motors.
  const double w = 0.005, ta = std::max(points.front().t, t - w), tb = std::min(points.back().t, t + w);
  if (tb > ta) qd = (at(tb) - at(ta)) / (tb - ta);
}

}  // namespace limbwave
