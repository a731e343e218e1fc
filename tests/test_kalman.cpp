// The observation filter: exact for noise-free ballistic flight, and better than the raw noisy
// observation once it has seen a few.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "limbwave/kalman.hpp"

using namespace limbwave;

namespace {
Vec2 ballistic(double t) { return {0.2 + 0.5 * t, 0.6 + 1.0 * t - 0.5 * 9.81 * t * t}; }
Vec2 ballistic_v(double t) { return {0.5, 1.0 - 9.81 * t}; }
}  // namespace

TEST(Kalman, PredictionIsTheBallisticClosedForm) {
  KalmanParams kp;
  kp.accel_sigma = 0.0;
  ObjectFilter f(kp);
  f.update(0.0, ballistic(0), ballistic_v(0));
  for (double t : {0.01, 0.1, 0.37}) {
    f.predict(t);
    // Gravity enters as a known input: the prediction is the closed form to rounding.
    EXPECT_NEAR((f.position() - ballistic(t)).norm(), 0.0, 1e-12) << t;
    EXPECT_NEAR((f.velocity() - ballistic_v(t)).norm(), 0.0, 1e-12) << t;
  }
}

TEST(Kalman, FilteringBeatsTheRawNoisyObservation) {
  // σ = 5 mm position and 5 cm/s velocity noise at 100 Hz: after 30 observations the estimate's
  // RMS position error must be below half the raw σ (a filter that only copied the measurement
  // would sit at σ). Seeded, so the test is deterministic.
  KalmanParams kp;
  kp.position_sigma = 0.005;
  kp.velocity_sigma = 0.05;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0, 1);
  double se = 0, raw = 0;
  int count = 0;
  for (int trial = 0; trial < 50; ++trial) {
    ObjectFilter f(kp);
    for (int k = 0; k <= 40; ++k) {
      const double t = 0.01 * k;
      const Vec2 zp = ballistic(t) + kp.position_sigma * Vec2(n(rng), n(rng));
      const Vec2 zv = ballistic_v(t) + kp.velocity_sigma * Vec2(n(rng), n(rng));
      f.update(t, zp, zv);
      if (k >= 30) {
        se += (f.position() - ballistic(t)).squaredNorm();
        raw += (zp - ballistic(t)).squaredNorm();
        ++count;
      }
    }
  }
  const double rms = std::sqrt(se / count / 2), rms_raw = std::sqrt(raw / count / 2);
  EXPECT_LT(rms, 0.5 * kp.position_sigma) << "filtered " << rms << " m, raw " << rms_raw << " m";
  EXPECT_NEAR(rms_raw, kp.position_sigma, 0.2 * kp.position_sigma);  // the noise is what it says
}

TEST(Kalman, DroppedObservationsAreBridgedByPrediction) {
  KalmanParams kp;
  kp.position_sigma = 0.002;
  ObjectFilter f(kp);
  for (int k = 0; k <= 10; ++k) f.update(0.01 * k, ballistic(0.01 * k), ballistic_v(0.01 * k));
  f.predict(0.25);  // 150 ms without observations
  // Exact inputs: the 150 ms prediction stays within a few σ of the truth.
  EXPECT_LT((f.position() - ballistic(0.25)).norm(), 0.01);
  EXPECT_GT(f.position_sigma().x(), 0.0);
}
