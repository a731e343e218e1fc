#include "limbwave/sim/rollout.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace limbwave::sim {

std::string target_out_of_play(const Scenario& s, const World& w, int i) {
  const Object& o = s.objects.at(static_cast<size_t>(i));
  const std::string who = "'" + o.name + "'";
  for (const ContactEvent& c : w.contacts())
    if (c.link < 0 && c.object == kGroundObject && c.target == i) return who + " hit the ground";
  const ObjectState st = w.object(i);
  if (st.position.y() < o.lost_below) return who + " fell below z = " + std::to_string(o.lost_below) + " m";
  if (st.position.norm() > s.world.workspace_radius) return who + " left the workspace";
  return "";
}

Scenario physics_future(const Scenario& s) {
  World w = World::objects_only(s);
  const size_t n = s.objects.size();
  std::vector<std::vector<Waypoint>> path(n);
  std::vector<double> lost(n, std::numeric_limits<double>::infinity());
  auto record = [&]() {
    for (size_t i = 0; i < n; ++i) {
      if (s.objects[i].motion.type != MotionType::dynamic) continue;
      const ObjectState st = w.object(static_cast<int>(i));
      Waypoint p{w.time(), st.position, st.angle};
      // Unwrapped, so that interpolating between two waypoints turns the short way.
      if (!path[i].empty()) p.angle = path[i].back().angle + wrap_angle(st.angle - path[i].back().angle);
      path[i].push_back(p);
    }
  };
  bool any_target = false;
  for (const Object& o : s.objects) any_target |= o.role == Role::target;
  record();
  const long total = std::lround(s.world.duration * s.world.physics_rate);
  for (long step = 0; step < total; ++step) {
    w.step();
    record();
    bool all_lost = any_target;
    for (size_t i = 0; i < n; ++i) {
      if (s.objects[i].role != Role::target) continue;
      if (!std::isfinite(lost[i]) && !target_out_of_play(s, w, static_cast<int>(i)).empty()) lost[i] = w.time();
      all_lost &= std::isfinite(lost[i]);
    }
    if (all_lost) break;
  }
  Scenario f = s;
  for (size_t i = 0; i < n; ++i) {
    Object& o = f.objects[i];
    if (o.role == Role::target) o.lost_at = lost[i];
    if (o.motion.type != MotionType::dynamic) continue;
    o.motion.type = MotionType::kinematic;
    o.motion.waypoints = std::move(path[i]);
    o.motion.angular_velocity = 0;
  }
  return f;
}

}  // namespace limbwave::sim
