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

StepVerdict judge_step(const Scenario& s, const World& w) {
  StepVerdict v;
  const ContactEvent* caught = nullptr;
  const ContactEvent* forbidden = nullptr;
  for (const ContactEvent& c : w.contacts()) {
    if (c.link < 0) continue;  // target–ground: a loss, judged below
    const bool tgt = c.object >= 0 && s.objects[static_cast<size_t>(c.object)].role == Role::target;
    if (tgt && c.link >= static_cast<int>(Segment::hand)) {  // the hand, or a finger beyond it
      if (!caught) caught = &c;
    } else if (!forbidden) {
      forbidden = &c;
    }
  }
  if (forbidden || caught) {
    v.kind = forbidden ? StepVerdict::collided : StepVerdict::caught;
    v.contact = forbidden ? forbidden : caught;
    return v;
  }
  bool any_target = false, all_lost = true;
  for (size_t i = 0; i < s.objects.size(); ++i) {
    if (s.objects[i].role != Role::target) continue;
    any_target = true;
    const std::string why = target_out_of_play(s, w, static_cast<int>(i));
    if (why.empty()) all_lost = false;
    else v.lost_why = why;
  }
  if (any_target && all_lost) v.kind = StepVerdict::missed;
  else v.lost_why.clear();
  return v;
}

lw_rollout_result play_commands(const Scenario& s, bool rigid, double wrist_angle, const CommandLog& past, const CommandLog& future) {
  World w(s, rigid, wrist_angle);
  const int per_ctrl = s.steps_per_control();
  const long total = std::lround(s.world.duration * s.world.physics_rate);
  lw_rollout_result r{LW_ROLLOUT_NONE, 0.0, -1, -1};
  for (size_t k = 0; k < past.q.size(); ++k) {
    w.set_joint_targets(past.q[k], past.qd[k]);
    for (int j = 0; j < per_ctrl; ++j) w.step();
  }
  for (size_t k = 0; w.steps() < total; ++k) {
    if (k < future.q.size()) w.set_joint_targets(future.q[k], future.qd[k]);
    else if (k == future.q.size() && k > 0) w.set_joint_targets(future.q.back(), JointVec::Zero(future.q.back().size()));
    for (int j = 0; j < per_ctrl && w.steps() < total; ++j) {
      w.step();
      if (!w.q().allFinite() || !w.qd().allFinite()) {
        r.time = w.time();
        return r;
      }
      const StepVerdict v = judge_step(s, w);
      if (v.kind == StepVerdict::none) continue;
      r.outcome = v.kind == StepVerdict::caught ? LW_ROLLOUT_CAUGHT : v.kind == StepVerdict::collided ? LW_ROLLOUT_COLLIDED : LW_ROLLOUT_MISSED;
      r.time = w.time();
      if (v.contact) {
        r.link = v.contact->link;
        r.object = v.contact->object;
      }
      return r;
    }
  }
  r.time = w.time();
  return r;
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
