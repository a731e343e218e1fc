// The generalized cognitive map (paper §IV): the wave explores the handspace from the limb's
// configuration, freezes effective objects where its front meets extended objects (eqs. 22–23),
// and leaves the arrival-time field G = {b_I} (eq. 21) whose descent is a timed, collision-free
// path to the target.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "limbwave/extended.hpp"
#include "limbwave/lattice.hpp"
#include "limbwave/wave.hpp"

namespace limbwave {

enum class StopReason { horizon, front_died, covered, step_limit };
/// ok: a trajectory to a target; refuge: no target, a trajectory to a cell to wait in (extended mode).
enum class PlanStatus { ok, no_target, start_invalid, refuge };
const char* stop_reason_name(StopReason s);
const char* plan_status_name(PlanStatus s);

/// Cell flags (GcmData::flag). kCellReclosed marks a frozen cell that the front had reached
/// before an object entered it (extended mode: WaveBuild::close_entered_waiters in wave_build.cpp).
enum : uint8_t { kCellOpen = 1, kCellFrozen = 2, kCellSource = 4, kCellReclosed = 8 };
/// Bits of GcmData::descendable: the cell's current passage (from b) leads to the start; the
/// cell has ended passages (GcmData::passages).
enum : uint8_t { kPassageNow = 1, kHasPassages = 2 };

/// A stay of the front in a cell that ended when an object entered the cell (extended mode): from
/// τ = b until τ = end, when the cell closed; it opened again later and was reached anew.
struct Passage {
  uint32_t cell;
  float b, end;
  uint8_t descendable;  ///< leads to the start (mark_descendable)
};

/// The mutable data of one planner (GcmModel is the constant part): what a build leaves per cell,
/// flat over the lattice box (nz × ny × nx, see Lattice), and, private, the solver's own state
/// (tile bitsets, per-thread parts, caches, scratch lists). Allocated once, reused by every plan:
/// the step loop allocates nothing.
class GcmData {
 public:
  /// `threads`: the most threads a build will use (per-thread scratch is allocated for them).
  explicit GcmData(const Lattice& lat, int threads = 1);
  /// For `model`'s lattice and thread count.
  explicit GcmData(const class GcmModel& model);
  ~GcmData();
  GcmData(GcmData&&) noexcept;
  GcmData& operator=(GcmData&&) noexcept;

  std::vector<float> u;                ///< membrane potential after the build; 0 on Ω
  std::vector<float> b;                ///< τ at which u first reached u_th; +inf if never (G, eq. 21)
  std::vector<float> ufreeze;          ///< u of each frozen cell when it joined Ω (pictures)
  std::vector<float> close_tau;        ///< kCellReclosed cells: τ at which the object entered them
  std::vector<uint8_t> flag;           ///< kCellOpen | kCellFrozen | kCellSource | kCellReclosed
  std::vector<uint8_t> cls;            ///< CellClass of frozen cells (free elsewhere)
  std::vector<int16_t> obj;            ///< object that froze the cell (kGroundObject, or −1)
  std::vector<int32_t> freeze_step;    ///< step n at which the cell joined Ω, −1 if never
  std::vector<Passage> passages;       ///< ended passages, sorted by cell then b after the build
  std::vector<uint32_t> passage_at;    ///< index of a cell's first one (kHasPassages cells)
  /// Extended mode, after the build: kPassageNow where a chain of passages with ever smaller b, each
  /// still open when the next began, leads to the start (mark_descendable), and kHasPassages;
  /// empty: every reached cell counts.
  std::vector<uint8_t> descendable;
  /// Bytes held, the solver's state included.
  size_t bytes() const;

  struct Solver;  ///< the solver's state (gcm_internal.hpp)

 private:
  friend struct GcmDataAccess;
  std::unique_ptr<Solver> solver_;
};

/// The wave kernel's instruction set: every kernel computes the same bits (the same IEEE
/// operations per cell in the same order); `best` is the widest the CPU runs. (An AVX-512 kernel
/// doing two tiles per iteration was 25–30% slower than AVX2 on this project's machine, see
/// benchmarks/README.md, so there is none.)
enum class WaveKernel { best, avx2, portable };
const char* wave_kernel_name(WaveKernel k);
bool wave_kernel_available(WaveKernel k);
/// The kernel `k` resolves to on this CPU (best → avx2 or portable); throws
/// std::invalid_argument for a kernel this CPU cannot run.
WaveKernel wave_kernel_chosen(WaveKernel k);

/// How build_gcm runs (results never depend on these).
/// How a path is timed. By default eq. 17 alone: no faster than c in the metric ‖ẋ‖² + γ0 α̇²,
/// and no earlier than the front reached each point. `dynamic` adds the limb's dynamics: from the
/// speed the limb already has along the path (its velocity's component along the chord over the
/// first centimetre of path, never negative), no faster anywhere than the motors' torques allow
/// (M q̈ + C q̇ + G within ±LimbModel::torque_limit, limb_dynamics.hpp), speeding up and slowing down
/// in time, and no limb point (elbow, wrist, tip) accelerating faster than `point_acceleration`
/// (the motors follow commands that the controller updates at its rate: see the gcm controller's
/// dynamic_timing). A limb that cannot hold the path's start against gravity is timed by eq. 17.
struct PathTiming {
  bool dynamic = false;
  JointVec qd0 = JointVec::Zero(3);  ///< the limb's joint speeds at the start, rad/s
  double gravity = 9.81;            ///< m/s²
  double point_acceleration = std::numeric_limits<double>::infinity();  ///< m/s²
};

struct GcmOptions {
  bool full_sweep = false;  ///< step every tile every step (the banded solver's own cross-check)
  WaveKernel kernel = WaveKernel::best;  ///< the wave kernel (tests compare them all)
  int threads = 1;          ///< threads of the build (at most the workspace's); G is the same for any
  /// How every path of the plan is timed (PathTiming; gravity is plan_gcm's). Default: eq. 17.
  PathTiming timing;
  /// Called after every step with the step, its mental and real time, the current u (flat, like
  /// every workspace array) and the extended objects posed at that time (pictures, analysis).
  std::function<void(int step, double tau, double t, const float* u, const GcmData& ws,
                     const ExtendedObjects& ext)>
      on_step;
};


/// H4, H5: the start ellipsoid L is eq. 17's, R cells in x and R·√γ_a levels along distal axis a,
/// with R = hn_start_radius(): start_radius, or more where that would leave L less than
/// kHnMinStartLevels levels deep along some axis. With a distal joint's levels several x cells
/// apart in the metric of eq. 17 (small γ_a), R0·√γ_a is under one level: L would be one level
/// thick, a nucleus the bistable wave of eq. 19 takes 60 τ and more to grow out of (measured at
/// gcm-h4's lattice: b = 68 τ three cells from the start, against 3.5 τ in H3). L grows as a whole,
/// not along the distal axes alone: a head start the same in every direction of the metric is what
/// the fitted τ → t map's offset removes (an L deeper along one axis made fronts early along it
/// and paths late against them).
inline constexpr double kHnMinStartLevels = 1.0;
/// R of the H4/H5 start ellipsoid (see kHnMinStartLevels), in x cells.
double hn_start_radius(const Lattice& lat, double start_radius);

struct GcmInput {
  Vec2 xh0{0, 0};      ///< start wrist position, m
  double alpha0 = 0;   ///< start wrist angle, rad (ignored in H2: α* is used)
  /// H4, H5: the start's n − 2 distal angles, rad (alpha0 is then ignored).
  JointVec distal0 = JointVec::Zero(0);
  double horizon = 1;  ///< stop the wave at this real time (s, plan-relative)
  int max_steps = 20000;
};

struct GcmInfo {
  StopReason stop = StopReason::horizon;
  int steps = 0;
  double tau_end = 0;
  double h = 0;                ///< mental-time step used
  TimeMap map;                 ///< τ → plan-relative real time
  double gamma_eff = 0;        ///< α coupling used
  JointVec start_distal = JointVec::Zero(0);  ///< H4, H5: the start's distal angles (GcmInput::distal0)
  size_t start_cell = Lattice::npos;
  size_t source_cells = 0, reached = 0, n_target = 0, n_obstacle = 0, queries = 0;
  size_t reopened = 0;         ///< effective-obstacle cells opened again after their object left (extended mode)
  size_t reclosed = 0;         ///< reached cells closed again when an object entered them while the front waited there (extended mode)
  size_t cell_updates = 0;     ///< cell updates of eq. (19) actually computed
  double build_ms = 0;
};

/// Runs the wave from (xh0, α0) with the extended objects of `ext` (plan-relative times) until the
/// horizon, the front dies out or covers the lattice. Fills ws; never throws on a valid lattice.
GcmInfo build_gcm(const Lattice& lat, const WaveConfig& cfg, const FrontCalibration& cal,
                  const GcmInput& in, ExtendedObjects& ext, GcmData& ws, const GcmOptions& opt = {});

struct PathPoint {
  double t = 0;        ///< plan-relative time, s
  Vec2 xh{0, 0};       ///< wrist, m
  double alpha = 0;    ///< rad
  JointVec q = JointVec::Zero(3);
};

struct Trajectory {
  std::vector<PathPoint> points;  ///< from the start (t = 0) to the contact, t increasing
  size_t target_cell = Lattice::npos;
  int target_object = -1;
  double contact_time = 0;        ///< plan-relative, s
  double hand_angle = 0;          ///< absolute hand direction at contact, rad
  LimbModel model;                ///< the limb the path was planned for (sample() solves its IK)
  /// Joint angles and speeds at plan-relative time t (held at the end after the contact).
  void sample(double t, JointVec& q, JointVec& qd) const;
  double duration() const { return points.empty() ? 0.0 : points.back().t; }
};

struct Plan {
  PlanStatus status = PlanStatus::no_target;
  std::string reason;  ///< why there is no trajectory (empty when ok)
  Trajectory trajectory;  ///< ok: to the contact; refuge: to the refuge, then held
  bool late = false;      ///< ok: the target is a late one (the limb waits at the cell from wait_from)
  double wait_from = 0;   ///< late: arrival at the cell, plan-relative s
  double clear_until = 0; ///< refuge: its first predicted obstacle contact (the horizon if none), s
  int late_checked = 0;   ///< late-target candidates whose wait was checked
  double descend_ms = 0, late_ms = 0, refuge_ms = 0;  ///< wall time of those stages (after the wave), ms
  GcmInfo info;
  double margin_used = 0;  ///< obstacle margin of this plan (less than asked when the start is close), m
  bool ok() const { return status == PlanStatus::ok; }
};

/// Σ of the stencil weights over the neighbours of cell i that conduct (conducts[j] != 0), in the
/// solver's fixed order; gamma is the α weight. Exposed for the reference solver in the tests.
float conduction_sum(const Lattice& lat, const std::vector<uint8_t>& conducts, size_t i, StencilKind st, float gamma);
/// The same with one weight per distal axis (gammas[a], a < lat.distal_axes(); H4, H5).
float conduction_sum(const Lattice& lat, const std::vector<uint8_t>& conducts, size_t i, StencilKind st, const float* gammas);

/// Fills ws.descendable: the reached cells from which a chain of neighbours with ever smaller b
/// leads to a source cell (the start); descend() then walks only on those.
void mark_descendable(const Lattice& lat, GcmData& ws);

/// The effective-target cell the policy prefers, or Lattice::npos when Ω has no target.
size_t choose_target(const Lattice& lat, const GcmData& ws, const PlannerSettings& ps, const JointVec& q0);
/// The n effective-target cells the policy prefers most, best first (fewer if Ω has fewer).
std::vector<size_t> rank_targets(const Lattice& lat, const GcmData& ws, const PlannerSettings& ps, const JointVec& q0,
                                 size_t n);

/// Descends G from a cell to the start with sub-cell (multi-linear) interpolation; the points
/// carry their real arrival times. From an effective target (frozen) the path ends at its freezing
/// time, the contact; from a reached cell it ends at t(b) there (contact_time is then that arrival;
/// the caller adds any wait). Empty points if the descent fails. `front_times` (optional) receives
/// each point's arrival time by the map alone, before eq. (17) retiming (shortcut() uses them).
/// `timing`: how the path is timed (PathTiming; the default is eq. 17 alone).
Trajectory descend(const Lattice& lat, const GcmData& ws, const GcmInfo& info, size_t target_cell,
                   const Vec2& xh0, double alpha0, std::vector<double>* front_times = nullptr,
                   const PathTiming& timing = {});

/// Retimes a path in place, only ever delaying its points: no segment faster than c in the eq.-17
/// metric ‖Δx‖² + γ0 Δα² and, when timing.dynamic, none faster than the limb's dynamics allow
/// (PathTiming). contact_time follows the last point.
void retime(Trajectory& tr, const LimbModel& m, bool h3, const PathTiming& timing);

/// The descended path with its detours cut: from each point, the farthest later point reachable by
/// one straight handspace segment whose every pose (sampled at a third of a cell) solves the IK
/// within the joint limits, keeps the shoulder continuous and lies on open, reached, unfrozen cells
/// (the target cell at the end). Times: each kept point no earlier than the front reached it
/// (`front_times`, from descend) and no segment faster than c (eq. 17), so the contact never comes
/// before the front met the target there. `free_at(q, t)` (optional) must hold at every sampled
/// pose at the time the new path passes it: the moving objects (a segment that meets an obstacle
/// is not taken, a shorter one is).
Trajectory shortcut(const Lattice& lat, const GcmData& ws, const Trajectory& tr, const std::vector<double>& front_times,
                    const std::function<bool(const JointVec&, double)>& free_at = nullptr);

/// Where a map without a target comes closest: over every reached cell, the hand's distance
/// (surface to surface, m) to each target at the instant the front reaches the cell (targets not
/// yet lost), and the descent to the nearest such cell — the paper's Fig. 4C, the rigid wrist's
/// path that "goes closely to the target" but fails. `gap` receives that distance (+inf and an
/// empty trajectory when no reached cell sees a target in play).
Trajectory closest_approach(const Lattice& lat, const GcmData& ws, const GcmInfo& info, const std::vector<Object>& objects,
                            double g, const Vec2& xh0, double alpha0, double& gap);

/// The whole planner of one limb and one lattice: lattice, calibration and workspace are built
/// once; plan() reuses them.
/// Most wave threads a planner takes: its team splits one lattice, and more threads than this
/// only wait on each other.
inline constexpr int kMaxPlannerThreads = 64;

/// What is wrong with planning for `model` with `ps`, "" if nothing: each problem as
/// "planner.KEY: expected …, got …" (or "limb: …"), joined by "; ". The core's own preconditions —
/// a usable limb, lattice sizes, a lattice fine enough for the capsules (a cell at most 8 limb
/// radii), the wave's parameters with h under the monotone bound (wave.hpp, max_monotone_h), the
/// margins — so a planner built in code is refused as clearly as a scenario file (whose loader
/// reports the same problems located in the file).
std::string check_planner_settings(const LimbModel& model, const PlannerSettings& ps);

/// The constant part of a planner (GcmData is the mutable one, Pinocchio / MuJoCo style): the limb,
/// the validated settings, the lattice, the wave's configuration and its front calibration, and
/// the one τ → t map of its plans (H3: fitted on the lattice itself, fit_time_map; H2: the radial
/// calibration), written into config().map_v / map_tau0. Built once per (limb, settings); any
/// number of GcmData may plan with it, one plan at a time each.
class GcmModel {
 public:
  /// Throws std::invalid_argument with check_planner_settings' text for settings it cannot plan with.
  GcmModel(const LimbModel& limb, const PlannerSettings& ps);
  const LimbModel& limb() const { return limb_; }
  const PlannerSettings& settings() const { return ps_; }
  const Lattice& lattice() const { return lat_; }
  const WaveConfig& config() const { return cfg_; }
  const FrontCalibration& calibration() const { return *cal_; }
  /// The τ → t map of a plan that starts at real time t0.
  TimeMap time_map(double t0 = 0) const { return {t0, cfg_.map_tau0, cfg_.map_v, lat_.cell_m(), limb_.c}; }

 private:
  LimbModel limb_;
  PlannerSettings ps_;
  Lattice lat_;
  WaveConfig cfg_;
  const FrontCalibration* cal_;
};

/// One plan: the wave of eq. 19 from configuration q0 against objects anchored at this instant
/// (see advance()), then the descent, and in extended mode late targets, refuges, and a path end
/// moved into the ball when the hand would otherwise pass within the check's 5 mm of it without
/// touching (H2, H3). `data` must have been made for `model`'s lattice (GcmData(model)).
Plan plan_gcm(const GcmModel& model, GcmData& data, const JointVec& q0, const std::vector<Object>& objects, double gravity,
              double horizon, double ground_z = -std::numeric_limits<double>::infinity(), const GcmOptions& opt = {});

/// A model and its data together: the planner of one limb and one lattice, built once; plan()
/// reuses them.
class GcmPlanner {
 public:
  /// Throws std::invalid_argument with check_planner_settings' text for settings it cannot plan with.
  GcmPlanner(const LimbModel& model, const PlannerSettings& ps) : gm_(model, ps), data_(gm_) {}
  /// Plans from configuration q0 against objects anchored at this instant (see advance()).
  Plan plan(const JointVec& q0, const std::vector<Object>& objects, double gravity, double horizon,
            double ground_z = -std::numeric_limits<double>::infinity(), const GcmOptions& opt = {}) {
    return plan_gcm(gm_, data_, q0, objects, gravity, horizon, ground_z, opt);
  }
  const GcmModel& gcm_model() const { return gm_; }
  const Lattice& lattice() const { return gm_.lattice(); }
  const GcmData& workspace() const { return data_; }
  const FrontCalibration& calibration() const { return gm_.calibration(); }
  const WaveConfig& config() const { return gm_.config(); }
  const PlannerSettings& settings() const { return gm_.settings(); }
  const LimbModel& model() const { return gm_.limb(); }

 private:
  GcmModel gm_;
  GcmData data_;
};

/// The τ → t map of a lattice fitted on the lattice itself: a free-space wave from a reference
/// start (mid wrist range, an open region), b against the eq.-17 metric distance over 10..45 cells
/// of the cells whose straight line to the start stays open. An H3 front starts as a spheroid
/// (mean curvature 2/R) and is slower early than the 2-D radial calibration says; this fit is what
/// H3 plans use. Returns {v (cells/τ), τ0}.
std::pair<double, double> fit_time_map(const Lattice& lat, const WaveConfig& cfg, const FrontCalibration& cal);

/// WaveConfig of the planner settings for a lattice (γ from the corrected eq. 20).
WaveConfig wave_config(const PlannerSettings& ps, const Lattice& lat);
/// LatticeSpec of the planner settings (r = 0 → the space's default).
LatticeSpec lattice_spec(const PlannerSettings& ps);

}  // namespace limbwave
