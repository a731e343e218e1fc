// The oracle's search (see oracle_search.hpp for the algorithm and its resolution).
#include "oracle_search.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>

namespace limbwave {
namespace {

constexpr int kNever = std::numeric_limits<int>::max();
constexpr int kStart = -1;  // the start configuration as a search node
// Largest shoulder-angle change allowed between two consecutive poses of a move, rad: the
// lattice's own cut threshold (lattice.cpp), so a move never jumps where the wave may not pass.
constexpr double kJump = 0.6;

struct Move {
  int di, dj, dk;
  int m;  // ticks
};

// A safe interval of one cell: ticks [s, e] at which its configuration is free (or a target
// contact), with no tick of another class in between.
struct Run {
  int32_t cell, s, e;
  uint8_t cls;
};

// A handspace point the search moves between, with the shoulder angle it solves to.
struct Node {
  Vec2 xh;
  double alpha;
  double q0;
};

struct Contact {
  int n = kNever;    // tick of the contact
  int from = kStart; // node the last move (or wait) leaves: a run id or kStart
  int dep = 0;       // tick it leaves
  int cell = -1;     // compact cell the move heads to; -1: the contact comes while waiting at `from`
  int m = 0;         // ticks of that move
  int sample = 0;    // contact after `sample` of the m ticks (= m: at the cell itself)
  int object = -1;   // original object index
};

class Search {
 public:
  Search(const LimbModel& model, const std::vector<Object>& objects, double g, const JointVec& q0, const OracleParams& p)
      : model_(model), p_(p), lat_(model, LatticeSpec{Space::H3, p.r, p.K, 0.0}), q0_(q0) {
    split_objects(objects, g);
  }

  OracleResult run() {
    const auto w0 = std::chrono::steady_clock::now();
    OracleResult res;
    res.margin_used = margin_;
    if (!setup_time(res)) return finish(res, w0);
    build_cells();
    build_stencil();
    build_runs();
    res.classify_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    res.ticks = N_;
    res.open_cells = cell_idx_.size();
    res.intervals = runs_.size();
    for (const Run& r : runs_)
      if (r.cls == static_cast<uint8_t>(CellClass::target)) last_target_ = std::max(last_target_, static_cast<int>(r.e));
    if (!start_ok(res)) return finish(res, w0);
    if (last_target_ < 0 && best_.n == kNever) {
      // Nothing to search for: no cell's pose touches a target at any tick (e.g. a ball that never
      // comes within reach), and neither does the start pose. Contacts are searched at cell poses
      // (a move's intermediate poses only ever bring one forward), so none is possible.
      res.reason = "no target ever comes within reach of the hand before t = " + std::to_string(N_ * p_.dt) + " s";
      return finish(res, w0);
    }
    search();
    res.cells_expanded = expanded_;
    res.moves_checked = moves_checked_;
    res.poses_checked = poses_checked_;
    if (best_.n == kNever) {
      res.reason = "no collision-free contact with a target before t = " + std::to_string(N_ * p_.dt) +
                   " s (every target lost or the horizon reached)";
      return finish(res, w0);
    }
    build_trajectory(res);
    return finish(res, w0);
  }

 private:
  static OracleResult& finish(OracleResult& r, std::chrono::steady_clock::time_point w0) {
    r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    return r;
  }

  // Fixed obstacles are classified once per pose; everything else (targets, moving obstacles) is
  // posed at every tick. classify() = "arm touches anything, or hand touches an obstacle →
  // obstacle; hand touches a target → target", so obstacle(static) ∨ class(dynamic) is exact.
  void split_objects(const std::vector<Object>& objects, double g) {
    std::vector<Object> st, dy;
    for (size_t i = 0; i < objects.size(); ++i) {
      if (objects[i].role == Role::obstacle && objects[i].motion.type == MotionType::fixed) {
        st.push_back(objects[i]);
      } else {
        dy.push_back(objects[i]);
        dyn_ids_.push_back(static_cast<int>(i));
      }
    }
    g_ = g;
    // A limb that starts closer to an obstacle than the margin could not move at all: keep half
    // of the clearance it has instead (the GCM does the same).
    ExtendedOptions probe_opt;
    probe_opt.ground_z = p_.ground_z;
    ExtendedObjects probe(model_, objects, g, probe_opt);
    const double clear = probe.clearance(forward_kinematics(model_, q0_));
    margin_ = std::min(p_.obstacle_margin, 0.5 * clear);
    eo_.obstacle_margin = margin_;
    eo_.target_margin = p_.target_margin;
    eo_.narrowphase = Narrowphase::fast;
    ExtendedOptions so = eo_;
    so.ground_z = p_.ground_z;
    has_static_ = !st.empty() || std::isfinite(p_.ground_z);
    static_ = std::make_unique<ExtendedObjects>(model_, std::move(st), g, so);
    dyn_objects_ = std::move(dy);
    for (const Object& o : dyn_objects_)
      if (o.role == Role::target) t_lost_ = std::max(t_lost_, lost_time(o, g));
    has_target_ = std::any_of(dyn_objects_.begin(), dyn_objects_.end(), [](const Object& o) { return o.role == Role::target; });
  }

  bool setup_time(OracleResult& res) {
    if (!has_target_) {
      res.reason = "the scene has no target";
      return false;
    }
    const double t_end = std::min(p_.horizon, t_lost_);
    if (!(t_end >= 0)) {
      res.reason = "every target is already lost";
      return false;
    }
    N_ = static_cast<int>(std::floor(t_end / p_.dt + 1e-9));
    dyn_.resize(N_ + 1);
    for (int j = 0; j <= N_; ++j) {
      dyn_[j] = std::make_unique<ExtendedObjects>(model_, dyn_objects_, g_, eo_);
      dyn_[j]->set_time(j * p_.dt);
    }
    return true;
  }

  // Compact ids for the open cells not blocked by a fixed obstacle, column by column (a column is
  // one wrist position, every wrist level), so the arm part of a classification is shared.
  void build_cells() {
    id_of_.assign(lat_.size(), -1);
    const int r = lat_.r(), K = lat_.levels();
    for (int j = -r; j <= r; ++j)
      for (int i = -r; i <= r; ++i) {
        const int first = static_cast<int>(cell_idx_.size());
        for (int k = 0; k < K; ++k) {
          const size_t idx = lat_.index(i, j, k);
          if (!lat_.is_open(idx)) continue;
          const LimbPose lp = lat_.pose(idx);
          if (has_static_ && static_->classify(lp).cls != CellClass::free) continue;
          id_of_[idx] = static_cast<int>(cell_idx_.size());
          cell_idx_.push_back(idx);
          ijk_.push_back({i, j, k});
          node_.push_back({lat_.xh(idx), lat_.alpha(idx), lat_.joints(idx)[0]});
          tip_.push_back(lp.tip);
        }
        const int n = static_cast<int>(cell_idx_.size()) - first;
        if (n == 0) continue;
        const LimbPose lp = lat_.pose(cell_idx_[first]);
        columns_.push_back({first, n, lp.elbow, lp.wrist});
      }
  }

  double metric(double dx, double dy, double da) const {
    return std::sqrt(dx * dx + dy * dy + model_.gamma0 * da * da);
  }
  int ticks_for(double d) const { return std::max(1, static_cast<int>(std::ceil(d / (model_.c * p_.dt) - 1e-9))); }

  void build_stencil() {
    const double cm = lat_.cell_m(), da = lat_.dalpha();
    const int ri = static_cast<int>(std::floor(p_.move_radius / cm)), rk = static_cast<int>(std::floor(p_.move_radius / (std::sqrt(model_.gamma0) * da)));
    for (int dk = -rk; dk <= rk; ++dk)
      for (int dj = -ri; dj <= ri; ++dj)
        for (int di = -ri; di <= ri; ++di) {
          if (std::gcd(std::gcd(std::abs(di), std::abs(dj)), std::abs(dk)) != 1) continue;  // also drops 0
          const double d = metric(di * cm, dj * cm, dk * da);
          if (d > p_.move_radius * (1 + 1e-12)) continue;
          moves_.push_back({di, dj, dk, ticks_for(d)});
        }
  }

  // Classifies every cell at every tick and run-length encodes the free and target ticks.
  void build_runs() {
    const size_t nc = cell_idx_.size();
    std::vector<uint8_t> cur(nc, 255);
    std::vector<int32_t> start(nc, 0);
    std::vector<Run> tmp;
    tmp.reserve(nc + nc / 4);
    const double pad = model_.radius + std::max(eo_.obstacle_margin, eo_.target_margin);
    auto emit = [&](size_t c, int e) {
      if (cur[c] != static_cast<uint8_t>(CellClass::obstacle) && cur[c] != 255)
        tmp.push_back({static_cast<int32_t>(c), start[c], e, cur[c]});
    };
    auto box = [](const Vec2& a, const Vec2& b) { return Aabb2{a.cwiseMin(b), a.cwiseMax(b)}; };
    for (int j = 0; j <= N_; ++j) {
      const ExtendedObjects& E = *dyn_[j];
      // Union of the present objects' bounds: the cull that makes most columns one box test.
      bool any = false;
      Aabb2 U;
      for (size_t i = 0; i < dyn_objects_.size(); ++i) {
        if (!E.present(static_cast<int>(i))) continue;
        const Aabb2& b = E.placed(static_cast<int>(i)).box;
        U = any ? Aabb2{U.lo.cwiseMin(b.lo), U.hi.cwiseMax(b.hi)} : b;
        any = true;
      }
      U = U.inflated(pad);
      for (const Column& col : columns_) {
        int arm = -1;
        bool hand_near = false;
        if (any) {
          if (U.overlaps(box(Vec2::Zero(), col.elbow)) || U.overlaps(box(col.elbow, col.wrist)))
            arm = E.arm_touch(col.elbow, col.wrist);
          hand_near = U.overlaps(Aabb2{col.wrist, col.wrist}.inflated(model_.hand));
        }
        for (int c = col.first; c < col.first + col.n; ++c) {
          CellClass cls = CellClass::free;
          if (arm != -1) cls = CellClass::obstacle;
          else if (hand_near) cls = E.hand_touch(col.wrist, tip_[c]).cls;
          const uint8_t u = static_cast<uint8_t>(cls);
          if (u != cur[c]) {
            emit(c, j - 1);
            cur[c] = u;
            start[c] = j;
          }
        }
      }
    }
    for (size_t c = 0; c < nc; ++c) emit(c, N_);
    // CSR by cell; the runs of a cell were emitted in time order and the counting sort is stable.
    run_begin_.assign(nc + 1, 0);
    for (const Run& r : tmp) ++run_begin_[r.cell + 1];
    std::partial_sum(run_begin_.begin(), run_begin_.end(), run_begin_.begin());
    runs_.resize(tmp.size());
    std::vector<int32_t> fill(run_begin_.begin(), run_begin_.end() - 1);
    for (const Run& r : tmp) runs_[fill[r.cell]++] = r;
    label_.assign(runs_.size(), kNever);
    parent_.assign(runs_.size(), kStart);
    parent_dep_.assign(runs_.size(), 0);
    done_.assign(runs_.size(), 0);
    buckets_.assign(N_ + 1, {});
  }

  Touch classify_pose(const LimbPose& lp, int j) const {
    if (has_static_) {
      const Touch t = static_->classify(lp);
      if (t.cls != CellClass::free) return t;
    }
    Touch t = dyn_[j]->classify(lp);
    if (t.object >= 0) t.object = dyn_ids_[t.object];
    return t;
  }

  bool continuous(double a, double b) const {
    double d = b - a;
    if (model_.shoulder_continuous) d = wrap_angle(d);
    return std::abs(d) <= kJump;
  }

  // The m − 1 intermediate poses of the straight handspace move A → B lasting m ticks, checked for
  // everything that does not depend on time (joint limits, open cells, no cut, fixed obstacles);
  // false if the move is impossible at any time.
  bool make_samples(const Node& A, const Node& B, int m, std::vector<LimbPose>& out) {
    out.clear();
    ++moves_checked_;
    double prev = A.q0;
    for (int s = 1; s < m; ++s) {
      const double f = static_cast<double>(s) / m;
      const Vec2 xh = A.xh + f * (B.xh - A.xh);
      const double al = A.alpha + f * (B.alpha - A.alpha);
      const IkResult ik = inverse_kinematics(model_, xh, al, 1e-9);
      if (!ik.ok()) return false;
      const size_t c = lat_.nearest(xh, al);
      if (c == Lattice::npos || !lat_.is_open(c)) return false;
      if (!continuous(prev, ik.q[0])) return false;
      prev = ik.q[0];
      const LimbPose lp = forward_kinematics(model_, ik.q);
      if (has_static_ && static_->classify(lp).cls != CellClass::free) return false;
      out.push_back(lp);
    }
    return continuous(prev, B.q0);
  }

  // The moving objects along the samples of a move leaving at tick d: 0 if free, −1 if an
  // obstacle is touched, else the tick at which the hand first touches a target (object in obj).
  int dynamic_check(const std::vector<LimbPose>& S, int d, int& obj) {
    for (size_t s = 0; s < S.size(); ++s) {
      const int j = d + 1 + static_cast<int>(s);
      ++poses_checked_;
      const Touch t = dyn_[j]->classify(S[s]);
      if (t.cls == CellClass::obstacle) return -1;
      if (t.cls == CellClass::target) {
        obj = dyn_ids_[t.object];
        return j;
      }
    }
    return 0;
  }

  bool start_ok(OracleResult& res) {
    const LimbPose p0 = forward_kinematics(model_, q0_);
    start_node_ = {p0.wrist, q0_[2], q0_[0]};
    const IkResult ik = inverse_kinematics(model_, p0.wrist, q0_[2], 1e-9);
    if (!ik.ok() || lat_.nearest(p0.wrist, q0_[2]) == Lattice::npos) {
      res.reason = std::string("the start configuration is outside the handspace: ") + ik_status_name(ik.status);
      return false;
    }
    start_end_ = -1;
    for (int j = 0; j <= N_; ++j) {
      const Touch t = classify_pose(p0, j);
      if (t.cls == CellClass::target) {
        if (j == 0 || start_end_ == j - 1) record({j, kStart, j, -1, 0, 0, t.object});
        break;
      }
      if (t.cls == CellClass::obstacle) break;
      start_end_ = j;
    }
    if (start_end_ < 0 && best_.n != 0) {
      res.reason = "the start configuration is in collision at t = 0";
      return false;
    }
    // Moves from the start: every cell within the move radius (the start need not be a cell centre).
    const Vec3 g = lat_.to_grid(p0.wrist, q0_[2]);
    const int ri = static_cast<int>(std::ceil(p_.move_radius / lat_.cell_m())) + 1;
    const int rk = static_cast<int>(std::ceil(p_.move_radius / (std::sqrt(model_.gamma0) * lat_.dalpha()))) + 1;
    const int gi = static_cast<int>(std::lround(g.x())) - lat_.r() - 1, gj = static_cast<int>(std::lround(g.y())) - lat_.r() - 1;
    const int gk = static_cast<int>(std::lround(g.z())) - 1;
    for (int k = gk - rk; k <= gk + rk; ++k)
      for (int j = gj - ri; j <= gj + ri; ++j)
        for (int i = gi - ri; i <= gi + ri; ++i) {
          if (std::abs(i) > lat_.r() || std::abs(j) > lat_.r() || k < 0 || k >= lat_.levels()) continue;
          const int c = id_of_[lat_.index(i, j, k)];
          if (c < 0) continue;
          const Node& B = node_[c];
          const double d = metric(B.xh.x() - p0.wrist.x(), B.xh.y() - p0.wrist.y(), B.alpha - q0_[2]);
          if (d <= p_.move_radius) start_moves_.emplace_back(c, ticks_for(d));
        }
    return true;
  }

  void record(const Contact& c) {
    if (c.n < best_.n) best_ = c;
  }

  const Node& node_of(int u) const { return u == kStart ? start_node_ : node_[runs_[u].cell]; }

  // Relaxes every move (and the wait into a contact) out of node u, reached at tick a and free
  // until tick e.
  void expand(int u, int a, int e) {
    ++expanded_;
    const Node& A = node_of(u);
    auto relax = [&](int x, int m) {
      const int n_lo = a + m;
      const int n_hi = std::min({e + m, N_, best_.n - 1});
      if (n_lo > n_hi) return;
      bool sampled = false;
      for (int r = run_begin_[x]; r < run_begin_[x + 1]; ++r) {
        const Run& R = runs_[r];
        if (R.e < n_lo) continue;
        if (R.s > n_hi) break;
        const bool free = R.cls == static_cast<uint8_t>(CellClass::free);
        const int lo = std::max(n_lo, R.s);
        const int hi = std::min({n_hi, R.e, free ? label_[r] - 1 : best_.n - 1});
        if (lo > hi) continue;
        if (!sampled) {
          sampled = true;
          if (!make_samples(A, node_[x], m, samples_)) return;
        }
        for (int n = lo; n <= hi && n < best_.n; ++n) {
          int obj = -1;
          const int hit = dynamic_check(samples_, n - m, obj);
          if (hit < 0) continue;  // blocked when leaving at n − m: try leaving a tick later
          if (hit > 0) {          // the hand meets a target during the move
            record({hit, u, n - m, x, m, hit - (n - m), obj});
            break;
          }
          if (free) {
            label_[r] = n;
            parent_[r] = u;
            parent_dep_[r] = n - m;
            buckets_[n].push_back(r);
          } else {
            record({n, u, n - m, x, m, m, classify_pose(lat_.pose(cell_idx_[x]), n).object});
          }
          break;
        }
      }
    };
    if (u == kStart) {
      for (const auto& [x, m] : start_moves_) relax(x, m);
      return;
    }
    const int c = runs_[u].cell;
    const auto& [ci, cj, ck] = ijk_[c];
    for (const Move& mv : moves_) {
      const int i = ci + mv.di, j = cj + mv.dj, k = ck + mv.dk;
      if (std::abs(i) > lat_.r() || std::abs(j) > lat_.r() || k < 0 || k >= lat_.levels()) continue;
      const int x = id_of_[lat_.index(i, j, k)];
      if (x >= 0) relax(x, mv.m);
    }
    // Waiting here until a target comes onto the hand.
    if (u + 1 < run_begin_[c + 1]) {
      const Run& nx = runs_[u + 1];
      if (nx.s == e + 1 && nx.cls == static_cast<uint8_t>(CellClass::target))
        record({nx.s, u, nx.s, -1, 0, 0, classify_pose(lat_.pose(cell_idx_[c]), nx.s).object});
    }
  }

  void search() {
    if (best_.n == 0) return;
    if (start_end_ >= 0) expand(kStart, 0, start_end_);
    for (int a = 1; a <= N_; ++a) {
      // Every arrival from a node expanded now is at a + 1 or later; after the last target tick
      // of every cell no contact is possible any more.
      if (a + 1 >= best_.n || a >= last_target_) break;
      for (size_t q = 0; q < buckets_[a].size(); ++q) {
        const int r = buckets_[a][q];
        if (label_[r] != a || done_[r]) continue;
        done_[r] = 1;
        expand(r, a, runs_[r].e);
      }
    }
  }

  PathPoint point(double t, const Vec2& xh, double alpha, const PathPoint* prev) const {
    PathPoint p;
    p.t = t;
    p.xh = xh;
    p.alpha = alpha;
    p.q = inverse_kinematics(model_, xh, alpha, 1e-9).q;
    if (prev) p.q[0] = prev->q[0] + wrap_angle(p.q[0] - prev->q[0]);  // the path's shoulder branch
    return p;
  }

  void build_trajectory(OracleResult& res) {
    std::vector<int> chain;
    for (int u = best_.from; u != kStart; u = parent_[u]) chain.push_back(u);
    std::reverse(chain.begin(), chain.end());
    Trajectory& tr = res.trajectory;
    tr.model = model_;
    PathPoint p0;
    p0.t = 0;
    p0.xh = start_node_.xh;
    p0.alpha = start_node_.alpha;
    p0.q = q0_;
    tr.points.push_back(p0);
    auto add = [&](int tick, const Vec2& xh, double alpha) {
      const double t = tick * p_.dt;
      if (t <= tr.points.back().t) return;  // a wait of no length, or the start itself
      tr.points.push_back(point(t, xh, alpha, &tr.points.back()));
    };
    for (int r : chain) {
      const Node& prev = node_of(parent_[r]);
      add(parent_dep_[r], prev.xh, prev.alpha);  // the wait before leaving
      add(label_[r], node_[runs_[r].cell].xh, node_[runs_[r].cell].alpha);
    }
    const Node& last = node_of(best_.from);
    add(best_.dep, last.xh, last.alpha);
    if (best_.cell >= 0) {
      const Node& B = node_[best_.cell];
      const double f = static_cast<double>(best_.sample) / best_.m;
      add(best_.n, last.xh + f * (B.xh - last.xh), last.alpha + f * (B.alpha - last.alpha));
      if (best_.sample == best_.m) tr.target_cell = cell_idx_[best_.cell];
    } else {
      add(best_.n, last.xh, last.alpha);
      if (best_.from != kStart) tr.target_cell = cell_idx_[runs_[best_.from].cell];
    }
    tr.contact_time = best_.n * p_.dt;
    tr.target_object = best_.object;
    tr.hand_angle = forward_kinematics(model_, tr.points.back().q).hand_angle;
    res.feasible = true;
    res.contact_time = tr.contact_time;
    res.target_object = best_.object;
  }

  struct Column {
    int first, n;
    Vec2 elbow, wrist;
  };

  const LimbModel model_;
  const OracleParams p_;
  const Lattice lat_;
  const JointVec q0_;
  double g_ = 0, margin_ = 0;
  double t_lost_ = -std::numeric_limits<double>::infinity();
  bool has_target_ = false, has_static_ = false;
  ExtendedOptions eo_;
  std::unique_ptr<ExtendedObjects> static_;
  std::vector<Object> dyn_objects_;
  std::vector<int> dyn_ids_;
  std::vector<std::unique_ptr<ExtendedObjects>> dyn_;  // the moving objects posed at every tick
  int N_ = 0;

  std::vector<int> id_of_;  // lattice index → compact cell, −1 if never enterable
  std::vector<size_t> cell_idx_;
  std::vector<std::array<int, 3>> ijk_;
  std::vector<Node> node_;
  std::vector<Vec2> tip_;
  std::vector<Column> columns_;
  std::vector<Move> moves_;

  std::vector<Run> runs_;
  std::vector<int32_t> run_begin_;
  std::vector<int> label_, parent_, parent_dep_;
  std::vector<uint8_t> done_;
  std::vector<std::vector<int>> buckets_;

  Node start_node_{};
  int start_end_ = -1;
  int last_target_ = -1;  // last tick at which some cell is a target contact
  std::vector<std::pair<int, int>> start_moves_;
  Contact best_;
  std::vector<LimbPose> samples_;
  size_t expanded_ = 0, moves_checked_ = 0, poses_checked_ = 0;
};

}  // namespace

OracleResult oracle_search(const LimbModel& model, const std::vector<Object>& objects, double g, const JointVec& q0,
                           const OracleParams& params) {
  if (const std::string why = model.check(); !why.empty()) throw std::invalid_argument("oracle: " + why);
  if (params.r < 2 || params.K < 2) throw std::invalid_argument("oracle: r and K must be >= 2");
  if (!(params.dt > 0) || !(params.horizon > 0)) throw std::invalid_argument("oracle: dt and horizon must be > 0");
  if (!(params.obstacle_margin >= 0) || !(params.target_margin >= 0))
    throw std::invalid_argument("oracle: margins must be >= 0");
  const double cell = (model.upper_arm + model.forearm) / params.r;
  const double level = std::sqrt(model.gamma0) * model.wrist.width() / params.K;
  if (!(params.move_radius >= std::max(cell, level)))
    throw std::invalid_argument("oracle: move_radius must be at least one cell (" + std::to_string(cell) +
                                " m) and one wrist level (" + std::to_string(level) + " m in the eq.-17 metric)");
  Search s(model, objects, g, q0, params);
  return s.run();
}

}  // namespace limbwave
