#include "limbwave/lattice.hpp"

#include <cmath>
#include <stdexcept>

namespace limbwave {

int space_segments(Space s) {
  switch (s) {
    case Space::H4: return 4;
    case Space::H5: return 5;
    default: return 3;
  }
}

int space_distal_axes(Space s) {
  switch (s) {
    case Space::H2: return 0;
    case Space::H3: return 1;
    case Space::H4: return 2;
    case Space::H5: return 3;
  }
  return 0;
}

Lattice::Lattice(const LimbModel& model, const LatticeSpec& spec) : model_(model), spec_(spec) {
  const int want = space_segments(spec_.space);
  if (model_.segments != want) {
    const std::string what = want == 3 ? "a limb of 3 segments (upper arm, forearm, hand)" : "a limb of " + std::to_string(want) + " segments";
    throw std::invalid_argument(std::string("the ") + space_name(spec_.space) + " lattice is for " + what + ", got " +
                                std::to_string(model_.segments));
  }
  if (spec_.r < 2) throw std::invalid_argument("lattice r must be >= 2 (got " + std::to_string(spec_.r) + ")");
  D_ = space_distal_axes(spec_.space);
  if (h3() && spec_.K < 2)
    throw std::invalid_argument(std::string(space_name(spec_.space)) + " lattice K must be >= 2 (got " + std::to_string(spec_.K) + ")");
  const int Kd = spec_.K_distal > 0 ? spec_.K_distal : spec_.K;
  if (D_ > 1 && Kd < 2)
    throw std::invalid_argument(std::string(space_name(spec_.space)) + " lattice K_distal must be >= 2 (got " + std::to_string(Kd) + ")");
  if (h3() && !(model_.wrist().width() > 0))
    throw std::invalid_argument("H3 needs a wrist range of positive width; use H2 for a rigid wrist");
  for (int a = 1; a < D_; ++a)
    if (!(model_.limits[static_cast<size_t>(a + 2)].width() > 0))
      throw std::invalid_argument(std::string(space_name(spec_.space)) + " needs every distal joint's range of positive width; joint " +
                                  std::to_string(a + 2) + " has none");
  const int r = spec_.r;
  // Rows are padded to a multiple of 8 cells so the wave solver's 8-cell tiles never straddle two
  // rows; the extra columns are pad (never open).
  nx_ = (2 * r + 3 + 7) / 8 * 8;
  ny_ = 2 * r + 3;
  nz_ = 1;
  for (int a = 0; a < D_; ++a) {
    K_[static_cast<size_t>(a)] = a == 0 ? spec_.K : Kd;
    zs_[static_cast<size_t>(a)] = static_cast<size_t>(nz_);
    nz_ *= K_[static_cast<size_t>(a)] + 2;
    da_[static_cast<size_t>(a)] = model_.limits[static_cast<size_t>(a + 2)].width() / K_[static_cast<size_t>(a)];
  }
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
  if (D_ <= 1) {
    for (int k = 0; k < levels(); ++k)
      for (int j = -r; j <= r; ++j)
        for (int i = -r; i <= r; ++i) {
          const size_t idx = index(i, j, k), p = idx % ps;
          in_lattice_[idx] = disk[p];
          reachable_[idx] = reach[p] && model_.wrist().contains(alpha_of_level(k), 1e-12);
          open_[idx] = reachable_[idx] && !plane_cut_[p];
        }
    return;
  }
  fill_distal_levels(disk, reach);
}

// H4, H5: every padded level whose distal levels are all inside their ranges carries the plane,
// and the cos / sin of each distal segment's angle from the forearm at each level (pose_at).
void Lattice::fill_distal_levels(const std::vector<uint8_t>& disk, const std::vector<uint8_t>& reach) {
  const size_t ps = plane_size();
  dcos_.assign(static_cast<size_t>(nz_) * D_, 1.0);
  dsin_.assign(static_cast<size_t>(nz_) * D_, 0.0);
  for (size_t kp = 0; kp < static_cast<size_t>(nz_); ++kp) {
    bool inside = true;
    double cum = 0;
    for (int a = 0; a < D_; ++a) {
      const int k = level_of(kp, a);
      inside &= k >= 0 && k < K_[static_cast<size_t>(a)];
      cum += distal_of_level(a, k);
      dcos_[kp * D_ + a] = std::cos(cum);
      dsin_[kp * D_ + a] = std::sin(cum);
    }
    if (!inside) continue;
    for (size_t p = 0; p < ps; ++p) {
      const size_t idx = kp * ps + p;
      in_lattice_[idx] = disk[p];
      reachable_[idx] = reach[p];
      open_[idx] = reach[p] && !plane_cut_[p];
    }
  }
}

double Lattice::distal_of_level(int a, int k) const {
  if (a == 0) return alpha_of_level(k);
  return model_.limits[static_cast<size_t>(a + 2)].lo + (k + 0.5) * da_[static_cast<size_t>(a)];
}

size_t Lattice::padded_level(const int* k) const {
  size_t kp = 0;
  for (int a = 0; a < D_; ++a) kp += static_cast<size_t>(k[a] + 1) * zs_[static_cast<size_t>(a)];
  return kp;
}

std::vector<size_t> Lattice::distal_levels(int stride) const {
  const auto n = [&](int a) { return a < D_ ? K_[static_cast<size_t>(a)] : 1; };
  std::vector<size_t> out;
  int k[3] = {0, 0, 0};
  for (k[2] = 0; k[2] < n(2); k[2] += stride)
    for (k[1] = 0; k[1] < n(1); k[1] += stride)
      for (k[0] = 0; k[0] < n(0); k[0] += stride) out.push_back(padded_level(k));
  return out;
}

double Lattice::distal(size_t idx, int a) const {
  return distal_of_level(a, level_of(idx / plane_size(), a));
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

double Lattice::gamma(int a) const {
  if (a == 0) return gamma();
  const double d = da_[static_cast<size_t>(a)];
  return (cell_m_ * cell_m_) / (model_.gamma0[static_cast<size_t>(a + 2)] * d * d);
}

void Lattice::decompose(size_t idx, int& i, int& j, int& k) const {
  const size_t ps = plane_size();
  const size_t kp = idx / ps, rem = idx % ps;
  k = D_ > 1 ? level_of(kp, 0) : static_cast<int>(kp) - kpad();
  j = static_cast<int>(rem / nx_) - spec_.r - 1;
  i = static_cast<int>(rem % nx_) - spec_.r - 1;
}

Vec2 Lattice::xh(size_t idx) const {
  int i, j, k;
  decompose(idx, i, j, k);
  return {i * cell_m_, j * cell_m_};
}

double Lattice::alpha(size_t idx) const {
  if (D_ > 1) return distal(idx, 0);
  int i, j, k;
  decompose(idx, i, j, k);
  return alpha_of_level(k);
}

JointVec Lattice::joints(size_t idx) const {
  const size_t p = plane_index(idx);
  if (D_ <= 1) return limbwave::joints({q0_[p], q1_[p], alpha(idx)});
  JointVec q(2 + D_);
  q[0] = q0_[p];
  q[1] = q1_[p];
  for (int a = 0; a < D_; ++a) q[2 + a] = distal(idx, a);
  return q;
}

LimbPose Lattice::pose_at(size_t p, size_t kp) const {
  if (D_ <= 1) return pose(kp * plane_size() + p);
  std::array<Vec2, kMaxSegments + 1> pt{};
  std::array<double, kMaxSegments> ang{};
  const double forearm = q0_[p] + kPi - q1_[p];
  pt[0] = Vec2::Zero();
  pt[1] = elbow_[p];
  pt[2] = wrist_[p];
  ang[0] = q0_[p];
  ang[1] = forearm;
  const Vec2& f = fdir_[p];
  double rel = 0;
  for (int a = 0; a < D_; ++a) {
    const size_t s = kp * D_ + a;
    const Vec2 d(dcos_[s] * f.x() - dsin_[s] * f.y(), dsin_[s] * f.x() + dcos_[s] * f.y());
    pt[static_cast<size_t>(a + 3)] = pt[static_cast<size_t>(a + 2)] + model_.length[static_cast<size_t>(a + 2)] * d;
    rel += distal_of_level(a, level_of(kp, a));
    ang[static_cast<size_t>(a + 2)] = forearm + rel;
  }
  return LimbPose::chain(2 + D_, pt, ang);
}

LimbPose Lattice::pose(size_t idx) const {
  if (D_ > 1) return pose_at(plane_index(idx), idx / plane_size());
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

Lattice::GridN Lattice::to_grid_n(const Vec2& x, const JointVec& distal) const {
  GridN g = GridN::Zero();
  g[0] = x.x() / cell_m_ + spec_.r + 1;
  g[1] = x.y() / cell_m_ + spec_.r + 1;
  for (int a = 0; a < D_; ++a)
    g[2 + a] = (distal[a] - model_.limits[static_cast<size_t>(a + 2)].lo) / da_[static_cast<size_t>(a)] - 0.5 + 1;
  return g;
}

size_t Lattice::nearest(const Vec2& x, const JointVec& distal) const {
  const GridN g = to_grid_n(x, distal);
  const long ip = std::lround(g[0]), jp = std::lround(g[1]);
  if (ip < 0 || jp < 0 || ip >= nx_ || jp >= ny_) return npos;
  size_t kp = 0;
  for (int a = 0; a < D_; ++a) {
    const long k = std::lround(g[2 + a]);
    if (k < 0 || k >= K_[static_cast<size_t>(a)] + 2) return npos;
    kp += static_cast<size_t>(k) * zs_[static_cast<size_t>(a)];
  }
  return (kp * ny_ + jp) * nx_ + ip;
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
