// Prediction: where an object is at a future time, and what a controller knows of the objects
// from its observations. The single answer used by the planner, the kinematic checks, the
// pictures and every controller (GCM, potential fields, Python through the SDK): ballistic flight
// is the closed form (no drag, no bounces); noisy observations go through a Kalman filter per
// object (kalman.hpp); contacts between the objects themselves are object_contacts.hpp.
#pragma once

#include <map>
#include <vector>

#include "limbwave/kalman.hpp"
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

/// One object as a sensor reports it (the controller ABI's lw_object_obs, in the core's types).
struct ObjectObservation {
  int id = -1;            ///< index into the scene's objects
  bool visible = false;   ///< false: not seen this tick (dropped)
  Vec2 position{0, 0};    ///< m
  Vec2 velocity{0, 0};    ///< m/s
  double angle = 0;       ///< rad
  double angular_velocity = 0;  ///< rad/s
};

/// What a controller knows of every object of its scene from a stream of observations: a Kalman
/// filter per object (ballistic for dynamic bodies, constant velocity for kinematic ones) with the
/// scene's stated noise, observations taken `noise.latency` ago moved to the present, dropped ones
/// bridged by prediction from the last estimate. Exact observations (no noise) pass through
/// unchanged. Kinematic objects keep their observed velocity (a controller does not know their
/// script), fixed ones stay; an object never seen keeps the scene's own initial motion.
class ObjectTracker {
 public:
  explicit ObjectTracker(const Scenario& scene);
  /// Folds in what the observation of time t (s) says of one object.
  void observe(double t, const ObjectObservation& o);
  /// Every object of the scene, re-anchored at time t.
  std::vector<Object> objects(double t) const;

 private:
  struct Seen {
    double t;
    Vec2 p, v;
    double angle, omega;
  };
  std::vector<Object> scene_objects_;
  double gravity_ = 9.81, latency_ = 0;
  bool exact_ = true;
  std::vector<ObjectFilter> filters_;
  std::map<int, Seen> seen_;
};

}  // namespace limbwave
