// The handspace lattice Λ of eq. (18): a disk of r cells across the wrist radius ρ+1 (H2), times
// K levels across the wrist range J (H3). Stored as a dense padded box so stencils never need
// bounds checks; every per-cell array of the planner uses the same flat index.
#pragma once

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
  int K = 32;               ///< levels across J (H3 only; H2 has one level)
  double alpha_star = 0.0;  ///< wrist angle of H2, rad
};

/// Lattice geometry. Index layout (x fastest): idx = (kp·ny + jp)·nx + ip with ip = i + r + 1,
/// jp = j + r + 1 (i, j ∈ [−r, r]) and kp = k + 1 in H3 (k ∈ [0, K)), kp = 0 in H2; ny = 2r + 3
/// and nx is 2r + 3 rounded up to a multiple of 8. The pad ring/plane is never open.
class Lattice {
 public:
  Lattice(const LimbModel& model, const LatticeSpec& spec);

  const LimbModel& model() const { return model_; }
  const LatticeSpec& spec() const { return spec_; }
  bool h3() const { return spec_.space == Space::H3; }
  int r() const { return spec_.r; }
  int levels() const { return h3() ? spec_.K : 1; }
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
  /// γ of eq. (20) for this lattice, in the corrected form γ = Δx² / (γ0 Δα²) (see README).
  double gamma() const;

  size_t index(int i, int j, int k) const {
    return (static_cast<size_t>(k + kpad()) * ny_ + (j + spec_.r + 1)) * nx_ + (i + spec_.r + 1);
  }
  void decompose(size_t idx, int& i, int& j, int& k) const;
  size_t plane_index(size_t idx) const { return idx % plane_size(); }

  /// Cell centre as a handspace point.
  Vec2 xh(size_t idx) const;
  double alpha(size_t idx) const;
  JointVec joints(size_t idx) const;
  LimbPose pose(size_t idx) const;
  /// Parts of pose() for the wave's front queries, from the plane position p = idx % plane_size()
  /// and the level kp = idx / plane_size(): the elbow and wrist (independent of α) and the tip.
  const Vec2& elbow_at(size_t p) const { return elbow_[p]; }
  const Vec2& wrist_at(size_t p) const { return wrist_[p]; }
  Vec2 tip_at(size_t p, size_t kp) const;

  /// Continuous padded-grid coordinates (cell centres at integers) of a handspace point, and back.
  Vec3 to_grid(const Vec2& xh, double alpha) const;
  void from_grid(const Vec3& g, Vec2& xh, double& alpha) const;
  /// Nearest cell of a handspace point, or npos when it is outside the box.
  size_t nearest(const Vec2& xh, double alpha) const;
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
  LimbModel model_;
  LatticeSpec spec_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  double cell_m_ = 0, dalpha_ = 0;
  std::vector<uint8_t> in_lattice_, reachable_, open_;
  // Per plane cell (ny × nx): joint angles of the wrist position (α does not change them).
  std::vector<double> q0_, q1_;
  std::vector<Vec2> elbow_, wrist_, fdir_;  // elbow, wrist positions and forearm direction
  std::vector<double> cos_a_, sin_a_;       // per level (nz)
  std::vector<uint8_t> plane_cut_;
};

}  // namespace limbwave
