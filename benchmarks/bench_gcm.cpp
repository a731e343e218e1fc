// GCM build time (wave + effective objects + trajectory) on fig2_falling_ball, the wave kernel
// against a plain streaming update of the same arrays, one Bullet step, and whole trials.
// Run: build/benchmarks/bench_gcm --benchmark_min_time=0.5   (see benchmarks/README.md)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "../tests/gcm_fixtures.hpp"
#include "limbwave/gcm.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"
#include "limbwave/sim/world.hpp"

using namespace limbwave;

namespace {

void BM_GcmBuild(benchmark::State& st) {
  const bool h3 = st.range(0) == 3;
  const int threads = static_cast<int>(st.range(1));
  const LimbModel m;
  PlannerSettings ps;
  ps.space = h3 ? Space::H3 : Space::H2;
  ps.threads = threads;
  GcmPlanner g(m, ps);
  const fixtures::Fig2 f;
  size_t steps = 0, updates = 0;
  double ms = 0;
  bool ok = true;
  for (auto _ : st) {
    const Plan p = g.plan(f.q0, f.objects, 9.81, f.horizon);
    steps = p.info.steps;
    updates = p.info.cell_updates;
    ms = p.info.build_ms;
    ok &= p.ok();
    benchmark::DoNotOptimize(p.trajectory.contact_time);
  }
  st.counters["steps"] = static_cast<double>(steps);
  st.counters["cell_updates"] = static_cast<double>(updates);
  st.counters["updates_per_s"] = benchmark::Counter(static_cast<double>(updates) * st.iterations(), benchmark::Counter::kIsRate);
  st.counters["wave_ms"] = ms;
  if (!ok) st.SkipWithError("the plan failed");
}
// The shared 2-core VM this project runs on has slow phases (everything ≈ 1.4× slower for minutes)
// and phases where its two vCPUs do not run in parallel: with --benchmark_repetitions the "min" row
// is the machine's undisturbed speed, the median what a run usually sees (benchmarks/README.md).
double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
BENCHMARK(BM_GcmBuild)->ArgNames({"H", "threads"})->Args({2, 1})->Args({3, 1})->Args({3, 2})->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);

// One whole plan (wave + descent) per handspace, the DoF table of benchmarks/README.md ("Cost per
// DoF"): fig2's falling ball, a limb of n segments (default_limb(n); n = 2 is the paper's rigid
// wrist, H2 of the 3-segment limb) from (−60°, 100°, 0°, 0°…), at the default lattices: H2 r = 100,
// H3 r = 64 × 32, H4 r = 48 × 12 × 12 (gcm-h4's), H5 r = 48 × 8 × 8 × 8. One thread.
void BM_GcmPlanDof(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const LimbModel m = default_limb(n == 2 ? 3 : n);
  PlannerSettings ps;
  ps.space = n == 2 ? Space::H2 : n == 3 ? Space::H3 : n == 4 ? Space::H4 : Space::H5;
  if (n >= 4) ps.K = ps.K_distal = n == 4 ? 12 : 8;
  GcmPlanner g(m, ps);
  const fixtures::Fig2 f;
  JointVec q0 = JointVec::Zero(m.segments);
  q0.head(3) = f.q0;
  size_t steps = 0, updates = 0;
  double wave_ms = 0, contact = 0, descend_ms = 0;
  bool ok = true;
  for (auto _ : st) {
    const Plan p = g.plan(q0, f.objects, 9.81, f.horizon);
    descend_ms = p.descend_ms;
    steps = static_cast<size_t>(p.info.steps);
    updates = p.info.cell_updates;
    wave_ms = p.info.build_ms;
    contact = p.trajectory.contact_time;
    ok &= p.ok();
    benchmark::DoNotOptimize(p.trajectory.contact_time);
  }
  st.counters["open_cells"] = static_cast<double>(g.lattice().count_open());
  st.counters["box_cells"] = static_cast<double>(g.lattice().size());
  st.counters["steps"] = static_cast<double>(steps);
  st.counters["cell_updates"] = static_cast<double>(updates);
  st.counters["workspace_MB"] = static_cast<double>(g.workspace().bytes()) / 1e6;
  st.counters["wave_ms"] = wave_ms;
  st.counters["descend_ms"] = descend_ms;
  st.counters["contact_s"] = contact;
  if (!ok) st.SkipWithError("the plan failed");
}
BENCHMARK(BM_GcmPlanDof)->ArgName("n")->DenseRange(2, 5)->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);

// The kernel alone: every tile of the H3 lattice stepped (full sweep), cell updates per second.
void BM_WaveKernelFullSweep(benchmark::State& st) {
  const LimbModel m;
  PlannerSettings ps;
  const Lattice lat(m, lattice_spec(ps));
  WaveConfig cfg = wave_config(ps, lat);
  const FrontCalibration& cal = calibrate_front(cfg, true, lat.gamma());
  GcmData ws(lat);
  ExtendedObjects none(m, {fixtures::falling_ball({9, 9}, -1e9)}, 0.0, {});
  GcmInput in;
  in.xh0 = Vec2(0.3, 0.2);
  in.horizon = 1e9;
  in.max_steps = 50;
  GcmOptions opt;
  opt.full_sweep = true;
  size_t updates = 0;
  for (auto _ : st) updates += build_gcm(lat, cfg, cal, in, none, ws, opt).cell_updates;
  st.counters["updates_per_s"] = benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
  st.counters["ns_per_update"] = benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  // One wave step of the whole H3 lattice (every tile), ms: the time / 50 steps.
  st.counters["ms_per_step"] = benchmark::Counter(50.0 * st.iterations() / 1000.0, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
// threads:2 runs two independent copies at once (each thread its own lattice and workspace, no
// sharing, no barrier): the summed rate against threads:1 is what the machine's two cores give this
// kernel, the ceiling of any two-thread build (benchmarks/README.md).
BENCHMARK(BM_WaveKernelFullSweep)->Threads(1)->Threads(2)->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);

// The bandwidth bound: a plain streaming update touching the same arrays per cell as the kernel
// (u read, cs and q read, un written), over the same number of cells, 50 times.
void BM_StreamingUpdate(benchmark::State& st) {
  const LimbModel m;
  PlannerSettings ps;
  const Lattice lat(m, lattice_spec(ps));
  const size_t n = lat.size();
  std::vector<float> u(n, 0.5f), un(n), cs(n, 1.f), q(n, 1.f);
  size_t updates = 0;
  for (auto _ : st) {
    for (int s = 0; s < 50; ++s) {
      float* __restrict a = u.data();
      float* __restrict b = un.data();
      const float* __restrict c = cs.data();
      const float* __restrict d = q.data();
      for (size_t i = 0; i < n; ++i) b[i] = a[i] + d[i] * (0.1f * (c[i] - a[i]));
      std::swap(u, un);
      updates += n;
    }
    benchmark::DoNotOptimize(u.data());
  }
  st.counters["updates_per_s"] = benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
  st.counters["ns_per_update"] = benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_StreamingUpdate)->Threads(1)->Threads(2)->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);

sim::LoadResult fig(const char* name) {
  return sim::load_scenario_file(std::string(LIMBWAVE_SOURCE_DIR) + "/assets/scenarios/" + name);
}

void BM_BulletStep(benchmark::State& st) {
  const sim::LoadResult r = fig("fig2_falling_ball.yaml");
  sim::World w(*r.scenario);
  int n = 0;
  for (auto _ : st) {
    w.step();
    if (++n == 500) {  // stay in the flight phase: rebuild before the ball reaches the ground
      st.PauseTiming();
      w = sim::World(*r.scenario);
      n = 0;
      st.ResumeTiming();
    }
  }
  st.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BulletStep)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

// The same step with a limb of n segments (default_limb: one Bullet link, motor and joint limit
// per segment), the ball in flight: what the physics costs per DoF.
void BM_BulletStepDof(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  Scenario s = *fig("fig2_falling_ball.yaml").scenario;
  s.limb = default_limb(n);
  s.initial = joints({deg2rad(-60), deg2rad(100), 0.0, 0.0, 0.0}).head(n);
  sim::World w(s);
  int k = 0;
  for (auto _ : st) {
    w.step();
    if (++k == 500) {
      st.PauseTiming();
      w = sim::World(s);
      k = 0;
      st.ResumeTiming();
    }
  }
  st.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BulletStepDof)->ArgName("segments")->DenseRange(2, 5)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

void BM_Trial(benchmark::State& st, const char* scenario, const char* controller) {
  const sim::LoadResult r = fig(scenario);
  std::string outcome;
  for (auto _ : st) outcome = sim::outcome_name(sim::run_trial(*r.scenario, controller).outcome);
  st.SetLabel(outcome);
}
BENCHMARK_CAPTURE(BM_Trial, fig2_gcm_h2, "fig2_falling_ball.yaml", "gcm-h2")->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);
BENCHMARK_CAPTURE(BM_Trial, fig2_gcm_h3, "fig2_falling_ball.yaml", "gcm-h3")->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);
BENCHMARK_CAPTURE(BM_Trial, fig4_gcm_h3, "fig4_hidden_ball.yaml", "gcm-h3")->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);
BENCHMARK_CAPTURE(BM_Trial, fig2_pf_khatib, "fig2_falling_ball.yaml", "pf-khatib")->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);
BENCHMARK_CAPTURE(BM_Trial, fig2_pf_intercept, "fig2_falling_ball.yaml", "pf-intercept")->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);
BENCHMARK_CAPTURE(BM_Trial, fig2_pf_dynamic, "fig2_falling_ball.yaml", "pf-dynamic")->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);
BENCHMARK_CAPTURE(BM_Trial, fig2_oracle, "fig2_falling_ball.yaml", "oracle")->Unit(benchmark::kMillisecond)->UseRealTime()->ComputeStatistics("min", min_of);

}  // namespace

BENCHMARK_MAIN();
