// Physical validation of a decoded scenario (scenario_check.hpp): every problem reported at the
// value the file wrote, with what was expected.
#include "scenario_check.hpp"

#include "text.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <tuple>
#include <unordered_map>

#include "limbwave/gcm.hpp"
#include "limbwave/geometry2d.hpp"
#include "limbwave/prediction.hpp"
#include "limbwave/wave.hpp"

namespace limbwave::sim::scenario_src {

namespace {

using text::join;

constexpr double kAngleTol = 1e-12;  // rad: degrees converted to radians may round by an ulp

std::string range_deg(const JointLimits& j) {
  // Appended piecewise: GCC 12 warns (-Wrestrict, a known false positive) on "[" + std::string.
  std::string s = "[";
  s += fmt_deg(j.lo);
  s += ", ";
  s += fmt_deg(j.hi);
  s += "]";
  return s;
}

// The limb file's key for a per-segment value: the three named segments have their own keys (and
// the masses and torques one list), each finger its entry under limb.fingers.
std::string finger_key(int k, const char* field) { return "limb.fingers." + std::to_string(k - 3) + "." + field; }

void check_limb(const Scenario& s, Checker& c) {
  const LimbModel& m = s.limb;
  const int n = m.segments;
  const size_t before = c.count();
  const struct {
    const char* key;
    double value;
  } lengths[] = {{"upper_arm", m.upper_arm()}, {"forearm", m.forearm()}, {"radius", m.radius}};
  for (const auto& l : lengths)
    c.expect(l.value > 0, {std::string("limb.") + l.key, "limb"},
             std::string("limb.") + l.key + " must be > 0 m (got " + fmt(l.value) + ")");
  c.expect(m.length[2] >= 0 && (n == 2 || m.length[2] > 0), {"limb.hand", "limb"},
           "limb.hand must be > 0 m, or 0 for a limb without a hand (got " + fmt(m.length[2]) + ")");
  for (int k = 3; k < n; ++k)
    c.expect(m.length[k] > 0, {finger_key(k, "length"), "limb.fingers", "limb"},
             finger_key(k, "length") + " must be > 0 m (got " + fmt(m.length[k]) + ")");
  c.expect(m.shoulder().lo >= -kPi - kAngleTol && m.shoulder().hi <= kPi + kAngleTol && m.shoulder().lo < m.shoulder().hi,
           {"limb.shoulder_limits", "limb"},
           "limb.shoulder_limits must lie inside [-180, 180] deg with lo < hi (got " + range_deg(m.shoulder()) + ")");
  // Continuity only makes sense when the shoulder can actually go all the way round.
  c.expect(!m.shoulder_continuous || (m.shoulder().lo <= -kPi + kAngleTol && m.shoulder().hi >= kPi - kAngleTol),
           {"limb.shoulder_continuous", "limb.shoulder_limits", "limb"},
           "limb.shoulder_continuous needs limb.shoulder_limits [-180, 180] (got " + range_deg(m.shoulder()) + ")");
  c.expect(m.elbow().lo >= -kAngleTol && m.elbow().hi <= kPi + kAngleTol && m.elbow().lo < m.elbow().hi,
           {"limb.elbow_limits", "limb"},
           "limb.elbow_limits must lie inside [0, 180] deg with lo < hi (got " + range_deg(m.elbow()) + ")");
  // The joint at the base of each segment: its limits and initial angle keys.
  const auto limits_key = [](int k) -> std::string {
    return k == 0 ? "limb.shoulder_limits" : k == 1 ? "limb.elbow_limits" : k == 2 ? "limb.wrist_limits" : finger_key(k, "limits");
  };
  const auto initial_key = [](int k) -> std::string {
    return k == 0 ? "limb.initial.shoulder" : k == 1 ? "limb.initial.elbow" : k == 2 ? "limb.initial.wrist"
                                                                             : "limb.initial.fingers." + std::to_string(k - 3);
  };
  for (int k = 2; k < n; ++k) {
    const JointLimits& l = m.limits[k];
    c.expect(l.lo > -kPi && l.hi < kPi && l.lo <= l.hi, {limits_key(k), "limb"},
             limits_key(k) + " must lie inside (-180, 180) deg with lo <= hi (got " + range_deg(l) + ")");
    const std::string gk = k == 2 ? "limb.gamma0" : finger_key(k, "gamma0");
    c.expect(m.gamma0[k] > 0, {gk, "limb"}, gk + " must be > 0 m²/rad² (got " + fmt(m.gamma0[k]) + ")");
  }
  c.expect(m.c > 0, {"limb.wrist_speed", "limb"}, "limb.wrist_speed must be > 0 m/s (got " + fmt(m.c) + ")");
  for (int k = 0; k < n && k < s.initial.size(); ++k)
    c.expect(m.limits[k].contains(s.initial[k], kAngleTol), {initial_key(k), "limb.initial", "limb"},
             initial_key(k) + " = " + fmt_deg(s.initial[k]) + " deg is outside " + limits_key(k) + " " +
                 range_deg(m.limits[k]));
  const int base = std::min(n, 3);  // segments whose mass and torque are in the limb.mass / limb.torque_limit lists
  for (int k = 0; k < n; ++k) {
    const std::string mk = k < base ? "limb.mass" : finger_key(k, "mass");
    const std::string tk = k < base ? "limb.torque_limit" : finger_key(k, "torque_limit");
    const std::string count = std::to_string(base) + " entries: " + (base == 2 ? "upper arm, forearm" : "upper arm, forearm, hand");
    c.expect(m.mass[k] > 0, {mk, "limb"},
             std::isnan(m.mass[k]) ? mk + " needs " + count : mk + " must be > 0 kg for every segment (got " + fmt(m.mass[k]) + ")");
    c.expect(m.torque_limit[k] > 0, {tk, "limb"},
             std::isnan(m.torque_limit[k]) ? tk + " needs " + count
                                           : tk + " must be > 0 N·m for every joint (got " + fmt(m.torque_limit[k]) + ")");
  }
  c.expect(s.physics.joint_damping >= 0, {"limb.joint_damping", "limb"}, "limb.joint_damping must be >= 0 (got " + fmt(s.physics.joint_damping) + ")");
  c.expect(s.physics.kp > 0 && s.physics.kp <= 1, {"limb.motor_kp", "limb"},
           "limb.motor_kp is the fraction of the position error removed per physics step: it must lie in (0, 1] (got " + fmt(s.physics.kp) + ")");
  c.expect(s.physics.kd >= 0, {"limb.motor_kd", "limb"}, "limb.motor_kd must be >= 0 (got " + fmt(s.physics.kd) + ")");
  // LimbModel::check() is the model's own word; say it only if the rules above missed something.
  if (c.count() == before) {
    const std::string why = m.check();
    c.expect(why.empty(), {"limb"}, "limb: " + why);
  }
  if (c.count() == before) {
    const LimbPose pose = forward_kinematics(m, s.initial);
    for (int k = 0; k < n; ++k) {
      const auto seg = pose.segment(k);
      const double low = std::min(seg[0].y(), seg[1].y()) - m.radius;
      c.expect(low >= s.world.ground_z, {"limb.initial", "limb", "world.ground_z"},
               std::string("the limb's ") + segment_name(static_cast<Segment>(k)) + " reaches below world.ground_z = " +
                   fmt(s.world.ground_z) + " m at its initial pose (down to z = " + fmt(low) + " m)");
    }
  }
}

constexpr int kMaxSteps = std::numeric_limits<int>::max() - 1;  // steps of a trial (run_trial counts in int)

void check_world(const World& w, Checker& c) {
  c.expect(w.duration > 0, {"world.duration", "world"}, "world.duration must be > 0 s (got " + fmt(w.duration) + ")");
  c.expect(w.physics_rate > 0, {"world.physics_rate", "world"}, "world.physics_rate must be > 0 Hz (got " + fmt(w.physics_rate) + ")");
  c.expect(w.control_rate > 0, {"world.control_rate", "world"}, "world.control_rate must be > 0 Hz (got " + fmt(w.control_rate) + ")");
  if (w.physics_rate > 0 && w.control_rate > 0) {
    const double ratio = w.physics_rate / w.control_rate;
    c.expect(ratio >= 1 - 1e-9 && std::abs(ratio - std::round(ratio)) <= 1e-9 * ratio, {"world.control_rate", "world"},
             "world.control_rate = " + fmt(w.control_rate) + " Hz must divide world.physics_rate = " + fmt(w.physics_rate) +
                 " Hz (a whole number of physics steps per control step; the ratio is " + fmt(ratio) + ")");
  }
  c.expect(w.workspace_radius > 0, {"world.workspace_radius", "world"},
           "world.workspace_radius must be > 0 m (got " + fmt(w.workspace_radius) + ")");
  // A trial counts its physics steps in an int: a longer one would wrap to a trial of no steps.
  const double steps = w.duration * w.physics_rate;
  c.expect(!(steps > kMaxSteps), {"world.duration", "world.physics_rate", "world"},
           "world.duration x world.physics_rate = " + fmt(steps) + " physics steps, more than the " +
               std::to_string(kMaxSteps) + " a trial can count (shorten world.duration or lower world.physics_rate)");
}

// Convex, counter-clockwise and winding once: every turn is left and the turns add up to 360°.
std::string polygon_problem(const std::vector<Vec2>& v) {
  if (v.size() < 3) return "needs at least 3 vertices (got " + std::to_string(v.size()) + ")";
  double turning = 0;
  const size_t n = v.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2 a = v[(i + 1) % n] - v[i], b = v[(i + 2) % n] - v[(i + 1) % n];
    const double cross = a.x() * b.y() - a.y() * b.x();
    if (a.norm() == 0) return "has two equal consecutive vertices (" + std::to_string(i) + " and " + std::to_string((i + 1) % n) + ")";
    if (cross <= 0) {
      return "must be convex and counter-clockwise, but turns " + std::string(cross < 0 ? "clockwise" : "by 0") +
             " at vertex " + std::to_string((i + 1) % n);
    }
    turning += std::atan2(cross, a.dot(b));
  }
  if (std::abs(turning - 2 * kPi) > 1e-6) return "winds around more than once (a star, not a convex polygon)";
  return {};
}

// Checks one object's own fields; returns whether its shape and motion are sound enough to place.
bool check_object(const Scenario& s, size_t i, const std::string& p, const std::string& label, Checker& c) {
  const Object& o = s.objects[i];
  const Shape& sh = o.shape;
  const size_t before = c.count();
  const auto pos = [&](const char* key, double v) {
    c.expect(v > 0, {p + ".shape." + key, p + ".shape", p}, label + ".shape." + key + " must be > 0 m (got " + fmt(v) + ")");
  };
  switch (sh.type) {
    case ShapeType::sphere: pos("radius", sh.radius); break;
    case ShapeType::capsule:
      pos("radius", sh.radius);
      pos("length", sh.length);
      break;
    case ShapeType::box:
      pos("size", std::min(sh.size.x(), sh.size.y()));
      pos("depth", sh.depth);
      break;
    case ShapeType::polygon: {
      const std::string why = polygon_problem(sh.vertices);
      c.expect(why.empty(), {p + ".shape.vertices", p + ".shape", p}, label + ".shape.vertices: the polygon " + why);
      pos("depth", sh.depth);
      break;
    }
  }
  if (o.motion.type == MotionType::dynamic)
    c.expect(o.mass > 0, {p + ".mass", p}, label + ".mass must be > 0 kg for a dynamic body (got " + fmt(o.mass) + ")");
  c.expect(o.restitution >= 0 && o.restitution <= 1, {p + ".restitution", p},
           label + ".restitution must lie in [0, 1] (got " + fmt(o.restitution) + ")");
  c.expect(o.friction >= 0, {p + ".friction", p}, label + ".friction must be >= 0 (got " + fmt(o.friction) + ")");
  const auto& w = o.motion.waypoints;
  if (o.motion.type == MotionType::kinematic && !w.empty()) {
    c.expect(w.size() >= 2, {p + ".motion.waypoints", p + ".motion"},
             label + ".motion.waypoints: a path needs at least 2 waypoints (use motion type static for a body that stays put)");
    c.expect(w.front().t >= 0, {p + ".motion.waypoints.0.t", p + ".motion.waypoints"},
             label + ".motion.waypoints: times must be >= 0 s (the first is " + fmt(w.front().t) + ")");
    for (size_t k = 1; k < w.size(); ++k) {
      const std::string wk = p + ".motion.waypoints." + std::to_string(k);
      c.expect(w[k].t > w[k - 1].t, {wk + ".t", wk, p + ".motion.waypoints"},
               label + ".motion.waypoints: times must increase strictly (waypoint " + std::to_string(k) + " has t = " +
                   fmt(w[k].t) + " s after t = " + fmt(w[k - 1].t) + " s)");
    }
  }
  return c.count() == before && c.decoded(p + ".shape") && c.decoded(p + ".motion");
}

// Where the object's start is written (for messages about its initial placement).
std::vector<std::string> start_paths(const std::string& p) {
  return {p + ".motion.position", p + ".motion.waypoints", p + ".motion", p};
}

// How far two placed shapes are apart (< 0: they overlap by that much; 0 for overlapping polygons,
// whose depth the geometry does not measure), m. A round shape is its core segment (a point for a
// sphere) grown by its radius.
double shape_gap(const PlacedShape& a, const PlacedShape& b) {
  const auto round = [](const PlacedShape& p) { return p.type == ShapeType::sphere || p.type == ShapeType::capsule; };
  const auto core = [](const PlacedShape& p) {
    return p.type == ShapeType::capsule ? std::pair(p.cap_a, p.cap_b) : std::pair(p.center, p.center);
  };
  if (round(a) && round(b)) {
    const auto [a0, a1] = core(a);
    const auto [b0, b1] = core(b);
    return segment_segment_distance(a0, a1, b0, b1) - a.radius - b.radius;
  }
  if (round(a) || round(b)) {
    const PlacedShape& r = round(a) ? a : b;
    const auto [r0, r1] = core(r);
    return segment_polygon_distance(r0, r1, (round(a) ? b : a).polygon) - r.radius;
  }
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0, n = a.polygon.size(); i < n; ++i)
    d = std::min(d, segment_polygon_distance(a.polygon[i], a.polygon[(i + 1) % n], b.polygon));
  return d;
}

struct Placed {
  size_t index;
  PlacedShape shape;
};

// Candidates of the overlap test: a uniform grid over the objects' boxes, its cells as wide as the
// median object (and at least 2^-20 of the scene's extent, so that a cell index fits in 21 bits);
// an object that would cover more than kMaxCells cells is on a list every query visits instead.
class OverlapGrid {
 public:
  explicit OverlapGrid(const std::vector<Placed>& placed) : p_(placed), seen_(placed.size(), kNone) {
    if (p_.empty()) return;
    std::vector<double> extent;
    Vec2 lo = p_[0].shape.box.lo, hi = p_[0].shape.box.hi;
    for (const Placed& q : p_) {
      extent.push_back((q.shape.box.hi - q.shape.box.lo).maxCoeff());
      lo = lo.cwiseMin(q.shape.box.lo);
      hi = hi.cwiseMax(q.shape.box.hi);
    }
    std::nth_element(extent.begin(), extent.begin() + static_cast<std::ptrdiff_t>(extent.size() / 2), extent.end());
    origin_ = lo;
    cell_ = std::max({extent[extent.size() / 2], (hi - lo).maxCoeff() / kAxisCells, 1e-12});
    for (size_t k = 0; k < p_.size(); ++k) {
      const auto [x0, y0, x1, y1] = range(k);
      if ((x1 - x0 + 1.0) * (y1 - y0 + 1.0) > kMaxCells) {
        big_.push_back(k);
        continue;
      }
      for (uint64_t x = x0; x <= x1; ++x)
        for (uint64_t y = y0; y <= y1; ++y) cells_[x << 32 | y].push_back(k);
    }
  }

  // Calls f(j) once for every other object j whose box may meet object k's, until f returns true;
  // returns whether it did.
  template <class F>
  bool any(size_t k, F&& f) {
    seen_[k] = k;
    const auto visit = [&](size_t j) {
      if (seen_[j] == k) return false;
      seen_[j] = k;
      return f(j);
    };
    for (size_t j : big_)
      if (visit(j)) return true;
    const auto [x0, y0, x1, y1] = range(k);
    if ((x1 - x0 + 1.0) * (y1 - y0 + 1.0) > kMaxCells) {  // a big one itself: every object
      for (size_t j = 0; j < p_.size(); ++j)
        if (visit(j)) return true;
      return false;
    }
    for (uint64_t x = x0; x <= x1; ++x)
      for (uint64_t y = y0; y <= y1; ++y)
        if (const auto it = cells_.find(x << 32 | y); it != cells_.end())
          for (size_t j : it->second)
            if (visit(j)) return true;
    return false;
  }

 private:
  static constexpr double kAxisCells = 1 << 20, kMaxCells = 64;
  static constexpr size_t kNone = std::numeric_limits<size_t>::max();
  // The cell index of a coordinate (NaN and overflow land on the edge cells: still correct, only slower).
  uint64_t index(double v, double o) const {
    const double u = std::floor((v - o) / cell_);
    return static_cast<uint64_t>(u >= 0 ? std::min(u, kAxisCells) : 0.0);
  }
  std::array<uint64_t, 4> range(size_t k) const {
    const Aabb2& b = p_[k].shape.box;
    return {index(b.lo.x(), origin_.x()), index(b.lo.y(), origin_.y()), index(b.hi.x(), origin_.x()),
            index(b.hi.y(), origin_.y())};
  }
  const std::vector<Placed>& p_;
  std::vector<size_t> seen_;  // per object: the last query that visited it
  Vec2 origin_{0, 0};
  double cell_ = 1;
  std::unordered_map<uint64_t, std::vector<size_t>> cells_;
  std::vector<size_t> big_;
};

// Objects that start inside each other: Bullet would throw them apart in the first steps (a ball
// inside a bar falls through it), which no scene means. Only a dynamic body is thrown (static and
// kinematic bodies are never pushed), so each dynamic body that starts inside another object gets
// one diagnostic, naming one object it is inside: a static or kinematic one, or an earlier dynamic
// one (of two dynamic bodies the later is named first, and pointed at). The search for a body
// stops at its first overlap, so bodies piled up at one point cost one short search each instead of
// a test and a diagnostic for each of the N²/2 pairs (2 000 of them took 13 s to validate).
void check_overlaps(const Scenario& s, const std::vector<Placed>& placed, Checker& c) {
  OverlapGrid grid(placed);
  const auto label = [&s](size_t i) { return "objects." + s.objects[i].name; };
  const auto dynamic = [&s](size_t i) { return s.objects[i].motion.type == MotionType::dynamic; };
  for (size_t k = 0; k < placed.size(); ++k) {
    const size_t mover = placed[k].index;
    if (!dynamic(mover)) continue;
    const PlacedShape& a = placed[k].shape;
    grid.any(k, [&](size_t j) {
      const size_t other = placed[j].index;
      if (dynamic(other) && other > mover) return false;  // that pair is the other's to report
      const PlacedShape& b = placed[j].shape;
      if (b.box.lo.x() > a.box.hi.x() || a.box.lo.x() > b.box.hi.x() || b.box.lo.y() > a.box.hi.y() ||
          a.box.lo.y() > b.box.hi.y())
        return false;
      const double gap = shape_gap(a, b);
      const auto round = [](const PlacedShape& p) { return p.type == ShapeType::sphere || p.type == ShapeType::capsule; };
      const bool polygons = !round(a) && !round(b);
      if (polygons ? gap > 0 : gap >= -1e-9) return false;
      c.expect(false, start_paths("objects." + std::to_string(mover)),
               label(mover) + " starts inside " + label(other) + (polygons ? "" : " (overlap " + fmt(-gap * 1000) + " mm)") +
                   ": the physics would throw them apart at the first step; move one of them");
      return true;
    });
  }
}

void check_objects(const Scenario& s, bool limb_ok, Checker& c) {
  std::vector<Placed> placed_all;
  std::map<std::string, size_t> names;
  bool roles_known = true;
  int targets = 0;
  const LimbPose pose = forward_kinematics(s.limb, s.initial);
  for (size_t i = 0; i < s.objects.size(); ++i) {
    const Object& o = s.objects[i];
    const std::string p = "objects." + std::to_string(i);
    const std::string label = "objects." + (o.name.empty() ? std::to_string(i) : o.name);
    if (c.decoded(p + ".name")) {
      const bool digits = !o.name.empty() && std::all_of(o.name.begin(), o.name.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
      c.expect(!o.name.empty() && !digits && o.name.find_first_of(".= \t") == std::string::npos, {p + ".name", p},
               label + ".name '" + o.name + "' must be non-empty, not all digits, and free of '.', '=' and spaces "
                       "(it names the object in --set paths)");
      if (const auto it = names.find(o.name); it != names.end())
        c.expect(false, {p + ".name", p},
                 "duplicate object name '" + o.name + "' (also object " + std::to_string(it->second) + ", line " +
                     std::to_string(c.at({"objects." + std::to_string(it->second) + ".name"}).line) + ")");
      else names[o.name] = i;
    }
    roles_known = roles_known && c.decoded(p + ".role");
    targets += o.role == Role::target;
    if (!check_object(s, i, p, label, c)) continue;

    const ObjectState st = predict(o, 0.0, s.world.gravity);
    const PlacedShape placed = place(o.shape, st);
    placed_all.push_back({i, placed});
    c.expect(placed.box.lo.y() >= s.world.ground_z, start_paths(p),
             label + " starts below the ground: its lowest point is at z = " + fmt(placed.box.lo.y()) +
                 " m, under world.ground_z = " + fmt(s.world.ground_z) + " m");
    if (o.role == Role::target)
      c.expect(!(st.position.y() < o.lost_below), {p + ".lost_below", p},
               label + " starts below its lost_below height (z = " + fmt(st.position.y()) + " m < " + fmt(o.lost_below) +
                   " m): it would be lost at once");
    if (!limb_ok) continue;
    std::vector<std::string> touching;
    double clearance = std::numeric_limits<double>::infinity();
    for (int k = 0; k < s.limb.segments; ++k) {
      const auto seg = pose.segment(k);
      const double gap = segment_shape_distance(seg[0], seg[1], placed) - s.limb.radius;
      clearance = std::min(clearance, gap);
      if (gap <= 0) touching.emplace_back(segment_name(static_cast<Segment>(k)));
    }
    c.expect(touching.empty(), start_paths(p),
             label + " starts inside the limb: at the initial pose it touches the " + join(touching, " and ") +
                 " (penetration " + fmt(-clearance * 1000) + " mm, capsule radius " + fmt(s.limb.radius * 1000) + " mm)");
  }
  check_overlaps(s, placed_all, c);
  if (roles_known)
    c.expect(targets > 0, {"objects", ""}, "no object has role target (a scenario needs at least one target)");
}

constexpr int kMaxThreads = kMaxPlannerThreads;
constexpr double kMaxLatticeBytes = 4.0 * (1u << 30);  // the planner's memory, for any scenario on any host

// The lattice's size and the wave's step: what the planner will allocate (the lattice, its
// workspace and the per-thread planes, about the bytes counted by GcmData::bytes), and the
// monotone bound on h (wave.hpp, max_monotone_h) above which u leaves [0, 1] and the fronts lie.
void check_lattice(const Scenario& s, Checker& c) {
  const PlannerSettings& p = s.planner;
  const bool h3 = p.space == Space::H3;
  if (h3 && (p.K < 2 || !(s.limb.wrist().width() > 0))) return;  // said above (or not a 3-segment limb)
  const double r = p.r ? p.r : default_r(p.space);
  const double nx = std::ceil((2 * r + 3) / 8) * 8, ny = 2 * r + 3, nz = h3 ? p.K + 2.0 : 1.0;
  const double plane = nx * ny, cells = plane * nz;
  const double bytes = cells * 60 + plane * (80 + 14.0 * std::max(1, p.threads));
  const auto gb = [](double b) {
    char t[32];
    std::snprintf(t, sizeof t, "%.1f GB", b / (1u << 30));
    return std::string(t);
  };
  c.expect(cells < 4294967296.0 && bytes <= kMaxLatticeBytes, {"planner.r", "planner.K", "planner"},
           "the lattice (r = " + fmt(r) + (h3 ? ", K = " + std::to_string(p.K) : std::string()) + ") has " + fmt(cells) +
               " cells and needs about " + gb(bytes) + " of memory, the limit is " + gb(kMaxLatticeBytes) +
               " (lower planner.r" + (h3 ? " or planner.K" : std::string()) + ")");
  if (!(p.d0 > 0 && p.h > 0)) return;
  double gamma = 0;
  if (h3) {
    const double cell = (s.limb.upper_arm() + s.limb.forearm()) / r, dalpha = s.limb.wrist().width() / p.K;
    gamma = cell * cell / (s.limb.wrist_gamma0() * dalpha * dalpha);  // Lattice::gamma()
  }
  const double h_max = max_monotone_h(p.stencil, p.d0, gamma, h3);
  c.expect(p.h <= h_max * (1 + 1e-12), {"planner.h", "planner"},
           "planner.h = " + fmt(p.h) + " is above the monotone bound 1/(d0 x sum of the stencil weights + 1) = " +
               fmt(h_max) + " (" + stencil_name(p.stencil) + " stencil, d0 = " + fmt(p.d0) +
               (h3 ? ", gamma = " + fmt(gamma) : std::string()) +
               "): the wave would leave [0, 1] and its fronts would arrive at the wrong times; use planner.h <= " + fmt(h_max));
}

void check_planner(const Scenario& s, bool limb_ok, Checker& c) {
  const PlannerSettings& p = s.planner;
  c.expect(p.r == 0 || p.r >= 2, {"planner.r", "planner"}, "planner.r must be >= 2 (or 0 for the default), got " + std::to_string(p.r));
  // The H2/H3 planner's wrist rules are for the 3-segment limb it plans for (the gcm controllers
  // refuse any other limb at the start of a trial, with the reason).
  const bool three = s.limb.segments == 3;
  if (three && p.space == Space::H3) {
    c.expect(p.K >= 2, {"planner.K", "planner"}, "planner.K must be >= 2 in the H3 space (got " + std::to_string(p.K) + ")");
    c.expect(s.limb.wrist().width() > 0, {"planner.space", "limb.wrist_limits", "planner"},
             "the H3 space needs a wrist range of positive width, but limb.wrist_limits is " + range_deg(s.limb.wrist()) +
                 " (use space H2 for a rigid wrist)");
  } else if (three) {
    c.expect(s.limb.wrist().contains(p.alpha_star, kAngleTol), {"planner.alpha_star", "planner.space", "planner"},
             "planner.alpha_star = " + fmt_deg(p.alpha_star) + " deg (the rigid wrist of H2) is outside limb.wrist_limits " +
                 range_deg(s.limb.wrist()));
  }
  c.expect(p.d0 > 0, {"planner.d0", "planner"}, "planner.d0 must be > 0 (got " + fmt(p.d0) + ")");
  c.expect(p.h > 0, {"planner.h", "planner"}, "planner.h must be > 0 (got " + fmt(p.h) + ")");
  c.expect(p.u_th > 0 && p.u_th < 1, {"planner.u_th", "planner"}, "planner.u_th must lie in (0, 1) (got " + fmt(p.u_th) + ")");
  c.expect(p.start_radius > 0, {"planner.start_radius", "planner"}, "planner.start_radius must be > 0 cells (got " + fmt(p.start_radius) + ")");
  c.expect(p.horizon >= 0, {"planner.horizon", "planner"}, "planner.horizon must be >= 0 s (0 = world duration; got " + fmt(p.horizon) + ")");
  c.expect(p.effort_weights.minCoeff() >= 0, {"planner.effort_weights", "planner"}, "planner.effort_weights must all be >= 0");
  c.expect(p.obstacle_margin >= 0, {"planner.obstacle_margin", "planner"}, "planner.obstacle_margin must be >= 0 m (got " + fmt(p.obstacle_margin) + ")");
  c.expect(p.time_slack >= 0, {"planner.time_slack", "planner"}, "planner.time_slack must be >= 0 s (got " + fmt(p.time_slack) + ")");
  c.expect(p.target_margin >= 0, {"planner.target_margin", "planner"}, "planner.target_margin must be >= 0 m (got " + fmt(p.target_margin) + ")");
  c.expect(p.threads >= 1 && p.threads <= kMaxThreads, {"planner.threads", "planner"},
           "planner.threads must lie in [1, " + std::to_string(kMaxThreads) + "] (got " + std::to_string(p.threads) +
               "; the planner's team splits one lattice, and more threads than that only wait on each other)");
  if (limb_ok && (p.r == 0 || p.r >= 2)) check_lattice(s, c);
  if (limb_ok && (p.r == 0 || p.r >= 2)) {
    const int r = p.r ? p.r : default_r(p.space);
    const double span = s.limb.upper_arm() + s.limb.forearm();
    const double cell = span / r;
    const int r_min = static_cast<int>(std::ceil(span / (8 * s.limb.radius) - 1e-9));
    c.expect(cell <= 8 * s.limb.radius * (1 + 1e-12), {"planner.r", "limb.radius", "planner"},
             "the lattice is too coarse for the limb: a cell is " + fmt(cell * 1000) + " mm ((upper_arm + forearm) / r with r = " +
                 std::to_string(r) + ") but may be at most 4 capsule diameters (8 x limb.radius = " +
                 fmt(8 * s.limb.radius * 1000) + " mm); use planner.r >= " + std::to_string(r_min));
  }
}

void check_noise(const ObservationNoise& n, double physics_rate, Checker& c) {
  c.expect(n.position_sigma >= 0, {"observation.position_sigma", "observation"}, "observation.position_sigma must be >= 0 m (got " + fmt(n.position_sigma) + ")");
  c.expect(n.velocity_sigma >= 0, {"observation.velocity_sigma", "observation"}, "observation.velocity_sigma must be >= 0 m/s (got " + fmt(n.velocity_sigma) + ")");
  c.expect(n.drop_probability >= 0 && n.drop_probability < 1, {"observation.drop_probability", "observation"},
           "observation.drop_probability must lie in [0, 1) (got " + fmt(n.drop_probability) + ")");
  c.expect(n.latency >= 0, {"observation.latency", "observation"}, "observation.latency must be >= 0 s (got " + fmt(n.latency) + ")");
  c.expect(!(n.latency * physics_rate > kMaxSteps), {"observation.latency", "observation"},
           "observation.latency = " + fmt(n.latency) + " s is more physics steps than a trial can count");
}

}  // namespace

void check_scenario(const Scenario& s, Checker& c) {
  const size_t before = c.count();
  check_limb(s, c);
  const bool limb_ok = c.count() == before && c.decoded("limb");
  check_world(s.world, c);
  check_objects(s, limb_ok, c);
  check_planner(s, limb_ok, c);
  check_noise(s.noise, s.world.physics_rate, c);
}

}  // namespace limbwave::sim::scenario_src
