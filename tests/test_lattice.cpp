// Handspace lattice (eq. 18): counts, round trips, masks vs joint limits, cuts.
#include <gtest/gtest.h>

#include <cmath>

#include "limbwave/lattice.hpp"

using namespace limbwave;

static size_t brute_count(int r, int K) {
  size_t n = 0;
  for (int i = -r; i <= r; ++i)
    for (int j = -r; j <= r; ++j)
      if (i * i + j * j <= r * r) n += K;
  return n;
}

TEST(Lattice, CellCountMatchesEquation18) {
  const LimbModel m;
  for (int r : {2, 7, 64, 100}) {
    EXPECT_EQ(Lattice(m, {Space::H2, r, 1, 0.0}).count_lattice(), brute_count(r, 1)) << r;
    EXPECT_EQ(Lattice(m, {Space::H3, r, 8, 0.0}).count_lattice(), brute_count(r, 8)) << r;
  }
}

TEST(Lattice, CellPointCellRoundTrip) {
  const LimbModel m;
  const Lattice lat(m, {Space::H3, 24, 12, 0.0});
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!lat.in_lattice()[idx]) continue;
    ASSERT_EQ(lat.nearest(lat.xh(idx), lat.alpha(idx)), idx);
    Vec2 x;
    double a;
    lat.from_grid(lat.to_grid(lat.xh(idx), lat.alpha(idx)), x, a);
    EXPECT_NEAR((x - lat.xh(idx)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(a, lat.alpha(idx), 1e-12);
  }
}

TEST(Lattice, AlphaLevelsAreCellCentredInJ) {
  const LimbModel m;
  const Lattice lat(m, {Space::H3, 16, 32, 0.0});
  EXPECT_NEAR(lat.dalpha(), m.wrist().width() / 32, 1e-15);
  EXPECT_NEAR(lat.alpha_of_level(0), m.wrist().lo + 0.5 * lat.dalpha(), 1e-15);
  EXPECT_NEAR(lat.alpha_of_level(31), m.wrist().hi - 0.5 * lat.dalpha(), 1e-15);
}

TEST(Lattice, FkOfEveryOpenCellIsItsCentre) {
  // FK∘IK identity over the whole lattice, H2 and H3, to 1e-9 m.
  const LimbModel m;
  for (const LatticeSpec& spec : {LatticeSpec{Space::H2, 100, 1, 0.0}, LatticeSpec{Space::H3, 64, 32, 0.0}}) {
    const Lattice lat(m, spec);
    size_t checked = 0;
    for (size_t idx = 0; idx < lat.size(); ++idx) {
      if (!lat.reachable()[idx]) continue;
      const JointVec q = lat.joints(idx);
      const LimbPose p = forward_kinematics(m, q);
      ASSERT_LT((p.wrist - lat.xh(idx)).norm(), 1e-9) << idx;
      const LimbPose fast = lat.pose(idx);
      ASSERT_LT((fast.tip - p.tip).norm(), 1e-12);
      ASSERT_LT((fast.elbow - p.elbow).norm(), 1e-12);
      ++checked;
    }
    EXPECT_GT(checked, lat.count_lattice() * 9 / 10);
  }
}

TEST(Lattice, MaskAgreesWithJointLimits) {
  LimbModel m;
  m.limits[1] = {deg2rad(40), deg2rad(170)};
  m.limits[0] = {deg2rad(-120), deg2rad(100)};
  const Lattice lat(m, {Space::H3, 40, 6, 0.0});
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!lat.in_lattice()[idx]) {
      EXPECT_FALSE(lat.open()[idx]);
      continue;
    }
    const IkResult ik = inverse_kinematics(m, lat.xh(idx), lat.alpha(idx), 1e-9);
    EXPECT_EQ(lat.reachable()[idx] != 0, ik.ok()) << idx;
    if (lat.open()[idx]) {
      EXPECT_TRUE(within_limits(m, lat.joints(idx)));
    }
  }
}

TEST(Lattice, FullShoulderRangeLeavesAWrapCutThatIsThin) {
  const LimbModel m;  // shoulder −180…180
  const Lattice lat(m, {Space::H2, 64, 1, 0.0});
  size_t cut = 0, reach = 0;
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    reach += lat.reachable()[idx];
    cut += lat.reachable()[idx] && !lat.open()[idx];
  }
  EXPECT_GT(cut, 0u);
  EXPECT_LT(cut, reach / 20);  // a wall a couple of cells thick, not a wedge
  // No open cell has an open 8-neighbour across the wrap (|Δq0| > π).
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!lat.open()[idx]) continue;
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const size_t n = idx + static_cast<long>(dj) * lat.nx() + di;
        if (n == idx || !lat.open()[n]) continue;
        EXPECT_LE(std::abs(lat.joints(idx)[0] - lat.joints(n)[0]), kPi) << idx << " " << n;
      }
  }
  LimbModel cont = m;
  cont.shoulder_continuous = true;
  const Lattice lc(cont, {Space::H2, 64, 1, 0.0});
  EXPECT_GT(lc.count_open(), lat.count_open());
}

TEST(Lattice, GammaMatchesEq17Bias) {
  const LimbModel m;
  const Lattice lat(m, {Space::H3, 64, 32, 0.0});
  // γ Δα² / Δx² = 1/γ0: a unit mental step in α covers √(1/γ0) the real distance of one in x.
  EXPECT_NEAR(lat.gamma() * lat.dalpha() * lat.dalpha() / (lat.cell_m() * lat.cell_m()), 1 / m.wrist_gamma0(), 1e-9);
  EXPECT_EQ(Lattice(m, {Space::H2, 64, 1, 0.0}).gamma(), 0.0);
}

// ---- H4 and H5: the handspace H_n of a limb of n segments, distal axes flattened into levels ----

TEST(Lattice, HnHasEveryDistalLevelOfEveryDiskCellAndItsFkIsTheCell) {
  // Counts against eq. (18) times the distal levels, the layout's round trips, and the fast pose
  // of every open cell against forward kinematics of its joints (1e-12 m: the same trigonometry in
  // another order) with the distal angles at their levels' centres.
  for (const int n : {4, 5}) {
    const LimbModel m = default_limb(n);
    const Space sp = n == 4 ? Space::H4 : Space::H5;
    LatticeSpec spec{sp, 12, 6, 0.0};
    spec.K_distal = 4;
    const Lattice lat(m, spec);
    ASSERT_EQ(lat.distal_axes(), n - 2);
    size_t levels = 6;
    for (int a = 1; a < n - 2; ++a) levels *= 4;
    EXPECT_EQ(lat.count_lattice(), brute_count(12, 1) * levels) << n;
    EXPECT_EQ(static_cast<size_t>(lat.nz()), static_cast<size_t>(8) * (n == 4 ? 6 : 36)) << "one pad level at each end of every axis";
    size_t open = 0;
    for (size_t idx = 0; idx < lat.size(); ++idx) {
      const size_t kp = idx / lat.plane_size();
      int k[3] = {0, 0, 0};
      bool pad = false;
      for (int a = 0; a < lat.distal_axes(); ++a) {
        k[a] = lat.level_of(kp, a);
        pad |= k[a] < 0 || k[a] >= lat.levels(a);
      }
      if (pad) {
        ASSERT_FALSE(lat.in_lattice()[idx]) << "a pad level holds a cell";
        continue;
      }
      ASSERT_EQ(lat.padded_level(k), kp);
      if (!lat.open()[idx]) continue;
      ++open;
      const JointVec q = lat.joints(idx);
      ASSERT_EQ(q.size(), n);
      for (int a = 0; a < lat.distal_axes(); ++a) {
        const JointLimits& J = m.limits[static_cast<size_t>(a + 2)];
        ASSERT_NEAR(q[2 + a], J.lo + (k[a] + 0.5) * J.width() / lat.levels(a), 1e-12);
      }
      const LimbPose fk = forward_kinematics(m, q), fast = lat.pose(idx);
      ASSERT_EQ(fast.segments, n);
      for (int p = 0; p <= n; ++p) ASSERT_LT((fk.point[p] - fast.point[p]).norm(), 1e-12) << "point " << p;
      for (int s = 0; s < n; ++s) ASSERT_NEAR(fk.angle[s], fast.angle[s], 1e-12) << "segment " << s;
      ASSERT_EQ(lat.nearest(lat.xh(idx), q.tail(n - 2)), idx);
    }
    EXPECT_GT(open, lat.count_lattice() / 2) << n;
  }
}

TEST(Lattice, TheSpaceMustBeTheLimbsAndEachDistalAxisHasItsOwnGamma) {
  EXPECT_THROW(Lattice(default_limb(4), {Space::H3, 12, 6, 0.0}), std::invalid_argument);
  EXPECT_THROW(Lattice(LimbModel{}, {Space::H4, 12, 6, 0.0}), std::invalid_argument);
  try {
    Lattice(default_limb(5), {Space::H4, 12, 6, 0.0});
    ADD_FAILURE() << "an H4 lattice for 5 segments";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the H4 lattice is for a limb of 4 segments, got 5"), std::string::npos) << e.what();
  }
  // Eq. (20) corrected, per axis: γ_a = Δx² / (γ0_a Δα_a²).
  LimbModel m = default_limb(4);
  m.gamma0[3] = 0.02;
  m.limits[3] = {-1.0, 0.5};
  LatticeSpec spec{Space::H4, 20, 10, 0.0};
  spec.K_distal = 5;
  const Lattice lat(m, spec);
  EXPECT_DOUBLE_EQ(lat.gamma(0), lat.gamma());
  EXPECT_NEAR(lat.dalpha(1), 1.5 / 5, 1e-15);
  EXPECT_NEAR(lat.gamma(1), lat.cell_m() * lat.cell_m() / (0.02 * 0.3 * 0.3), 1e-12);
  EXPECT_NEAR(lat.distal_of_level(1, 0), -1.0 + 0.15, 1e-15);
}
