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
// Lattice coordinates of a cell: i, j, then the level of each distal axis (H3: the wrist's α;
// H4, H5: every joint beyond the elbow); unused axes are 0.
constexpr int kAxes = 5;
using Grid = std::array<int, kAxes>;

struct Move {
  Grid d;
  int m;  // ticks
};

// A safe interval of one cell: ticks [s, e] at which its configuration is free (or a target
// contact), with no tick of another class in between.
struct Run {
  int32_t cell, s, e;
  uint8_t cls;
};

// A handspace point the search moves between: the wrist, the distal angles (alpha() is the
// wrist's), and the joint angles it solves to.
struct Node {
  Vec2 xh;
  JointVec dist;  // the n − 2 distal angles, rad
  JointVec q;     // every joint angle, rad
  double alpha() const { return dist[0]; }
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

// The handspace the oracle searches for a limb of n segments: H3 for 3, H4 for 4, H5 for 5.
Space space_of(int segments) { return segments >= 5 ? Space::H5 : segments == 4 ? Space::H4 : Space::H3; }

class Search {
 public:
  Search(const LimbModel& model, const std::vector<Object>& objects, double g, const JointVec& q0, const OracleParams& p)
      : model_(model), p_(p), lat_(model, LatticeSpec{space_of(model.segments), p.r, p.K, 0.0, p.K_distal}), q0_(q0),
        D_(lat_.distal_axes()), lag_(static_cast<int>(std::lround(p.lag / p.dt))) {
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
    if (p_.survive && blocked_at_ >= 0) {
      res.reason = "every configuration touches an object at t = " + std::to_string(blocked_at_ * p_.dt) + " s: no dodge";
      return finish(res, w0);
    }
    if (p_.survive) last_target_ = N_ + 1;  // every tick may matter: the search runs to the end
    build_target_boxes();
    if (!start_ok(res)) return finish(res, w0);
    if (!p_.survive && last_target_ < 0 && best_.n == kNever) {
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
    res.pruned = pruned_;
    res.gave_up = gave_up_ && best_.n == kNever;
    if (best_.n == kNever) {
      res.reason = p_.survive ? "no state stays clear of every object until t = " + std::to_string(N_ * p_.dt) + " s"
                              : "no collision-free contact with a target before t = " + std::to_string(N_ * p_.dt) +
                                    " s (every target lost or the horizon reached)";
      if (res.gave_up)
        res.reason = "the search gave up after " + std::to_string(moves_checked_) + " moves without a contact (not proven infeasible)";
      else if (blocked_at_ >= 0)
        res.reason = "every configuration touches an object at t = " + std::to_string(blocked_at_ * p_.dt) +
                     " s (unavoidable), and no contact comes before";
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
    const int r = lat_.r();
    const std::vector<size_t> kps = lat_.distal_levels();  // every distal combination, the wrist's α fastest
    const size_t open = lat_.count_open();
    cell_idx_.reserve(open);
    grid_.reserve(open);
    node_.reserve(open);
    if (D_ == 1) tip_.reserve(open);
    for (int j = -r; j <= r; ++j)
      for (int i = -r; i <= r; ++i) {
        const int first = static_cast<int>(cell_idx_.size());
        const size_t p = lat_.plane_index(lat_.index(i, j, 0));
        // The fixed obstacles on the upper arm and forearm, once per wrist position (classify()
        // is that, then the hand or the distal chain).
        if (has_static_ && static_->arm_touch(lat_.elbow_at(p), lat_.wrist_at(p)) != -1) continue;
        const bool hand_free = !static_hand_near(lat_.wrist_at(p));  // no fixed obstacle within the hand's reach
        for (const size_t kp : kps) {
          const size_t idx = kp * lat_.plane_size() + p;
          if (!lat_.is_open(idx)) continue;
          const LimbPose lp = D_ == 1 || !hand_free ? lat_.pose(idx) : LimbPose{};
          if (!hand_free && (D_ == 1 ? static_->hand_touch(lp.wrist, lp.tip) : static_->distal_touch(lp)).cls != CellClass::free) continue;
          id_of_[idx] = static_cast<int>(cell_idx_.size());
          cell_idx_.push_back(idx);
          Grid g{i, j, 0, 0, 0};
          for (int a = 0; a < D_; ++a) g[static_cast<size_t>(2 + a)] = lat_.level_of(kp, a);
          grid_.push_back(g);
          node_.push_back(node_at(idx));
          if (D_ == 1) tip_.push_back(lp.tip);
        }
        const int n = static_cast<int>(cell_idx_.size()) - first;
        if (n == 0) continue;
        const LimbPose lp = lat_.pose(cell_idx_[first]);
        col_of_.resize(cell_idx_.size(), static_cast<int>(columns_.size()));
        columns_.push_back({first, n, lp.elbow, lp.wrist});
      }
  }

  // Whether a fixed obstacle (or the ground) may touch a hand or distal chain whose wrist is at w:
  // a bounds test of everything within the chain's length, the limb's radius and the margin.
  bool static_hand_near(const Vec2& w) const {
    if (!has_static_) return false;
    const double pad = model_.distal_length() + model_.radius + eo_.obstacle_margin;
    if (std::isfinite(p_.ground_z) && w.y() - pad <= p_.ground_z) return true;
    const Aabb2 reach = Aabb2{w, w}.inflated(pad);
    for (int i = 0; i < static_cast<int>(static_->objects().size()); ++i)
      if (static_->present(i) && static_->placed(i).box.overlaps(reach)) return true;
    return false;
  }

  Node node_at(size_t idx) const {
    Node nd{lat_.xh(idx), JointVec(D_), lat_.joints(idx)};
    for (int a = 0; a < D_; ++a) nd.dist[a] = lat_.distal(idx, a);
    return nd;
  }
  // Length of a handspace step in eq. 17's metric: √(‖Δx_h‖² + Σ_a γ0_a Δq_a²) over the distal axes.
  double metric(double dx, double dy, const JointVec& da) const {
    double s = dx * dx + dy * dy;
    for (int a = 0; a < D_; ++a) s += model_.gamma0[static_cast<size_t>(2 + a)] * da[a] * da[a];
    return std::sqrt(s);
  }
  double metric(const Node& A, const Node& B) const {
    return metric(B.xh.x() - A.xh.x(), B.xh.y() - A.xh.y(), JointVec(B.dist - A.dist));
  }
  // Levels of distal axis a within one move of length `radius` (eq. 17's metric).
  int level_reach(int a, double radius) const {
    return static_cast<int>(std::floor(radius / (std::sqrt(model_.gamma0[static_cast<size_t>(2 + a)]) * lat_.dalpha(a))));
  }
  // Flat lattice index of grid coordinates.
  size_t flat(const Grid& g) const { return lat_.index(g[0], g[1], static_cast<int>(lat_.padded_level(&g[2])) - 1); }
  bool in_box(const Grid& g) const {
    if (std::abs(g[0]) > lat_.r() || std::abs(g[1]) > lat_.r()) return false;
    for (int a = 0; a < D_; ++a)
      if (g[static_cast<size_t>(2 + a)] < 0 || g[static_cast<size_t>(2 + a)] >= lat_.levels(a)) return false;
    return true;
  }
  // Calls f for every point of the box lo … hi over the first 2 + D_ coordinates, x fastest.
  template <class F>
  void for_box(const Grid& lo, const Grid& hi, F&& f) const {
    Grid g = lo;
    const int n = 2 + D_;
    for (;;) {
      f(g);
      int a = 0;
      while (a < n && g[static_cast<size_t>(a)] == hi[static_cast<size_t>(a)]) {
        g[static_cast<size_t>(a)] = lo[static_cast<size_t>(a)];
        ++a;
      }
      if (a == n) return;
      ++g[static_cast<size_t>(a)];
    }
  }
  int ticks_for(double d) const { return std::max(1, static_cast<int>(std::ceil(d / (model_.c * p_.dt) - 1e-9))); }
  // Ticks a move A → B needs so that no joint turns faster than max_joint_speed (the ends' joint
  // angles; along a straight handspace move they change nearly linearly over a stencil's length).
  int joint_ticks(const Node& A, const Node& B) const {
    if (!(p_.max_joint_speed > 0)) return 1;
    double dq = std::abs(B.q[1] - A.q[1]);
    for (int a = 0; a < D_; ++a) dq = std::max(dq, std::abs(B.dist[a] - A.dist[a]));
    dq = std::max(dq, std::abs(model_.shoulder_continuous ? wrap_angle(B.q[0] - A.q[0]) : B.q[0] - A.q[0]));
    return std::max(1, static_cast<int>(std::ceil(dq / (p_.max_joint_speed * p_.dt) - 1e-9)));
  }

  // Every offset with gcd 1 within move_radius in eq. 17's metric, the last distal axis slowest.
  void build_stencil() {
    const double cm = lat_.cell_m();
    const int ri = static_cast<int>(std::floor(p_.move_radius / cm));
    Grid lo{-ri, -ri, 0, 0, 0}, hi{ri, ri, 0, 0, 0};
    for (int a = 0; a < D_; ++a) {
      lo[static_cast<size_t>(2 + a)] = -level_reach(a, p_.move_radius);
      hi[static_cast<size_t>(2 + a)] = level_reach(a, p_.move_radius);
    }
    JointVec da(D_);
    for_box(lo, hi, [&](const Grid& g) {
      int d = 0;
      for (int a = 0; a < 2 + D_; ++a) d = std::gcd(d, std::abs(g[static_cast<size_t>(a)]));
      if (d != 1) return;  // also drops 0
      for (int a = 0; a < D_; ++a) da[a] = g[static_cast<size_t>(2 + a)] * lat_.dalpha(a);
      const double len = metric(g[0] * cm, g[1] * cm, da);
      if (len > p_.move_radius * (1 + 1e-12)) return;
      moves_.push_back({g, ticks_for(len)});
    });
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
    std::vector<Aabb2> boxes;
    // Per column: every cell's current class is free (a column far from every object then costs
    // its box tests alone, not one step per cell and tick: H4 has 16 × 20 cells per column).
    std::vector<uint8_t> all_free(columns_.size(), 0);
    for (int j = 0; j <= N_; ++j) {
      const ExtendedObjects& E = *dyn_[j];
      // The present objects' bounds, inflated by the limb's radius and the margins: the cull that
      // makes most columns a few box tests (each object's own box, not their union, which a stone
      // low on the left and a dart high on the right would stretch over the whole workspace).
      boxes.clear();
      for (size_t i = 0; i < dyn_objects_.size(); ++i)
        if (E.present(static_cast<int>(i))) boxes.push_back(E.placed(static_cast<int>(i)).box.inflated(pad));
      const auto near = [&](const Aabb2& q) {
        return std::any_of(boxes.begin(), boxes.end(), [&](const Aabb2& b) { return b.overlaps(q); });
      };
      bool open_tick = false;  // some configuration is not in collision at this tick
      for (size_t k = 0; k < columns_.size(); ++k) {
        const Column& col = columns_[k];
        int arm = -1;
        bool hand_near = false;
        if (!boxes.empty()) {
          if (near(box(Vec2::Zero(), col.elbow)) || near(box(col.elbow, col.wrist))) arm = E.arm_touch(col.elbow, col.wrist);
          hand_near = near(Aabb2{col.wrist, col.wrist}.inflated(model_.distal_length()));
        }
        if (arm == -1 && !hand_near && all_free[k]) {  // free before and free now: no run changes
          open_tick = true;
          continue;
        }
        bool free_now = true;
        for (int c = col.first; c < col.first + col.n; ++c) {
          CellClass cls = CellClass::free;
          if (arm != -1) cls = CellClass::obstacle;
          else if (hand_near && D_ == 1) cls = E.hand_touch(col.wrist, tip_[c]).cls;
          else if (hand_near) cls = E.distal_touch(lat_.pose(cell_idx_[c])).cls;  // palm and fingers
          const uint8_t u = static_cast<uint8_t>(cls);
          open_tick |= cls != CellClass::obstacle;
          free_now &= cls == CellClass::free;
          if (u != cur[c]) {
            emit(c, j - 1);
            cur[c] = u;
            start[c] = j;
          }
        }
        all_free[k] = free_now;
      }
      if (!open_tick) {
        // Every configuration touches something now (e.g. a ball flying through the shoulder): no
        // plan survives this tick, so the search ends before it.
        blocked_at_ = j;
        N_ = std::max(0, j - 1);
        break;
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
    if (lag_ > 0) erode_runs();
    label_.assign(runs_.size(), kNever);
    parent_.assign(runs_.size(), kStart);
    parent_dep_.assign(runs_.size(), 0);
    expanded_at_.assign(runs_.size(), kNever);
    buckets_.assign(N_ + 1, {});
  }

  // The lag (OracleParams::lag): every chain of safe ticks that an obstacle ends loses its last
  // lag_ ticks, run by run from the end (a run shorter than what is left goes whole), so a limb
  // that reaches a pose lag_ ticks late is still gone when the obstacle comes. A chain the
  // search's end closes keeps every tick. Runs left empty are removed and the CSR rebuilt.
  void erode_runs() {
    const size_t nc = run_begin_.size() - 1;
    std::vector<Run> kept;
    kept.reserve(runs_.size());
    std::vector<int32_t> begin(nc + 1, 0);
    std::vector<Run> cell_runs;
    for (size_t c = 0; c < nc; ++c) {
      cell_runs.assign(runs_.begin() + run_begin_[c], runs_.begin() + run_begin_[c + 1]);
      int rem = 0;
      for (size_t q = cell_runs.size(); q-- > 0;) {
        Run& R = cell_runs[q];
        const bool last = q + 1 == cell_runs.size();
        const bool obstacle_next = last ? R.e < N_ : cell_runs[q + 1].s > R.e + 1;
        if (obstacle_next) rem = lag_;
        if (rem == 0) continue;
        const int len = R.e - R.s + 1;
        if (len <= rem) {
          rem -= len;
          R.e = R.s - 1;  // emptied
        } else {
          R.e -= rem;
          rem = 0;
        }
      }
      for (const Run& R : cell_runs)
        if (R.e >= R.s) kept.push_back(R);
      begin[c + 1] = static_cast<int32_t>(kept.size());
    }
    runs_ = std::move(kept);
    run_begin_ = std::move(begin);
  }

  // The targets' bounds at every tick, for the contact bound below.
  void build_target_boxes() {
    box_begin_.assign(N_ + 2, 0);
    for (int j = 0; j <= N_; ++j) {
      for (size_t i = 0; i < dyn_objects_.size(); ++i)
        if (dyn_objects_[i].role == Role::target && dyn_[j]->present(static_cast<int>(i)))
          boxes_.push_back(dyn_[j]->placed(static_cast<int>(i)).box);
      box_begin_[j + 1] = static_cast<int>(boxes_.size());
    }
    reach_ = model_.distal_length() + model_.radius + eo_.target_margin;
    bound_a_.assign(columns_.size(), -1);
    bound_t_.assign(columns_.size(), 0);
  }

  // A lower bound on the tick of any target contact made after being at column k at tick a: a pose
  // touching a target at tick t has its wrist within reach_ of the target's bounds B_t, and the
  // wrist moves at most c·dt per tick, so t ≥ the first tick t ≥ a with dist(w_k, B_t) − reach_ ≤
  // c·(t − a)·dt; kNever when there is none. Non-decreasing in a and along every move (consistent),
  // so expanding states in its order is A*. Cached per column (a only grows between calls).
  int contact_bound(int k, int a) {
    int t = bound_a_[static_cast<size_t>(k)] >= 0 && a >= bound_a_[static_cast<size_t>(k)] ? std::max(a, bound_t_[static_cast<size_t>(k)]) : a;
    const Vec2& w = columns_[static_cast<size_t>(k)].wrist;
    const double per_tick = model_.c * p_.dt;
    for (; t <= N_; ++t) {
      bool ok = false;
      for (int b = box_begin_[t]; b < box_begin_[t + 1] && !ok; ++b) {
        const Vec2 gap = (boxes_[b].lo - w).cwiseMax(w - boxes_[b].hi).cwiseMax(Vec2::Zero());
        ok = gap.norm() - reach_ <= per_tick * (t - a) + 1e-12;
      }
      if (ok) break;
    }
    if (a >= bound_a_[static_cast<size_t>(k)]) {
      bound_a_[static_cast<size_t>(k)] = a;
      bound_t_[static_cast<size_t>(k)] = t;
    }
    return t <= N_ ? t : kNever;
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
    double prev = A.q[0];
    for (int s = 1; s < m; ++s) {
      const double f = static_cast<double>(s) / m;
      const Vec2 xh = A.xh + f * (B.xh - A.xh);
      const JointVec al = A.dist + f * (B.dist - A.dist);
      const IkResult ik = solve(xh, al);
      if (!ik.ok()) return false;
      const size_t c = nearest(xh, al);
      if (c == Lattice::npos || !lat_.is_open(c)) return false;
      if (!continuous(prev, ik.q[0])) return false;
      prev = ik.q[0];
      const LimbPose lp = forward_kinematics(model_, ik.q);
      if (has_static_ && static_->classify(lp).cls != CellClass::free) return false;
      out.push_back(lp);
    }
    return continuous(prev, B.q[0]);
  }

  // The IK and the nearest cell of a wrist and its distal angles (H3: the wrist's α alone).
  IkResult solve(const Vec2& xh, const JointVec& dist) const {
    return D_ == 1 ? inverse_kinematics(model_, xh, dist[0], 1e-9) : inverse_kinematics(model_, xh, dist, 1e-9);
  }
  size_t nearest(const Vec2& xh, const JointVec& dist) const {
    return D_ == 1 ? lat_.nearest(xh, dist[0]) : lat_.nearest(xh, dist);
  }

  // The moving objects along the samples of a move leaving at tick d: 0 if free, −1 if an
  // obstacle is touched (the sample that was, in blocked), else the tick at which the hand first
  // touches a target (object in obj).
  int dynamic_check(const std::vector<LimbPose>& S, int d, int& obj, int& blocked) {
    for (size_t s = 0; s < S.size(); ++s) {
      const int j = d + 1 + static_cast<int>(s);
      ++poses_checked_;
      const Touch t = dyn_[j]->classify(S[s]);
      if (t.cls == CellClass::obstacle || lagged_obstacle(S[s], j, &poses_checked_)) {
        blocked = static_cast<int>(s);
        return -1;
      }
      if (t.cls == CellClass::target) {
        obj = dyn_ids_[t.object];
        return j;
      }
    }
    return 0;
  }

  // With a lag: pose lp, planned for tick j, touches an obstacle lag_/2 or lag_ ticks later
  // (within the search's end), when the motors may only be reaching it. `checked` counts the poses
  // classified.
  bool lagged_obstacle(const LimbPose& lp, int j, size_t* checked = nullptr) const {
    for (const int k : {std::min(N_, j + (lag_ + 1) / 2), std::min(N_, j + lag_)}) {
      if (k <= j) continue;  // no lag, or the search's end
      if (checked) ++*checked;
      if (dyn_[k]->classify(lp).cls == CellClass::obstacle) return true;
    }
    return false;
  }

  bool start_ok(OracleResult& res) {
    const LimbPose p0 = forward_kinematics(model_, q0_);
    start_node_ = {p0.wrist, JointVec(q0_.tail(D_)), q0_};
    const IkResult ik = solve(p0.wrist, start_node_.dist);
    if (!ik.ok() || nearest(p0.wrist, start_node_.dist) == Lattice::npos) {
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
    // The limb leaves the start lag_ ticks late too (at worst): a start an obstacle reaches must be
    // left that much earlier — at once, if the obstacle comes sooner.
    if (lag_ > 0 && start_end_ >= 0 && start_end_ < N_ && best_.n == kNever) start_end_ = std::max(0, start_end_ - lag_);
    if (p_.survive && start_end_ == N_) record({0, kStart, 0, -1, 0, 0, -1});  // holding still is safe
    // Moves from the start: every cell within the move radius (the start need not be a cell centre).
    Lattice::GridN g = Lattice::GridN::Zero();
    if (D_ == 1) g.head<3>() = lat_.to_grid(p0.wrist, q0_[2]);
    else g = lat_.to_grid_n(p0.wrist, start_node_.dist);
    const int ri = static_cast<int>(std::ceil(p_.move_radius / lat_.cell_m())) + 1;
    Grid lo{}, hi{};
    for (int a = 0; a < 2; ++a) {
      const int c = static_cast<int>(std::lround(g[a])) - lat_.r() - 1;
      lo[static_cast<size_t>(a)] = c - ri;
      hi[static_cast<size_t>(a)] = c + ri;
    }
    for (int a = 0; a < D_; ++a) {
      const int rk = static_cast<int>(std::ceil(p_.move_radius / (std::sqrt(model_.gamma0[static_cast<size_t>(2 + a)]) * lat_.dalpha(a)))) + 1;
      const int c = static_cast<int>(std::lround(g[2 + a])) - 1;
      lo[static_cast<size_t>(2 + a)] = c - rk;
      hi[static_cast<size_t>(2 + a)] = c + rk;
    }
    for_box(lo, hi, [&](const Grid& gc) {
      if (!in_box(gc)) return;
      const int c = id_of_[flat(gc)];
      if (c < 0) return;
      const Node& B = node_[c];
      const double d = metric(start_node_, B);
      if (d <= p_.move_radius) start_moves_.emplace_back(c, std::max(ticks_for(d), joint_ticks(start_node_, B)));
    });
    return true;
  }

  void record(const Contact& c) {
    if (c.n < best_.n) best_ = c;
  }

  const Node& node_of(int u) const { return u == kStart ? start_node_ : node_[runs_[u].cell]; }

  // Relaxes every move (and the wait into a contact) out of node u, reached at tick a and free
  // until tick e.
  // Relaxes the move A → x (m ticks) out of node u, reached at tick a and free until tick e: every
  // run of x the move can arrive in (waiting at u first where needed); with targets_only, only the
  // runs that are target contacts.
  void relax(int u, int a, int e, const Node& A, int x, int m, bool targets_only) {
    const int n_lo = a + m;
    const int n_hi = std::min({e + m, N_, best_.n - 1});
    if (n_lo > n_hi) return;
    bool sampled = false;
    for (int r = run_begin_[x]; r < run_begin_[x + 1]; ++r) {
      const Run& R = runs_[r];
      if (R.e < n_lo) continue;
      if (R.s > n_hi) break;
      const bool free = R.cls == static_cast<uint8_t>(CellClass::free);
      if (free && targets_only) continue;
      const int lo = std::max(n_lo, R.s);
      const int hi = std::min({n_hi, R.e, free ? label_[r] - 1 : best_.n - 1});
      if (lo > hi) continue;
      if (!sampled) {
        sampled = true;
        if (!make_samples(A, node_[x], m, samples_)) return;
      }
      for (int n = lo; n <= hi && n < best_.n; ++n) {
        int obj = -1, blocked = -1;
        const int hit = dynamic_check(samples_, n - m, obj, blocked);
        if (hit < 0) {
          // Blocked when leaving at n − m, at sample `blocked`: every later departure that puts
          // that sample on a tick where it is still blocked is blocked too, so skip to the first
          // departure at which it is free (one pose per skipped tick, not the whole move again).
          const LimbPose& B = samples_[static_cast<size_t>(blocked)];
          for (int j = n - m + 1 + blocked; n + 1 <= hi && j + 1 <= N_; ++n) {
            ++poses_checked_;
            if (dyn_[++j]->classify(B).cls != CellClass::obstacle) break;
          }
          continue;  // the loop's ++n: the first departure not ruled out
        }
        if (hit > 0) {  // the hand meets a target during the move
          record({hit, u, n - m, x, m, hit - (n - m), obj});
          break;
        }
        if (free) {
          label_[r] = n;
          parent_[r] = u;
          parent_dep_[r] = n - m;
          if (p_.survive && R.e == N_) {
            record({n, u, n - m, x, m, m, -1});  // clear from here to the end
          } else {
            // Expanded in order of the earliest contact it could still lead to (survive: of arrival).
            const int key = p_.survive ? n : contact_bound(col_of_[static_cast<size_t>(x)], n);
            if (key == kNever) ++pruned_;  // no target can be met from here in time
            else buckets_[static_cast<size_t>(key)].push_back(r);
          }
        } else {
          record({n, u, n - m, x, m, m, classify_pose(lat_.pose(cell_idx_[x]), n).object});
        }
        break;
      }
    }
  }

  // Relaxes every move (and the wait into a contact) out of node u, reached at tick a and free
  // until tick e.
  void expand(int u, int a, int e) {
    ++expanded_;
    const Node& A = node_of(u);
    if (u == kStart) {
      for (const auto& [x, m] : start_moves_) relax(u, a, e, A, x, m, false);
      return;
    }
    const int c = runs_[u].cell;
    const Grid& gc = grid_[static_cast<size_t>(c)];
    for (const Move& mv : moves_) {
      Grid g;
      for (size_t a = 0; a < kAxes; ++a) g[a] = gc[a] + mv.d[a];
      if (!in_box(g)) continue;
      const int x = id_of_[flat(g)];
      if (x >= 0) relax(u, a, e, A, x, std::max(mv.m, joint_ticks(A, node_[x])), false);
    }
    // Waiting here until a target comes onto the hand.
    if (u + 1 < run_begin_[c + 1]) {
      const Run& nx = runs_[u + 1];
      if (nx.s == e + 1 && nx.cls == static_cast<uint8_t>(CellClass::target))
        record({nx.s, u, nx.s, -1, 0, 0, classify_pose(lat_.pose(cell_idx_[c]), nx.s).object});
    }
  }

  // Direct shots: one straight move at full speed from the start (after waiting there, if need
  // be) into a target contact, in any direction — not the stencil's. In free space the earliest
  // contact is such a line, which the stencil's paths only approximate (their direction error,
  // one rounded-up tick per move). Tried in order of their earliest possible contact, at most
  // kMaxShots; the best found bounds the search that follows.
  void direct_shots() {
    if (start_end_ < 0 || p_.survive) return;
    struct Shot {
      int lo, x, m;
    };
    std::vector<Shot> shots;
    for (int x = 0; x < static_cast<int>(cell_idx_.size()); ++x) {
      int m = -1;
      for (int r = run_begin_[x]; r < run_begin_[x + 1]; ++r) {
        const Run& R = runs_[r];
        if (R.cls != static_cast<uint8_t>(CellClass::target)) continue;
        if (m < 0) {
          const Node& B = node_[x];
          m = std::max(ticks_for(metric(start_node_, B)), joint_ticks(start_node_, B));
        }
        const int lo = std::max(R.s, m), hi = std::min(R.e, start_end_ + m);
        if (lo <= hi) {
          shots.push_back({lo, x, m});
          break;  // the earliest reachable run of this cell
        }
      }
    }
    std::stable_sort(shots.begin(), shots.end(), [](const Shot& p, const Shot& q) { return p.lo < q.lo; });
    int tried = 0;
    for (const Shot& sh : shots) {
      if (sh.lo >= best_.n || tried++ >= kMaxShots) break;
      relax(kStart, 0, start_end_, start_node_, sh.x, sh.m, true);
    }
    shots_ = tried;
  }
  static constexpr int kMaxShots = 3000;

  void search() {
    if (best_.n == 0) return;
    direct_shots();
    if (start_end_ >= 0) expand(kStart, 0, start_end_);
    // Buckets by key (the contact bound, or the arrival when surviving): every contact found from a
    // state comes at or after its key, so once the key reaches the best contact nothing can beat it.
    for (int f = 0; f <= N_; ++f) {
      if (f >= best_.n || (!p_.survive && f > last_target_)) break;
      for (size_t q = 0; q < buckets_[f].size(); ++q) {
        if (p_.max_moves > 0 && moves_checked_ >= p_.max_moves) {
          gave_up_ = true;
          return;
        }
        const int r = buckets_[f][q];
        if (expanded_at_[r] <= label_[r]) continue;  // already expanded with this arrival or an earlier one
        expanded_at_[r] = label_[r];
        expand(r, label_[r], runs_[r].e);
        if (f >= best_.n) break;
      }
    }
  }

  PathPoint point(double t, const Vec2& xh, const JointVec& dist, const PathPoint* prev) const {
    PathPoint p;
    p.t = t;
    p.xh = xh;
    p.alpha = dist[0];
    p.q = solve(xh, dist).q;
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
    p0.alpha = start_node_.alpha();
    p0.q = q0_;
    tr.points.push_back(p0);
    auto add = [&](int tick, const Vec2& xh, const JointVec& dist) {
      const double t = tick * p_.dt;
      if (t <= tr.points.back().t) return;  // a wait of no length, or the start itself
      tr.points.push_back(point(t, xh, dist, &tr.points.back()));
    };
    for (int r : chain) {
      const Node& prev = node_of(parent_[r]);
      add(parent_dep_[r], prev.xh, prev.dist);  // the wait before leaving
      add(label_[r], node_[runs_[r].cell].xh, node_[runs_[r].cell].dist);
    }
    const Node& last = node_of(best_.from);
    add(best_.dep, last.xh, last.dist);
    if (best_.cell >= 0) {
      const Node& B = node_[best_.cell];
      const double f = static_cast<double>(best_.sample) / best_.m;
      add(best_.n, last.xh + f * (B.xh - last.xh), JointVec(last.dist + f * (B.dist - last.dist)));
      if (best_.sample == best_.m) tr.target_cell = cell_idx_[best_.cell];
    } else {
      add(best_.n, last.xh, last.dist);
      if (best_.from != kStart) tr.target_cell = cell_idx_[runs_[best_.from].cell];
    }
    tr.contact_time = best_.n * p_.dt;
    tr.target_object = best_.object;
    tr.hand_angle = forward_kinematics(model_, tr.points.back().q).hand_angle;
    if (!p_.survive) continue_through(tr);
    res.feasible = true;
    res.contact_time = tr.contact_time;
    res.target_object = best_.object;
  }

  // The plan's contact may be a graze at the edge of the target, and a limb that lags its command
  // by a few millimetres (the motors' tracking error) would then miss it. So a moving contact is
  // continued along its last direction, at its speed, for up to kThrough of travel, tick by tick
  // while every pose stays clear of obstacles: a late hand still goes into the ball.
  void continue_through(Trajectory& tr) const {
    static constexpr double kThrough = 0.015;  // m in the eq.-17 metric: a few times the tracking error
    if (tr.points.size() < 2) return;
    const PathPoint a = tr.points[tr.points.size() - 2], b = tr.points.back();
    const JointVec da = distal_of(b) - distal_of(a);
    const double len = metric(b.xh.x() - a.xh.x(), b.xh.y() - a.xh.y(), da);
    if (!(len > 1e-9) || !(b.t > a.t)) return;  // the contact came while waiting: nothing lags
    const double v = std::min(model_.c, len / (b.t - a.t));
    const Vec2 ux = (b.xh - a.xh) / len;
    const JointVec ua = da / len;
    const JointVec b_dist = distal_of(b);
    const int n0 = static_cast<int>(std::lround(b.t / p_.dt));
    for (int k = 1; n0 + k <= N_; ++k) {
      const double s = v * k * p_.dt;
      if (s > kThrough + 1e-12) break;
      const Vec2 xh = b.xh + s * ux;
      const JointVec al = b_dist + s * ua;
      const IkResult ik = solve(xh, al);
      if (!ik.ok() || !within_limits(al)) break;
      const size_t c = nearest(xh, al);
      if (c == Lattice::npos || !lat_.is_open(c)) break;
      PathPoint p = point((n0 + k) * p_.dt, xh, al, &tr.points.back());
      if (!continuous(tr.points.back().q[0], p.q[0])) break;
      if (p_.max_joint_speed > 0 && (p.q - tr.points.back().q).cwiseAbs().maxCoeff() > p_.max_joint_speed * p_.dt) break;
      const LimbPose lp = forward_kinematics(model_, p.q);
      if (classify_pose(lp, n0 + k).cls == CellClass::obstacle || lagged_obstacle(lp, n0 + k)) break;
      tr.points.push_back(p);
    }
  }

  // The distal angles of a path point (H3: its α; H4, H5: the joint angles beyond the elbow).
  JointVec distal_of(const PathPoint& p) const { return D_ == 1 ? joints({p.alpha}) : JointVec(p.q.tail(D_)); }
  bool within_limits(const JointVec& dist) const {
    for (int a = 0; a < D_; ++a)
      if (!model_.limits[static_cast<size_t>(2 + a)].contains(dist[a])) return false;
    return true;
  }

  struct Column {
    int first, n;
    Vec2 elbow, wrist;
  };

  const LimbModel model_;
  const OracleParams p_;
  const Lattice lat_;
  const JointVec q0_;
  const int D_;  // distal axes: n − 2
  double g_ = 0, margin_ = 0;
  double t_lost_ = -std::numeric_limits<double>::infinity();
  bool has_target_ = false, has_static_ = false;
  ExtendedOptions eo_;
  std::unique_ptr<ExtendedObjects> static_;
  std::vector<Object> dyn_objects_;
  std::vector<int> dyn_ids_;
  std::vector<std::unique_ptr<ExtendedObjects>> dyn_;  // the moving objects posed at every tick
  int N_ = 0;
  int lag_ = 0;  // OracleParams::lag in ticks

  std::vector<int> id_of_;  // lattice index → compact cell, −1 if never enterable
  std::vector<size_t> cell_idx_;
  std::vector<Grid> grid_;  // compact cell → its lattice coordinates
  std::vector<Node> node_;
  std::vector<Vec2> tip_;  // H3: each cell's hand tip (H4, H5 pose the distal chain from the lattice)
  std::vector<Column> columns_;
  std::vector<Move> moves_;

  std::vector<Run> runs_;
  std::vector<int32_t> run_begin_;
  std::vector<int> label_, parent_, parent_dep_;
  std::vector<int> expanded_at_;  // per run: the arrival it was expanded with (kNever: not yet)
  std::vector<std::vector<int>> buckets_;

  Node start_node_{};
  int start_end_ = -1;
  int last_target_ = -1;  // last tick at which some cell is a target contact
  int blocked_at_ = -1;
  bool gave_up_ = false;
  int shots_ = 0;  // direct shots tried   // first tick at which every configuration is in collision (−1: none)
  std::vector<std::pair<int, int>> start_moves_;
  Contact best_;
  std::vector<LimbPose> samples_;
  size_t expanded_ = 0, moves_checked_ = 0, poses_checked_ = 0, pruned_ = 0;
  std::vector<Aabb2> boxes_;    // the targets' bounds, tick by tick: boxes_[box_begin_[j] .. box_begin_[j+1])
  std::vector<int> box_begin_;
  double reach_ = 0;
  std::vector<int> bound_a_, bound_t_;  // per column: the last contact_bound query and its answer
  std::vector<int> col_of_;             // compact cell → column
};

}  // namespace

OracleResult oracle_search(const LimbModel& model, const std::vector<Object>& objects, double g, const JointVec& q0,
                           const OracleParams& params) {
  if (const std::string why = model.check(); !why.empty()) throw std::invalid_argument("oracle: " + why);
  if (model.segments < 3)
    throw std::invalid_argument("oracle: the search needs a limb of 3 to 5 segments (its handspace H3, H4 or H5), got " +
                                std::to_string(model.segments));
  if (params.r < 2 || params.K < 2) throw std::invalid_argument("oracle: r and K must be >= 2");
  if (model.segments > 3 && params.K_distal < 2)
    throw std::invalid_argument("oracle: K_distal must be >= 2 for a limb of " + std::to_string(model.segments) + " segments, got " +
                                std::to_string(params.K_distal));
  if (!(params.dt > 0) || !(params.horizon > 0)) throw std::invalid_argument("oracle: dt and horizon must be > 0");
  if (!(params.obstacle_margin >= 0) || !(params.target_margin >= 0))
    throw std::invalid_argument("oracle: margins must be >= 0");
  if (!(params.lag >= 0) || !(params.lag <= 1)) throw std::invalid_argument("oracle: lag must be in [0, 1] s, got " + std::to_string(params.lag));
  const double cell = (model.upper_arm() + model.forearm()) / params.r;
  const double level = std::sqrt(model.wrist_gamma0()) * model.wrist().width() / params.K;
  if (!(params.move_radius >= std::max(cell, level)))
    throw std::invalid_argument("oracle: move_radius must be at least one cell (" + std::to_string(cell) +
                                " m) and one wrist level (" + std::to_string(level) + " m in the eq.-17 metric)");
  for (int k = 3; k < model.segments; ++k) {
    const double lv = std::sqrt(model.gamma0[static_cast<size_t>(k)]) * model.limits[static_cast<size_t>(k)].width() / params.K_distal;
    if (!(params.move_radius >= lv))
      throw std::invalid_argument("oracle: move_radius must be at least one level of joint " + std::to_string(k) + " (" +
                                  std::to_string(lv) + " m in the eq.-17 metric: raise K_distal), got " + std::to_string(params.move_radius));
  }
  Search s(model, objects, g, q0, params);
  return s.run();
}

}  // namespace limbwave
