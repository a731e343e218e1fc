#include "limbwave/gcm.hpp"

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

// What one thread of the solver collects during a step (merged by the calling thread). Aligned to
// a cache line: the threads update their parts tile word by tile word, and parts sharing a line
// made two threads slower than one.
struct alignas(64) ThreadPart {
  std::vector<uint32_t> frozen;  // cells frozen this step, in tile-word order
  // Ranges of tile-mask words with a changed tile / a front tile (empty: lo = max, hi = −1).
  long chg_lo = std::numeric_limits<long>::max(), chg_hi = -1;
  long keep_lo = std::numeric_limits<long>::max(), keep_hi = -1;
  // `reached`: cells that crossed u_th; `frozen_unreached`: cells frozen before they did;
  // `queries`: front cells queried.
  size_t cell_updates = 0, reached = 0, frozen_unreached = 0, n_target = 0, n_obstacle = 0, queries = 0;
  void clear_step();
};

// The solver's state inside GcmData: per-cell arrays only the build uses, per-thread parts and
// caches, the tile bitsets and the scratch lists.
struct GcmData::Solver {
  std::vector<float> un;               // the other ping-pong buffer of u
  std::vector<float> cs;               // Σ_taps w_J over the conducting neighbours J (Neumann) where the
                                       // cell evolves; −1 where q_I = 0 of eq. (19) (closed, L, Ω)
  std::vector<float> cs_open;          // cs of the open lattice before any plan (cached)
  float cs_key = -1;                   // which (stencil, γ) cs_open belongs to
  std::vector<uint32_t> plane_stamp;   // per thread × plane cell (ny × nx): step of the cached arm query
  std::vector<int16_t> plane_arm;      // cached arm touch: object, −1 (hand may touch) or −3 (nothing near)
  std::vector<double> plane_clear;     // per thread × plane cell: real time until which nothing can be near
  std::vector<ThreadPart> parts;       // per thread
  // Tiles: 8 cells along x (one AVX2 register); rows are padded to a multiple of 8 cells, so
  // tile T holds cells [8T, 8T + 8) and flat bitsets hold one bit per tile (64 per word).
  int ntx = 0;                  // tiles per row
  size_t tile_words = 0;        // words of a tile bitset
  long tile_guard = 0;          // zero words before and after the guarded bitsets (shifts stay in bounds)
  std::vector<uint64_t> tile_chg, tile_elo, tile_ehi;   // guarded: changed tiles, changed first / last cell
  std::vector<uint64_t> tile_keep;                      // guarded: tiles with a front cell (stepped again)
  std::vector<uint64_t> tile_tmp1, tile_tmp2;           // guarded scratch of the dilation, kept zero
  std::vector<uint64_t> tile_active;                    // tiles to step in this step
  std::vector<uint64_t> tile_steppable;                 // tiles with an open cell, off the padding rows
  std::vector<uint32_t> active_words;                   // words of tile_active that are not zero
  std::vector<uint32_t> frozen_now;           // cells frozen in the current step
  std::vector<uint32_t> frozen_obstacles;     // effective obstacles that may open again (extended mode)
  std::vector<uint32_t> reopened_now;         // of those, opened again in the current step
  std::vector<uint32_t> reclosed;             // kCellReclosed cells, which open again as the others do
  std::vector<uint8_t> omega_waits;           // per cell of frozen_obstacles then reclosed: waiting neighbours
  std::vector<uint32_t> close_stamp;          // step at which a cell was last a closing candidate
  std::vector<uint64_t> order, order_tmp;     // mark_descendable's passages in order of b
  std::vector<uint8_t> wait_done;             // scratch of find_late_target
};

// The one door to GcmData's solver state (a friend of GcmData).
struct GcmDataAccess {
  static GcmData::Solver& solver(GcmData& d) { return *d.solver_; }
  static const GcmData::Solver& solver(const GcmData& d) { return *d.solver_; }
};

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
constexpr float kInf = std::numeric_limits<float>::infinity();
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
  const long dy = sv.ntx / 64 + 1, dz = static_cast<long>(sv.ntx) * lat.ny() / 64 + 1;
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

LatticeSpec lattice_spec(const PlannerSettings& ps) {
  return {ps.space, ps.r > 0 ? ps.r : default_r(ps.space), ps.K, ps.alpha_star};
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

}  // namespace

float conduction_sum(const Lattice& lat, const std::vector<uint8_t>& conducts, size_t i, StencilKind st,
                     float gamma) {
  // Same grouping as step_body: axial, diagonal, α; each group summed in a fixed order.
  const long sy = static_cast<long>(lat.stride_y()), sz = static_cast<long>(lat.stride_z());
  const bool iso = st == StencilKind::isotropic;
  const float wa = iso ? 2.f / 3.f : 1.f, wd = iso ? 1.f / 6.f : 0.f;
  auto c = [&](long o) { return conducts[i + o] ? 1.f : 0.f; };
  float s = wa * (c(1) + c(-1) + c(sy) + c(-sy));
  if (iso) s += wd * (c(1 + sy) + c(1 - sy) + c(-1 + sy) + c(-1 - sy));
  if (lat.h3()) s += gamma * (c(sz) + c(-sz));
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
        nx_(lat.nx()), ny_(lat.ny()), nz_(lat.nz()), sy_(static_cast<long>(lat.stride_y())), sz_(static_cast<long>(lat.stride_z())),
        iso_(cfg.stencil == StencilKind::isotropic),
        chg_(sv_.tile_chg.data() + sv_.tile_guard), elo_(sv_.tile_elo.data() + sv_.tile_guard), ehi_(sv_.tile_ehi.data() + sv_.tile_guard),
        tmc_(sv_.tile_tmp1.data() + sv_.tile_guard), tmy_(sv_.tile_tmp2.data() + sv_.tile_guard), act_(sv_.tile_active.data()),
        keep_(sv_.tile_keep.data() + sv_.tile_guard), steppable_(sv_.tile_steppable.data()), nw_(static_cast<long>(sv_.tile_words)),
        sy_bits_(sv_.ntx), sz_bits_(static_cast<long>(sv_.ntx) * lat.ny()), ps_(lat.plane_size()), ps32_(static_cast<uint32_t>(ps_)) {
    info_.map = cfg.map_v > 0 ? TimeMap{0.0, cfg.map_tau0, cfg.map_v, lat.cell_m(), lat.model().c}
                              : TimeMap{0.0, cal.tau_offset, cal.v_radial, lat.cell_m(), lat.model().c};
    info_.gamma_eff = lat.h3() ? cal.gamma_eff : 0.0;
    info_.h = cfg.h;
    wz_ = static_cast<float>(info_.gamma_eff);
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
    if (sv_.cs_key != wz_ + static_cast<float>(cfg_.stencil) * 1000.f) {
      sv_.cs_key = wz_ + static_cast<float>(cfg_.stencil) * 1000.f;
      for (size_t i = 0; i < n_; ++i) sv_.cs_open[i] = open_[i] ? conduction_sum(lat_, open_, i, cfg_.stencil, wz_) : -1.f;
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
    const long dy = sy_bits_ / 64 + 1, dz = lat_.h3() ? sz_bits_ / 64 + 1 : 0;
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
      if (dz) m |= shl_word(tmy_, q, sz_bits_) | shr_word(tmy_, q, sz_bits_);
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
    step_fn_ = wave_step_fn(iso_, lat_.h3(), opt_.kernel);
    wa_ = iso_ ? 2.f / 3.f : 1.f;
    wd_ = iso_ ? 1.f / 6.f : 0.f;
    h_ = static_cast<float>(cfg_.h);
    th_ = static_cast<float>(cfg_.u_th);
    kern_ = KernelParams{h_, static_cast<float>(cfg_.d0), wa_, wd_, wz_, static_cast<float>(cfg_.snap),
                       static_cast<float>(cfg_.front_lo), static_cast<float>(cfg_.front_hi), th_, 0.f};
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
      const RowScan sc = step_fn_(cur_, nxt_, sv_.cs.data(), ws_.b.data(), base, m, sy_, sz_, kern_, lanes);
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
        for (int di = -1; di <= 1; ++di) {
          const size_t j = idx + dk * sz_ + dj * sy_ + di;
          if (ws_.flag[j] != kCellOpen) continue;  // only cells that still evolve carry a sum
          float c = wa_ * (float(conducts(j + 1)) + float(conducts(j - 1)) + float(conducts(j + sy_)) + float(conducts(j - sy_)));
          if (iso_)
            c += wd_ * (float(conducts(j + 1 + sy_)) + float(conducts(j + 1 - sy_)) + float(conducts(j - 1 + sy_)) +
                        float(conducts(j - 1 - sy_)));
          if (lat_.h3()) c += wz_ * (float(conducts(j + sz_)) + float(conducts(j - sz_)));
          sv_.cs[j] = c;
        }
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
    for (const long o : {1L, -1L, sy_, -sy_, sz_, -sz_}) {
      if (!lat_.h3() && (o == sz_ || o == -sz_)) continue;
      f(static_cast<size_t>(static_cast<long>(idx) + o));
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

GcmInfo build_gcm(const Lattice& lat, const WaveConfig& cfg, const FrontCalibration& cal, const GcmInput& in,
                  ExtendedObjects& ext, GcmData& ws, const GcmOptions& opt) {
  return WaveBuild(lat, cfg, cal, in, ext, ws, opt).run();
}

namespace {

// The ended passages of a cell (sorted by b), empty for most.
std::pair<const Passage*, const Passage*> passages_of(const GcmData& ws, size_t idx) {
  if (ws.descendable.empty() || !(ws.descendable[idx] & kHasPassages)) return {nullptr, nullptr};
  const Passage* const lo = ws.passages.data() + ws.passage_at[idx];
  const Passage* const end = ws.passages.data() + ws.passages.size();
  const Passage* hi = lo;
  while (hi != end && hi->cell == idx) ++hi;
  return {lo, hi};
}

// Until when (τ) the current passage of a reached cell lasts: until an object entered it if it is
// closed now (kCellReclosed), else for good.
double now_end(const GcmData& ws, size_t idx) {
  return (ws.flag[idx] & kCellFrozen) ? double(ws.close_tau[idx]) : std::numeric_limits<double>::infinity();
}

// The τ from which the limb can be in cell idx and stay there until τ = `leave`, +inf if it
// cannot: the cell's b (reached, descendable) unless an object entered it before `leave`
// (kCellReclosed), or an earlier passage of it that lasted until then (extended mode, where
// waiting cells close when an object enters them: WaveBuild::close_entered_waiters).
double b_at(const GcmData& ws, size_t idx, double leave = std::numeric_limits<double>::infinity()) {
  const uint8_t f = ws.flag[idx];
  if (!(f & kCellOpen)) return kInf;
  double v = kInf;
  const bool now_ok = (!(f & kCellFrozen) || (f & kCellReclosed)) && now_end(ws, idx) >= leave;
  if (now_ok && ws.b[idx] != kInf && (ws.descendable.empty() || (ws.descendable[idx] & kPassageNow))) v = ws.b[idx];
  const auto [p0, p1] = passages_of(ws, idx);
  for (const Passage* p = p0; p != p1 && p->b < v; ++p)
    if (p->descendable && p->end >= leave) v = p->b;
  return v;
}

// A reached cell the descent may pass (held until `leave`, +inf: for good).
bool valid_cell(const GcmData& ws, size_t idx, double leave = std::numeric_limits<double>::infinity()) {
  return b_at(ws, idx, leave) != kInf;
}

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

JointVec ik_clamped(const LimbModel& m, const Vec2& xh, double alpha) {
  Vec2 x = xh;
  const double d = x.norm(), lo = std::abs(m.upper_arm() - m.forearm()), hi = m.upper_arm() + m.forearm();
  if (d > hi) x *= hi / d;
  if (d < lo && d > 0) x *= lo / d;
  return inverse_kinematics(m, x, alpha, 1e-9).q;
}

}  // namespace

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
  for (const uint64_t o : order) {
    const size_t id = static_cast<uint32_t>(o);
    const bool current = id < n;
    const uint32_t cell = current ? static_cast<uint32_t>(id) : ws.passages[id - n].cell;
    const float b = current ? ws.b[cell] : ws.passages[id - n].b;
    bool ok = (ws.flag[cell] & kCellSource) != 0;
    for (int dk = -kr; dk <= kr && !ok; ++dk)
      for (int dj = -1; dj <= 1 && !ok; ++dj)
        for (int di = -1; di <= 1 && !ok; ++di) {
          const size_t j = static_cast<size_t>(static_cast<long>(cell) + di + dj * sy + dk * sz);
          ok = (ws.descendable[j] & kPassageNow) && ws.b[j] < b && now_end(ws, j) >= b;
          const auto [p0, p1] = passages_of(ws, j);
          for (const Passage* p = p0; p != p1 && !ok && p->b < b; ++p) ok = p->descendable && p->end >= b;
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
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!(ws.flag[idx] & kCellFrozen) || ws.cls[idx] != static_cast<uint8_t>(CellClass::target)) continue;
    double b = 0;  // the limb waits in the neighbour until the contact
    const size_t nb = best_neighbour(lat, ws, idx, std::numeric_limits<double>::infinity(), ws.freeze_step[idx] * ps.h, &b);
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
    p.t = std::max(info.map.t(taus[i]), tr.points.back().t + 1e-9);
    p.q = ik_clamped(m, p.xh, p.alpha);
    // Keep the shoulder continuous along the path (no wrap jumps when the shoulder is continuous).
    p.q[0] = tr.points.back().q[0] + wrap_angle(p.q[0] - tr.points.back().q[0]);
    tr.points.push_back(p);
  }
  if (front_times) {
    front_times->clear();
    for (const PathPoint& p : tr.points) front_times->push_back(p.t);
  }
  // Inside the start spheroid b is 0 (it is held at u = 1), so the map gives the first points too
  // early; near a frozen target the last step may be short in τ.
  retime(tr, m, h3, timing);
}

}  // namespace

namespace {

// The length of the handspace segment a → b in the eq.-17 metric √(‖Δx‖² + γ0 Δα²) (Δα = 0 in H2).
double eq17_length(const LimbModel& m, const PathPoint& a, const PathPoint& b, bool h3) {
  const double da = h3 ? b.alpha - a.alpha : 0.0;
  return std::sqrt((b.xh - a.xh).squaredNorm() + m.wrist_gamma0() * da * da);
}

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
      JointVec qq = k == pieces ? b.q : ik_clamped(m, a.xh + f * (b.xh - a.xh), a.alpha + f * (b.alpha - a.alpha));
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

Trajectory descend(const Lattice& lat, const GcmData& ws, const GcmInfo& info, size_t target, const Vec2& xh0,
                   double alpha0, std::vector<double>* front_times, const PathTiming& timing) {
  Trajectory tr;
  if (target == Lattice::npos) return tr;
  const double ge = lat.h3() ? info.gamma_eff : 1.0;
  tr.model = lat.model();
  tr.target_cell = target;
  tr.target_object = ws.obj[target];
  tr.hand_angle = lat.pose(target).hand_angle;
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
    const double cells = std::max((B.xh - A.xh).norm() / lat.cell_m(), h3 && lat.dalpha() > 0 ? std::abs(da) / lat.dalpha() : 0.0);
    const int steps = std::max(1, static_cast<int>(std::ceil(3 * cells)));
    double q0 = A.q[0];
    for (int k = 1; k <= steps; ++k) {
      const double u = static_cast<double>(k) / steps;
      const Vec2 x = A.xh + u * (B.xh - A.xh);
      const double al = A.alpha + u * da;
      const IkResult ik = inverse_kinematics(m, x, al, 1e-9);
      if (!ik.ok() || !within_limits(m, ik.q, 1e-9)) return false;
      if (std::abs(wrap_angle(ik.q[0] - q0)) > 0.3) return false;  // a shoulder jump (the cut)
      q0 = q0 + wrap_angle(ik.q[0] - q0);
      const size_t c = grid_nearest(lat, lat.to_grid(x, al));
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
    JointVec qq = ik_clamped(model, a.xh + s * (b.xh - a.xh), a.alpha + s * (b.alpha - a.alpha));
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

std::pair<double, double> fit_time_map(const Lattice& lat, const WaveConfig& cfg, const FrontCalibration& cal) {
  static std::mutex mu;
  static std::map<std::string, std::pair<double, double>> cache;
  const LimbModel& m = lat.model();
  std::ostringstream key;
  key.precision(17);
  key << cal.key << " r=" << lat.r() << " K=" << lat.levels() << " cell=" << lat.cell_m() << " da=" << lat.dalpha();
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
  in.horizon = 1e9;
  in.max_steps = static_cast<int>(60.0 / (cal.v_radial * cfg.h)) + 50;  // the front past 45 cells
  build_gcm(lat, c, cal, in, ext, ws);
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
  const bool h3 = ps.space == Space::H3;
  if (!(ps.r == 0 || ps.r >= 2)) bad("r", "0 (the default) or >= 2 cells", ps.r);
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
      const double h_max = max_monotone_h(ps.stencil, ps.d0, gamma, h3);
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
