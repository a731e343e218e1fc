// Analytic point-object images E1, E2, E3 (paper §III-B), derived from the geometry.
//
// Ground truth: a configuration touches a point x iff x lies on one of its segments. Everything
// below runs in the paper's units (forearm l = 1, upper arm ρ, hand h); r = |x|, x̂ = x/r,
// M = R(arg x) the rotation taking +x to x̂ (eq. 7), R(a) the counter-clockwise rotation by a,
// u(a) = (cos a, sin a). Our joint conventions (limb.hpp): elbow e = ρ u(q0), forearm direction
// f = u(q0 + π − θ) with θ ∈ [0, π], so cross(u(q0), f) = sin θ ≥ 0 (the elbow always bends
// counter-clockwise), wrist w = e + f = x_h, hand direction R(α) f with α counter-clockwise.
//
// E1, upper arm (eqs. 5–7). x on the upper arm ⇔ q0 = arg x and 0 < r ≤ ρ; then
//   w = ρ u(q0) + u(q0 + π − θ) = M (ρ − cos θ, sin θ)                       (eq. 6, as printed)
// M = (1/r)[[x1, −x2], [x2, x1]] = R(arg x) is counter-clockwise, which matches our angles.
// Correction: θ runs over the elbow limits, not [0, π] (the paper allows for it), and E1 is empty
// when the shoulder limits exclude arg x.
//
// E2, forearm (eqs. 8–11). Let φ = q0 − arg x, so e = ρ M u(φ). The point is on the forearm at
// distance λ = |x − e| = (ρ² + r² − 2ρ r cos φ)^½ from the elbow (eq. 10, as printed), λ ≤ 1, and
//   w = e + (x − e)/λ = x/λ − ρ (1/λ − 1) M u(φ)                               (eq. 9, as printed).
// In the upper-arm frame x = r (cos φ, −sin φ); the forearm (hence x) lies counter-clockwise of
// the upper arm iff −sin φ ≥ 0, so φ ∈ [−φ_max, 0] (eq. 8) is right for our counter-clockwise
// elbow (a clockwise one would need [0, φ_max]). λ ≤ 1 ⇔ cos φ ≥ (ρ² + r² − 1)/(2ρ r) gives
// eq. (11), with the argument clamped: below −1 (r + ρ ≤ 1, only if ρ < 1) φ_max = π; above 1
// the forearm cannot reach x. Samples outside the elbow/shoulder limits are dropped; λ → 0
// (x at the elbow) is dropped because it leaves f free (those configurations are in E1).
//
// E3, hand (eqs. 12–16). In the forearm frame (wrist at 0, forearm along +x) the elbow is at
// (−1, 0) and the point at d u(α), so elbow→point = (1 + d cos α, d sin α) = (I + d R(α)) (1, 0):
//   β = |x − e| = (1 + d² + 2d cos α)^½                          (eq. 14, as printed: elbow–point)
//   x − e = (I + d R(α)) f  ⇒  f = (I + d R(α))⁻¹ (x − e) = (I + d R(−α)) (x − e) / β²,
// because (I + d R(α))(I + d R(−α)) = β² I. Then x_h = w = e + f.
//   eq. 13: x_e + sign(α)/(β‖x − x_e‖) (I + d R_α)(x − x_e) with R_α clockwise, i.e. R(−α) for
//     our counter-clockwise α, and ‖x − x_e‖ = β: the bracket is exactly the inverse above. The
//     factor sign(α) is wrong: it points f backwards for α < 0 and collapses F3 to x_e at α = 0
//     (the straight wrist, the usual α* of H2). Corrected: factor 1.
//   eq. 15: the elbow lies on |e| = ρ at distance β from x (two circles), so λ_x there must be
//     β of eq. 14; λ_x of eq. 10 is E2's elbow–point distance as a function of φ and has no
//     meaning for the hand. With a = (r² + ρ² − β²)/(2r) and
//       b = (ρ² − a²)^½ = [(β² − (r − ρ)²)((r + ρ)² − β²)]^½ / (2r)   (factored: no cancellation
//                                                                     at tangency, b → 0),
//     e = M (a, σ b), σ = ±1; eq. 15 is σ = −1 only (its 1/(2‖x‖) and M's 1/‖x‖ are consistent).
//   Branch: σ = −1 is the only one when d sin α = 0, but not in general. Let ω ∈ [0, π] be the
//     angle from e to x − e on the σ = −1 branch and γ = atan2(d sin α, 1 + d cos α) the angle
//     from f to x − e. The elbow bends counter-clockwise on σ = −1 iff ω − γ ∈ [0, π], on σ = +1
//     iff ω + γ ≥ π (σ = +1 is the mirror image, about the line 0–x, of σ = −1 at −α). Both,
//     one or neither can hold. Example (ρ = 1, h = 0.4): q = (0, 10°, 90°) touches its hand tip
//     x = (−0.054, −0.220) with the elbow counter-clockwise of x, σ = +1, which eq. 15 never
//     produces (test Analytic.E3HasACounterClockwiseElbowBranchThatEq15Misses). Corrected: both
//     branches, each kept iff cross(e, f) ≥ 0 and within the joint limits.
//   eq. 16: the circles meet iff |r − ρ| ≤ β ≤ r + ρ; with β² = (d + cos α)² + sin²α and
//     S∓ = (r ∓ ρ)² − sin²α this is (d + cos α)² ≥ S− and (d + cos α)² ≤ S+. The paper's
//     d_min = (S−)^½ − cos α is the first one's root for d + cos α ≥ 0, but:
//     (i) S− < 0 makes the root imaginary and there is no lower bound (d_min = 0; "if positive"
//         does not cover NaN);
//     (ii) the upper bound d ≤ (S+)^½ − cos α is missing; it binds near the shoulder
//         (r + ρ < 1 + h), and S+ < 0 means the hand cannot reach x at that α at all;
//     (iii) for cos α < 0 the first inequality also holds for d ≤ −(S−)^½ − cos α, a second
//         interval starting at d = 0 (only when J reaches beyond ±90°).
//     So d ∈ [0, h] ∩ {|d + cos α| ≥ (S−)^½} ∩ {|d + cos α| ≤ (S+)^½} (E3_d_intervals), and
//     eq. 12's [d_min, h] is the common case cos α > 0, S− > 0, S+ ≥ (h + cos α)².
#include "limbwave/analytic.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace limbwave {

namespace {

// Below this (a.u.) a length is treated as zero (point at the shoulder / elbow).
constexpr double kTinyAu = 1e-12;
// A wrist this close to the shoulder (a.u.; only ρ = 1, θ ≈ 0) does not fix the shoulder angle:
// at 0 any q0 fits, and within ~1e-8 of it rounding alone (E3 meets it at tangent circles, where
// b has √ε error) decides the direction. 1e-6 a.u. is far above that and far below a cell.
constexpr double kWristHoleAu = 1e-6;
// Rounding slack for sin θ ≥ 0 and for the joint limits; tighter than inverse_kinematics()'s
// 1e-12 so that every kept sample is also accepted there.
constexpr double kSlack = 1e-13;

double cross2(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}
Vec2 rot(double a, const Vec2& v) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}
Vec2 perp(const Vec2& v) {
  return {-v.y(), v.x()};
}
// M v of eq. 7 for the unit direction x̂ of x: the rotation taking +x to x̂.
Vec2 M(const Vec2& xhat, const Vec2& v) {
  return v.x() * xhat + v.y() * perp(xhat);
}

void check_n(int n) {
  if (n < 2)
    throw std::invalid_argument("analytic sampling needs n >= 2 (got " + std::to_string(n) + ")");
}

// Sample from an elbow e, a unit forearm direction f and the wrist w = e + f (all a.u.; w passed
// in so E1 can use a form that does not cancel near the hole), or nothing when the elbow would
// bend clockwise or a limit is violated.
std::optional<HandspaceSample> make_sample(const LimbModel& m, const Vec2& e, const Vec2& f,
                                           const Vec2& w, double alpha, Segment seg, double param) {
  const Vec2 u = e.normalized();
  double s = cross2(u, f);  // sin θ
  if (s < -kSlack) return std::nullopt;
  s = std::max(s, 0.0);
  const double theta = kPi - std::atan2(s, u.dot(f));
  const double q0 = wrap_angle(std::atan2(e.y(), e.x()));
  if (!m.elbow().contains(theta, kSlack) || !m.shoulder().contains(q0, kSlack) ||
      !m.wrist().contains(alpha, kSlack))
    return std::nullopt;
  if (w.norm() <= kWristHoleAu) return std::nullopt;
  return HandspaceSample{w * m.forearm(), alpha, seg, param, joints({q0, theta, alpha})};
}

// x in a.u. and its norm, or false for a point at the shoulder.
bool normalise(const LimbModel& m, const Vec2& x_m, Vec2& x, double& r) {
  x = x_m / m.forearm();
  r = x.norm();
  return std::isfinite(r) && r > kTinyAu;
}

}  // namespace

std::optional<HandspaceSample> E1_at(const LimbModel& m, const Vec2& x_m, double theta,
                                     double alpha) {
  Vec2 x;
  double r;
  if (!normalise(m, x_m, x, r)) return std::nullopt;
  const double rho = m.rho();
  if (r > rho * (1 + kSlack)) return std::nullopt;
  const Vec2 xhat = x / r;
  // Eq. 6: w = M (ρ − cos θ, sin θ), i.e. e = ρ x̂ and f = R(π − θ) x̂; ρ − cos θ is evaluated as
  // (ρ − 1) + 2 sin²(θ/2), which keeps its digits as the wrist nears the hole (ρ = 1, θ → 0).
  const double sh = std::sin(theta / 2);
  const Vec2 w = M(xhat, Vec2((rho - 1) + 2 * sh * sh, std::sin(theta)));
  return make_sample(m, rho * xhat, rot(kPi - theta, xhat), w, alpha, Segment::upper_arm, theta);
}

double E2_phi_max(const LimbModel& m, const Vec2& x_m) {
  const double rho = m.rho(), r = x_m.norm() / m.forearm();
  if (!(r > kTinyAu)) return -1.0;
  const double c = (rho * rho + r * r - 1) / (2 * rho * r);  // eq. 11
  if (c > 1 + kSlack) return -1.0;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

std::optional<HandspaceSample> E2_at(const LimbModel& m, const Vec2& x_m, double phi,
                                     double alpha) {
  Vec2 x;
  double r;
  if (!normalise(m, x_m, x, r)) return std::nullopt;
  const double rho = m.rho();
  const Vec2 e = rho * rot(phi, x / r);  // ρ M u(φ)
  const Vec2 v = x - e;
  const double lambda = v.norm();  // eq. 10
  if (lambda <= kTinyAu || lambda > 1 + 1e-12) return std::nullopt;
  // Eq. 9 written as e + (x − e)/λ, which does not cancel as λ → 0.
  const Vec2 f = v / lambda;
  return make_sample(m, e, f, e + f, alpha, Segment::forearm, phi);
}

std::vector<std::pair<double, double>> E3_d_intervals(const LimbModel& m, const Vec2& x_m,
                                                      double alpha) {
  std::vector<std::pair<double, double>> out;
  const double rho = m.rho(), h = m.hand_ratio(), r = x_m.norm() / m.forearm();
  if (!(r > kTinyAu)) return out;
  const double ca = std::cos(alpha), s2 = std::sin(alpha) * std::sin(alpha);
  const double Sm = (r - rho) * (r - rho) - s2, Sp = (r + rho) * (r + rho) - s2;
  if (Sp < 0) return out;
  // y = d + cos α must satisfy |y| ≤ √S+ and, when S− > 0, |y| ≥ √S−.
  const double yp = std::sqrt(Sp);
  std::vector<std::pair<double, double>> ys;
  if (Sm <= 0) {
    ys.push_back({-yp, yp});
  } else {
    const double ym = std::sqrt(Sm);
    ys.push_back({-yp, -ym});
    ys.push_back({ym, yp});
  }
  for (const auto& [lo, hi] : ys) {
    const double dlo = std::max(0.0, lo - ca), dhi = std::min(h, hi - ca);
    if (dlo <= dhi) out.push_back({dlo * m.forearm(), dhi * m.forearm()});
  }
  return out;
}

namespace {

// One elbow branch σ of the hand through x (a.u., r = |x|) at distance d (a.u.) from the wrist.
std::optional<HandspaceSample> e3_branch(const LimbModel& m, const Vec2& x, double r, double d,
                                         double alpha, int sigma) {
  const double rho = m.rho();
  if (d < -kSlack || d > m.hand_ratio() * (1 + kSlack)) return std::nullopt;
  const double b2 = 1 + d * d + 2 * d * std::cos(alpha);  // β², eq. 14
  const double beta = std::sqrt(std::max(0.0, b2));
  if (beta <= kTinyAu) return std::nullopt;
  // Two-circle intersection (corrected eq. 15, with β in place of λ_x).
  const double dm = std::abs(r - rho), dp = r + rho;
  const double P = (beta - dm) * (beta + dm), Q = (dp - beta) * (dp + beta);
  // Rounding at the interval ends of eq. 16 may give −1e-16; a real miss is much larger.
  if (P < -1e-12 || Q < -1e-12) return std::nullopt;
  const double a = (r * r + rho * rho - b2) / (2 * r);
  const double b = std::sqrt(std::max(0.0, P) * std::max(0.0, Q)) / (2 * r);
  if (sigma > 0 && b == 0.0) return std::nullopt;  // tangent circles: one elbow, given as σ = −1
  const Vec2 xhat = x / r;
  const Vec2 e = a * xhat + (sigma * b) * perp(xhat);
  const Vec2 v = x - e;
  // f = (I + d R(−α)) (x − e) / β² (eq. 13 without sign(α)); normalised so |w − e| = 1 exactly.
  const Vec2 f = (v + d * rot(-alpha, v)).normalized();
  return make_sample(m, e, f, e + f, alpha, Segment::hand, d * m.forearm());
}

}  // namespace

std::vector<HandspaceSample> E3_at(const LimbModel& m, const Vec2& x_m, double d_m, double alpha) {
  std::vector<HandspaceSample> out;
  Vec2 x;
  double r;
  if (!normalise(m, x_m, x, r)) return out;
  for (int sigma : {-1, 1})
    if (auto s = e3_branch(m, x, r, d_m / m.forearm(), alpha, sigma)) out.push_back(*s);
  return out;
}

std::vector<HandspaceSample> sample_E1(const LimbModel& m, const Vec2& x, int n,
                                       const std::vector<double>& alphas) {
  check_n(n);
  std::vector<HandspaceSample> out;
  const double lo = m.elbow().lo, hi = m.elbow().hi;
  for (double al : alphas)
    for (int k = 0; k < n; ++k) {
      const double theta = k == n - 1 ? hi : lo + (hi - lo) * k / (n - 1);
      if (auto s = E1_at(m, x, theta, al)) out.push_back(*s);
    }
  return out;
}

std::vector<HandspaceSample> sample_E2(const LimbModel& m, const Vec2& x, int n,
                                       const std::vector<double>& alphas) {
  check_n(n);
  std::vector<HandspaceSample> out;
  const double pm = E2_phi_max(m, x);
  if (pm < 0) return out;
  for (double al : alphas)
    for (int k = 0; k < n; ++k) {
      const double phi = k == n - 1 ? 0.0 : -pm + pm * k / (n - 1);
      if (auto s = E2_at(m, x, phi, al)) out.push_back(*s);
    }
  return out;
}

std::vector<HandspaceSample> sample_E3(const LimbModel& m, const Vec2& x, int n,
                                       const std::vector<double>& alphas) {
  check_n(n);
  std::vector<HandspaceSample> out;
  for (double al : alphas) {
    if (!m.wrist().contains(al, kSlack)) continue;
    const auto iv = E3_d_intervals(m, x, al);
    double total = 0;
    for (const auto& [lo, hi] : iv) total += hi - lo;
    // Parameter values per interval: n split by length (at least 2 each, 1 for a single point).
    std::vector<double> ds;
    for (const auto& [lo, hi] : iv) {
      if (hi <= lo) {
        ds.push_back(lo);
        continue;
      }
      const int ni =
          iv.size() == 1 ? n : std::max(2, static_cast<int>(std::lround(n * (hi - lo) / total)));
      for (int k = 0; k < ni; ++k) ds.push_back(k == ni - 1 ? hi : lo + (hi - lo) * k / (ni - 1));
    }
    Vec2 xa;
    double r;
    if (!normalise(m, x, xa, r)) return out;
    for (int sigma : {-1, 1})
      for (double d : ds)
        if (auto s = e3_branch(m, xa, r, d / m.forearm(), al, sigma)) out.push_back(*s);
  }
  return out;
}

std::vector<HandspaceSample> sample_E(const LimbModel& m, const Vec2& x, int n,
                                      const std::vector<double>& alphas) {
  std::vector<HandspaceSample> out = sample_E1(m, x, n, alphas);
  for (auto* f : {&sample_E2, &sample_E3}) {
    std::vector<HandspaceSample> v = f(m, x, n, alphas);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

}  // namespace limbwave
