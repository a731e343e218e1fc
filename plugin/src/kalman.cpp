#include "limbwave/kalman.hpp"

#include <Eigen/Dense>
#include <algorithm>

namespace limbwave {

void ObjectFilter::predict(double t) {
  if (!init_ || t <= t_) return;
  const double dt = t - t_;
  Eigen::Matrix4d F = Eigen::Matrix4d::Identity();
  F(0, 2) = F(1, 3) = dt;
  // Gravity is a known input: exact for ballistic flight, so the filter adds no lag to it.
  const Eigen::Vector4d u(0, -0.5 * p_.gravity * dt * dt, 0, -p_.gravity * dt);
  x_ = F * x_ + u;
  // Process noise of a random acceleration (white, σa) over dt: the standard discrete form.
  const double q = p_.accel_sigma * p_.accel_sigma, dt2 = dt * dt;
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  Q(0, 0) = Q(1, 1) = q * dt2 * dt2 / 4;
  Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = q * dt2 * dt / 2;
  Q(2, 2) = Q(3, 3) = q * dt2;
  P_ = F * P_ * F.transpose() + Q;
  t_ = t;
}

void ObjectFilter::update(double t, const Vec2& position, const Vec2& velocity) {
  const Eigen::Vector4d z(position.x(), position.y(), velocity.x(), velocity.y());
  // A floor on the measurement noise keeps the gain finite for exact observations (σ = 0).
  const double rp = std::max(p_.position_sigma, 1e-6), rv = std::max(p_.velocity_sigma, 1e-5);
  Eigen::Matrix4d R = Eigen::Matrix4d::Zero();
  R(0, 0) = R(1, 1) = rp * rp;
  R(2, 2) = R(3, 3) = rv * rv;
  if (!init_) {
    x_ = z;
    P_ = R;
    t_ = t;
    init_ = true;
    return;
  }
  predict(t);
  const Eigen::Matrix4d S = P_ + R;
  const Eigen::Matrix4d K = P_ * S.inverse();
  x_ += K * (z - x_);
  P_ = (Eigen::Matrix4d::Identity() - K) * P_;
  P_ = 0.5 * (P_ + P_.transpose());  // keep it symmetric against rounding
}

}  // namespace limbwave
