// Analytic point-object images E1–E3 (paper eqs. 5–16, corrected): every sample touches the point,
// every touching configuration is sampled, and the FCL / fast extended-object module agrees.
// Failure messages print points, samples and configurations as C++ literals to paste into a test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "limbwave/analytic.hpp"
#include "limbwave/extended.hpp"
#include "limbwave/geometry2d.hpp"
#include "limbwave/lattice.hpp"

using namespace limbwave;

// These tests are of the default 3-segment limb (upper arm, forearm, hand).
constexpr int kSegments = 3;

namespace {

std::string show(const Vec2& v) {
  std::ostringstream o;
  o << std::setprecision(17) << "Vec2(" << v.x() << ", " << v.y() << ")";
  return o.str();
}
std::string show(const JointVec& q) {
  std::ostringstream o;
  o << std::setprecision(17) << "JointVec(" << q[0] << ", " << q[1] << ", " << q[2] << ")";
  return o.str();
}
std::string show(const HandspaceSample& s) {
  std::ostringstream o;
  o << std::setprecision(17) << "HandspaceSample{" << show(s.xh) << ", " << s.alpha
    << ", Segment::" << segment_name(s.segment) << ", " << s.param << ", " << show(s.q) << "}";
  return o.str();
}

struct NamedLimb {
  std::string name;
  LimbModel m;
};

// The default limb (ρ = 1: the handspace hole is a point), a long upper arm (ρ = 1.4: a real hole)
// with narrowed elbow and shoulder, and a short one (ρ < 1, as the paper never assumes) whose
// asymmetric wrist reaches past 90° so eq. 16's second d-interval occurs.
std::vector<NamedLimb> limbs() {
  std::vector<NamedLimb> v;
  v.push_back({"default", LimbModel{}});
  LimbModel a;
  a.length[0] = 0.35;
  a.length[1] = 0.25;
  a.length[2] = 0.10;
  a.limits[1] = {deg2rad(20), deg2rad(170)};
  a.limits[0] = {deg2rad(-150), deg2rad(120)};
  v.push_back({"long_upper", a});
  LimbModel b;
  b.length[0] = 0.22;
  b.length[1] = 0.30;
  b.length[2] = 0.20;
  b.limits[2] = {deg2rad(-130), deg2rad(75)};
  v.push_back({"short_upper", b});
  return v;
}

std::vector<double> alphas_across(const LimbModel& m, int k) {
  std::vector<double> a;
  for (int i = 0; i < k; ++i) a.push_back(m.wrist().lo + m.wrist().width() * i / (k - 1));
  return a;
}

std::vector<HandspaceSample> sample_segment(const LimbModel& m, const Vec2& p, Segment s, int n,
                                            const std::vector<double>& alphas) {
  switch (s) {
    case Segment::upper_arm:
      return sample_E1(m, p, n, alphas);
    case Segment::forearm:
      return sample_E2(m, p, n, alphas);
    case Segment::hand:
      return sample_E3(m, p, n, alphas);
    case Segment::finger:
    case Segment::fingertip:
      break;  // E1–E3 are the 3-segment limb's
  }
  return {};
}

double segment_distance(const LimbModel& m, const JointVec& q, Segment s, const Vec2& p) {
  const auto ab = forward_kinematics(m, q).segment(s);
  return point_segment_distance(p, ab[0], ab[1]);
}

Vec2 random_in_disk(std::mt19937_64& rng, double radius) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double r = radius * std::sqrt(u(rng)), a = 2 * kPi * u(rng);
  return {r * std::cos(a), r * std::sin(a)};
}

}  // namespace

// ---- closed forms at hand-checked points ----

TEST(Analytic, KnownValuesOfTheDefaultLimb) {
  const LimbModel m;  // 0.30 / 0.30 / 0.12 m
  // Upper arm through (0.15, 0) with a right-angle elbow: wrist at (0.3, 0.3) (eq. 6).
  auto s1 = E1_at(m, Vec2(0.15, 0), kPi / 2, 0.0);
  ASSERT_TRUE(s1);
  EXPECT_NEAR((s1->xh - Vec2(0.3, 0.3)).norm(), 0, 1e-15);
  // The wrist of the straight arm is reached by the forearm only there: φ_max = 0.
  EXPECT_NEAR(E2_phi_max(m, Vec2(0.6, 0)), 0.0, 1e-7);
  auto s2 = E2_at(m, Vec2(0.6, 0), 0.0, 0.0);
  ASSERT_TRUE(s2);
  EXPECT_NEAR((s2->xh - Vec2(0.6, 0)).norm(), 0, 1e-15);
  // Forearm through its midpoint (0.3, 0.15) with the upper arm along +x (φ = −atan(1/2)): the
  // right-angle elbow again.
  auto s2b = E2_at(m, Vec2(0.3, 0.15), -std::atan(0.5), 0.0);
  ASSERT_TRUE(s2b);
  EXPECT_NEAR((s2b->xh - Vec2(0.3, 0.3)).norm(), 0, 1e-15);
  EXPECT_NEAR(s2b->q[1], kPi / 2, 1e-15);
  // φ > 0 would need a clockwise elbow: nothing.
  EXPECT_FALSE(E2_at(m, Vec2(0.3, 0.3), 0.3, 0.0));
  // The tip of the straight arm: d ∈ [h, h], one configuration (eq. 16 and its upper bound).
  const auto iv = E3_d_intervals(m, Vec2(0.72, 0), 0.0);
  ASSERT_EQ(iv.size(), 1u);
  EXPECT_NEAR(iv[0].first, 0.12, 1e-12);
  EXPECT_NEAR(iv[0].second, 0.12, 1e-12);
  const auto s3 = sample_E3(m, Vec2(0.72, 0), 8, {0.0});
  ASSERT_FALSE(s3.empty());
  for (const auto& s : s3) EXPECT_NEAR((s.xh - Vec2(0.6, 0)).norm(), 0, 1e-7) << show(s);
  // α = 0 is where the paper's sign(α) would collapse F3 onto the elbow; here the hand's base
  // (d = 0) is the forearm's end: the same wrist as E2 at λ = 1.
  const auto s3b = E3_at(m, Vec2(0.3, 0.3), 0.0, 0.0);
  ASSERT_EQ(s3b.size(), 1u);
  EXPECT_NEAR((s3b[0].xh - Vec2(0.3, 0.3)).norm(), 0, 1e-15);
}

TEST(Analytic, E3HasACounterClockwiseElbowBranchThatEq15Misses) {
  // The configuration of analytic.cpp's example: elbow 10°, wrist 90°, the point at the hand tip.
  const LimbModel m;
  const JointVec q = joints({0.0, deg2rad(10), deg2rad(90)});
  const LimbPose lp = forward_kinematics(m, q);
  LimbModel wide = m;
  wide.limits[2] = {-deg2rad(100), deg2rad(100)};
  const auto v = E3_at(wide, lp.tip, m.hand(), q[2]);
  ASSERT_EQ(v.size(), 2u) << "point " << show(lp.tip);
  // Eq. 15 puts the elbow clockwise of x (σ = −1); this configuration's elbow is counter-clockwise.
  EXPECT_GT(lp.tip.x() * lp.elbow.y() - lp.tip.y() * lp.elbow.x(), 0.0);
  bool found = false;
  for (const auto& s : v) {
    found |= (s.xh - lp.wrist).norm() < 1e-12;
    EXPECT_LT(segment_distance(wide, s.q, Segment::hand, lp.tip), 1e-12) << show(s);
  }
  EXPECT_TRUE(found) << "wrist " << show(lp.wrist);
}

TEST(Analytic, E3BeyondNinetyDegreesUsesTheIntervalEq16Misses) {
  // ρ = 0.733, h = 0.667, α = −2.2 rad (cos α < 0), |x| = 1.6 a.u.: eq. 16 gives
  // d_min = √((|x| − ρ)² − sin²α) − cos α ≈ 0.90 > h, i.e. no contact, yet the hand bent back
  // touches x for d ∈ [0, −√(…) − cos α] ≈ [0, 0.276].
  LimbModel m;
  m.length[0] = 0.22;
  m.length[1] = 0.30;
  m.length[2] = 0.20;
  m.limits[2] = {deg2rad(-130), deg2rad(75)};
  const double alpha = -2.2, ca = std::cos(alpha), s2 = std::sin(alpha) * std::sin(alpha);
  const Vec2 x = 1.6 * m.forearm() * Vec2(std::cos(0.4), std::sin(0.4));
  const double r = 1.6, rho = m.rho();
  const double paper_dmin = std::sqrt((r - rho) * (r - rho) - s2) - ca;
  ASSERT_GT(paper_dmin, m.hand_ratio());
  const auto iv = E3_d_intervals(m, x, alpha);
  ASSERT_EQ(iv.size(), 1u);
  EXPECT_EQ(iv[0].first, 0.0);
  EXPECT_NEAR(iv[0].second / m.forearm(), -std::sqrt((r - rho) * (r - rho) - s2) - ca, 1e-12);
  const auto v = sample_E3(m, x, 64, {alpha});
  ASSERT_FALSE(v.empty());
  for (const auto& s : v) {
    EXPECT_LE(s.param, iv[0].second + 1e-15);
    EXPECT_LT(segment_distance(m, s.q, Segment::hand, x), 1e-12) << show(x) << " " << show(s);
  }
}

TEST(Analytic, DegeneratePointsAndBadInput) {
  const LimbModel m;
  EXPECT_TRUE(sample_E(m, Vec2(0, 0), 16, {0.0}).empty());             // the shoulder: dropped
  EXPECT_TRUE(sample_E(m, Vec2(0.8, 0), 16, {0.0}).empty());           // beyond the workspace
  EXPECT_TRUE(sample_E1(m, Vec2(0.31, 0), 16, {0.0}).empty());         // beyond the upper arm
  EXPECT_TRUE(sample_E2(m, Vec2(0.61, 0), 16, {0.0}).empty());         // beyond the forearm
  EXPECT_TRUE(sample_E1(m, Vec2(0.2, 0), 16, {deg2rad(70)}).empty());  // α outside J
  EXPECT_THROW(sample_E1(m, Vec2(0.2, 0), 1, {0.0}), std::invalid_argument);
  LimbModel narrow = m;
  narrow.limits[0] = {deg2rad(-90), deg2rad(90)};
  EXPECT_TRUE(
      sample_E1(narrow, Vec2(-0.2, 0.01), 16, {0.0}).empty());  // arg x outside the shoulder range
}

TEST(Analytic, InverseKinematicsKeepsTheElbowSideAtTheHole) {
  // Regression for limb.cpp: with ρ = 1 a wrist a few nm from the shoulder made acos round θ to
  // 0 and a − l cos θ cancel, so IK put the upper arm at arg(x_h) instead of arg(x_h) − π/2 and
  // E1/E3 samples there (the d_max end of E3 at α = 0 is one) missed their point by centimetres.
  // The FK wrist itself carries ~ε·l absolute error, i.e. a relative ~2e-7 at θ = 1e-9: 1e-5 rad.
  const LimbModel m;
  for (double theta : {1e-3, 1e-6, 1e-9})
    for (double q0 : {-2.5, 0.3, 3.0}) {
      const JointVec q = joints({q0, theta, 0.1});
      const IkResult ik = inverse_kinematics(m, forward_kinematics(m, q).wrist, q[2]);
      ASSERT_TRUE(ik.ok()) << show(q);
      EXPECT_LT(std::abs(wrap_angle(ik.q[0] - q0)), 1e-5) << show(q) << " IK " << show(ik.q);
      EXPECT_NEAR(ik.q[1] / theta, 1.0, 1e-5) << show(q) << " IK " << show(ik.q);
    }
}

// ---- every sample is a configuration touching the point ----

TEST(Analytic, EverySampleTouchesThePoint) {
  // Tolerance: the closed forms and FK lose a few ulps of 1 m (< 1e-15 m). IK's θ inherits the
  // wrist radius's rounding through the fold conditioning ∂θ/∂|x_h| ∝ 1/sin θ: ≤ 1e-12 rad while
  // sin θ ≥ 1e-3, moving the limb by < 1e-12 m. 1e-9 m leaves three orders of margin and is six
  // below any formula error (a wrong sign or branch misses by millimetres or more). At a fold
  // (sin θ < 1e-3: θ at an elbow limit of 0 or π) rounding |x_h| by ε·|x_h| ≈ 1e-16 m is a θ
  // error of up to √(2ε) ≈ 2e-8 rad, inherent to the handspace, and up to 0.72 m × 2e-8 ≈
  // 1.5e-8 m along the limb; allow 1e-7 m there.
  for (const NamedLimb& L : limbs()) {
    const LimbModel& m = L.m;
    std::mt19937_64 rng(20240601);
    const std::vector<double> alphas = alphas_across(m, 9);
    size_t counts[3] = {0, 0, 0};
    double worst = 0;
    for (int t = 0; t < 500; ++t) {
      const Vec2 p = random_in_disk(rng, m.workspace_radius());
      for (const HandspaceSample& s : sample_E(m, p, 40, alphas)) {
        ++counts[static_cast<int>(s.segment)];
        const IkResult ik = inverse_kinematics(m, s.xh, s.alpha);
        ASSERT_TRUE(ik.ok()) << L.name << ": " << ik_status_name(ik.status) << "\n  point "
                             << show(p) << "\n  sample " << show(s);
        const bool fold = std::sin(s.q[1]) < 1e-3;
        const double tol = fold ? 1e-7 : 1e-9;
        const double dist = segment_distance(m, ik.q, s.segment, p);
        worst = std::max(worst, fold ? 0.0 : dist);
        ASSERT_LT(dist, tol) << L.name << ": the " << segment_name(s.segment)
                             << " misses the point by " << dist << " m\n  point " << show(p)
                             << "\n  sample " << show(s) << "\n  IK q " << show(ik.q);
        // The sample's own joint angles are the same configuration (the counter-clockwise branch IK
        // picks).
        ASSERT_LT(segment_distance(m, s.q, s.segment, p), 1e-12)
            << L.name << " " << show(p) << " " << show(s);
        ASSERT_LT(std::abs(wrap_angle(ik.q[0] - s.q[0])) + std::abs(ik.q[1] - s.q[1]),
                  fold ? 1e-7 : 1e-9)
            << L.name << " " << show(p) << " " << show(s) << " IK " << show(ik.q);
      }
    }
    // Every segment is exercised.
    for (int k = 0; k < 3; ++k)
      EXPECT_GT(counts[k], 10000u) << L.name << " " << segment_name(Segment(k));
    RecordProperty(L.name + "_worst_m", std::to_string(worst));
  }
}

// ---- every touching configuration is (near) a sample ----

TEST(Analytic, ImagesAreComplete) {
  for (const NamedLimb& L : limbs()) {
    const LimbModel& m = L.m;
    std::mt19937_64 rng(77);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int checked = 0;
    for (int t = 0; t < 600; ++t) {
      const JointVec q = joints({m.shoulder().lo + m.shoulder().width() * u(rng),
                       m.elbow().lo + m.elbow().width() * u(rng),
                       m.wrist().lo + m.wrist().width() * u(rng)});
      const Segment seg = Segment(t % 3);
      const LimbPose lp = forward_kinematics(m, q);
      const auto ab = lp.segment(seg);
      const Vec2 p = ab[0] + u(rng) * (ab[1] - ab[0]);
      if (p.norm() < 1e-6 || lp.wrist.norm() < 1e-6) continue;  // the shoulder, the handspace hole
      ++checked;
      // (1) The closed form at this configuration's own parameter gives it back exactly (up to
      // rounding: 1e-12 m, a few thousand ulps of the lengths).
      std::vector<HandspaceSample> exact;
      if (seg == Segment::upper_arm) {
        if (auto s = E1_at(m, p, q[1], q[2])) exact.push_back(*s);
      } else if (seg == Segment::forearm) {
        const double phi = wrap_angle(q[0] - std::atan2(p.y(), p.x()));
        if (auto s = E2_at(m, p, phi, q[2])) exact.push_back(*s);
      } else {
        exact = E3_at(m, p, (p - lp.wrist).norm(), q[2]);
      }
      double best = INFINITY;
      for (const auto& s : exact) best = std::min(best, (s.xh - lp.wrist).norm());
      EXPECT_LT(best, 1e-12) << L.name << ": the closed form misses\n  point " << show(p)
                             << "\n  q " << show(q) << " (" << segment_name(seg) << ")";
      // (2) A dense sampling has a sample near it. The configuration sits on the sampled curve
      // between two consecutive samples (or between the last kept one and where the curve leaves
      // the limits), so it is within about one spacing of the nearest sample; the spacing varies
      // along the curve (E2 speeds up as λ → 0, E3 near tangent circles), so the bound is the
      // larger gap next to the nearest sample, with 1.5× for the arc-vs-chord and end effects.
      const auto v = sample_segment(m, p, seg, 4001, {q[2]});
      ASSERT_FALSE(v.empty()) << L.name << " " << show(p) << " " << show(q);
      size_t k = 0;
      double dk = INFINITY;
      for (size_t i = 0; i < v.size(); ++i)
        if (double d = (v[i].xh - lp.wrist).norm(); d < dk) dk = d, k = i;
      double gap = 0;
      if (k > 0) gap = std::max(gap, (v[k].xh - v[k - 1].xh).norm());
      if (k + 1 < v.size()) gap = std::max(gap, (v[k].xh - v[k + 1].xh).norm());
      EXPECT_LE(dk, 1.5 * gap + 1e-12)
          << L.name << ": nearest sample " << dk << " m away (local spacing " << gap
          << " m)\n  point " << show(p) << "\n  q " << show(q) << " (" << segment_name(seg)
          << ")\n  nearest " << show(v[k]);
    }
    EXPECT_GT(checked, 500) << L.name;
  }
}

// ---- the extended-object module against the analytic images ----

namespace {

// Cells whose configuration has `seg` touching the object, over every reachable cell (the
// planner's cut does not change what touches what).
std::vector<uint8_t> marked_cells(const Lattice& lat, const ExtendedObjects& ext, Segment seg) {
  std::vector<uint8_t> mk(lat.size(), 0);
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!lat.reachable()[idx]) continue;
    for (const SegmentTouch& t : ext.touches(lat.pose(idx)))
      if (t.segment == seg) mk[idx] = 1;
  }
  return mk;
}

struct Agreement {
  size_t marked = 0, samples = 0;
  size_t marked_far = 0;       // marked cells with no sample within one cell
  size_t samples_far = 0;      // samples with no marked cell within one cell
  size_t samples_skipped = 0;  // samples at the folds, not checked
  std::string first_marked_far, first_sample_far;
};

Agreement compare(const Lattice& lat, const std::vector<uint8_t>& mk,
                  const std::vector<HandspaceSample>& v) {
  Agreement a;
  std::vector<Vec3> g;
  for (const auto& s : v) g.push_back(lat.to_grid(s.xh, s.alpha));
  a.samples = v.size();
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!mk[idx]) continue;
    ++a.marked;
    int i, j, k;
    lat.decompose(idx, i, j, k);
    const Vec3 c(i + lat.r() + 1, j + lat.r() + 1, lat.h3() ? k + 1 : 0);
    // "Within one cell": the sample's nearest cell is this one or a neighbour, |Δ| < 1.5 per axis.
    const bool near = std::any_of(
        g.begin(), g.end(), [&](const Vec3& s) { return (s - c).cwiseAbs().maxCoeff() < 1.5; });
    if (!near && a.marked_far++ == 0) {
      std::ostringstream o;
      o << "cell (" << i << ", " << j << ", " << k << ") xh " << show(lat.xh(idx)) << " alpha "
        << lat.alpha(idx) << " q " << show(lat.joints(idx));
      a.first_marked_far = o.str();
    }
  }
  // Near the elbow's folds θ = 0, π (wrist radii |a − l| and a + l, whatever the elbow limits)
  // the handspace → limb map is singular: a radial wrist step δ from a fold moves the elbow by
  // ~√δ, and when the inner fold is the point hole of ρ = 1 a step of one cell at radius |x_h|
  // swings the whole limb by cell/|x_h| rad. There the band of configurations within R of the
  // point is thinner than a cell and may fall between cell centres, so samples within half a
  // cell of a fold circle, or 3 cells of a point hole, need not have a marked neighbour.
  const LimbModel& m = lat.model();
  const double c = lat.cell_m(), inner = std::abs(m.upper_arm() - m.forearm());
  const double hole = inner + (inner < c ? 3 * c : 0.5 * c),
               rim = m.upper_arm() + m.forearm() - 0.5 * c;
  for (size_t n = 0; n < v.size(); ++n) {
    if (const double rw = v[n].xh.norm(); rw < hole || rw > rim) {
      ++a.samples_skipped;
      continue;
    }
    const long ip = std::lround(g[n].x()), jp = std::lround(g[n].y()), kp = std::lround(g[n].z());
    bool near = false;
    for (long dk = lat.h3() ? -1 : 0; dk <= (lat.h3() ? 1 : 0) && !near; ++dk)
      for (long dj = -1; dj <= 1 && !near; ++dj)
        for (long di = -1; di <= 1 && !near; ++di) {
          const long x = ip + di, y = jp + dj, z = kp + dk;
          if (x < 0 || y < 0 || z < 0 || x >= lat.nx() || y >= lat.ny() || z >= lat.nz()) continue;
          near = mk[(static_cast<size_t>(z) * lat.ny() + y) * lat.nx() + x] != 0;
        }
    if (!near && a.samples_far++ == 0) a.first_sample_far = show(v[n]);
  }
  return a;
}

struct BandCase {
  const char* what;
  Vec2 p;
  int segments;  // how many segments can reach p (3: all, 2: forearm and hand, 1: hand)
};

struct BandLimb {
  const char* name;
  LimbModel m;
  std::vector<BandCase> cases;
};

std::vector<BandLimb> band_limbs() {
  // Tiny capsules (see check_band). Points keep more than R from the reach boundaries of each
  // segment so that "reachable" has one answer for the analytic and the inflated images.
  LimbModel d;
  d.radius = 1e-4;
  // 0.30 / 0.30 / 0.12 m: three segments inside 0.3 m, forearm and hand to 0.6 m, the hand alone
  // beyond.
  BandLimb a{"default",
             d,
             {{"three segments", Vec2(0.17, 0.13), 3},
              {"two segments", Vec2(-0.26, 0.33), 2},
              {"hand only", Vec2(0.45, -0.43), 1}}};
  // 0.35 / 0.25 / 0.10 m, elbow 20…170°, shoulder −150…120°: a real hole (the forearm reaches
  // 0.10…0.60 m) and a wedge the shoulder cannot enter.
  LimbModel l = d;
  l.length[0] = 0.35;
  l.length[1] = 0.25;
  l.length[2] = 0.10;
  l.limits[1] = {deg2rad(20), deg2rad(170)};
  l.limits[0] = {deg2rad(-150), deg2rad(120)};
  BandLimb b{"long_upper",
             l,
             {{"three segments", Vec2(0.15, 0.2), 3},
              {"two segments", Vec2(0.1, -0.45), 2},
              {"hand only", Vec2(0.5, -0.38), 1}}};
  return {a, b};
}

void check_band(Space space, Narrowphase np) {
  // Tiny capsules and a sphere so that their radii sum to R = half a cell diagonal: with R = 0 the
  // image is a curve (H2) or surface (H3) of measure zero that no cell centre hits; with R = half
  // a diagonal the configurations within R of the point form a band about one cell thick around
  // the analytic image (where moving the wrist by one cell moves the touching segment by about
  // one cell; compare() says where that fails), so every cell the image crosses or grazes is
  // marked and no marked cell is more than one cell from it.
  for (const BandLimb& L : band_limbs()) {
    const LimbModel& m = L.m;
    const LatticeSpec spec = space == Space::H2 ? LatticeSpec{Space::H2, 40, 1, 0.3}
                                                : LatticeSpec{Space::H3, 24, 10, 0.0};
    const Lattice lat(m, spec);
    const double R = lat.cell_m() * std::sqrt(0.5);
    std::vector<double> alphas;
    for (int k = 0; k < lat.levels(); ++k) alphas.push_back(lat.alpha_of_level(k));
    for (const BandCase& bc : L.cases) {
      Object ob;
      ob.name = "point";
      ob.role = Role::obstacle;
      ob.shape.type = ShapeType::sphere;
      ob.shape.radius = R - m.radius;
      ob.motion.type = MotionType::fixed;
      ob.motion.position = bc.p;
      ExtendedOptions opt;
      opt.narrowphase = np;
      ExtendedObjects ext(m, {ob}, 9.81, opt);
      for (int s = 0; s < kSegments; ++s) {
        const Segment seg = Segment(s);
        const std::vector<uint8_t> mk = marked_cells(lat, ext, seg);
        const auto v = sample_segment(m, bc.p, seg, 1500, alphas);
        const Agreement a = compare(lat, mk, v);
        const bool reachable = s >= 3 - bc.segments;
        SCOPED_TRACE(std::string(L.name) + " " + space_name(space) + " " +
                     (np == Narrowphase::fcl ? "fcl" : "fast") + " " + bc.what + " " +
                     segment_name(seg) + " point " + show(bc.p));
        EXPECT_EQ(reachable, !v.empty());
        EXPECT_EQ(reachable, a.marked > 0) << a.marked << " cells marked";
        EXPECT_EQ(a.marked_far, 0u)
            << a.marked_far << " of " << a.marked << " marked cells are over a cell from "
            << "the analytic image; first: " << a.first_marked_far;
        EXPECT_EQ(a.samples_far, 0u)
            << a.samples_far << " of " << a.samples << " samples have no marked cell "
            << "within one cell; first: " << a.first_sample_far;
        EXPECT_LT(a.samples_skipped, a.samples / 3 + 1) << "most samples lie at the folds";
      }
      if (space == Space::H2) {
        // rasterise() on the open cells says obstacle exactly where some segment touches.
        std::vector<uint8_t> cls;
        std::vector<int16_t> obj;
        rasterise(lat, ext, 0.0, cls, obj);
        for (size_t idx = 0; idx < lat.size(); ++idx) {
          if (!lat.is_open(idx)) continue;
          const bool any = !ext.touches(lat.pose(idx)).empty();
          ASSERT_EQ(cls[idx] == static_cast<uint8_t>(CellClass::obstacle), any) << idx;
        }
      }
    }
  }
}

}  // namespace

TEST(ExtendedVsAnalytic, H2Fcl) {
  check_band(Space::H2, Narrowphase::fcl);
}
TEST(ExtendedVsAnalytic, H2Fast) {
  check_band(Space::H2, Narrowphase::fast);
}
TEST(ExtendedVsAnalytic, H3Fcl) {
  check_band(Space::H3, Narrowphase::fcl);
}
TEST(ExtendedVsAnalytic, H3Fast) {
  check_band(Space::H3, Narrowphase::fast);
}
