#include "limbwave/prediction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace limbwave {

ObjectState predict(const Object& o, double t, double g) {
  const Motion& m = o.motion;
  ObjectState s;
  switch (m.type) {
    case MotionType::fixed:
      s.position = m.position;
      s.angle = m.angle;
      break;
    case MotionType::dynamic:
      s.position = m.position + m.velocity * t + Vec2(0, -0.5 * g * t * t);
      s.velocity = m.velocity + Vec2(0, -g * t);
      s.angle = m.angle;  // spheres: orientation is irrelevant; others are not spun by the planner
      break;
    case MotionType::kinematic:
      if (m.waypoints.empty()) {
        s.position = m.position + m.velocity * t;
        s.velocity = m.velocity;
        s.angle = m.angle + m.angular_velocity * t;
        s.angular_velocity = m.angular_velocity;
      } else {
        const auto& w = m.waypoints;
        if (t <= w.front().t) {
          s.position = w.front().position;
          s.angle = w.front().angle;
        } else if (t >= w.back().t) {
          s.position = w.back().position;
          s.angle = w.back().angle;
        } else {
          // First waypoint at or after t (a rollout path has one per physics step).
          const size_t i = static_cast<size_t>(
              std::lower_bound(w.begin(), w.end(), t, [](const Waypoint& p, double v) { return p.t < v; }) - w.begin());
          const double dt = w[i].t - w[i - 1].t;
          const double a = (t - w[i - 1].t) / dt;
          s.position = (1 - a) * w[i - 1].position + a * w[i].position;
          s.angle = (1 - a) * w[i - 1].angle + a * w[i].angle;
          s.velocity = (w[i].position - w[i - 1].position) / dt;
          s.angular_velocity = (w[i].angle - w[i - 1].angle) / dt;
        }
      }
      break;
  }
  return s;
}

namespace {

double height_loss_time(const Object& o, double g) {
  const Motion& m = o.motion;
  if (!std::isfinite(o.lost_below)) return std::numeric_limits<double>::infinity();
  // Height above the loss line now (for a waypoint path, where the path is at t = 0, not
  // m.position, which the waypoints override).
  const double z0 = predict(o, 0.0, g).position.y() - o.lost_below;
  if (z0 < 0) return 0.0;
  if (m.type != MotionType::dynamic) {
    // Scripted bodies are lost when their predicted centre crosses the line.
    if (m.waypoints.empty()) {
      if (m.velocity.y() >= 0) return std::numeric_limits<double>::infinity();
      return z0 / -m.velocity.y();
    }
    // The path is linear between waypoints and rests at the last one: the first piece (from t = 0
    // on) that ends below the line crosses it, at the root of its linear height. (Stepping at 1 ms
    // answered late and missed crossings after the last step.)
    double ta = 0, za = z0;
    for (const Waypoint& w : m.waypoints) {
      if (w.t <= ta) continue;
      const double zb = w.position.y() - o.lost_below;
      if (zb < 0) return ta + (w.t - ta) * za / (za - zb);
      ta = w.t;
      za = zb;
    }
    return std::numeric_limits<double>::infinity();
  }
  // z(t) = z0 + vz t − g t²/2 = 0, the later root.
  const double vz = m.velocity.y();
  if (g <= 0) return vz >= 0 ? std::numeric_limits<double>::infinity() : z0 / -vz;
  return (vz + std::sqrt(vz * vz + 2 * g * z0)) / g;
}

}  // namespace

double lost_time(const Object& o, double g) { return std::max(0.0, std::min(o.lost_at, height_loss_time(o, g))); }

Object advance(const Object& o, double t0, double g) {
  Object r = o;
  const ObjectState s = predict(o, t0, g);
  r.lost_at = o.lost_at - t0;
  if (o.motion.type == MotionType::kinematic && !o.motion.waypoints.empty()) {
    for (Waypoint& w : r.motion.waypoints) w.t -= t0;
  }
  r.motion.position = s.position;
  r.motion.angle = s.angle;
  if (o.motion.type != MotionType::fixed) r.motion.velocity = s.velocity;
  if (o.motion.type == MotionType::kinematic && o.motion.waypoints.empty())
    r.motion.angular_velocity = s.angular_velocity;
  return r;
}

ObjectTracker::ObjectTracker(const Scenario& scene)
    : scene_objects_(scene.objects),
      gravity_(scene.world.gravity),
      latency_(scene.noise.latency),
      exact_(scene.noise.position_sigma == 0 && scene.noise.velocity_sigma == 0) {
  for (const Object& o : scene.objects) {
    KalmanParams fp;
    fp.gravity = o.motion.type == MotionType::dynamic ? scene.world.gravity : 0.0;
    fp.position_sigma = scene.noise.position_sigma;
    fp.velocity_sigma = scene.noise.velocity_sigma;
    filters_.emplace_back(fp);
  }
}

void ObjectTracker::observe(double t, const ObjectObservation& o) {
  if (o.id < 0 || o.id >= static_cast<int>(filters_.size()) || !o.visible) return;
  const double t_meas = t - latency_;
  if (exact_) {
    seen_[o.id] = {t_meas, o.position, o.velocity, o.angle, o.angular_velocity};
  } else {
    ObjectFilter& f = filters_[static_cast<size_t>(o.id)];
    f.update(t_meas, o.position, o.velocity);
    seen_[o.id] = {t_meas, f.position(), f.velocity(), o.angle, o.angular_velocity};
  }
}

std::vector<Object> ObjectTracker::objects(double t) const {
  std::vector<Object> out;
  out.reserve(scene_objects_.size());
  for (size_t i = 0; i < scene_objects_.size(); ++i) {
    const Object& base = scene_objects_[i];
    const auto it = seen_.find(static_cast<int>(i));
    if (it == seen_.end()) {
      out.push_back(advance(base, t, gravity_));
      continue;
    }
    const Seen& s = it->second;
    Object x = base;
    x.motion.waypoints.clear();
    x.motion.position = s.p;
    x.motion.angle = s.angle;
    x.motion.velocity = base.motion.type == MotionType::fixed ? Vec2::Zero() : s.v;
    x.motion.angular_velocity = base.motion.type == MotionType::kinematic ? s.omega : 0.0;
    out.push_back(advance(x, t - s.t, gravity_));
  }
  return out;
}

}  // namespace limbwave
