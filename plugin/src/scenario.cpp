#include <algorithm>
#include <cmath>

#include "limbwave/scenario.hpp"

namespace limbwave {

const char* role_name(Role r) { return r == Role::target ? "target" : "obstacle"; }
const char* shape_name(ShapeType s) {
  switch (s) {
    case ShapeType::sphere: return "sphere";
    case ShapeType::box: return "box";
    case ShapeType::capsule: return "capsule";
    case ShapeType::polygon: return "polygon";
  }
  return "?";
}
const char* motion_name(MotionType m) {
  switch (m) {
    case MotionType::dynamic: return "dynamic";
    case MotionType::fixed: return "static";
    case MotionType::kinematic: return "kinematic";
  }
  return "?";
}
const char* space_name(Space s) {
  switch (s) {
    case Space::H2: return "H2";
    case Space::H3: return "H3";
    case Space::H4: return "H4";
    case Space::H5: return "H5";
  }
  return "?";
}
const char* stencil_name(StencilKind s) { return s == StencilKind::compact ? "compact" : "isotropic"; }
const char* policy_name(TargetPolicy p) {
  switch (p) {
    case TargetPolicy::earliest: return "earliest";
    case TargetPolicy::kick_angle: return "kick_angle";
    case TargetPolicy::least_effort: return "least_effort";
  }
  return "?";
}

const char* plan_mode_name(PlanMode m) { return m == PlanMode::paper ? "paper" : "extended"; }

int default_r(Space s) {
  switch (s) {
    case Space::H2: return 100;
    case Space::H3: return 64;
    default: return 48;
  }
}

double Shape::bounding_radius() const {
  switch (type) {
    case ShapeType::sphere: return radius;
    case ShapeType::box: return 0.5 * size.norm();
    case ShapeType::capsule: return 0.5 * length + radius;
    case ShapeType::polygon: {
      double r = 0;
      for (const Vec2& v : vertices) r = std::max(r, v.norm());
      return r;
    }
  }
  return 0;
}

int Scenario::first_target() const {
  for (size_t i = 0; i < objects.size(); ++i)
    if (objects[i].role == Role::target) return static_cast<int>(i);
  return -1;
}

}  // namespace limbwave
