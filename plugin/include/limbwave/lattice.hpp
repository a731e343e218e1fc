// The handspace lattice Λ of eq. (18): a disk of r cells across the wrist radius ρ+1 (H2), times
// K levels across the wrist range J (H3), and for a limb of n = 4 or 5 segments K_distal levels
// across each further distal joint's range (H4, H5: the handspace H_n, the wrist × the n − 2
// distal angles). Stored as a dense padded box so stencils never need bounds checks; every
// per-cell array of the planner uses the same flat index.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "limbwave/limb.hpp"
#include "limbwave/scenario.hpp"

namespace limbwave {

struct LatticeSpec {
  Space space = Space::H3;
  int r = 64;               ///< cells across ρ+1 (eq. 18: i² + j² ≤ r²)
  int K = 32;               ///< levels across J (H3 and up; H2 has one level)
  double alpha_star = 0.0;  ///< wrist angle of H2, rad
  int K_distal = 0;         ///< H4, H5: levels across each distal joint beyond the wrist (0 = K)
};

/// The number of segments a space's lattice is for: H2 and H3 plan for the limb of 3 segments (H2
/// with its wrist held at α*), H4 for 4 and H5 for 5.
int space_segments(Space s);
/// Distal axes of a space's lattice: 0 (H2), 1 (H3: α), n − 2 (H4, H5: every joint beyond the elbow).
int space_distal_axes(Space s);

/// Lattice geometry. Index layout (x fastest): idx = (kp·ny + jp)·nx + ip with ip = i + r + 1,
/// jp = j + r + 1 (i, j ∈ [−r, r]) and kp = k + 1 in H3 (k ∈ [0, K)), kp = 0 in H2; ny = 2r + 3
/// and nx is 2r + 3 rounded up to a multiple of 8. The pad ring/plane is never open.
/// H4 and H5 flatten their distal axes into kp: kp = Σ_a (k_a + 1)·zs_a with zs_0 = 1 and
/// zs_a = zs_{a−1}·(K_{a−1} + 2), so every distal axis has its own pad levels (never open) and a
/// stencil neighbour along axis a is ±zs_a planes away. For H3 this is the layout above.
class Lattice {
 public:
  Lattice(const LimbModel& model, const LatticeSpec& spec);

  const LimbModel& model() const { return model_; }
  const LatticeSpec& spec() const { return spec_; }
  /// Whether the lattice has distal axes (H3, H4, H5; H2 holds the wrist at α*).
  bool h3() const { return D_ > 0; }
  /// Distal axes: 0 (H2), 1 (H3), 2 (H4), 3 (H5).
  int distal_axes() const { return D_; }
  int r() const { return spec_.r; }
  /// Levels of the first distal axis (the wrist's α), 1 in H2.
  int levels() const { return h3() ? spec_.K : 1; }
  /// Levels of distal axis a (a < distal_axes()).
  int levels(int a) const { return K_[static_cast<size_t>(a)]; }
  /// Planes between neighbouring levels of distal axis a (zs_a of the layout).
  size_t level_stride(int a) const { return zs_[static_cast<size_t>(a)]; }
  /// Flat-index offset between neighbouring levels of distal axis a.
  size_t stride_z(int a) const { return zs_[static_cast<size_t>(a)] * plane_size(); }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  size_t size() const { return static_cast<size_t>(nx_) * ny_ * nz_; }
  size_t plane_size() const { return static_cast<size_t>(nx_) * ny_; }
  size_t stride_y() const { return nx_; }
  size_t stride_z() const { return plane_size(); }

  double cell_m() const { return cell_m_; }  ///< cell size in x_h, m
  double cell_au() const { return cell_m_ / model_.forearm(); }  ///< cell size in a.u. (forearm = 1)
  double dalpha() const { return dalpha_; }  ///< level spacing in α, rad (0 in H2)
  double alpha_of_level(int k) const;        ///< α at level k (cell centre), rad
  /// Level spacing of distal axis a, rad.
  double dalpha(int a) const { return da_[static_cast<size_t>(a)]; }
  /// Angle of distal joint a at its level k (cell centre), rad.
  double distal_of_level(int a, int k) const;
  /// γ of eq. (20) for this lattice, in the corrected form γ = Δx² / (γ0 Δα²) (see README).
  double gamma() const;
  /// The same for distal axis a, with that joint's γ0 and level spacing (gamma(0) = gamma()).
  double gamma(int a) const;
  /// Level of distal axis a of a padded level kp (−1 or levels(a) on its pad levels).
  int level_of(size_t kp, int a) const {
    return static_cast<int>(kp / zs_[static_cast<size_t>(a)] % static_cast<size_t>(K_[static_cast<size_t>(a)] + 2)) - 1;
  }
  /// Padded level kp of distal levels k[0 … distal_axes()).
  size_t padded_level(const int* k) const;
  /// The padded levels of every combination of distal levels, every `stride`-th level along each
  /// axis, the first axis fastest: {0} in H2, k + 1 in H3.
  std::vector<size_t> distal_levels(int stride = 1) const;

  size_t index(int i, int j, int k) const {
    return (static_cast<size_t>(k + kpad()) * ny_ + (j + spec_.r + 1)) * nx_ + (i + spec_.r + 1);
  }
  /// Cell indices of a flat index; k is the level of the first distal axis (H4, H5: level_of()).
  void decompose(size_t idx, int& i, int& j, int& k) const;
  size_t plane_index(size_t idx) const { return idx % plane_size(); }

  /// Cell centre as a handspace point.
  Vec2 xh(size_t idx) const;
  double alpha(size_t idx) const;
  /// Angle of distal joint a of a cell, rad (a = 0: alpha()).
  double distal(size_t idx, int a) const;
  JointVec joints(size_t idx) const;
  LimbPose pose(size_t idx) const;
  /// Parts of pose() for the wave's front queries, from the plane position p = idx % plane_size()
  /// and the level kp = idx / plane_size(): the elbow and wrist (independent of α) and the tip.
  const Vec2& elbow_at(size_t p) const { return elbow_[p]; }
  const Vec2& wrist_at(size_t p) const { return wrist_[p]; }
  Vec2 tip_at(size_t p, size_t kp) const;
  /// pose() from the plane position and the padded level (the wave's queries in H4, H5).
  LimbPose pose_at(size_t p, size_t kp) const;

  /// Continuous padded-grid coordinates (cell centres at integers) of a handspace point, and back.
  Vec3 to_grid(const Vec2& xh, double alpha) const;
  void from_grid(const Vec3& g, Vec2& xh, double& alpha) const;
  /// Nearest cell of a handspace point, or npos when it is outside the box.
  size_t nearest(const Vec2& xh, double alpha) const;
  /// H_n: padded-grid coordinates (x, y, then one per distal axis; the rest 0) of a wrist and its
  /// distal angles (distal.size() = distal_axes()), and the nearest cell (npos outside the box).
  using GridN = Eigen::Matrix<double, 5, 1>;
  GridN to_grid_n(const Vec2& xh, const JointVec& distal) const;
  size_t nearest(const Vec2& xh, const JointVec& distal) const;
  static constexpr size_t npos = static_cast<size_t>(-1);

  // Flat masks over the whole padded box (nz × ny × nx), 1 = yes.
  const std::vector<uint8_t>& in_lattice() const { return in_lattice_; }  ///< eq. (18)
  const std::vector<uint8_t>& reachable() const { return reachable_; }   ///< joint limits allow it
  const std::vector<uint8_t>& open() const { return open_; }             ///< reachable and not on a cut
  bool is_open(size_t idx) const { return open_[idx] != 0; }
  size_t count_lattice() const;
  size_t count_open() const;

  /// Why a handspace point is not an open cell ("" if it is).
  std::string why_closed(const Vec2& xh, double alpha) const;

 private:
  int kpad() const { return h3() ? 1 : 0; }
  void fill_distal_levels(const std::vector<uint8_t>& disk, const std::vector<uint8_t>& reach);
  LimbModel model_;
  LatticeSpec spec_;
  int D_ = 0;
  std::array<int, 3> K_{};          // levels per distal axis
  std::array<size_t, 3> zs_{};      // planes per level step of each distal axis
  std::array<double, 3> da_{};      // level spacing per distal axis, rad
  int nx_ = 0, ny_ = 0, nz_ = 0;
  double cell_m_ = 0, dalpha_ = 0;
  std::vector<uint8_t> in_lattice_, reachable_, open_;
  // Per plane cell (ny × nx): joint angles of the wrist position (α does not change them).
  std::vector<double> q0_, q1_;
  std::vector<Vec2> elbow_, wrist_, fdir_;  // elbow, wrist positions and forearm direction
  std::vector<double> cos_a_, sin_a_;       // per level (nz)
  // H4, H5, per padded level and distal axis (kp·D + a): cos and sin of the distal segment's
  // angle from the forearm (the sum of the distal angles up to a).
  std::vector<double> dcos_, dsin_;
  std::vector<uint8_t> plane_cut_;
};

}  // namespace limbwave
