// Extended-object queries (extended.hpp): the cost of classifying one limb configuration, of its
// arm and hand parts, and of rasterising a whole lattice, on the Fig. 4 geometry with the default
// limb. Each per-configuration benchmark runs with the FCL narrowphase and with the fast 2-D
// closed forms; "free" configurations are far from every object (the bounds cull decides),
// "touch" ones reach the narrowphase and touch.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "limbwave/extended.hpp"
#include "limbwave/lattice.hpp"

using namespace limbwave;

namespace {

constexpr double kG = 9.81;

Object ball() {  // the target: a 3 cm ball
  Object o;
  o.name = "ball";
  o.role = Role::target;
  o.shape.type = ShapeType::sphere;
  o.shape.radius = 0.03;
  o.motion.type = MotionType::fixed;
  o.motion.position = Vec2(0.485, 0.55);
  return o;
}

Object bar() {  // the obstacle: a 1 cm × 1.17 m vertical bar
  Object o;
  o.name = "bar";
  o.role = Role::obstacle;
  o.shape.type = ShapeType::box;
  o.shape.size = Vec2(0.01, 1.17);
  o.motion.type = MotionType::fixed;
  o.motion.position = Vec2(0.42, -0.365);
  return o;
}

ExtendedOptions options(Narrowphase np) {
  ExtendedOptions opt;
  opt.narrowphase = np;
  return opt;
}

const LimbModel kLimb{};
// Far from both objects: the limb straight along −x.
const JointVec kFree = joints({kPi, kPi, 0.0});
// The straight limb pointing at the ball: only its hand reaches it (the ball is 0.733 m out).
const JointVec kAtBall = joints({std::atan2(0.55, 0.485), kPi, 0.0});
// The straight limb along +x: its forearm crosses the bar at x = 0.42.
const JointVec kAtBar = joints({0.0, kPi, 0.0});

void classify(benchmark::State& st, Narrowphase np, Object obj, JointVec q, CellClass expect) {
  ExtendedObjects ext(kLimb, {obj}, kG, options(np));
  const LimbPose lp = forward_kinematics(kLimb, q);
  if (ext.classify(lp).cls != expect) {
    st.SkipWithError("the configuration does not have the expected class");
    return;
  }
  for (auto _ : st) benchmark::DoNotOptimize(ext.classify(lp));
}

void arm_touch(benchmark::State& st, Narrowphase np, JointVec q, int expect) {
  ExtendedObjects ext(kLimb, {ball(), bar()}, kG, options(np));
  const LimbPose lp = forward_kinematics(kLimb, q);
  if (ext.arm_touch(lp.elbow, lp.wrist) != expect) {
    st.SkipWithError("unexpected arm_touch");
    return;
  }
  for (auto _ : st) benchmark::DoNotOptimize(ext.arm_touch(lp.elbow, lp.wrist));
}

void hand_touch(benchmark::State& st, Narrowphase np, JointVec q, CellClass expect) {
  ExtendedObjects ext(kLimb, {ball(), bar()}, kG, options(np));
  const LimbPose lp = forward_kinematics(kLimb, q);
  if (ext.hand_touch(lp.wrist, lp.tip).cls != expect) {
    st.SkipWithError("unexpected hand_touch");
    return;
  }
  for (auto _ : st) benchmark::DoNotOptimize(ext.hand_touch(lp.wrist, lp.tip));
}

void rasterise_all(benchmark::State& st, Narrowphase np, LatticeSpec spec) {
  const Lattice lat(kLimb, spec);
  ExtendedObjects ext(kLimb, {ball(), bar()}, kG, options(np));
  std::vector<uint8_t> cls;
  std::vector<int16_t> obj;
  for (auto _ : st) {
    rasterise(lat, ext, 0.0, cls, obj);
    benchmark::DoNotOptimize(cls.data());
    benchmark::ClobberMemory();
  }
  // Time per open (classified) cell.
  st.counters["per_cell"] = benchmark::Counter(
      static_cast<double>(lat.count_open()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  st.counters["open_cells"] = static_cast<double>(lat.count_open());
}

// One configuration of a limb of n segments (default_limb) near both objects, classified: what a
// handspace cell of H_n costs to query, per DoF. The pose reaches up to the ball with the distal
// joints curled a little, so every segment's bounds meet the ball's and the narrowphase runs.
void classify_dof(benchmark::State& st, Narrowphase np) {
  const int n = static_cast<int>(st.range(0));
  const LimbModel m = default_limb(n);
  ExtendedObjects ext(m, {ball(), bar()}, kG, options(np));
  JointVec q = JointVec::Zero(n);
  q[0] = std::atan2(0.55, 0.485) - 0.05;
  q[1] = kPi - 0.1;
  for (int k = 2; k < n; ++k) q[k] = 0.05;
  const LimbPose lp = forward_kinematics(m, q);
  for (auto _ : st) benchmark::DoNotOptimize(ext.classify(lp));
  st.SetLabel(cell_class_name(ext.classify(lp).cls));
}

// Forward kinematics, the tip Jacobian and the mass matrix of a limb of n segments, per call.
void kinematics_dof(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const LimbModel m = default_limb(n);
  JointVec q = JointVec::Zero(n);
  for (int k = 0; k < n; ++k) q[k] = 0.3 + 0.1 * k;
  for (auto _ : st) {
    benchmark::DoNotOptimize(forward_kinematics(m, q));
    benchmark::DoNotOptimize(jacobian_tip(m, q));
  }
}

const LatticeSpec kH2{Space::H2, 100, 1, 0.0};
const LatticeSpec kH3{Space::H3, 64, 32, 0.0};

}  // namespace

// Names as fcl|fast / object / free|touch (clang-format would space the slashes).
// clang-format off
BENCHMARK_CAPTURE(classify, fcl/ball/free, Narrowphase::fcl, ball(), kFree, CellClass::free);
BENCHMARK_CAPTURE(classify, fast/ball/free, Narrowphase::fast, ball(), kFree, CellClass::free);
BENCHMARK_CAPTURE(classify, fcl/ball/touch, Narrowphase::fcl, ball(), kAtBall, CellClass::target);
BENCHMARK_CAPTURE(classify, fast/ball/touch, Narrowphase::fast, ball(), kAtBall, CellClass::target);
BENCHMARK_CAPTURE(classify, fcl/bar/free, Narrowphase::fcl, bar(), kFree, CellClass::free);
BENCHMARK_CAPTURE(classify, fast/bar/free, Narrowphase::fast, bar(), kFree, CellClass::free);
BENCHMARK_CAPTURE(classify, fcl/bar/touch, Narrowphase::fcl, bar(), kAtBar, CellClass::obstacle);
BENCHMARK_CAPTURE(classify, fast/bar/touch, Narrowphase::fast, bar(), kAtBar, CellClass::obstacle);

// Both objects present, as in a planning scene.
BENCHMARK_CAPTURE(arm_touch, fcl/free, Narrowphase::fcl, kFree, -1);
BENCHMARK_CAPTURE(arm_touch, fast/free, Narrowphase::fast, kFree, -1);
BENCHMARK_CAPTURE(arm_touch, fcl/bar, Narrowphase::fcl, kAtBar, 1);
BENCHMARK_CAPTURE(arm_touch, fast/bar, Narrowphase::fast, kAtBar, 1);
BENCHMARK_CAPTURE(hand_touch, fcl/free, Narrowphase::fcl, kFree, CellClass::free);
BENCHMARK_CAPTURE(hand_touch, fast/free, Narrowphase::fast, kFree, CellClass::free);
BENCHMARK_CAPTURE(hand_touch, fcl/ball, Narrowphase::fcl, kAtBall, CellClass::target);
BENCHMARK_CAPTURE(hand_touch, fast/ball, Narrowphase::fast, kAtBall, CellClass::target);

BENCHMARK_CAPTURE(rasterise_all, fcl/H2_r100, Narrowphase::fcl, kH2)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(rasterise_all, fast/H2_r100, Narrowphase::fast, kH2)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(rasterise_all, fcl/H3_r64_K32, Narrowphase::fcl, kH3)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(rasterise_all, fast/H3_r64_K32, Narrowphase::fast, kH3)->Unit(benchmark::kMillisecond);

// Per DoF: n = 2 … 5 segments.
BENCHMARK_CAPTURE(classify_dof, fcl, Narrowphase::fcl)->ArgName("segments")->DenseRange(2, 5);
BENCHMARK_CAPTURE(classify_dof, fast, Narrowphase::fast)->ArgName("segments")->DenseRange(2, 5);
BENCHMARK(kinematics_dof)->ArgName("segments")->DenseRange(2, 5);
// clang-format on

BENCHMARK_MAIN();
