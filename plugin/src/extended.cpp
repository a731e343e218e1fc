#include "limbwave/extended.hpp"

#include <fcl/narrowphase/collision.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/sphere.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace limbwave {

const char* cell_class_name(CellClass c) {
  switch (c) {
    case CellClass::free: return "free";
    case CellClass::target: return "target";
    case CellClass::obstacle: return "obstacle";
  }
  return "?";
}

namespace {

// Rotation by a counter-clockwise angle in the x–z plane (x right, z up) = about −y.
Eigen::Matrix3d plane_rotation(double angle) {
  return Eigen::AngleAxisd(angle, -Eigen::Vector3d::UnitY()).toRotationMatrix();
}

fcl::Transform3d pose3(const Vec2& p, double angle) {
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() = plane_rotation(angle);
  tf.translation() = Eigen::Vector3d(p.x(), 0.0, p.y());
  return tf;
}

// A capsule (FCL: axis along local z) covering the segment [a, b].
fcl::Transform3d segment_pose(const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  // plane_rotation(φ) maps local z to (−sin φ, cos φ) in (x, z); we want it along d.
  const double phi = std::atan2(-d.x(), d.y());
  return pose3(0.5 * (a + b), phi);
}

std::shared_ptr<fcl::CollisionGeometryd> make_geometry(const Shape& s) {
  switch (s.type) {
    case ShapeType::sphere: return std::make_shared<fcl::Sphered>(s.radius);
    case ShapeType::box: return std::make_shared<fcl::Boxd>(s.size.x(), s.depth, s.size.y());
    case ShapeType::capsule: return std::make_shared<fcl::Capsuled>(s.radius, s.length);
    case ShapeType::polygon: {
      // Prism: front face at y = −depth/2 (outward −y, seen counter-clockwise from the viewer at
      // −y), back face at +depth/2 (reversed), one quad per edge.
      const int n = static_cast<int>(s.vertices.size());
      auto verts = std::make_shared<std::vector<Eigen::Vector3d>>();
      for (const Vec2& v : s.vertices) verts->emplace_back(v.x(), -0.5 * s.depth, v.y());
      for (const Vec2& v : s.vertices) verts->emplace_back(v.x(), 0.5 * s.depth, v.y());
      auto faces = std::make_shared<std::vector<int>>();
      faces->push_back(n);
      for (int i = 0; i < n; ++i) faces->push_back(i);
      faces->push_back(n);
      for (int i = n - 1; i >= 0; --i) faces->push_back(n + i);
      for (int i = 0; i < n; ++i) {
        const int j = (i + 1) % n;
        faces->insert(faces->end(), {4, i, n + i, n + j, j});
      }
      return std::make_shared<fcl::Convexd>(verts, n + 2, faces);
    }
  }
  return nullptr;
}

}  // namespace

struct ExtendedObjects::Posed {
  bool present = false;
  double slack = 0;   // speed × time_slack, m
  double vbound = 0;  // bound on the speed of every point of the object over [t, t + kClearAhead], m/s
  PlacedShape shape;
  Aabb2 cull;  // shape bounds inflated by the largest limb radius used against it
  std::shared_ptr<fcl::CollisionGeometryd> geom;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
};

// FCL capsules of the segments at the two radii (against obstacles / against targets).
struct ExtendedObjects::FclLimb {
  std::shared_ptr<fcl::Capsuled> cap[2][kMaxSegments];  // [role: 0 obstacle-radius, 1 target-radius]
};

ExtendedObjects::ExtendedObjects(const LimbModel& model, std::vector<Object> objects, double g,
                                 ExtendedOptions opt)
    : model_(model), objects_(std::move(objects)), g_(g), opt_(opt) {
  posed_.resize(objects_.size());
  lost_.resize(objects_.size());
  for (size_t i = 0; i < objects_.size(); ++i) {
    posed_[i].geom = make_geometry(objects_[i].shape);
    // Only targets are lost (Object::lost_below); an obstacle stays an obstacle wherever it falls.
    lost_[i] = objects_[i].role == Role::target ? lost_time(objects_[i], g_) : std::numeric_limits<double>::infinity();
  }
  // Speed bounds of kinematic paths (|v| + |ω|·r of the fastest waypoint leg); ballistic bodies get
  // theirs in set_time (their speed grows with time); fixed ones do not move.
  vconst_.assign(objects_.size(), 0.0);
  for (size_t i = 0; i < objects_.size(); ++i) {
    const Motion& m = objects_[i].motion;
    const double R = objects_[i].shape.bounding_radius();
    if (m.type != MotionType::kinematic) continue;
    if (m.waypoints.empty()) {
      vconst_[i] = m.velocity.norm() + std::abs(m.angular_velocity) * R;
      continue;
    }
    for (size_t k = 1; k < m.waypoints.size(); ++k) {
      const double dt = m.waypoints[k].t - m.waypoints[k - 1].t;
      const double d = (m.waypoints[k].position - m.waypoints[k - 1].position).norm() +
                       std::abs(m.waypoints[k].angle - m.waypoints[k - 1].angle) * R;
      vconst_[i] = std::max(vconst_[i], dt > 0 ? d / dt : (d > 0 ? std::numeric_limits<double>::infinity() : 0.0));
    }
  }
  fcl_limb_ = std::make_unique<FclLimb>();
  for (int s = 0; s < model_.segments; ++s) {
    fcl_limb_->cap[0][s] = std::make_shared<fcl::Capsuled>(limb_radius(Segment(s), Role::obstacle), model_.length[s]);
    fcl_limb_->cap[1][s] = std::make_shared<fcl::Capsuled>(limb_radius(Segment(s), Role::target), model_.length[s]);
  }
  set_time(0.0);
}

ExtendedObjects::~ExtendedObjects() = default;

double ExtendedObjects::limb_radius(Segment s, Role r) const {
  // The hand (and its fingers) reaching for a target may be inflated by target_margin; every other
  // pair keeps the obstacle margin (a target is an obstacle for the upper arm and forearm).
  if (r == Role::target && s >= Segment::hand) return model_.radius + opt_.target_margin;
  return model_.radius + opt_.obstacle_margin;
}

void ExtendedObjects::set_time(double t) {
  t_ = t;
  const double pad = model_.radius + std::max(opt_.obstacle_margin, opt_.target_margin);
  for (size_t i = 0; i < objects_.size(); ++i) {
    Posed& p = posed_[i];
    p.present = t < lost_[i];
    if (!p.present) continue;
    const ObjectState st = predict(objects_[i], t, g_);
    place_into(objects_[i].shape, st, p.shape);
    // Rotation counts too: the fastest point of a spinning body moves at |v| + |ω|·r.
    p.slack = opt_.time_slack * (st.velocity.norm() + std::abs(st.angular_velocity) * objects_[i].shape.bounding_radius());
    p.cull = p.shape.box.inflated(pad + p.slack);
    p.tf = pose3(st.position, st.angle);
    p.vbound = objects_[i].motion.type == MotionType::dynamic
                   ? objects_[i].motion.velocity.norm() + std::abs(g_) * (std::max(t, 0.0) + kClearAhead)
                   : vconst_[i];
  }
}

double ExtendedObjects::clear_until(const Aabb2& arm_box) const {
  // Every point of object i moves at most vb·Δ in Δ ≤ kClearAhead, so its bounds at t + Δ lie
  // within its bounds now inflated by vb·Δ, and its speed allowance is at most time_slack·vb. With
  // the box-to-box distance d now, the condition of hand_may_touch() and the bounds cull of
  // arm_touch() both fail while d − vb·Δ > pad + time_slack·vb (pad: the hand's reach plus the
  // largest inflated radius, which also covers the upper arm and forearm).
  constexpr double kEps = 1e-9;  // m: keeps the bound strict under rounding
  const double pad = hand_reach() + kEps;
  if (opt_.ground_z > -std::numeric_limits<double>::infinity() && arm_box.lo.y() - pad <= opt_.ground_z) return t_;
  double ahead = kClearAhead;
  for (size_t i = 0; i < posed_.size(); ++i) {
    const Posed& p = posed_[i];
    if (!p.present) continue;
    const Vec2 gap = (p.shape.box.lo - arm_box.hi).cwiseMax(arm_box.lo - p.shape.box.hi).cwiseMax(Vec2::Zero());
    const double room = gap.norm() - pad - opt_.time_slack * p.vbound;
    if (room <= 0) return t_;
    if (p.vbound > 0) ahead = std::min(ahead, room / p.vbound);
  }
  return t_ + ahead;
}

bool ExtendedObjects::present(int i) const { return posed_[i].present; }
const PlacedShape& ExtendedObjects::placed(int i) const { return posed_[i].shape; }

bool ExtendedObjects::target_ahead() const {
  for (size_t i = 0; i < objects_.size(); ++i)
    if (objects_[i].role == Role::target && t_ < lost_[i]) return true;
  return false;
}

bool ExtendedObjects::any_present() const {
  return std::any_of(posed_.begin(), posed_.end(), [](const Posed& p) { return p.present; });
}

bool ExtendedObjects::touching(const Vec2& a, const Vec2& b, Segment s, int obj, double radius) const {
  const Posed& p = posed_[obj];
  if (opt_.narrowphase == Narrowphase::fast) {
    const bool hand_on_target = s >= Segment::hand && objects_[obj].role == Role::target;
    return segment_shape_distance(a, b, p.shape) <= radius + (hand_on_target ? 0.0 : p.slack);
  }
  // The capsule radius is fixed per (role, segment) and matches limb_radius().
  const int role = (objects_[obj].role == Role::target && s >= Segment::hand) ? 1 : 0;
  const fcl::CollisionGeometryd* cap = fcl_limb_->cap[role][static_cast<int>(s)].get();
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  return fcl::collide(cap, segment_pose(a, b), p.geom.get(), p.tf, req, res) > 0;
}

static Aabb2 segment_box(const Vec2& a, const Vec2& b) { return {a.cwiseMin(b), a.cwiseMax(b)}; }

Touch ExtendedObjects::classify(const LimbPose& lp) const {
  // The arm part first (any touch there is forbidden), then the hand; the planner caches the arm
  // part per wrist position because it does not depend on α.
  const int arm = arm_touch(lp.elbow, lp.wrist);
  if (arm != -1) return {CellClass::obstacle, arm};
  return lp.segments == 3 ? hand_touch(lp.wrist, lp.tip) : distal_touch(lp);
}

Touch ExtendedObjects::distal_touch(const LimbPose& lp) const {
  // hand_touch() for every segment beyond the wrist: an obstacle on any of them (or the ground
  // under any) decides, else the first target that one of them touches.
  const int n = lp.segments;
  if (n <= 2) return {};
  if (opt_.ground_z > -std::numeric_limits<double>::infinity()) {
    double low = lp.point[2].y();
    for (int k = 3; k <= n; ++k) low = std::min(low, lp.point[static_cast<size_t>(k)].y());
    if (low - model_.radius - opt_.obstacle_margin <= opt_.ground_z) return {CellClass::obstacle, kGroundObject};
  }
  Touch out;
  for (size_t i = 0; i < posed_.size(); ++i) {
    const Posed& p = posed_[i];
    if (!p.present) continue;
    const Role role = objects_[i].role;
    for (int k = 2; k < n; ++k) {
      const Segment seg = static_cast<Segment>(k);
      const Vec2 &a = lp.point[static_cast<size_t>(k)], &b = lp.point[static_cast<size_t>(k + 1)];
      const double rad = limb_radius(seg, role);
      if (!p.shape.box.inflated(rad + (role == Role::target ? 0.0 : p.slack)).overlaps(segment_box(a, b))) continue;
      if (!touching(a, b, seg, static_cast<int>(i), rad)) continue;
      if (role == Role::obstacle) return {CellClass::obstacle, static_cast<int>(i)};
      if (out.cls == CellClass::free) out = {CellClass::target, static_cast<int>(i)};
    }
  }
  return out;
}

int ExtendedObjects::arm_touch(const Vec2& elbow, const Vec2& wrist) const {
  const Vec2 sh(0, 0);
  if (opt_.ground_z > -std::numeric_limits<double>::infinity() &&
      std::min({0.0, elbow.y(), wrist.y()}) - model_.radius - opt_.obstacle_margin <= opt_.ground_z)
    return kGroundObject;
  const Aabb2 b0 = segment_box(sh, elbow), b1 = segment_box(elbow, wrist);
  const double rad = model_.radius + opt_.obstacle_margin;
  for (size_t i = 0; i < posed_.size(); ++i) {
    const Posed& p = posed_[i];
    if (!p.present) continue;
    const Aabb2 ob = p.shape.box.inflated(rad + p.slack);
    if (ob.overlaps(b0) && touching(sh, elbow, Segment::upper_arm, static_cast<int>(i), rad)) return static_cast<int>(i);
    if (ob.overlaps(b1) && touching(elbow, wrist, Segment::forearm, static_cast<int>(i), rad)) return static_cast<int>(i);
  }
  return -1;
}

double ExtendedObjects::hand_reach() const {
  // Everything beyond the wrist (the hand, and its fingers) reaches at most its length from it.
  return model_.distal_length() + model_.radius + std::max(opt_.obstacle_margin, opt_.target_margin);
}

bool ExtendedObjects::hand_may_touch(const Vec2& wrist) const {
  const double pad = hand_reach();
  if (opt_.ground_z > -std::numeric_limits<double>::infinity() && wrist.y() - pad <= opt_.ground_z) return true;
  for (size_t i = 0; i < posed_.size(); ++i) {
    const Posed& p = posed_[i];
    if (!p.present) continue;
    // Distance from the wrist to the shape's bounding box, against the hand's reach.
    const Vec2 d = (p.shape.box.lo - wrist).cwiseMax(wrist - p.shape.box.hi).cwiseMax(Vec2::Zero());
    if (d.squaredNorm() <= (pad + p.slack) * (pad + p.slack)) return true;
  }
  return false;
}

Touch ExtendedObjects::hand_touch(const Vec2& wrist, const Vec2& tip) const {
  Touch out;
  if (opt_.ground_z > -std::numeric_limits<double>::infinity() &&
      std::min(wrist.y(), tip.y()) - model_.radius - opt_.obstacle_margin <= opt_.ground_z)
    return {CellClass::obstacle, kGroundObject};
  const Aabb2 hb = segment_box(wrist, tip);
  for (size_t i = 0; i < posed_.size(); ++i) {
    const Posed& p = posed_[i];
    if (!p.present) continue;
    const Role role = objects_[i].role;
    const double rad = limb_radius(Segment::hand, role);
    if (!p.shape.box.inflated(rad + (role == Role::target ? 0.0 : p.slack)).overlaps(hb)) continue;
    if (!touching(wrist, tip, Segment::hand, static_cast<int>(i), rad)) continue;
    if (role == Role::obstacle) return {CellClass::obstacle, static_cast<int>(i)};
    if (out.cls == CellClass::free) out = {CellClass::target, static_cast<int>(i)};
  }
  return out;
}

std::vector<SegmentTouch> ExtendedObjects::touches(const LimbPose& lp) const {
  const auto& pts = lp.point;
  std::vector<SegmentTouch> v;
  for (size_t i = 0; i < posed_.size(); ++i) {
    if (!posed_[i].present) continue;
    for (int s = 0; s < lp.segments; ++s)
      if (touching(pts[s], pts[s + 1], Segment(s), static_cast<int>(i), limb_radius(Segment(s), objects_[i].role)))
        v.push_back({static_cast<int>(i), Segment(s)});
  }
  return v;
}

double ExtendedObjects::clearance(const LimbPose& lp) const {
  const auto& pts = lp.point;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < posed_.size(); ++i) {
    if (!posed_[i].present) continue;
    const bool target = objects_[i].role == Role::target;
    for (int s = 0; s < lp.segments; ++s) {
      if (target && s >= static_cast<int>(Segment::hand)) continue;
      const double d = segment_shape_distance(pts[s], pts[s + 1], posed_[i].shape) - model_.radius - posed_[i].slack;
      best = std::min(best, std::max(0.0, d));
    }
  }
  return best;
}

void rasterise(const Lattice& lat, ExtendedObjects& ext, double t, std::vector<uint8_t>& cls,
               std::vector<int16_t>& obj) {
  ext.set_time(t);
  cls.assign(lat.size(), 0);
  obj.assign(lat.size(), -1);
  const auto& open = lat.open();
  for (size_t idx = 0; idx < lat.size(); ++idx) {
    if (!open[idx]) continue;
    const Touch tch = ext.classify(lat.pose(idx));
    cls[idx] = static_cast<uint8_t>(tch.cls);
    obj[idx] = static_cast<int16_t>(tch.object);
  }
}

}  // namespace limbwave
