#include "limbwave/lattice.hpp"

#include <cmath>
#include <stdexcept>

namespace limbwave {

Lattice::Lattice(const LimbModel& model, const LatticeSpec& spec) : model_(model), spec_(spec) {
  if (model_.segments != 3)
    throw std::invalid_argument("the H2/H3 lattice is for a limb of 3 segments (upper arm, forearm, hand), got " +
                                std::to_string(model_.segments));
  if (spec_.r < 2) throw std::invalid_argument("lattice r must be >= 2 (got " + std::to_string(spec_.r) + ")");
  if (h3() && spec_.K < 2) throw std::invalid_argument("H3 lattice K must be >= 2 (got " + std::to_string(spec_.K) + ")");
  if (h3() && !(model_.wrist().width() > 0))
    throw std::invalid_argument("H3 needs a wrist range of positive width; use H2 for a rigid wrist");
  const int r = spec_.r;
  // Rows are padded to a multiple of 8 cells so the wave solver's 8-cell tiles never straddle two
  // rows; the extra columns are pad (never open).
  nx_ = (2 * r + 3 + 7) / 8 * 8;
  ny_ = 2 * r + 3;
  nz_ = h3() ? spec_.K + 2 : 1;
  cell_m_ = (model_.upper_arm() + model_.forearm()) / r;
  dalpha_ = h3() ? model_.wrist().width() / spec_.K : 0.0;

  const size_t ps = plane_size();
  q0_.assign(ps, 0.0);
  q1_.assign(ps, 0.0);
  elbow_.assign(ps, Vec2::Zero());
  wrist_.assign(ps, Vec2::Zero());
  fdir_.assign(ps, Vec2::UnitX());
  std::vector<uint8_t> disk(ps, 0), reach(ps, 0);
  for (int j = -r; j <= r; ++j)
    for (int i = -r; i <= r; ++i) {
      const size_t p = index(i, j, 0) % ps;
      if (i * i + j * j > r * r) continue;
      disk[p] = 1;
      const Vec2 x(i * cell_m_, j * cell_m_);
      // Rounding may put the rim a hair outside the annulus; the IK tolerance absorbs it.
      const IkResult ik = inverse_kinematics(model_, x, model_.wrist().lo, 1e-9 * cell_m_);
      if (ik.status == IkStatus::outside_annulus) continue;
      q0_[p] = ik.q[0];
      q1_[p] = ik.q[1];
      const LimbPose lp = forward_kinematics(model_, ik.q);
      elbow_[p] = lp.elbow;
      wrist_[p] = x;  // the cell centre itself, not the FK round trip
      fdir_[p] = Vec2(std::cos(lp.forearm_angle), std::sin(lp.forearm_angle));
      if (ik.status == IkStatus::elbow_limit || ik.status == IkStatus::shoulder_limit) continue;
      reach[p] = 1;
    }

  // Cuts: where the shoulder angle of neighbouring cells jumps, the joint path would jump too, so
  // the wave must not cross. A wrap (Δq0 > π) is walled on its +π side only; any other jump larger
  // than kJump (only near the folded-elbow singularity) walls both cells. Marking a cell when any
  // of its 8 neighbours is across makes the wall thick enough that no diagonal link leaks.
  constexpr double kJump = 0.6;  // rad; neighbouring cells 3+ cells from the hole differ by < 0.35
  plane_cut_.assign(ps, 0);
  for (int j = -r; j <= r; ++j)
    for (int i = -r; i <= r; ++i) {
      const size_t p = index(i, j, 0) % ps;
      if (!reach[p]) continue;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!di && !dj) continue;
          const size_t n = p + static_cast<long>(dj) * nx_ + di;
          if (!reach[n]) continue;
          const double d = q0_[p] - q0_[n];
          if (d > kPi) {
            if (!model_.shoulder_continuous) plane_cut_[p] = 1;
          } else if (std::abs(d) > kJump && std::abs(d) <= kPi) {
            plane_cut_[p] = 1;
          }
        }
    }

  cos_a_.assign(nz_, 1.0);
  sin_a_.assign(nz_, 0.0);
  for (int k = 0; k < levels(); ++k) {
    cos_a_[k + kpad()] = std::cos(alpha_of_level(k));
    sin_a_[k + kpad()] = std::sin(alpha_of_level(k));
  }

  const size_t n = size();
  in_lattice_.assign(n, 0);
  reachable_.assign(n, 0);
  open_.assign(n, 0);
  for (int k = 0; k < levels(); ++k)
    for (int j = -r; j <= r; ++j)
      for (int i = -r; i <= r; ++i) {
        const size_t idx = index(i, j, k), p = idx % ps;
        in_lattice_[idx] = disk[p];
        reachable_[idx] = reach[p] && model_.wrist().contains(alpha_of_level(k), 1e-12);
        open_[idx] = reachable_[idx] && !plane_cut_[p];
      }
}

double Lattice::alpha_of_level(int k) const {
  if (!h3()) return spec_.alpha_star;
  return model_.wrist().lo + (k + 0.5) * dalpha_;
}

double Lattice::gamma() const {
  if (!h3()) return 0.0;
  // Eq. (17) in handspace units: ‖v‖² + γ0 ω² = c² means a front at speed c in x and c/√γ0 in α.
  // A discrete Laplacian d0(Δx + γΔα) in cell units has diffusion d0·Δx² in x and d0·γ·Δα² in
  // α; the front-speed ratio √(D_α/D_x) must equal 1/√γ0, so γ = Δx²/(γ0·Δα²) (the paper's
  // eq. (20) prints γ0 in the numerator, which would invert the bias of eq. (17)).
  return (cell_m_ * cell_m_) / (model_.wrist_gamma0() * dalpha_ * dalpha_);
}

void Lattice::decompose(size_t idx, int& i, int& j, int& k) const {
  const size_t ps = plane_size();
  const size_t kp = idx / ps, rem = idx % ps;
  k = static_cast<int>(kp) - kpad();
  j = static_cast<int>(rem / nx_) - spec_.r - 1;
  i = static_cast<int>(rem % nx_) - spec_.r - 1;
}

Vec2 Lattice::xh(size_t idx) const {
  int i, j, k;
  decompose(idx, i, j, k);
  return {i * cell_m_, j * cell_m_};
}

double Lattice::alpha(size_t idx) const {
  int i, j, k;
  decompose(idx, i, j, k);
  return alpha_of_level(k);
}

JointVec Lattice::joints(size_t idx) const {
  const size_t p = plane_index(idx);
  return limbwave::joints({q0_[p], q1_[p], alpha(idx)});
}

LimbPose Lattice::pose(size_t idx) const {
  // Same numbers as forward_kinematics(joints(idx)) without the trigonometry per call.
  const size_t p = plane_index(idx), kp = idx / plane_size();
  const double forearm = q0_[p] + kPi - q1_[p];
  const double hand = forearm + (h3() ? model_.wrist().lo + (static_cast<double>(kp) - kpad() + 0.5) * dalpha_ : spec_.alpha_star);
  return LimbPose::chain(3, {Vec2::Zero(), elbow_[p], wrist_[p], tip_at(p, kp)}, {q0_[p], forearm, hand});
}

Vec2 Lattice::tip_at(size_t p, size_t kp) const {
  const Vec2& f = fdir_[p];
  const Vec2 hd(cos_a_[kp] * f.x() - sin_a_[kp] * f.y(), sin_a_[kp] * f.x() + cos_a_[kp] * f.y());
  return wrist_[p] + model_.hand() * hd;
}

Vec3 Lattice::to_grid(const Vec2& x, double a) const {
  const double gz = h3() ? (a - model_.wrist().lo) / dalpha_ - 0.5 + kpad() : 0.0;
  return {x.x() / cell_m_ + spec_.r + 1, x.y() / cell_m_ + spec_.r + 1, gz};
}

void Lattice::from_grid(const Vec3& g, Vec2& x, double& a) const {
  x = Vec2((g.x() - spec_.r - 1) * cell_m_, (g.y() - spec_.r - 1) * cell_m_);
  a = h3() ? model_.wrist().lo + (g.z() - kpad() + 0.5) * dalpha_ : spec_.alpha_star;
}

size_t Lattice::nearest(const Vec2& x, double a) const {
  const Vec3 g = to_grid(x, a);
  const long ip = std::lround(g.x()), jp = std::lround(g.y()), kp = std::lround(g.z());
  if (ip < 0 || jp < 0 || kp < 0 || ip >= nx_ || jp >= ny_ || kp >= nz_) return npos;
  return (static_cast<size_t>(kp) * ny_ + jp) * nx_ + ip;
}

size_t Lattice::count_lattice() const {
  size_t c = 0;
  for (uint8_t v : in_lattice_) c += v;
  return c;
}
size_t Lattice::count_open() const {
  size_t c = 0;
  for (uint8_t v : open_) c += v;
  return c;
}

std::string Lattice::why_closed(const Vec2& x, double a) const {
  const IkResult ik = inverse_kinematics(model_, x, a, 1e-9 * cell_m_);
  if (!ik.ok()) return ik_status_name(ik.status);
  if (x.norm() < 2 * cell_m_)
    return "the wrist is on the shoulder (the elbow folded flat): every shoulder angle puts it there, so the handspace "
           "has no cell for this pose; unfold the elbow by a few degrees";
  const size_t idx = nearest(x, a);
  if (idx == npos || !in_lattice_[idx]) return "outside the lattice";
  if (!reachable_[idx]) return "its cell is outside the joint limits";
  if (!open_[idx]) return "its cell lies on a cut (the shoulder angle wraps or jumps there)";
  return "";
}

}  // namespace limbwave
