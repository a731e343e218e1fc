// The wave of eq. 19 on the handspace lattice: GcmData's storage, the thread team, and build_gcm —
// the start region, the kernel steps with the front's queries (eqs. 21–22), the effective objects'
// freezing and, in the extended mode, their re-opening.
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

GcmData::~GcmData() = default;
GcmData::GcmData(GcmData&&) noexcept = default;
GcmData& GcmData::operator=(GcmData&&) noexcept = default;

void ThreadPart::clear_step() {
  frozen.clear();
  chg_lo = keep_lo = std::numeric_limits<long>::max();
  chg_hi = keep_hi = -1;
  cell_updates = reached = frozen_unreached = n_target = n_obstacle = queries = 0;
}

namespace {

// A barrier for two or a few threads that spins briefly, then yields (planners run next to
// physics and campaigns, so a sleeping spin must not hog a core).
class SpinBarrier {
 public:
  explicit SpinBarrier(int n) : n_(n) {}
  void wait() {
    const int g = gen_.load(std::memory_order_acquire);
    if (count_.fetch_add(1, std::memory_order_acq_rel) == n_ - 1) {
      count_.store(0, std::memory_order_relaxed);
      gen_.fetch_add(1, std::memory_order_acq_rel);
      return;
    }
    for (int spins = 0; gen_.load(std::memory_order_acquire) == g; ++spins) {
      // pause: a spinning vCPU may share its core with the thread it waits for.
#if defined(__x86_64__) || defined(__i386__)
      _mm_pause();
#endif
      if (spins > 4000) std::this_thread::yield();
    }
  }

 private:
  const int n_;
  std::atomic<int> count_{0}, gen_{0};
};

// Runs a phase function on T threads: part t of the work on thread t, this thread doing part 0.
class Team {
 public:
  Team(int T, std::vector<ThreadPart>& parts) : T_(T), parts_(parts), bar_(T) {
    for (int t = 1; t < T_; ++t)
      workers_.emplace_back([this, t] {
        for (;;) {
          bar_.wait();
          if (stop_) return;
          (*fn_)(t, parts_[t]);
          bar_.wait();
        }
      });
  }
  ~Team() { finish(); }
  template <class F>
  void run(F& f) {
    if (T_ == 1) {
      f(0, parts_[0]);
      return;
    }
    std::function<void(int, ThreadPart&)> g = std::ref(f);
    fn_ = &g;
    bar_.wait();
    f(0, parts_[0]);
    bar_.wait();
  }
  void finish() {
    if (workers_.empty()) return;
    stop_ = true;
    bar_.wait();
    for (std::thread& w : workers_) w.join();
    workers_.clear();
  }

 private:
  const int T_;
  std::vector<ThreadPart>& parts_;
  SpinBarrier bar_;
  std::vector<std::thread> workers_;
  std::function<void(int, ThreadPart&)>* fn_ = nullptr;
  bool stop_ = false;
};

}  // namespace

namespace {
// Set bits of a word. Inline: without -mpopcnt (not in the x86-64 baseline) __builtin_popcountll
// is a call into libgcc.
inline size_t popcount64(uint64_t x) {
  x -= (x >> 1) & 0x5555555555555555ull;
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<size_t>((x * 0x0101010101010101ull) >> 56);
}
constexpr int16_t kHandClear = -3;  // plane_arm: arm free and no object within the hand's reach
}

GcmData::GcmData(const Lattice& lat, int threads) : solver_(std::make_unique<Solver>()) {
  Solver& sv = *solver_;
  const size_t n = lat.size();
  u.assign(n, 0.f);
  sv.un.assign(n, 0.f);
  b.assign(n, kInf);
  sv.cs.assign(n, 0.f);
  sv.cs_open.assign(n, -1.f);
  ufreeze.assign(n, 0.f);
  close_tau.assign(n, 0.f);
  passage_at.assign(n, 0);
  sv.close_stamp.assign(n, 0);
  flag.assign(n, 0);
  cls.assign(n, 0);
  obj.assign(n, -1);
  freeze_step.assign(n, -1);
  threads = std::max(1, threads);
  sv.plane_stamp.assign(lat.plane_size() * threads, 0);
  sv.plane_arm.assign(lat.plane_size() * threads, -1);
  sv.plane_clear.assign(lat.plane_size() * threads, -kInf);
  sv.parts.resize(threads);
  for (ThreadPart& tp : sv.parts) tp.frozen.reserve(lat.count_open() / threads + 64);
  sv.ntx = lat.nx() / kTile;  // rows are padded to a multiple of kTile
  if (lat.nx() % kTile != 0) throw std::logic_error("lattice rows are not padded to whole tiles");
  if (n >= (size_t{1} << 32)) throw std::invalid_argument("lattice too large for the wave solver (2^32 cells)");
  const size_t ntiles = n / kTile;
  sv.tile_words = (ntiles + 63) / 64;
  const size_t zs_max = lat.h3() ? lat.level_stride(lat.distal_axes() - 1) : 1;
  const long dy = sv.ntx / 64 + 1, dz = static_cast<long>(zs_max * sv.ntx * lat.ny() / 64 + 1);
  sv.tile_guard = 2 * dy + dz + 4;
  const size_t guarded = sv.tile_words + 2 * static_cast<size_t>(sv.tile_guard);
  for (auto* v : {&sv.tile_chg, &sv.tile_elo, &sv.tile_ehi, &sv.tile_keep, &sv.tile_tmp1, &sv.tile_tmp2}) v->assign(guarded, 0);
  sv.tile_active.assign(sv.tile_words, 0);
  sv.tile_steppable.assign(sv.tile_words, 0);
  const auto& open = lat.open();
  const int ny = lat.ny(), nz = lat.nz();
  const int kp_lo = lat.h3() ? 1 : 0, kp_hi = lat.h3() ? nz - 2 : 0;
  for (size_t T = 0; T < ntiles; ++T) {
    const size_t row = T / sv.ntx;
    const int j = static_cast<int>(row % ny), k = static_cast<int>(row / ny);
    if (j < 1 || j > ny - 2 || k < kp_lo || k > kp_hi) continue;  // the stencil must stay inside the box
    bool any = false;
    for (int l = 0; l < kTile; ++l) any |= open[T * kTile + l] != 0;
    if (any) sv.tile_steppable[T / 64] |= 1ull << (T % 64);
  }
  sv.active_words.reserve(sv.tile_words);
  sv.frozen_now.reserve(lat.count_open());
  sv.frozen_obstacles.reserve(lat.count_open());
  sv.reopened_now.reserve(lat.count_open());
  sv.reclosed.reserve(lat.count_open());
  sv.omega_waits.reserve(lat.count_open());  // frozen_obstacles and reclosed together hold each open cell at most once
  passages.reserve(lat.count_open());  // a plan whose cells close and re-open more often than this allocates
  descendable.reserve(n);
  sv.order.reserve(lat.count_open());
  sv.order_tmp.reserve(lat.count_open());
  // Every page written once now: the first plan then pays no page faults (some 900 on H3, several
  // milliseconds on a virtual machine), as none of the later ones does.
  const auto prefault = [](auto& v) {
    const size_t c = v.capacity();
    v.resize(c);
    v.clear();
  };
  for (ThreadPart& tp : sv.parts) prefault(tp.frozen);
  prefault(sv.active_words);
  prefault(sv.frozen_now);
  prefault(sv.frozen_obstacles);
  prefault(sv.reopened_now);
  prefault(sv.reclosed);
  prefault(sv.omega_waits);
  prefault(passages);
  prefault(descendable);
  prefault(sv.order);
  prefault(sv.order_tmp);
}

size_t GcmData::bytes() const {
  const Solver& sv = *solver_;
  size_t parts = 0;
  for (const ThreadPart& tp : sv.parts) parts += tp.frozen.capacity() * 4;
  return (u.capacity() + sv.un.capacity() + b.capacity() + sv.cs.capacity() + sv.cs_open.capacity() + ufreeze.capacity() + close_tau.capacity()) * 4 +
         passages.capacity() * sizeof(Passage) + sv.reclosed.capacity() * 4 + passage_at.capacity() * 4 + sv.close_stamp.capacity() * 4 +
         flag.capacity() + cls.capacity() + obj.capacity() * 2 + freeze_step.capacity() * 4 +
         sv.plane_stamp.capacity() * 4 + sv.plane_arm.capacity() * 2 + sv.plane_clear.capacity() * 8 +
         (sv.tile_chg.capacity() + sv.tile_elo.capacity() + sv.tile_ehi.capacity() + sv.tile_keep.capacity() + sv.tile_tmp1.capacity() + sv.tile_tmp2.capacity() +
          sv.tile_active.capacity() + sv.tile_steppable.capacity()) * 8 + sv.active_words.capacity() * 4 +
         (sv.frozen_now.capacity() + sv.frozen_obstacles.capacity() + sv.reopened_now.capacity()) * 4 + descendable.capacity() + sv.omega_waits.capacity() +
         (sv.order.capacity() + sv.order_tmp.capacity()) * 8 + parts;
}

namespace {

}  // namespace

float conduction_sum(const Lattice& lat, const std::vector<uint8_t>& conducts, size_t i, StencilKind st,
                     float gamma) {
  return conduction_sum(lat, conducts, i, st, &gamma);
}

float conduction_sum(const Lattice& lat, const std::vector<uint8_t>& conducts, size_t i, StencilKind st,
                     const float* gammas) {
  // Same grouping as step_body: axial, diagonal, then each distal axis; each group summed in a
  // fixed order.
  const long sy = static_cast<long>(lat.stride_y());
  const bool iso = st == StencilKind::isotropic;
  const float wa = iso ? 2.f / 3.f : 1.f, wd = iso ? 1.f / 6.f : 0.f;
  auto c = [&](long o) { return conducts[i + o] ? 1.f : 0.f; };
  float s = wa * (c(1) + c(-1) + c(sy) + c(-sy));
  if (iso) s += wd * (c(1 + sy) + c(1 - sy) + c(-1 + sy) + c(-1 - sy));
  for (int a = 0; a < lat.distal_axes(); ++a) {
    const long sz = static_cast<long>(lat.stride_z(a));
    s += gammas[a] * (c(sz) + c(-sz));
  }
  return s;
}

namespace {

// Multi-word bit shifts of a flat tile bitset (guard words on both sides keep every read in
// bounds): word q of (X << s) and of (X >> s), s > 0.
inline uint64_t shl_word(const uint64_t* X, long q, long s) {
  const long w = s / 64, r = s % 64;
  return r ? (X[q - w] << r) | (X[q - w - 1] >> (64 - r)) : X[q - w];
}
inline uint64_t shr_word(const uint64_t* X, long q, long s) {
  const long w = s / 64, r = s % 64;
  return r ? (X[q + w] >> r) | (X[q + w + 1] << (64 - r)) : X[q + w];
}

}  // namespace

#ifdef LIMBWAVE_PROFILE
// Phase timers (benchmarks/README.md, "Profile history"): ms summed over builds for 0 set-up,
// 1 kernel and front queries (one team run), 2 (empty), 3 merging the threads' lists, 4 freezing,
// 5 dilation, 6 closing and re-opening (extended mode); [7] counts arm queries. Single-threaded
// use only (the counters are plain doubles).
double g_prof[8];
#define PROF(k) g_prof[k] += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - _pt).count(), _pt = std::chrono::steady_clock::now()
#else
#define PROF(k)
#endif

namespace {

// The open cell nearest (in grid units, α levels counted as cells) to the grid point g within
// `radius` cells of it along x and y and one level along α, or npos. Only cells on the same side
// of the shoulder's cut as the start (shoulder angle within 0.5 rad of `shoulder`): across the cut
// the cell's pose is the limb turned the other way round.
size_t nearest_open_cell(const Lattice& lat, const Vec3& g, double radius, double shoulder) {
  const long r = static_cast<long>(std::ceil(radius)), rz = lat.h3() ? 1 : 0;
  const long i0 = std::lround(g.x()), j0 = std::lround(g.y()), k0 = std::lround(g.z());
  size_t best = Lattice::npos;
  double best_d = radius * radius + 1.0;
  for (long k = k0 - rz; k <= k0 + rz; ++k)
    for (long j = j0 - r; j <= j0 + r; ++j)
      for (long i = i0 - r; i <= i0 + r; ++i) {
        if (i < 0 || j < 0 || k < 0 || i >= lat.nx() || j >= lat.ny() || k >= lat.nz()) continue;
        const size_t idx = (static_cast<size_t>(k) * lat.ny() + j) * lat.nx() + i;
        const double d = (i - g.x()) * (i - g.x()) + (j - g.y()) * (j - g.y()) + (k - g.z()) * (k - g.z());
        if (lat.open()[idx] && d < best_d && std::abs(lat.joints(idx)[0] - shoulder) < 0.5) {
          best_d = d;
          best = idx;
        }
      }
  return best;
}

}  // namespace

namespace {

// One build_gcm call as named stages over the workspace: reset, the start region L, then per step
// the kernel of eq. 19 with the front's queries (eqs. 21–22) on the thread team, the merge of the
// threads' results, the effective objects' freezing (and, extended mode, re-opening), and the
// tile sets of the next step.
class WaveBuild {
 public:
  WaveBuild(const Lattice& lat, const WaveConfig& cfg, const FrontCalibration& cal, const GcmInput& in, ExtendedObjects& ext,
            GcmData& ws, const GcmOptions& opt)
      : lat_(lat), cfg_(cfg), cal_(cal), in_(in), ext_(ext), ws_(ws), sv_(GcmDataAccess::solver(ws)), opt_(opt), open_(lat.open()), n_(lat.size()),
        nx_(lat.nx()), ny_(lat.ny()), nz_(lat.nz()), sy_(static_cast<long>(lat.stride_y())), sz_(static_cast<long>(lat.stride_z())), D_(lat.distal_axes()),
        iso_(cfg.stencil == StencilKind::isotropic),
        chg_(sv_.tile_chg.data() + sv_.tile_guard), elo_(sv_.tile_elo.data() + sv_.tile_guard), ehi_(sv_.tile_ehi.data() + sv_.tile_guard),
        tmc_(sv_.tile_tmp1.data() + sv_.tile_guard), tmy_(sv_.tile_tmp2.data() + sv_.tile_guard), act_(sv_.tile_active.data()),
        keep_(sv_.tile_keep.data() + sv_.tile_guard), steppable_(sv_.tile_steppable.data()), nw_(static_cast<long>(sv_.tile_words)),
        sy_bits_(sv_.ntx), sz_bits_(static_cast<long>(sv_.ntx) * lat.ny()), ps_(lat.plane_size()), ps32_(static_cast<uint32_t>(ps_)) {
    info_.map = cfg.map_v > 0 ? TimeMap{0.0, cfg.map_tau0, cfg.map_v, lat.cell_m(), lat.model().c}
                              : TimeMap{0.0, cal.tau_offset, cal.v_radial, lat.cell_m(), lat.model().c};
    info_.gamma_eff = lat.h3() ? cal.gamma_eff : 0.0;
    info_.h = cfg.h;
    info_.start_distal = in.distal0;
    wz_ = static_cast<float>(info_.gamma_eff);
    // One weight, stride and tile-bit stride per distal axis; the first is H3's α.
    wzs_[0] = wz_;
    for (int a = 0; a < D_; ++a) {
      szs_[a] = static_cast<long>(lat.stride_z(a));
      szb_[a] = static_cast<long>(lat.level_stride(a)) * sz_bits_;
      if (a > 0) wzs_[a] = static_cast<float>(effective_gamma(cfg, lat.gamma(a)));
    }
    chg_lo_ = keep_lo_ = nw_;
  }

  GcmInfo run() {
    const auto wall0 = std::chrono::steady_clock::now();
#ifdef LIMBWAVE_PROFILE
    auto _pt = wall0;
#endif
    reset_workspace();
    if (!seed_start()) return info_;
    PROF(0);
    spread_changes();
    if (opt_.full_sweep) sweep_all();
    set_kernel();
    // The thread team: T threads (this one and T − 1 workers) split the tile words of each step,
    // and each queries the front cells of its own words; every per-cell result is independent of
    // the split, so G is bit-identical for any T. One team run (two barriers) per step.
    T_ = std::max(1, std::min(opt_.threads, static_cast<int>(sv_.parts.size())));
    Team team(T_, sv_.parts);
    split_.assign(static_cast<size_t>(T_) + 1, 0);
    sv_.frozen_obstacles.clear();
    sv_.reclosed.clear();
    std::fill(sv_.close_stamp.begin(), sv_.close_stamp.end(), 0u);
    ws_.passages.clear();
    cur_ = ws_.u.data();
    nxt_ = sv_.un.data();
    auto part = [this](int t, ThreadPart& tp) { kernel_part(t, tp); };
    int step = 0;
    for (step = 1; step <= in_.max_steps; ++step) {
      step_ = step;
      st_ = static_cast<uint32_t>(step);
      kern_.tau_prev = h_ * static_cast<float>(step - 1);  // read by the team after the barrier
      // Eq. (19) on every active tile, then, per tile while it is in cache: did it change, which
      // cells crossed u_th (eq. 21) and which lie on the front. Then effective objects (eq. 22):
      // front cells occupied by an extended object at this step's real time join Ω and freeze;
      // they stop evolving and stop conducting (zero flux).
      const double tau = cfg_.h * step;
      treal_ = info_.map.t(tau);
      ext_.set_time(treal_);  // before the team runs: the threads only read the objects
      split_words();
      team.run(part);
      PROF(1);
      size_t frozen_unreached = 0;
      const bool alive = merge_parts(frozen_unreached);
      std::swap(cur_, nxt_);
      // The front has died out when no cell changed at all (with the snap rule a settled wave is
      // exactly stationary); the lattice is covered when every evolving cell has its b (counted
      // before this step's freezing, as the step is defined).
      const bool covered = unreached_ == 0;
      unreached_ -= frozen_unreached;
      PROF(3);
      freeze_new();
      PROF(4);
      if (cfg_.reopen_dt > 0 && treal_ >= next_reopen_) reopen_passed();
      PROF(6);
      spread_changes();
      if (opt_.full_sweep) sweep_all();
      PROF(5);
      info_.steps = step;
      info_.tau_end = tau;
      if (opt_.on_step) opt_.on_step(step, tau, treal_, cur_, ws_, ext_);
      // No target left to meet (all lost) or past the horizon: the rest cannot change the plan.
      if (treal_ >= in_.horizon || !ext_.target_ahead()) { info_.stop = StopReason::horizon; break; }
      if (!alive) { info_.stop = StopReason::front_died; break; }
      if (covered) { info_.stop = StopReason::covered; break; }
    }
    team.finish();
    std::sort(ws_.passages.begin(), ws_.passages.end(),
              [](const Passage& x, const Passage& y) { return x.cell < y.cell || (x.cell == y.cell && x.b < y.b); });
    if (step > in_.max_steps) info_.stop = StopReason::step_limit;
    if (cur_ != ws_.u.data()) std::copy(sv_.un.begin(), sv_.un.end(), ws_.u.begin());
    info_.reached = updatable_ - unreached_ - info_.n_target - info_.n_obstacle + info_.source_cells;
    info_.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
    return info_;
  }

 private:
  // Every per-build array to its initial state; the open lattice's weight sums once per (lattice,
  // stencil, γ).
  void reset_workspace() {
    const float key = wz_ + wzs_[1] * 7.f + wzs_[2] * 13.f + static_cast<float>(cfg_.stencil) * 1000.f;
    if (sv_.cs_key != key) {
      sv_.cs_key = key;
      for (size_t i = 0; i < n_; ++i) sv_.cs_open[i] = open_[i] ? conduction_sum(lat_, open_, i, cfg_.stencil, wzs_) : -1.f;
    }
    std::fill(ws_.u.begin(), ws_.u.end(), 0.f);
    std::fill(ws_.b.begin(), ws_.b.end(), kInf);
    ws_.descendable.clear();  // every reached cell is valid for the descent until mark_descendable()
    std::fill(ws_.cls.begin(), ws_.cls.end(), 0);
    std::fill(ws_.obj.begin(), ws_.obj.end(), -1);
    std::fill(ws_.freeze_step.begin(), ws_.freeze_step.end(), -1);
    std::fill(sv_.plane_stamp.begin(), sv_.plane_stamp.end(), 0);
    std::fill(sv_.plane_clear.begin(), sv_.plane_clear.end(), -static_cast<double>(kInf));
    for (ThreadPart& tp : sv_.parts) tp.clear_step();
    for (auto* v : {&sv_.tile_chg, &sv_.tile_elo, &sv_.tile_ehi, &sv_.tile_keep, &sv_.tile_tmp1, &sv_.tile_tmp2, &sv_.tile_active})
      std::fill(v->begin(), v->end(), 0ull);
    for (size_t i = 0; i < n_; ++i) ws_.flag[i] = open_[i] ? kCellOpen : 0;
  }

  // Tile bookkeeping: a tile is stepped when it or one of its 26 neighbour tiles changed in the
  // previous step; otherwise its update would reproduce its values exactly (all inputs equal), so
  // stepping a tile that need not be stepped is harmless too. Rows are padded to a multiple of
  // kTile cells, so tile T holds the cells [8T, 8T + 8) and one flat bitset over all tiles holds
  // a tile per bit: the neighbour along x is the next bit, along j the bit ntx on, along α the
  // bit ntx·ny on. chg_ / elo_ / ehi_: tiles that changed, whose first / last cell changed (so
  // the tile before / after must be stepped); chg_lo_..chg_hi_ bounds their words. keep_: tiles
  // with a front cell after their step; they are stepped again next step even if nothing around
  // them changed (that reproduces their values), so every front cell is in a stepped tile and the
  // kernel lists the whole front (the objects move, so a resting front cell must still be queried
  // every step).
  void changed_at(size_t idx) {
    const size_t T = idx / kTile, lane = idx % kTile;
    const long q = static_cast<long>(T / 64);
    const uint64_t bit = 1ull << (T % 64);
    chg_[q] |= bit;
    if (lane == 0) elo_[q] |= bit;
    if (lane == kTile - 1) ehi_[q] |= bit;
    chg_lo_ = std::min(chg_lo_, q);
    chg_hi_ = std::max(chg_hi_, q);
  }

  // Tiles to step next (act_, sv_.active_words): the changed tiles spread along x at their edges,
  // then dilated by one row in j and one level in α (the 3 × 3 rows around each), restricted to
  // tiles with an open cell. Clears the changed sets and the scratch.
  void spread_changes() {
    sv_.active_words.clear();
    if (chg_hi_ < 0 && keep_hi_ < 0) return;
    const long dy = sy_bits_ / 64 + 1, dz = lat_.h3() ? szb_[D_ - 1] / 64 + 1 : 0;
    if (chg_hi_ < 0) chg_lo_ = chg_hi_ = keep_lo_;  // only kept tiles: an empty changed range there
    const long clo = chg_lo_ - 1, chi = chg_hi_ + 1;
    for (long q = clo; q <= chi; ++q)
      tmc_[q] = chg_[q] | (elo_[q] >> 1) | (elo_[q + 1] << 63) | (ehi_[q] << 1) | (ehi_[q - 1] >> 63);
    const long ylo = clo - dy, yhi = chi + dy;
    for (long q = ylo; q <= yhi; ++q) tmy_[q] = tmc_[q] | shl_word(tmc_, q, sy_bits_) | shr_word(tmc_, q, sy_bits_);
    long alo = std::max(0L, ylo - dz), ahi = std::min(nw_ - 1, yhi + dz);
    if (keep_hi_ >= 0) {
      alo = std::min(alo, keep_lo_);
      ahi = std::max(ahi, keep_hi_);
    }
    for (long q = alo; q <= ahi; ++q) {
      uint64_t m = tmy_[q];
      for (int a = 0; a < D_; ++a) m |= shl_word(tmy_, q, szb_[a]) | shr_word(tmy_, q, szb_[a]);
      m = (m | keep_[q]) & steppable_[q];
      act_[q] = m;
      if (m) sv_.active_words.push_back(static_cast<uint32_t>(q));
    }
    std::fill(tmc_ + clo, tmc_ + chi + 1, 0ull);
    std::fill(tmy_ + ylo, tmy_ + yhi + 1, 0ull);
    std::fill(chg_ + chg_lo_, chg_ + chg_hi_ + 1, 0ull);
    std::fill(elo_ + chg_lo_, elo_ + chg_hi_ + 1, 0ull);
    std::fill(ehi_ + chg_lo_, ehi_ + chg_hi_ + 1, 0ull);
    if (keep_hi_ >= 0) std::fill(keep_ + keep_lo_, keep_ + keep_hi_ + 1, 0ull);
    chg_lo_ = keep_lo_ = nw_;
    chg_hi_ = keep_hi_ = -1;
  }

  void sweep_all() {
    sv_.active_words.clear();
    for (long q = 0; q < nw_; ++q) {
      act_[q] = steppable_[q];
      if (act_[q]) sv_.active_words.push_back(static_cast<uint32_t>(q));
    }
  }

  void mark_source(size_t idx) {
    ws_.u[idx] = 1.f;
    ws_.b[idx] = 0.f;
    ws_.flag[idx] |= kCellSource;
    changed_at(idx);
  }

  // The start spheroid L: radius R0 cells in x, R0·√γ levels in α (the ellipsoid of eq. 17), and
  // the weight sums of the cells that evolve; false when no start cell is open.
  bool seed_start() {
    if (D_ > 1) return seed_sources_n() && finish_seed();
    const double alpha0 = lat_.h3() ? in_.alpha0 : lat_.spec().alpha_star;
    const Vec3 g0 = lat_.to_grid(in_.xh0, alpha0);
    // The start cell: the nearest one if open, else the nearest open cell of the start spheroid's
    // box. A valid pose can round to a closed cell: with the elbow near straight the wrist lies
    // within a cell of the outer reach, and the nearest cell centre beyond it; its inner neighbour
    // is a fraction of a cell away and the descent's last step joins it to the true pose.
    size_t s0 = lat_.nearest(in_.xh0, alpha0);
    if (s0 == Lattice::npos || !open_[s0]) {
      const IkResult ik = inverse_kinematics(lat_.model(), in_.xh0, alpha0, 1e-6);
      s0 = ik.status == IkStatus::outside_annulus ? Lattice::npos : nearest_open_cell(lat_, g0, cfg_.start_radius, ik.q[0]);
    }
    if (s0 == Lattice::npos) return false;
    info_.start_cell = s0;
    const double R0 = cfg_.start_radius, Ra = lat_.h3() ? std::max(R0 * std::sqrt(cal_.gamma_model), 0.5) : 0.0;
    const int rx = static_cast<int>(std::ceil(R0)) + 1, rz = lat_.h3() ? static_cast<int>(std::ceil(Ra)) + 1 : 0;
    const long i0 = std::lround(g0.x()), j0 = std::lround(g0.y()), k0 = std::lround(g0.z());
    mark_source(s0);
    for (long k = k0 - rz; k <= k0 + rz; ++k)
      for (long j = j0 - rx; j <= j0 + rx; ++j)
        for (long i = i0 - rx; i <= i0 + rx; ++i) {
          if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_) continue;
          const size_t idx = (static_cast<size_t>(k) * ny_ + j) * nx_ + i;
          if (!open_[idx] || (ws_.flag[idx] & kCellSource)) continue;
          const double dx = (i - g0.x()) / R0, dy = (j - g0.y()) / R0, dz = lat_.h3() ? (k - g0.z()) / Ra : 0.0;
          if (dx * dx + dy * dy + dz * dz <= 1.0) mark_source(idx);
        }
    return finish_seed();
  }

  // H4, H5: the start cell (the nearest open one within start_radius cells in x and y and one
  // level along each distal axis, on the start's side of the shoulder's cut, as nearest_open_cell)
  // and the start ellipsoid L: R0 cells in x and y, R0·√γ_a levels along distal axis a (eq. 17).
  bool seed_sources_n() {
    const JointVec& d0 = in_.distal0;
    if (d0.size() != D_)
      throw std::invalid_argument("GcmInput::distal0 must hold the " + std::to_string(D_) + " distal angles of an " +
                                  space_name(lat_.spec().space) + " start, got " + std::to_string(d0.size()));
    const Lattice::GridN g0 = lat_.to_grid_n(in_.xh0, d0);
    long c0[5];
    for (int a = 0; a < 2 + D_; ++a) c0[a] = std::lround(g0[a]);
    const double R0 = hn_start_radius(lat_, cfg_.start_radius);
    // Visits every cell of the box c0 ± half[a] (padded coordinates) that lies in the lattice box.
    const auto for_box = [&](const long* half, auto&& f) {
      long lo[5] = {0, 0, 0, 0, 0}, hi[5] = {0, 0, 0, 0, 0}, c[5];
      for (int a = 0; a < 2 + D_; ++a) {
        lo[a] = c0[a] - half[a];
        hi[a] = c0[a] + half[a];
      }
      for (c[4] = lo[4]; c[4] <= hi[4]; ++c[4])
        for (c[3] = lo[3]; c[3] <= hi[3]; ++c[3])
          for (c[2] = lo[2]; c[2] <= hi[2]; ++c[2])
            for (c[1] = lo[1]; c[1] <= hi[1]; ++c[1])
              for (c[0] = lo[0]; c[0] <= hi[0]; ++c[0]) {
                if (c[0] < 0 || c[1] < 0 || c[0] >= nx_ || c[1] >= ny_) continue;
                size_t kp = 0;
                bool inside = true;
                for (int a = 0; a < D_; ++a) {
                  inside &= c[2 + a] >= 0 && c[2 + a] < lat_.levels(a) + 2;
                  kp += static_cast<size_t>(std::max(0L, c[2 + a])) * lat_.level_stride(a);
                }
                if (!inside) continue;
                f((kp * ny_ + static_cast<size_t>(c[1])) * nx_ + static_cast<size_t>(c[0]), c);
              }
    };
    size_t s0 = lat_.nearest(in_.xh0, d0);
    if (s0 == Lattice::npos || !open_[s0]) {
      s0 = Lattice::npos;
      const IkResult ik = inverse_kinematics(lat_.model(), in_.xh0, d0, 1e-6);
      if (ik.status == IkStatus::outside_annulus) return false;
      const long r = static_cast<long>(std::ceil(R0));
      const long half[5] = {r, r, 1, 1, 1};
      double best = R0 * R0 + 1.0;
      for_box(half, [&](size_t idx, const long* c) {
        double d = 0;
        for (int a = 0; a < 2 + D_; ++a) d += (c[a] - g0[a]) * (c[a] - g0[a]);
        if (open_[idx] && d < best && std::abs(lat_.joints(idx)[0] - ik.q[0]) < 0.5) {
          best = d;
          s0 = idx;
        }
      });
    }
    if (s0 == Lattice::npos) return false;
    info_.start_cell = s0;
    double Ra[5] = {R0, R0, 1, 1, 1};
    long half[5] = {0, 0, 0, 0, 0};
    for (int a = 0; a < 2 + D_; ++a) {
      if (a >= 2) Ra[a] = R0 * std::sqrt(lat_.gamma(a - 2));
      half[a] = static_cast<long>(std::ceil(Ra[a])) + 1;
    }
    mark_source(s0);
    for_box(half, [&](size_t idx, const long* c) {
      if (!open_[idx] || (ws_.flag[idx] & kCellSource)) return;
      double d = 0;
      for (int a = 0; a < 2 + D_; ++a) d += ((c[a] - g0[a]) / Ra[a]) * ((c[a] - g0[a]) / Ra[a]);
      if (d <= 1.0) mark_source(idx);
    });
    return true;
  }

  // The weight sums of the cells that evolve, once the sources are marked.
  bool finish_seed() {
    // cs: the weight sum of the conducting neighbours for cells that evolve; −1 marks q_I = 0
    // (closed cells, L, and later Ω), which the kernel leaves unchanged.
    for (size_t idx = 0; idx < n_; ++idx) {
      if (ws_.flag[idx] & kCellSource) ++info_.source_cells;
      else if (ws_.flag[idx] & kCellOpen) ++updatable_;
      sv_.cs[idx] = (ws_.flag[idx] == kCellOpen) ? sv_.cs_open[idx] : -1.f;
    }
    std::copy(ws_.u.begin(), ws_.u.end(), sv_.un.begin());
    unreached_ = updatable_;
    return true;
  }

  void set_kernel() {
    step_fn_ = wave_step_fn(iso_, D_, opt_.kernel);
    wa_ = iso_ ? 2.f / 3.f : 1.f;
    wd_ = iso_ ? 1.f / 6.f : 0.f;
    h_ = static_cast<float>(cfg_.h);
    th_ = static_cast<float>(cfg_.u_th);
    kern_ = KernelParams{h_, static_cast<float>(cfg_.d0), wa_, wd_, wz_, static_cast<float>(cfg_.snap),
                       static_cast<float>(cfg_.front_lo), static_cast<float>(cfg_.front_hi), th_, 0.f, wzs_[1], wzs_[2]};
  }

  // The words split so that every thread steps about as many tiles (not words: a word holds 1 to
  // 64 active tiles): thread t steps words [split_[t], split_[t+1]).
  void split_words() {
    const size_t nwords_step = sv_.active_words.size();
    if (T_ > 1) {
      size_t total = 0;
      for (const uint32_t q : sv_.active_words) total += popcount64(act_[q]);
      size_t acc = 0, wi = 0;
      for (int t = 1; t < T_; ++t) {
        const size_t want = total * static_cast<size_t>(t) / static_cast<size_t>(T_);
        while (wi < nwords_step && acc < want) acc += popcount64(act_[sv_.active_words[wi++]]);
        split_[static_cast<size_t>(t)] = wi;
      }
    }
    split_[static_cast<size_t>(T_)] = nwords_step;
  }

  // One front cell of thread t against the objects at this step's real time, frozen in the new
  // state (nxt_). pstamp, parm, pclear: the thread's caches per wrist position (plane cell): the
  // step of its arm query, its result, and a real time before which the arm and the hand of any
  // angle are clear of every object for certain (ExtendedObjects::clear_until); skipping those
  // cells gives exactly what querying them would (tests/test_extended.cpp checks the bound).
  // idx = level · plane size + p.
  void query_cell(uint32_t idx, uint32_t level, uint32_t p, uint32_t* pstamp, int16_t* parm, double* pclear, ThreadPart& tp) {
    const Touch tc = touch_now(level, p, pstamp, parm, pclear);
    if (tc.cls == CellClass::free) return;
    ws_.flag[idx] |= kCellFrozen;
    ws_.ufreeze[idx] = nxt_[idx];
    nxt_[idx] = 0.f;
    sv_.cs[idx] = -1.f;
    ws_.cls[idx] = static_cast<uint8_t>(tc.cls);
    ws_.obj[idx] = static_cast<int16_t>(tc.object);
    ws_.freeze_step[idx] = step_;
    if (ws_.b[idx] == kInf) ++tp.frozen_unreached;  // leaves the evolving cells without a b
    (tc.cls == CellClass::target ? tp.n_target : tp.n_obstacle)++;
    tp.frozen.push_back(idx);
  }

  // What touches the cell (padded level kp, plane position p) at this step's real time: the same as
  // ext_.classify(lat_.pose(idx)), through the caches of one thread (see query_cell).
  Touch touch_now(uint32_t level, uint32_t p, uint32_t* pstamp, int16_t* parm, double* pclear) {
    if (treal_ < pclear[p]) return {};  // arm and hand clear of everything for a while yet
    if (pstamp[p] != st_) {  // the arm does not depend on α: one query per wrist position
      pstamp[p] = st_;
#ifdef LIMBWAVE_PROFILE
      g_prof[7] += 1;
#endif
      const Vec2& wrist = lat_.wrist_at(p);
      const int arm = ext_.arm_touch(lat_.elbow_at(p), wrist);
      // −1: free arm, hand may touch; kHandClear: free arm and nothing within a hand's reach.
      parm[p] = static_cast<int16_t>(arm != -1 ? arm : (ext_.hand_may_touch(wrist) ? -1 : kHandClear));
      if (parm[p] == kHandClear) {
        const Vec2& e = lat_.elbow_at(p);
        const Aabb2 box{Vec2(0, 0).cwiseMin(e).cwiseMin(wrist), Vec2(0, 0).cwiseMax(e).cwiseMax(wrist)};
        pclear[p] = ext_.clear_until(box);
      }
    }
    const int16_t pa = parm[p];
    if (pa == kHandClear) return {};
    if (pa != -1) return {CellClass::obstacle, pa};
    if (D_ > 1) return ext_.distal_touch(lat_.pose_at(p, level));
    return ext_.hand_touch(lat_.wrist_at(p), lat_.tip_at(p, level));
  }
  // The same between the team's runs (closing and re-opening), through thread 0's caches: the team
  // is idle then, and a cache entry holds for whichever thread reads it next (same step, same time).
  Touch touch_now(size_t idx) {
    const uint32_t level = static_cast<uint32_t>(idx / ps_), p = static_cast<uint32_t>(idx - level * ps_);
    return touch_now(level, p, sv_.plane_stamp.data(), sv_.plane_arm.data(), sv_.plane_clear.data());
  }

  // Thread t's share of a step: the kernel on its tile words, then the front cells' queries.
  void kernel_part(int t, ThreadPart& tp) {
    const size_t w0 = split_[static_cast<size_t>(t)], w1 = split_[static_cast<size_t>(t) + 1];
    uint32_t* const pstamp = sv_.plane_stamp.data() + static_cast<size_t>(t) * ps_;
    int16_t* const parm = sv_.plane_arm.data() + static_cast<size_t>(t) * ps_;
    double* const pclear = sv_.plane_clear.data() + static_cast<size_t>(t) * ps_;
    uint8_t lanes[64] = {};  // front-band bits per tile of one mask word
    for (size_t wi = w0; wi < w1; ++wi) {
      const uint32_t q = sv_.active_words[wi];
      const uint64_t m = act_[q];
      act_[q] = 0;
      const size_t base = static_cast<size_t>(q) * 64 * kTile;
      const RowScan sc = step_fn_(cur_, nxt_, sv_.cs.data(), ws_.b.data(), base, m, sy_, szs_, kern_, lanes);
      tp.cell_updates += static_cast<size_t>(sc.tiles) * kTile;
      // Each word belongs to one thread: plain stores (the sets are zero before the kernel).
      if (sc.changed) {
        chg_[q] = sc.changed;
        elo_[q] = sc.edge_lo;
        ehi_[q] = sc.edge_hi;
        tp.chg_lo = std::min(tp.chg_lo, static_cast<long>(q));
        tp.chg_hi = std::max(tp.chg_hi, static_cast<long>(q));
      }
      // The front band's cells, queried while their tiles are in cache (each tile is stepped
      // once per step, and a tile with a front cell is stepped again next step, so this is the
      // whole front). Freezing writes only the new state and the weight sum of the cell itself,
      // which no later tile of this step reads: every tile reads the old state and its own sums.
      tp.reached += static_cast<size_t>(sc.reached);
      if (sc.front) {
        keep_[q] = sc.front;
        tp.keep_lo = std::min(tp.keep_lo, static_cast<long>(q));
        tp.keep_hi = std::max(tp.keep_hi, static_cast<long>(q));
      }
      for (uint64_t a = sc.front; a; a &= a - 1) {
        const int tt = __builtin_ctzll(a);
        const uint32_t t0 = static_cast<uint32_t>(base + static_cast<size_t>(tt) * kTile);  // < 2^32 cells
        const uint32_t level = t0 / ps32_, p0 = t0 - level * ps32_;  // a tile lies in one row, so in one level
        for (unsigned l = lanes[tt]; l; l &= l - 1) {
          ++tp.queries;
          const uint32_t lane = static_cast<uint32_t>(__builtin_ctz(l));
          query_cell(t0 + lane, level, p0 + lane, pstamp, parm, pclear, tp);
        }
      }
    }
  }

  // The threads' results merged in thread order, which is the order of the tile words: the same
  // list for any T. Returns whether any cell changed (the front is alive).
  bool merge_parts(size_t& frozen_unreached) {
    bool any_change = false;
    sv_.frozen_now.clear();
    for (ThreadPart& tp : sv_.parts) {
      any_change |= tp.chg_hi >= 0;
      chg_lo_ = std::min(chg_lo_, tp.chg_lo);
      chg_hi_ = std::max(chg_hi_, tp.chg_hi);
      keep_lo_ = std::min(keep_lo_, tp.keep_lo);
      keep_hi_ = std::max(keep_hi_, tp.keep_hi);
      info_.cell_updates += tp.cell_updates;
      unreached_ -= tp.reached;
      frozen_unreached += tp.frozen_unreached;
      info_.n_target += tp.n_target;
      info_.n_obstacle += tp.n_obstacle;
      info_.queries += tp.queries;
      sv_.frozen_now.insert(sv_.frozen_now.end(), tp.frozen.begin(), tp.frozen.end());
      tp.clear_step();
    }
    return any_change;
  }

  bool conducts(size_t j) const { return (ws_.flag[j] & kCellOpen) && !(ws_.flag[j] & kCellFrozen); }

  // Recomputes the weight sums of a cell whose conduction changed and of its neighbours (from the
  // flags, in a fixed order, so the result does not depend on the order of the changes).
  void resum_around(uint32_t idx) {
    for (int dk = lat_.h3() ? -1 : 0; dk <= (lat_.h3() ? 1 : 0); ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) resum(idx + dk * sz_ + dj * sy_ + di);
    // H4, H5: along the further distal axes the stencil has only its two face neighbours.
    for (int a = 1; a < D_; ++a) {
      resum(idx + szs_[a]);
      resum(idx - szs_[a]);
    }
  }
  void resum(size_t j) {
    if (ws_.flag[j] != kCellOpen) return;  // only cells that still evolve carry a sum
    float c = wa_ * (float(conducts(j + 1)) + float(conducts(j - 1)) + float(conducts(j + sy_)) + float(conducts(j - sy_)));
    if (iso_)
      c += wd_ * (float(conducts(j + 1 + sy_)) + float(conducts(j + 1 - sy_)) + float(conducts(j - 1 + sy_)) +
                  float(conducts(j - 1 - sy_)));
    for (int a = 0; a < D_; ++a) c += wzs_[a] * (float(conducts(j + szs_[a])) + float(conducts(j - szs_[a])));
    sv_.cs[j] = c;
  }

  // The neighbours of new Ω cells lose a conducting neighbour.
  void freeze_new() {
    if (sv_.frozen_now.empty()) return;
    for (uint32_t idx : sv_.frozen_now) changed_at(idx);
    for (uint32_t idx : sv_.frozen_now) resum_around(idx);
    if (cfg_.reopen_dt > 0)
      for (uint32_t idx : sv_.frozen_now)
        if (ws_.cls[idx] == static_cast<uint8_t>(CellClass::obstacle)) sv_.frozen_obstacles.push_back(idx);
  }

  // Effective obstacles whose object has left them open again (extended mode): the front waiting
  // behind them (a neighbour at u ≥ u_th) re-enters, so their b — and that of the region beyond —
  // is the time at which the limb can go on after the obstacle has passed. The waiting cells an
  // object enters close first (close_entered_waiters), so the front goes on only from where a limb
  // could have waited unhit; they open again in the same way, and are reached anew.
  void reopen_passed() {
    next_reopen_ = treal_ + cfg_.reopen_dt;
    close_entered_waiters();
    sv_.reopened_now.clear();
    // A cell of Ω with no waiting neighbour before the closing has none after it (closing only takes
    // waiting cells away, re-opening makes none: a re-opened cell is at u = 0): omega_waits says
    // which to look at again.
    const uint8_t* w = sv_.omega_waits.data();
    const auto passed = [&](uint32_t idx) {
      if (!*w++ || touch_now(idx).cls != CellClass::free) return false;
      bool waiting = false;
      for_faces(idx, [&](size_t j) { waiting |= ws_.flag[j] == kCellOpen && cur_[j] >= th_; });
      return waiting;
    };
    size_t keep_n = 0;
    for (const uint32_t idx : sv_.frozen_obstacles) {
      if (passed(idx)) {
        open_again(idx);
        ++info_.reopened;
        continue;
      }
      sv_.frozen_obstacles[keep_n++] = idx;
    }
    sv_.frozen_obstacles.resize(keep_n);
    keep_n = 0;
    // The cells closed just now come last and have no entry: an object touches them (they stay).
    const size_t listed = sv_.omega_waits.size() - (static_cast<size_t>(w - sv_.omega_waits.data()));
    for (size_t k = 0; k < sv_.reclosed.size(); ++k) {
      const uint32_t idx = sv_.reclosed[k];
      if (k < listed && passed(idx)) {
        ws_.passages.push_back({idx, ws_.b[idx], ws_.close_tau[idx], 0});  // the stay that the object ended
        open_again(idx);
        continue;
      }
      sv_.reclosed[keep_n++] = idx;
    }
    sv_.reclosed.resize(keep_n);
    for (uint32_t idx : sv_.reopened_now) changed_at(idx);
    for (uint32_t idx : sv_.reopened_now) resum_around(idx);
  }

  void open_again(uint32_t idx) {
    ws_.flag[idx] &= static_cast<uint8_t>(~(kCellFrozen | kCellReclosed));
    ws_.cls[idx] = static_cast<uint8_t>(CellClass::free);
    ws_.obj[idx] = -1;
    ws_.b[idx] = kInf;  // reached again from now on
    ++unreached_;
    --info_.n_obstacle;
    sv_.reopened_now.push_back(idx);
  }

  // The face neighbours of a cell (4 in H2, 6 in H3); an open cell has them all in the box (the
  // lattice's rim is closed).
  template <class F>
  void for_faces(size_t idx, F&& f) const {
    for (const long o : {1L, -1L, sy_, -sy_}) f(static_cast<size_t>(static_cast<long>(idx) + o));
    for (int a = 0; a < D_; ++a) {
      f(static_cast<size_t>(static_cast<long>(idx) + szs_[a]));
      f(static_cast<size_t>(static_cast<long>(idx) - szs_[a]));
    }
  }

  // The front waits in the reached cells next to Ω (effective obstacles and cells closed so): those
  // an object touches now as the front's query would (any object on the arm, an obstacle or the
  // ground on the hand) close — they freeze as effective obstacles and stop conducting, the
  // extended image of a moving object carving its way through the reached region. The eq. (19)
  // front had tested them only at the instant it passed them.
  void close_entered_waiters() {
    std::vector<uint32_t>& cand = sv_.reopened_now;  // scratch
    cand.clear();
    // Each candidate once per step (close_stamp), in the order of the lists: the result does not
    // depend on it (a cell closes on its own pose alone).
    // With it, how many waiting neighbours each cell of Ω has (omega_waits, in the lists' order).
    const uint32_t stamp = static_cast<uint32_t>(step_);
    sv_.omega_waits.clear();
    for (const std::vector<uint32_t>* list : {&sv_.frozen_obstacles, &sv_.reclosed})
      for (const uint32_t idx : *list) {
        uint8_t waits = 0;
        for_faces(idx, [&](size_t j) {
          if (ws_.flag[j] == kCellOpen && cur_[j] >= th_) {
            ++waits;
            if (sv_.close_stamp[j] != stamp) {
              sv_.close_stamp[j] = stamp;
              cand.push_back(static_cast<uint32_t>(j));
            }
          }
        });
        sv_.omega_waits.push_back(waits);
      }
    size_t n_closed = 0;
    for (const uint32_t j : cand) {
      const Touch tc = touch_now(j);
      if (tc.cls != CellClass::obstacle) continue;
      ws_.flag[j] |= kCellFrozen | kCellReclosed;
      ws_.close_tau[j] = static_cast<float>(cfg_.h * step_);
      ws_.ufreeze[j] = cur_[j];
      cur_[j] = 0.f;
      sv_.cs[j] = -1.f;
      ws_.cls[j] = static_cast<uint8_t>(CellClass::obstacle);
      ws_.obj[j] = static_cast<int16_t>(tc.object);
      ws_.freeze_step[j] = step_;
      ++info_.n_obstacle;
      ++info_.reclosed;
      cand[n_closed++] = j;
    }
    cand.resize(n_closed);
    for (uint32_t j : cand) changed_at(j);
    for (uint32_t j : cand) resum_around(j);
    sv_.reclosed.insert(sv_.reclosed.end(), cand.begin(), cand.end());
  }

  const Lattice& lat_;
  const WaveConfig& cfg_;
  const FrontCalibration& cal_;
  const GcmInput& in_;
  ExtendedObjects& ext_;
  GcmData& ws_;
  GcmData::Solver& sv_;
  const GcmOptions& opt_;
  const std::vector<uint8_t>& open_;
  const size_t n_;
  const int nx_, ny_, nz_;
  const long sy_, sz_;
  const int D_;                   // distal axes (0 H2, 1 H3, 2 H4, 3 H5)
  long szs_[3] = {0, 0, 0};       // flat stride of each distal axis
  long szb_[3] = {0, 0, 0};       // the same in tile bits
  float wzs_[3] = {0, 0, 0};      // stencil weight of each distal axis (γ_eff)
  const bool iso_;
  uint64_t* const chg_;
  uint64_t* const elo_;
  uint64_t* const ehi_;
  uint64_t* const tmc_;
  uint64_t* const tmy_;
  uint64_t* const act_;
  uint64_t* const keep_;
  const uint64_t* const steppable_;
  const long nw_;
  const long sy_bits_, sz_bits_;
  const size_t ps_;
  const uint32_t ps32_;
  GcmInfo info_;
  float wz_ = 0, wa_ = 0, wd_ = 0, h_ = 0, th_ = 0;
  KernelParams kern_{};
  StepFn step_fn_ = nullptr;
  long chg_lo_ = 0, chg_hi_ = -1, keep_lo_ = 0, keep_hi_ = -1;
  size_t updatable_ = 0, unreached_ = 0;
  double next_reopen_ = 0;
  int T_ = 1;
  std::vector<size_t> split_;
  float* cur_ = nullptr;
  float* nxt_ = nullptr;
  int step_ = 0;
  uint32_t st_ = 0;
  double treal_ = 0;
};

}  // namespace

double hn_start_radius(const Lattice& lat, double start_radius) {
  double R = start_radius;
  for (int a = 0; a < lat.distal_axes(); ++a) R = std::max(R, kHnMinStartLevels / std::sqrt(lat.gamma(a)));
  return R;
}

GcmInfo build_gcm(const Lattice& lat, const WaveConfig& cfg, const FrontCalibration& cal, const GcmInput& in,
                  ExtendedObjects& ext, GcmData& ws, const GcmOptions& opt) {
  return WaveBuild(lat, cfg, cal, in, ext, ws, opt).run();
}

}  // namespace limbwave
