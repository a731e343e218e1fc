// Where an object is at a future time: the single answer used by the planner, the kinematic
// checks and the pictures. Ballistic flight is the closed form (no drag, no bounces).
#pragma once

#include "limbwave/scenario.hpp"

namespace limbwave {

struct ObjectState {
  Vec2 position{0, 0};  ///< m
  double angle = 0;     ///< rad
  Vec2 velocity{0, 0};  ///< m/s
  double angular_velocity = 0;  ///< rad/s
};

/// State of `o` at time t (s) after the instant its Motion describes; gravity g (m/s², along −z).
ObjectState predict(const Object& o, double t, double g);

/// First time ≥ 0 at which the object's predicted centre falls below its `lost_below` height (s),
/// or +inf: the exact root for every motion type (ballistic, constant velocity, waypoint path);
/// `lost_at` when that comes first.
/// Only targets are lost (ExtendedObjects ignores it for obstacles).
double lost_time(const Object& o, double g);

/// The same object with its Motion re-anchored at time t0 (so predict(shifted, t) = predict(o, t0 + t)).
Object advance(const Object& o, double t0, double g);

}  // namespace limbwave
