// A Kalman filter for one object observed with noise: state (x, z, vx, vz), motion ballistic under
// gravity (dynamic bodies) or at constant velocity (kinematic ones), measurements of position and
// velocity with known Gaussian noise. Used by the controllers to predict from noisy observations.
#pragma once

#include <Eigen/Core>

#include "limbwave/limb.hpp"

namespace limbwave {

struct KalmanParams {
  double gravity = 9.81;       ///< m/s², along −z (0 for constant velocity)
  double position_sigma = 0;   ///< measurement noise of each position axis, m
  double velocity_sigma = 0;   ///< measurement noise of each velocity axis, m/s
  double accel_sigma = 0.5;    ///< process noise: unmodelled acceleration, m/s² (spin, drag, contacts)
};

class ObjectFilter {
 public:
  explicit ObjectFilter(const KalmanParams& p = {}) : p_(p) {}
  bool initialised() const { return init_; }
  /// Moves the estimate to time t (s); no-op before the first measurement or for t ≤ time().
  void predict(double t);
  /// Folds in a measurement taken at time t: position (m) and velocity (m/s).
  void update(double t, const Vec2& position, const Vec2& velocity);
  double time() const { return t_; }
  Vec2 position() const { return x_.head<2>(); }
  Vec2 velocity() const { return x_.tail<2>(); }
  /// Standard deviation of the position estimate along x and z, m.
  Vec2 position_sigma() const { return Vec2(std::sqrt(P_(0, 0)), std::sqrt(P_(1, 1))); }

 private:
  KalmanParams p_;
  bool init_ = false;
  double t_ = 0;
  Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
  Eigen::Matrix4d P_ = Eigen::Matrix4d::Identity();
};

}  // namespace limbwave
