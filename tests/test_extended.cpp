// Extended objects (extended.hpp) and the motion prediction behind them (prediction.hpp):
//   - the fast 2-D closed forms (geometry2d.hpp) agree with FCL on random limbs × shapes,
//   - the class rules (target / obstacle / ground / margins),
//   - images of shapes contain the images of their boundary points; sphere images are nested,
//   - rotating an object about the shoulder rotates its image,
//   - prediction, lost time, advance(), presence.
// The analytic point images (E1–E3) against this module are in test_analytic.cpp.
// Failure messages print the case as C++ statements to paste into a test.
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "limbwave/extended.hpp"
#include "limbwave/geometry2d.hpp"
#include "limbwave/lattice.hpp"
#include "limbwave/prediction.hpp"

using namespace limbwave;

// These tests are of the default 3-segment limb (upper arm, forearm, hand).
constexpr int kSegments = 3;

namespace {

constexpr double kG = 9.81;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- printing cases as C++ ----

std::string num(double v) {
  std::ostringstream o;
  if (std::isinf(v))
    o << (v > 0 ? "kInf" : "-kInf");
  else
    o << std::setprecision(17) << v;
  return o.str();
}
std::string show(const Vec2& v) {
  return "Vec2(" + num(v.x()) + ", " + num(v.y()) + ")";
}
std::string show(const JointVec& q) {
  return "JointVec(" + num(q[0]) + ", " + num(q[1]) + ", " + num(q[2]) + ")";
}
const char* shape_enum(ShapeType t) {
  switch (t) {
    case ShapeType::sphere:
      return "ShapeType::sphere";
    case ShapeType::box:
      return "ShapeType::box";
    case ShapeType::capsule:
      return "ShapeType::capsule";
    case ShapeType::polygon:
      return "ShapeType::polygon";
  }
  return "?";
}
const char* motion_enum(MotionType t) {
  switch (t) {
    case MotionType::dynamic:
      return "MotionType::dynamic";
    case MotionType::fixed:
      return "MotionType::fixed";
    case MotionType::kinematic:
      return "MotionType::kinematic";
  }
  return "?";
}
std::string show(const Object& o, const std::string& v) {
  std::ostringstream s;
  s << v << ".role = Role::" << role_name(o.role) << "; " << v
    << ".shape.type = " << shape_enum(o.shape.type) << "; ";
  switch (o.shape.type) {
    case ShapeType::sphere:
      s << v << ".shape.radius = " << num(o.shape.radius) << "; ";
      break;
    case ShapeType::box:
      s << v << ".shape.size = " << show(o.shape.size) << "; " << v
        << ".shape.depth = " << num(o.shape.depth) << "; ";
      break;
    case ShapeType::capsule:
      s << v << ".shape.radius = " << num(o.shape.radius) << "; " << v
        << ".shape.length = " << num(o.shape.length) << "; ";
      break;
    case ShapeType::polygon:
      s << v << ".shape.depth = " << num(o.shape.depth) << "; " << v << ".shape.vertices = {";
      for (size_t k = 0; k < o.shape.vertices.size(); ++k)
        s << (k ? ", " : "") << show(o.shape.vertices[k]);
      s << "}; ";
      break;
  }
  s << v << ".motion.type = " << motion_enum(o.motion.type) << "; " << v
    << ".motion.position = " << show(o.motion.position) << "; " << v
    << ".motion.angle = " << num(o.motion.angle) << "; ";
  if (o.motion.type != MotionType::fixed)
    s << v << ".motion.velocity = " << show(o.motion.velocity) << "; " << v
      << ".motion.angular_velocity = " << num(o.motion.angular_velocity) << "; ";
  if (std::isfinite(o.lost_below)) s << v << ".lost_below = " << num(o.lost_below) << "; ";
  return s.str();
}
std::string show(const ExtendedOptions& o) {
  std::string s = "ExtendedOptions opt; opt.obstacle_margin = " + num(o.obstacle_margin) +
                  "; opt.target_margin = " + num(o.target_margin) + ";";
  if (std::isfinite(o.ground_z)) s += " opt.ground_z = " + num(o.ground_z) + ";";
  return s;
}
// The whole case: limb, configuration, objects, options and time.
std::string show_case(const LimbModel& m, const JointVec& q, const std::vector<Object>& objs,
                      const ExtendedOptions& opt, double t) {
  std::ostringstream s;
  s << "\n  LimbModel m;  // radius " << num(m.radius)
    << (m.radius == LimbModel{}.radius ? " (default)" : "") << "\n  const JointVec q = " << show(q)
    << ";  const LimbPose lp = forward_kinematics(m, q);"
    << "\n  std::vector<Object> objs(" << objs.size() << ");";
  for (size_t i = 0; i < objs.size(); ++i)
    s << "\n  " << show(objs[i], "objs[" + std::to_string(i) + "]");
  s << "\n  " << show(opt) << "\n  ExtendedObjects ext(m, objs, 9.81, opt); ext.set_time(" << num(t)
    << ");";
  return s.str();
}
std::string show(const Touch& t) {
  return std::string("{") + cell_class_name(t.cls) + ", " + std::to_string(t.object) + "}";
}
std::string show(const std::vector<SegmentTouch>& v) {
  std::string s = "[";
  for (const SegmentTouch& t : v)
    s += " (" + std::to_string(t.object) + ", " + segment_name(t.segment) + ")";
  return s + " ]";
}
std::string show_cell(const Lattice& lat, size_t idx) {
  int i, j, k;
  lat.decompose(idx, i, j, k);
  std::ostringstream o;
  o << "cell (" << i << ", " << j << ", " << k << ") xh " << show(lat.xh(idx)) << " alpha "
    << num(lat.alpha(idx)) << " q " << show(lat.joints(idx));
  return o.str();
}

// ---- small builders ----

Object fixed_object(Role role, const Shape& shape, const Vec2& p, double angle = 0) {
  Object o;
  o.name = "o";
  o.role = role;
  o.shape = shape;
  o.motion.type = MotionType::fixed;
  o.motion.position = p;
  o.motion.angle = angle;
  return o;
}
Shape sphere(double r) {
  Shape s;
  s.type = ShapeType::sphere;
  s.radius = r;
  return s;
}
Shape box(double w, double h, double depth = 0.1) {
  Shape s;
  s.type = ShapeType::box;
  s.size = Vec2(w, h);
  s.depth = depth;
  return s;
}
Shape capsule(double r, double len) {
  Shape s;
  s.type = ShapeType::capsule;
  s.radius = r;
  s.length = len;
  return s;
}
Shape polygon(std::vector<Vec2> v, double depth = 0.1) {
  Shape s;
  s.type = ShapeType::polygon;
  s.vertices = std::move(v);
  s.depth = depth;
  return s;
}

// The documented radius of a limb segment against an object role (extended.hpp, ExtendedOptions):
// the obstacle margin inflates every segment against obstacles and the upper arm and forearm
// against targets; the target margin inflates the hand against targets only.
double threshold(const LimbModel& m, const ExtendedOptions& o, Segment s, Role r) {
  return m.radius + (r == Role::target && s == Segment::hand ? o.target_margin : o.obstacle_margin);
}

// Exact 2-D gap (distance minus threshold; ≤ 0 touches) of every (present object, segment).
std::vector<std::array<double, kSegments>> gaps(const LimbModel& m, const ExtendedObjects& ext,
                                                const LimbPose& lp) {
  std::vector<std::array<double, kSegments>> g(ext.objects().size());
  for (size_t i = 0; i < g.size(); ++i)
    for (int s = 0; s < kSegments; ++s) {
      if (!ext.present(static_cast<int>(i))) {
        g[i][s] = kInf;
        continue;
      }
      const auto ab = lp.segment(Segment(s));
      g[i][s] = segment_shape_distance(ab[0], ab[1], ext.placed(static_cast<int>(i))) -
                threshold(m, ext.options(), Segment(s), ext.objects()[i].role);
    }
  return g;
}

// The class rules restated from the gaps (extended.hpp): the first object touching the upper arm
// or forearm makes an obstacle; else the first obstacle touching the hand; else the first target
// touching the hand makes a target. (No ground here.)
Touch reference_class(const ExtendedObjects& ext,
                      const std::vector<std::array<double, kSegments>>& g) {
  for (size_t i = 0; i < g.size(); ++i)
    if (g[i][0] <= 0 || g[i][1] <= 0) return {CellClass::obstacle, static_cast<int>(i)};
  for (size_t i = 0; i < g.size(); ++i)
    if (ext.objects()[i].role == Role::obstacle && g[i][2] <= 0)
      return {CellClass::obstacle, static_cast<int>(i)};
  for (size_t i = 0; i < g.size(); ++i)
    if (ext.objects()[i].role == Role::target && g[i][2] <= 0)
      return {CellClass::target, static_cast<int>(i)};
  return {};
}

bool same(const Touch& a, const Touch& b) {
  return a.cls == b.cls && a.object == b.object;
}

// ---- random cases ----

struct Rng {
  std::mt19937_64 g;
  explicit Rng(uint64_t seed) : g(seed) {}
  double u(double a, double b) { return std::uniform_real_distribution<double>(a, b)(g); }
  int i(int a, int b) { return std::uniform_int_distribution<int>(a, b)(g); }
  bool coin(double p) { return u(0, 1) < p; }
};

Shape random_shape(Rng& rng, ShapeType t) {
  switch (t) {
    case ShapeType::sphere:
      return sphere(rng.u(0.003, 0.08));
    case ShapeType::box:
      return box(rng.u(0.003, 0.25), rng.u(0.003, 0.25), rng.u(0.002, 0.2));
    case ShapeType::capsule:
      return capsule(rng.u(0.002, 0.05), rng.u(0.001, 0.25));
    case ShapeType::polygon: {
      // Points on an ellipse at increasing angles are in convex position, counter-clockwise; the
      // ellipse is tilted and off the body origin so the body rotation moves the polygon.
      const int n = rng.i(3, 8);
      const double a = rng.u(0.01, 0.12), b = rng.u(0.005, 0.12), tilt = rng.u(-kPi, kPi);
      const Vec2 c(rng.u(-0.05, 0.05), rng.u(-0.05, 0.05));
      std::vector<double> pieces(n);
      double sum = 0;
      for (double& g : pieces) sum += (g = rng.u(0.3, 1.0));
      std::vector<Vec2> v;
      double ang = rng.u(-kPi, kPi);
      for (int k = 0; k < n; ++k) {
        const Vec2 e(a * std::cos(ang), b * std::sin(ang));
        v.push_back(c + Vec2(std::cos(tilt) * e.x() - std::sin(tilt) * e.y(),
                             std::sin(tilt) * e.x() + std::cos(tilt) * e.y()));
        ang += 2 * kPi * pieces[k] / sum;
      }
      return polygon(v, rng.u(0.002, 0.2));
    }
  }
  return {};
}

JointVec random_q(Rng& rng, const LimbModel& m) {
  // Braced lists evaluate left to right: shoulder, elbow, wrist draws in that order.
  return joints({rng.u(m.shoulder().lo, m.shoulder().hi), rng.u(m.elbow().lo, m.elbow().hi),
                 rng.u(m.wrist().lo, m.wrist().hi)});
}

Vec2 body_centroid(const Shape& s) {
  if (s.type != ShapeType::polygon) return Vec2::Zero();
  Vec2 c = Vec2::Zero();
  for (const Vec2& v : s.vertices) c += v;
  return c / static_cast<double>(s.vertices.size());
}
Vec2 rotate(double a, const Vec2& v) {
  return {std::cos(a) * v.x() - std::sin(a) * v.y(), std::sin(a) * v.x() + std::cos(a) * v.y()};
}

}  // namespace

// ---- 1. the fast path agrees with FCL ----

TEST(ExtendedFastVsFcl, ClassifyAndTouchesAgreeOnRandomCases) {
  // Tolerance: fcl::collide of a capsule with a box, capsule or convex prism runs libccd's MPR,
  // whose answer is only decided up to its tolerance, and sphere–capsule runs a closed form with
  // its own rounding; near the touching threshold the two paths may legitimately disagree. Cases
  // where any (object, segment) pair has an exact 2-D gap within 1e-6 m of the threshold (the
  // accuracy FCL's GJK/MPR answers are trusted to) are counted and not compared; everything else
  // must match exactly. To make that band meaningful a third of the objects are slid to within
  // 3e-7…1e-3 m of touching one segment, so the comparison is dense right outside the excluded
  // band. (Inside it FCL does differ: libccd's MPR misses some touches that penetrate by up to
  // ~8e-7 m, mostly capsule–capsule; the stats line reports how many and how deep.)
  const LimbModel m;
  Rng rng(20240917);
  constexpr int kCases = 20000;
  constexpr double kBand = 1e-6;
  int compared = 0, near_threshold = 0, near_differ = 0, nonfree = 0, targets = 0, slid = 0,
      within_1e5 = 0;
  int by_shape[4] = {0, 0, 0, 0};
  double closest_compared = kInf;  // smallest |gap| among the compared cases
  double widest_differ = 0;        // largest |gap| of a case where the paths differ
  for (int c = 0; c < kCases; ++c) {
    const JointVec q = random_q(rng, m);
    const LimbPose lp = forward_kinematics(m, q);
    ExtendedOptions opt;
    opt.obstacle_margin = rng.coin(0.5) ? 0.0 : rng.u(0.0, 0.03);
    opt.target_margin = rng.coin(0.5) ? 0.0 : rng.u(0.0, 0.03);
    const double t = rng.coin(0.5) ? 0.0 : rng.u(0.0, 0.3);
    const int n = rng.i(1, 3);
    std::vector<Object> objs;
    for (int k = 0; k < n; ++k) {
      const ShapeType type = ShapeType((c + k) % 4);
      Object o = fixed_object(rng.coin(0.5) ? Role::target : Role::obstacle,
                              random_shape(rng, type), Vec2::Zero(), rng.u(-kPi, kPi));
      if (rng.coin(0.3)) {
        // A kinematic body (constant velocity and spin), posed at time t by predict().
        o.motion.type = MotionType::kinematic;
        o.motion.velocity = Vec2(rng.u(-0.5, 0.5), rng.u(-0.5, 0.5));
        o.motion.angular_velocity = rng.u(-3, 3);
      }
      // Anchor the shape's centre near a random point of a random segment at time t (targets
      // mostly near the hand, so that target cells are common too).
      const Segment seg =
          o.role == Role::target && rng.coin(0.7) ? Segment::hand : Segment(rng.i(0, 2));
      const auto ab = lp.segment(seg);
      const Vec2 anchor = ab[0] + rng.u(0, 1) * (ab[1] - ab[0]);
      const double dir = rng.u(-kPi, kPi);
      const Vec2 u(std::cos(dir), std::sin(dir));
      const double angle_t = o.motion.angle + o.motion.angular_velocity * t;
      const Vec2 centre0 = anchor - rotate(angle_t, body_centroid(o.shape)) - o.motion.velocity * t;
      auto gap_at = [&](double lambda) {
        Object p = o;
        p.motion.position = centre0 + lambda * u;
        const PlacedShape ps = place(p.shape, predict(p, t, kG));
        return segment_shape_distance(ab[0], ab[1], ps) - threshold(m, opt, seg, o.role);
      };
      double lambda = rng.u(0, 0.4);
      if (rng.coin(1.0 / 3)) {
        // Bisect the touching shift along u (centre inside at 0, 1 m away is far outside), then
        // step off it by ±10^U(−6.5, −3) m.
        double lo = 0, hi = 1;
        if (gap_at(lo) <= 0 && gap_at(hi) > 0) {
          for (int it = 0; it < 80; ++it)
            (gap_at(0.5 * (lo + hi)) <= 0 ? lo : hi) = 0.5 * (lo + hi);
          lambda = hi + (rng.coin(0.5) ? 1 : -1) * std::pow(10.0, rng.u(-6.5, -3));
          ++slid;
        }
      }
      o.motion.position = centre0 + lambda * u;
      objs.push_back(o);
    }
    ExtendedObjects ext(m, objs, kG, opt);
    ext.set_time(t);
    const auto g = gaps(m, ext, lp);
    double closest = kInf;
    for (const auto& row : g)
      for (double v : row) closest = std::min(closest, std::abs(v));
    if (closest <= kBand) {
      // Not compared; counted, and how often the paths actually differ there (FCL's tolerance).
      ++near_threshold;
      ext.set_narrowphase(Narrowphase::fast);
      const Touch a = ext.classify(lp);
      const auto ta = ext.touches(lp);
      ext.set_narrowphase(Narrowphase::fcl);
      if (!same(a, ext.classify(lp)) || ta != ext.touches(lp)) {
        ++near_differ;
        widest_differ = std::max(widest_differ, closest);
      }
      continue;
    }
    ++compared;
    closest_compared = std::min(closest_compared, closest);
    within_1e5 += closest <= 1e-5;
    for (const Object& o : objs) ++by_shape[static_cast<int>(o.shape.type)];

    ext.set_narrowphase(Narrowphase::fast);
    const Touch cf = ext.classify(lp);
    const std::vector<SegmentTouch> tf = ext.touches(lp);
    const int af = ext.arm_touch(lp.elbow, lp.wrist);
    const Touch hf = ext.hand_touch(lp.wrist, lp.tip);
    ext.set_narrowphase(Narrowphase::fcl);
    const Touch cc = ext.classify(lp);
    const std::vector<SegmentTouch> tc = ext.touches(lp);
    const int ac = ext.arm_touch(lp.elbow, lp.wrist);
    const Touch hc = ext.hand_touch(lp.wrist, lp.tip);
    const Touch ref = reference_class(ext, g);
    nonfree += cf.cls != CellClass::free;
    targets += cf.cls == CellClass::target;

    std::ostringstream gs;
    for (size_t i = 0; i < g.size(); ++i)
      gs << "\n  gaps of object " << i << " (upper arm, forearm, hand): " << num(g[i][0]) << ", "
         << num(g[i][1]) << ", " << num(g[i][2]);
    const std::string where = show_case(m, q, objs, opt, t) + gs.str();
    ASSERT_TRUE(same(cf, cc)) << "classify: fast " << show(cf) << " fcl " << show(cc) << where;
    ASSERT_TRUE(same(cf, ref)) << "classify: fast " << show(cf) << " rules " << show(ref) << where;
    ASSERT_EQ(tf, tc) << "touches: fast " << show(tf) << " fcl " << show(tc) << where;
    ASSERT_EQ(af, ac) << "arm_touch" << where;
    ASSERT_TRUE(same(hf, hc)) << "hand_touch: fast " << show(hf) << " fcl " << show(hc) << where;
    // touches() lists exactly the pairs with a non-positive gap.
    std::vector<SegmentTouch> expect;
    for (size_t i = 0; i < g.size(); ++i)
      for (int s = 0; s < kSegments; ++s)
        if (g[i][s] <= 0) expect.push_back({static_cast<int>(i), Segment(s)});
    ASSERT_EQ(tf, expect) << "touches vs gaps" << where;
  }
  std::printf(
      "[ stats    ] %d cases: %d compared (%d non-free, %d target; %d with a gap within 1e-5 m, "
      "the "
      "closest %.3g m), %d within %.0e m of touching not compared (fast and FCL differ on %d of "
      "them, up to %.2g m); "
      "%d objects slid to the threshold; objects per shape (sphere, box, capsule, polygon): %d %d "
      "%d %d\n",
      kCases, compared, nonfree, targets, within_1e5, closest_compared, near_threshold, kBand,
      near_differ, widest_differ, slid, by_shape[0], by_shape[1], by_shape[2], by_shape[3]);
  RecordProperty("near_threshold", near_threshold);
  RecordProperty("compared", compared);
  RecordProperty("near_threshold_differ", near_differ);
  // The sampling must exercise every class and shape and put cases right next to the band.
  EXPECT_GT(compared, kCases * 8 / 10);
  EXPECT_GT(nonfree, compared / 4);
  EXPECT_GT(targets, compared / 20);
  EXPECT_GT(compared - nonfree, compared / 4);
  for (int s = 0; s < 4; ++s) EXPECT_GT(by_shape[s], compared / 5) << shape_name(ShapeType(s));
  EXPECT_GT(near_threshold, 0);
  EXPECT_LT(closest_compared, 1e-5);
}

namespace {

// FCL shapes and poses built here independently of extended.cpp (rotation matrices written out
// rather than angle-axis), so the distance check also checks extended.cpp's shape conventions:
// a body's x axis is the world x rotated by its angle, a capsule's axis is the body z, a box's
// size is (x, z) and its depth is along y, a polygon is extruded along y.
fcl::Transform3d plane_pose(const Vec2& p, double angle) {
  // Columns: images of body x, y, z. Body x → (cos, sin) in (x, z); y stays; z = x × y.
  const double c = std::cos(angle), s = std::sin(angle);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() << c, 0, -s, 0, 1, 0, s, 0, c;
  tf.translation() = Eigen::Vector3d(p.x(), 0, p.y());
  return tf;
}
fcl::Transform3d capsule_along(const Vec2& a, const Vec2& b) {
  // A capsule's axis is its local z: local z = (d.x, 0, d.y)/|d|, local y = world y, x = y × z.
  const Vec2 d = (b - a).normalized();
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() << d.y(), 0, d.x(), 0, 1, 0, -d.x(), 0, d.y();
  const Vec2 mid = 0.5 * (a + b);
  tf.translation() = Eigen::Vector3d(mid.x(), 0, mid.y());
  return tf;
}
std::shared_ptr<fcl::CollisionGeometryd> fcl_shape(const Shape& s) {
  switch (s.type) {
    case ShapeType::sphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case ShapeType::box:
      return std::make_shared<fcl::Boxd>(s.size.x(), s.depth, s.size.y());
    case ShapeType::capsule:
      return std::make_shared<fcl::Capsuled>(s.radius, s.length);
    case ShapeType::polygon: {
      const int n = static_cast<int>(s.vertices.size());
      auto v = std::make_shared<std::vector<Eigen::Vector3d>>();
      for (double y : {-0.5 * s.depth, 0.5 * s.depth})
        for (const Vec2& p : s.vertices) v->emplace_back(p.x(), y, p.y());
      auto f = std::make_shared<std::vector<int>>();
      f->push_back(n);
      for (int i = 0; i < n; ++i) f->push_back(i);
      f->push_back(n);
      for (int i = n - 1; i >= 0; --i) f->push_back(n + i);
      for (int i = 0; i < n; ++i) f->insert(f->end(), {4, i, n + i, n + (i + 1) % n, (i + 1) % n});
      return std::make_shared<fcl::Convexd>(v, n + 2, f);
    }
  }
  return nullptr;
}

}  // namespace

TEST(ExtendedFastVsFcl, SegmentShapeDistanceMatchesFclDistance) {
  // fcl::distance between a limb capsule of radius rc and the shape equals
  // segment_shape_distance − rc. Sphere–capsule and capsule–capsule are closed forms in FCL
  // (rounding only: 1e-12 relative is thousands of ulps). Capsule–box and capsule–convex run
  // libccd's GJK, which stops once an iteration improves the distance by less than
  // DistanceRequest::distance_tolerance (1e-6 m by default). The capsule's round ends make the
  // support map curved, where GJK converges slowly and that stop comes early: with the default a
  // box 0.84 m away came out 1.8e-4 m (2e-4 relative) too far. With the tolerance tightened to
  // 1e-12 m the worst relative error seen is ~3e-8 (boxes) and ~2e-10 (prisms); allow a relative
  // 1e-6 plus 1e-9 m absolute (libccd's arithmetic on coordinates of O(1 m)). The planner itself
  // never uses fcl::distance (clearance() is the closed form).
  const LimbModel m;
  Rng rng(99);
  const double rc = m.radius;
  int checked[4] = {0, 0, 0, 0};
  double worst_rel[4] = {0, 0, 0, 0};
  for (int c = 0; c < 8000; ++c) {
    const ShapeType type = ShapeType(c % 4);
    const Object o = fixed_object(Role::obstacle, random_shape(rng, type),
                                  Vec2(rng.u(-0.8, 0.8), rng.u(-0.8, 0.8)), rng.u(-kPi, kPi));
    const PlacedShape ps = place(o.shape, predict(o, 0, kG));
    const LimbPose lp = forward_kinematics(m, random_q(rng, m));
    const Segment seg = Segment(c % 3);
    const auto ab = lp.segment(seg);
    const double d2 = segment_shape_distance(ab[0], ab[1], ps) - rc;
    if (d2 <= 1e-4) continue;  // separated cases only (penetration is not what the planner uses)
    const double len = (ab[1] - ab[0]).norm();
    fcl::Capsuled cap(rc, len);
    const auto geom = fcl_shape(o.shape);
    fcl::DistanceRequestd req;
    req.distance_tolerance = 1e-12;
    fcl::DistanceResultd res;
    const double d3 = fcl::distance(&cap, capsule_along(ab[0], ab[1]), geom.get(),
                                    plane_pose(o.motion.position, o.motion.angle), req, res);
    const bool closed_form = type == ShapeType::sphere || type == ShapeType::capsule;
    const double rel = closed_form ? 1e-12 : 1e-6, abs_tol = closed_form ? 1e-15 : 1e-9;
    const int ti = static_cast<int>(type);
    ++checked[ti];
    worst_rel[ti] = std::max(worst_rel[ti], std::abs(d3 - d2) / d2);
    ASSERT_NEAR(d3, d2, rel * d2 + abs_tol)
        << shape_name(type) << " vs the " << segment_name(seg) << " [" << show(ab[0]) << ", "
        << show(ab[1]) << "] capsule radius " << num(rc) << "\n  Object o; " << show(o, "o");
  }
  std::printf(
      "[ stats    ] separated cases checked (sphere, box, capsule, polygon): %d %d %d %d; worst "
      "relative "
      "error %.2g %.2g %.2g %.2g\n",
      checked[0], checked[1], checked[2], checked[3], worst_rel[0], worst_rel[1], worst_rel[2],
      worst_rel[3]);
  for (int k = 0; k < 4; ++k) EXPECT_GT(checked[k], 500) << shape_name(ShapeType(k));
}

// ---- 2. the class rules ----

namespace {

// The straight limb along +x: shoulder (0, 0), elbow (0.3, 0), wrist (0.6, 0), tip (0.72, 0).
const JointVec kStraight = joints({0.0, kPi, 0.0});

Touch classify_with(const std::vector<Object>& objs, const JointVec& q, Narrowphase np,
                    ExtendedOptions opt = {}) {
  opt.narrowphase = np;
  const LimbModel m;
  ExtendedObjects ext(m, objs, kG, opt);
  return ext.classify(forward_kinematics(m, q));
}

}  // namespace

class ExtendedRules : public ::testing::TestWithParam<Narrowphase> {};

TEST_P(ExtendedRules, TargetAndObstacleRules) {
  const Narrowphase np = GetParam();
  const LimbModel m;
  const LimbPose lp = forward_kinematics(m, kStraight);
  // A 2 cm sphere 3 cm off the limb axis: gap 0.03 − 0.02 − 0.015 = −5 mm (touching) next to the
  // segment it is centred on, clear of the other segments by ≥ 5 cm.
  const Shape ball = sphere(0.02);
  const Vec2 at_hand(0.68, 0.03), at_forearm(0.45, 0.03), at_upper(0.15, 0.03), away(0.3, 0.4);
  // A target touched only by the hand is target, with its id.
  auto c = classify_with({fixed_object(Role::target, ball, at_hand)}, kStraight, np);
  EXPECT_EQ(c.cls, CellClass::target);
  EXPECT_EQ(c.object, 0);
  // A target touched by the forearm or the upper arm is an obstacle (arm_touch reports it).
  for (const Vec2& p : {at_forearm, at_upper}) {
    c = classify_with({fixed_object(Role::target, ball, p)}, kStraight, np);
    EXPECT_EQ(c.cls, CellClass::obstacle) << show(p);
    EXPECT_EQ(c.object, 0) << show(p);
  }
  // Any obstacle touch is an obstacle, on every segment.
  for (const Vec2& p : {at_hand, at_forearm, at_upper}) {
    c = classify_with({fixed_object(Role::obstacle, ball, p)}, kStraight, np);
    EXPECT_EQ(c.cls, CellClass::obstacle) << show(p);
    EXPECT_EQ(c.object, 0) << show(p);
  }
  // Nothing touching: free, object −1.
  c = classify_with(
      {fixed_object(Role::obstacle, ball, away), fixed_object(Role::target, ball, -away)},
      kStraight, np);
  EXPECT_EQ(c.cls, CellClass::free);
  EXPECT_EQ(c.object, -1);
  // An untouched obstacle does not spoil a hand–target touch.
  c = classify_with(
      {fixed_object(Role::obstacle, ball, away), fixed_object(Role::target, ball, at_hand)},
      kStraight, np);
  EXPECT_EQ(c.cls, CellClass::target);
  EXPECT_EQ(c.object, 1);
  // An obstacle touch wins over a simultaneous hand–target touch, whatever the object order, on
  // the hand itself (hand_touch) and on the arm (arm_touch).
  const Vec2 at_hand_below(0.68, -0.03);
  for (const Vec2& op : {at_hand_below, at_forearm, at_upper}) {
    c = classify_with(
        {fixed_object(Role::target, ball, at_hand), fixed_object(Role::obstacle, ball, op)},
        kStraight, np);
    EXPECT_EQ(c.cls, CellClass::obstacle) << show(op);
    EXPECT_EQ(c.object, 1) << show(op);
    c = classify_with(
        {fixed_object(Role::obstacle, ball, op), fixed_object(Role::target, ball, at_hand)},
        kStraight, np);
    EXPECT_EQ(c.cls, CellClass::obstacle) << show(op);
    EXPECT_EQ(c.object, 0) << show(op);
  }
  // Two targets at the hand: the first one decides.
  c = classify_with(
      {fixed_object(Role::target, ball, at_hand_below), fixed_object(Role::target, ball, at_hand)},
      kStraight, np);
  EXPECT_EQ(c.cls, CellClass::target);
  EXPECT_EQ(c.object, 0);

  // The parts: arm_touch counts a target as an obstacle; hand_touch tells the roles apart.
  ExtendedOptions opt;
  opt.narrowphase = np;
  ExtendedObjects ext(
      m, {fixed_object(Role::target, ball, at_forearm), fixed_object(Role::target, ball, at_hand)},
      kG, opt);
  EXPECT_EQ(ext.arm_touch(lp.elbow, lp.wrist), 0);
  const Touch h = ext.hand_touch(lp.wrist, lp.tip);
  EXPECT_EQ(h.cls, CellClass::target);
  EXPECT_EQ(h.object, 1);
  const std::vector<SegmentTouch> expect{{0, Segment::forearm}, {1, Segment::hand}};
  EXPECT_EQ(ext.touches(lp), expect) << show(ext.touches(lp));
}

TEST_P(ExtendedRules, GroundPlaneMakesLowConfigurationsObstacles) {
  const Narrowphase np = GetParam();
  const LimbModel m;
  ExtendedOptions opt;
  opt.narrowphase = np;
  opt.ground_z = -0.2;
  ExtendedObjects ext(m, {}, kG, opt);
  // Straight along +x: the lowest limb point is at z = −radius, above the ground.
  EXPECT_EQ(ext.classify(forward_kinematics(m, kStraight)).cls, CellClass::free);
  // Hanging down: the elbow is at z = −0.3: the arm part reports the ground.
  const LimbPose down = forward_kinematics(m, joints({-kPi / 2, kPi, 0}));
  EXPECT_EQ(ext.arm_touch(down.elbow, down.wrist), kGroundObject);
  Touch c = ext.classify(down);
  EXPECT_EQ(c.cls, CellClass::obstacle);
  EXPECT_EQ(c.object, kGroundObject);
  // Only the hand low: with the ground at −0.3 m, the straight arm along −20° has its wrist at
  // z = −0.6·sin 20° = −0.205 (clear by 8 cm); the hand bent a further −60° puts the tip at
  // −0.205 − 0.12·sin 80° = −0.323.
  opt.ground_z = -0.3;
  const ExtendedObjects low(m, {}, kG, opt);
  const LimbPose hand_low = forward_kinematics(m, joints({-deg2rad(20), kPi, -deg2rad(60)}));
  ASSERT_GT(hand_low.wrist.y() - m.radius, opt.ground_z);
  ASSERT_LT(hand_low.tip.y() - m.radius, opt.ground_z);
  EXPECT_EQ(low.arm_touch(hand_low.elbow, hand_low.wrist), -1);
  const Touch h = low.hand_touch(hand_low.wrist, hand_low.tip);
  EXPECT_EQ(h.cls, CellClass::obstacle);
  EXPECT_EQ(h.object, kGroundObject);
  c = low.classify(hand_low);
  EXPECT_EQ(c.cls, CellClass::obstacle);
  EXPECT_EQ(c.object, kGroundObject);
  // The ground wins over a hand–target touch at the same cell.
  Object ball = fixed_object(Role::target, sphere(0.02), hand_low.tip);
  ExtendedObjects ext2(m, {ball}, kG, opt);
  EXPECT_EQ(ext2.classify(hand_low).object, kGroundObject);
  // The threshold is inclusive and moves with the obstacle margin: the lowest surface point
  // (segment z − radius − margin) at or below ground_z touches.
  ExtendedOptions o2 = opt;
  o2.ground_z = hand_low.tip.y() - m.radius;  // exactly at the tip's surface
  EXPECT_EQ(ExtendedObjects(m, {}, kG, o2).classify(hand_low).object, kGroundObject);
  o2.ground_z = hand_low.tip.y() - m.radius - 0.01;
  EXPECT_EQ(ExtendedObjects(m, {}, kG, o2).classify(hand_low).cls, CellClass::free);
  o2.obstacle_margin = 0.011;
  EXPECT_EQ(ExtendedObjects(m, {}, kG, o2).classify(hand_low).object, kGroundObject);
  // A ground above the shoulder's surface makes every configuration an obstacle.
  o2 = opt;
  o2.ground_z = -m.radius + 1e-9;
  EXPECT_EQ(ExtendedObjects(m, {}, kG, o2)
                .classify(forward_kinematics(m, joints({kPi / 2, kPi, 0})))
                .object,
            kGroundObject);
  // No ground (the default −inf): hanging down is free.
  EXPECT_EQ(ExtendedObjects(m, {}, kG, {}).classify(down).cls, CellClass::free);
}

TEST_P(ExtendedRules, MarginsInflateAsDocumented) {
  // A 1 cm sphere whose surface is 4 mm beyond the limb capsule (centre 0.015 + 0.01 + 0.004 m off
  // the axis) touches once the relevant margin reaches 4 mm, and no other margin moves it.
  const Narrowphase np = GetParam();
  const LimbModel m;
  const LimbPose lp = forward_kinematics(m, kStraight);
  const double off = m.radius + 0.01 + 0.004;
  const Vec2 by_hand(0.68, off), by_forearm(0.45, off), by_upper(0.15, -off);
  auto cls = [&](Role role, const Vec2& p, double om, double tm) {
    ExtendedOptions opt;
    opt.obstacle_margin = om;
    opt.target_margin = tm;
    return classify_with({fixed_object(role, sphere(0.01), p)}, kStraight, np, opt).cls;
  };
  // Obstacles: the obstacle margin inflates every segment; the target margin none.
  for (const Vec2& p : {by_hand, by_forearm, by_upper}) {
    EXPECT_EQ(cls(Role::obstacle, p, 0, 0), CellClass::free) << show(p);
    EXPECT_EQ(cls(Role::obstacle, p, 0.003, 0), CellClass::free) << show(p);
    EXPECT_EQ(cls(Role::obstacle, p, 0.005, 0), CellClass::obstacle) << show(p);
    EXPECT_EQ(cls(Role::obstacle, p, 0, 0.05), CellClass::free) << show(p);
  }
  // A target by the hand: only the target margin reaches it.
  EXPECT_EQ(cls(Role::target, by_hand, 0, 0), CellClass::free);
  EXPECT_EQ(cls(Role::target, by_hand, 0.05, 0), CellClass::free);
  EXPECT_EQ(cls(Role::target, by_hand, 0, 0.003), CellClass::free);
  EXPECT_EQ(cls(Role::target, by_hand, 0, 0.005), CellClass::target);
  // A target by the upper arm or forearm: only the obstacle margin, and then it is an obstacle.
  for (const Vec2& p : {by_forearm, by_upper}) {
    EXPECT_EQ(cls(Role::target, p, 0, 0.05), CellClass::free) << show(p);
    EXPECT_EQ(cls(Role::target, p, 0.005, 0), CellClass::obstacle) << show(p);
  }
  // clearance() measures from the bare limb surface (margins do not enter), skips the hand
  // against targets, clamps penetration to 0 and is +inf with nothing present.
  ExtendedOptions opt;
  opt.narrowphase = np;
  opt.obstacle_margin = 0.02;
  EXPECT_NEAR(ExtendedObjects(m, {fixed_object(Role::obstacle, sphere(0.01), by_forearm)}, kG, opt)
                  .clearance(lp),
              0.004, 1e-12);
  EXPECT_NEAR(ExtendedObjects(m, {fixed_object(Role::target, sphere(0.01), by_forearm)}, kG, opt)
                  .clearance(lp),
              0.004, 1e-12);
  // (the target by the hand: its 4 mm do not count, the forearm's distance to it does)
  EXPECT_NEAR(ExtendedObjects(m, {fixed_object(Role::target, sphere(0.01), by_hand)}, kG, opt)
                  .clearance(lp),
              std::hypot(0.68 - 0.6, off) - 0.01 - m.radius, 1e-12);
  EXPECT_EQ(ExtendedObjects(m, {fixed_object(Role::obstacle, sphere(0.01), Vec2(0.45, 0))}, kG, opt)
                .clearance(lp),
            0.0);
  EXPECT_EQ(ExtendedObjects(m, {}, kG, opt).clearance(lp), kInf);
}

INSTANTIATE_TEST_SUITE_P(BothNarrowphases, ExtendedRules,
                         ::testing::Values(Narrowphase::fast, Narrowphase::fcl),
                         [](const auto& info) {
                           return info.param == Narrowphase::fcl ? "fcl" : "fast";
                         });

// ---- 3. images of shapes ----

namespace {

// Points on the boundary of a placed shape, no two consecutive ones farther apart than
// `spacing`; `cover` is the largest distance from any boundary point to its nearest sample
// (half a chord on a straight edge, 2r·sin(Δ/4) on an arc of step Δ).
struct Boundary {
  std::vector<Vec2> pts;
  double cover = 0;
};

Boundary sample_boundary(const PlacedShape& s, double spacing) {
  Boundary b;
  auto line = [&](const Vec2& a, const Vec2& c) {
    const int n = std::max(1, static_cast<int>(std::ceil((c - a).norm() / spacing)));
    for (int k = 0; k < n; ++k) b.pts.push_back(a + (c - a) * (static_cast<double>(k) / n));
    b.cover = std::max(b.cover, 0.5 * (c - a).norm() / n);
  };
  auto arc = [&](const Vec2& c, double r, double a0, double a1) {
    const int n = std::max(1, static_cast<int>(std::ceil(r * std::abs(a1 - a0) / spacing)));
    for (int k = 0; k <= n; ++k) {
      const double a = a0 + (a1 - a0) * k / n;
      b.pts.push_back(c + r * Vec2(std::cos(a), std::sin(a)));
    }
    b.cover = std::max(b.cover, 2 * r * std::sin(std::abs(a1 - a0) / n / 4));
  };
  switch (s.type) {
    case ShapeType::sphere:
      arc(s.center, s.radius, 0, 2 * kPi);
      break;
    case ShapeType::box:
    case ShapeType::polygon:
      for (size_t i = 0; i < s.polygon.size(); ++i)
        line(s.polygon[i], s.polygon[(i + 1) % s.polygon.size()]);
      break;
    case ShapeType::capsule: {
      const Vec2 u = (s.cap_b - s.cap_a).normalized(), nrm(-u.y(), u.x());
      const double an = std::atan2(nrm.y(), nrm.x()), r = s.radius;
      line(s.cap_a + r * nrm, s.cap_b + r * nrm);
      arc(s.cap_b, r, an, an - kPi);  // +n through +u to −n
      line(s.cap_b - r * nrm, s.cap_a - r * nrm);
      arc(s.cap_a, r, an + kPi, an);  // −n through −u to +n
      break;
    }
  }
  return b;
}

std::vector<Object> point_objects(const std::vector<Vec2>& pts, double radius) {
  std::vector<Object> v;
  for (const Vec2& p : pts) v.push_back(fixed_object(Role::obstacle, sphere(radius), p));
  return v;
}

struct ImageCase {
  const char* name;
  Object obj;
};

std::vector<ImageCase> image_cases() {
  // Rotated, of different sizes and aspect ratios, within reach of every segment.
  return {
      {"box", fixed_object(Role::obstacle, box(0.04, 0.25), Vec2(0.35, 0.2), 0.4)},
      {"thin box", fixed_object(Role::obstacle, box(0.01, 0.6), Vec2(-0.2, -0.3), 0.9)},
      {"capsule", fixed_object(Role::obstacle, capsule(0.02, 0.2), Vec2(-0.3, 0.35), -0.9)},
      {"polygon", fixed_object(Role::obstacle,
                               polygon({Vec2(0.02, -0.03), Vec2(0.07, 0.0), Vec2(0.05, 0.05),
                                        Vec2(-0.01, 0.06), Vec2(-0.04, 0.01)}),
                               Vec2(0.1, -0.45), 1.1)},
  };
}

std::vector<LatticeSpec> image_lattices() {
  return {LatticeSpec{Space::H2, 40, 1, 0.3}, LatticeSpec{Space::H3, 16, 6, 0.0}};
}

// Smallest gap over the segments of the configuration of cell idx to the placed shape, with the
// obstacle threshold of `opt`.
double min_gap(const Lattice& lat, size_t idx, const PlacedShape& ps, const ExtendedOptions& opt) {
  const LimbPose lp = lat.pose(idx);
  double g = kInf;
  for (int s = 0; s < kSegments; ++s) {
    const auto ab = lp.segment(Segment(s));
    g = std::min(g, segment_shape_distance(ab[0], ab[1], ps) -
                        threshold(lat.model(), opt, Segment(s), Role::obstacle));
  }
  return g;
}

bool some_segment_buried(const Lattice& lat, size_t idx, const PlacedShape& ps) {
  const LimbPose lp = lat.pose(idx);
  for (int s = 0; s < kSegments; ++s) {
    const auto ab = lp.segment(Segment(s));
    if (shape_contains(ps, ab[0]) && shape_contains(ps, ab[1])) return true;
  }
  return false;
}

}  // namespace

TEST(ExtendedImages, ShapeImagesContainTheImagesOfTheirBoundaryPoints) {
  // Let S be the shape's image (rasterise), P_ε the union of the images of tiny spheres (radius
  // ε = 1e-9 m, same limb radius) at boundary samples p_k, and P_δ the same with spheres of radius
  // δ = the samples' cover (every boundary point lies within δ of a sample). Both are evaluated at
  // the very same cell centres, so no lattice discretisation enters: the statements are per cell.
  //   (a) P_ε ⊆ S: a limb within R + ε of a boundary point is within R + ε of the shape. Allowed:
  //       cells whose exact gap to the shape is in (0, ε + 1e-12] (ε itself, and boundary samples a
  //       rounding outside the shape), and with FCL cells within 1e-6 m of touching (its
  //       tolerance).
  //   (b) S ⊆ P_δ: a limb touching the shape touches its boundary (unless a segment lies wholly
  //       inside the shape), at a point within δ of a sample. Allowed: cells with a buried segment,
  //       and with FCL cells within 1e-6 m of touching.
  const LimbModel m;
  constexpr double kEps = 1e-9, kSpacing = 0.002;
  for (const LatticeSpec& spec : image_lattices()) {
    const Lattice lat(m, spec);
    for (Narrowphase np : {Narrowphase::fast, Narrowphase::fcl}) {
      ExtendedOptions opt;
      opt.narrowphase = np;
      const double band = np == Narrowphase::fcl ? 1e-6 : 0.0;
      for (const ImageCase& ic : image_cases()) {
        SCOPED_TRACE(std::string(ic.name) + " " + space_name(spec.space) + " " +
                     (np == Narrowphase::fcl ? "fcl" : "fast") + "\n  Object o; " +
                     show(ic.obj, "o"));
        ExtendedObjects shape(m, {ic.obj}, kG, opt);
        const PlacedShape ps = shape.placed(0);
        const Boundary bd = sample_boundary(ps, kSpacing);
        ExtendedObjects pe(m, point_objects(bd.pts, kEps), kG, opt);
        ExtendedObjects pd(m, point_objects(bd.pts, bd.cover), kG, opt);
        std::vector<uint8_t> cs, ce, cd;
        std::vector<int16_t> os, oe, od;
        rasterise(lat, shape, 0, cs, os);
        rasterise(lat, pe, 0, ce, oe);
        rasterise(lat, pd, 0, cd, od);
        size_t in_s = 0, in_pe = 0, allowed_a = 0, allowed_b = 0, buried = 0;
        for (size_t idx = 0; idx < lat.size(); ++idx) {
          if (!lat.is_open(idx)) {
            ASSERT_EQ(cs[idx], 0u);
            ASSERT_EQ(os[idx], -1);
            continue;
          }
          const bool s = cs[idx] != 0, e = ce[idx] != 0, d = cd[idx] != 0;
          in_s += s;
          in_pe += e;
          if (s) {
            ASSERT_EQ(os[idx], 0);
          }
          if (e && !s) {
            const double g = min_gap(lat, idx, ps, opt);
            const bool ok = (g > 0 && g <= kEps + 1e-12) || std::abs(g) <= band;
            allowed_a += ok;
            ASSERT_TRUE(ok) << "(a) a boundary point's image leaves the shape's: "
                            << show_cell(lat, idx) << ", gap to the shape " << num(g) << " m";
          }
          if (s && !d) {
            const bool bur = some_segment_buried(lat, idx, ps);
            const double g = min_gap(lat, idx, ps, opt);
            const bool ok = bur || std::abs(g) <= band;
            buried += bur;
            allowed_b += ok && !bur;
            ASSERT_TRUE(ok) << "(b) the shape's image leaves the boundary's (cover "
                            << num(bd.cover) << " m): " << show_cell(lat, idx)
                            << ", gap to the shape " << num(g) << " m";
          }
        }
        std::printf(
            "[ stats    ] %-8s %s %-4s: %zu boundary samples (cover %.2g m), image %zu cells, "
            "points' "
            "image %zu; allowed (a) %zu (b) %zu, buried %zu\n",
            ic.name, space_name(spec.space), np == Narrowphase::fcl ? "fcl" : "fast", bd.pts.size(),
            bd.cover, in_s, in_pe, allowed_a, allowed_b, buried);
        // Non-trivial: the image is a real part of the lattice and the boundary makes most of it.
        EXPECT_GT(in_pe, 20u);
        EXPECT_GE(in_s, in_pe);
      }
    }
  }
}

TEST(ExtendedImages, SphereImagesGrowMonotonicallyWithTheRadius) {
  // dist(segment, sphere) = max(0, |c − segment| − r) is non-increasing in r in floating point too
  // (subtracting a larger r never rounds to a larger result), so the fast images are nested with
  // no exception; FCL's sphere–capsule test is a closed form of the same kind. Checked for the
  // non-free set and, for a target, for its obstacle set (a bigger ball also reaches the arm).
  const LimbModel m;
  const std::vector<double> radii{0.0005, 0.002, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16};
  for (const LatticeSpec& spec : image_lattices()) {
    const Lattice lat(m, spec);
    for (Narrowphase np : {Narrowphase::fast, Narrowphase::fcl})
      for (Role role : {Role::obstacle, Role::target})
        for (const Vec2& c : {Vec2(0.3, 0.45), Vec2(-0.55, -0.2), Vec2(0.1, 0.05)}) {
          ExtendedOptions opt;
          opt.narrowphase = np;
          std::vector<uint8_t> prev, cls;
          std::vector<int16_t> obj;
          size_t prev_count = 0;
          for (double r : radii) {
            ExtendedObjects ext(m, {fixed_object(role, sphere(r), c)}, kG, opt);
            rasterise(lat, ext, 0, cls, obj);
            size_t count = 0;
            for (size_t idx = 0; idx < lat.size(); ++idx) {
              count += cls[idx] != 0;
              if (prev.empty()) continue;
              ASSERT_TRUE(!prev[idx] || cls[idx])
                  << "radius " << r << " loses " << show_cell(lat, idx) << " (" << role_name(role)
                  << " at " << show(c) << ", " << space_name(spec.space) << ")";
              if (prev[idx] == static_cast<uint8_t>(CellClass::obstacle)) {
                ASSERT_EQ(cls[idx], static_cast<uint8_t>(CellClass::obstacle))
                    << "radius " << r << " " << show_cell(lat, idx) << " " << show(c);
              }
            }
            EXPECT_GT(count, prev_count) << "radius " << r << " at " << show(c);
            prev_count = count;
            prev = cls;
          }
        }
  }
}

// ---- 4. symmetry about the shoulder ----

namespace {

LimbModel round_limb() {
  LimbModel m;
  m.limits[0] = {-kPi, kPi};
  m.shoulder_continuous = true;
  return m;
}

// Rotates an object about the shoulder: its position by `angle` and its body by the same angle.
// The quarter turn is done exactly ((x, z) → (−z, x)).
Object rotated(const Object& o, double angle, bool quarter) {
  Object r = o;
  r.motion.position = quarter ? Vec2(-o.motion.position.y(), o.motion.position.x())
                              : rotate(angle, o.motion.position);
  r.motion.angle += angle;
  return r;
}

std::vector<Object> symmetry_objects() {
  return {
      fixed_object(Role::obstacle, box(0.05, 0.3), Vec2(0.4, 0.1), 0.3),
      fixed_object(Role::target, capsule(0.02, 0.1), Vec2(-0.2, 0.55), 1.0),
      fixed_object(
          Role::obstacle,
          polygon({Vec2(0.0, -0.04), Vec2(0.06, 0.0), Vec2(0.02, 0.05), Vec2(-0.05, 0.02)}),
          Vec2(-0.35, -0.3), -0.4),
      fixed_object(Role::target, sphere(0.03), Vec2(0.1, -0.64)),
  };
}

// Smallest |gap| of the cell's configuration to any object.
double closest_gap(const Lattice& lat, const ExtendedObjects& ext, size_t idx) {
  double best = kInf;
  for (const auto& row : gaps(lat.model(), ext, lat.pose(idx)))
    for (double v : row) best = std::min(best, std::abs(v));
  return best;
}

}  // namespace

TEST(ExtendedSymmetry, QuarterTurnRotatesTheImageExactly) {
  // (x_h, α) touches R·O iff (R⁻¹x_h, α) touches O: the rotated limb (shoulder + 90°, same θ, α)
  // is within the full, continuous shoulder range. A quarter turn maps cell (i, j) onto (−j, i)
  // and the disk i² + j² ≤ r² onto itself, so the images must match cell for cell. The cell poses
  // are computed (atan2, cos, sin) rather than rotated, so they agree to ~1e-16 m: a cell whose
  // configuration is within 1e-12 m of touching an object may differ (counted; none expected).
  // The centre cell (0, 0) of this ρ = 1 limb is excluded: its wrist is at the shoulder, where
  // the shoulder angle is undefined and IK picks 0 whatever the rotation.
  const LimbModel m = round_limb();
  for (const LatticeSpec& spec :
       {LatticeSpec{Space::H2, 40, 1, 0.2}, LatticeSpec{Space::H3, 16, 6, 0.0}}) {
    const Lattice lat(m, spec);
    for (Narrowphase np : {Narrowphase::fast, Narrowphase::fcl}) {
      ExtendedOptions opt;
      opt.narrowphase = np;
      std::vector<Object> objs = symmetry_objects(), rot;
      for (const Object& o : objs) rot.push_back(rotated(o, kPi / 2, true));
      ExtendedObjects e0(m, objs, kG, opt), e1(m, rot, kG, opt);
      std::vector<uint8_t> c0, c1;
      std::vector<int16_t> o0, o1;
      rasterise(lat, e0, 0, c0, o0);
      rasterise(lat, e1, 0, c1, o1);
      const int r = lat.r();
      size_t compared = 0, nonfree = 0, near = 0, classes[3] = {0, 0, 0};
      for (int k = 0; k < lat.levels(); ++k)
        for (int j = -r; j <= r; ++j)
          for (int i = -r; i <= r; ++i) {
            const size_t a = lat.index(i, j, k), b = lat.index(-j, i, k);
            // The open mask is itself symmetric (the cuts near the hole are computed per cell).
            ASSERT_EQ(lat.is_open(a), lat.is_open(b)) << show_cell(lat, a);
            if (!lat.is_open(a) || (i == 0 && j == 0)) continue;
            ++compared;
            nonfree += c0[a] != 0;
            ++classes[c0[a]];
            if (c0[a] == c1[b] && o0[a] == o1[b]) continue;
            const double g = std::min(closest_gap(lat, e0, a), closest_gap(lat, e1, b));
            ++near;
            ASSERT_LE(g, 1e-12) << "quarter turn: " << show_cell(lat, a) << " is "
                                << cell_class_name(CellClass(c0[a])) << "/" << o0[a]
                                << " but its image " << show_cell(lat, b) << " is "
                                << cell_class_name(CellClass(c1[b])) << "/" << o1[b] << " ("
                                << space_name(spec.space) << ", "
                                << (np == Narrowphase::fcl ? "fcl" : "fast") << ")";
          }
      std::printf(
          "[ stats    ] quarter turn %s %-4s: %zu cells compared (free %zu, target %zu, obstacle "
          "%zu), "
          "%zu differ within 1e-12 m of touching\n",
          space_name(spec.space), np == Narrowphase::fcl ? "fcl" : "fast", compared, classes[0],
          classes[1], classes[2], near);
      EXPECT_GT(classes[1], 10u);
      EXPECT_GT(classes[2], 100u);
    }
  }
}

TEST(ExtendedSymmetry, GenericTurnRotatesTheImageUpToOneCell) {
  // For a generic angle φ the cell c of the rotated image samples the original image's continuous
  // set at R⁻¹x_c, which is not a cell centre; compare with the nearest cell c'. They can only
  // disagree when the image's boundary passes between R⁻¹x_c and c' (≤ 0.71 cells apart), so c'
  // must have an 8-neighbour of another class: every mismatch lies in the one-cell band around
  // the image boundary. Their number is bounded by the boundary length: with the offset
  // R⁻¹x_c − c' spread evenly over a cell, a boundary crossing unit length in cells flips on
  // average E|offset·n| ≤ 0.25 cells, and it has at least one 4-neighbour pair of differing class
  // per unit length; so mismatches ≤ 0.5 × (number of differing 4-neighbour pairs) leaves a
  // factor 2 for the thin parts of the image and the singular region near the hole.
  const LimbModel m = round_limb();
  for (const LatticeSpec& spec :
       {LatticeSpec{Space::H2, 40, 1, 0.2}, LatticeSpec{Space::H3, 16, 6, 0.0}}) {
    const Lattice lat(m, spec);
    for (double phi : {0.37, -2.1}) {
      std::vector<Object> objs = symmetry_objects(), rot;
      for (const Object& o : objs) rot.push_back(rotated(o, phi, false));
      ExtendedObjects e0(m, objs, kG), e1(m, rot, kG);
      std::vector<uint8_t> c0, c1;
      std::vector<int16_t> o0, o1;
      rasterise(lat, e0, 0, c0, o0);
      rasterise(lat, e1, 0, c1, o1);
      const auto differ = [&](size_t p, size_t q) {
        return lat.is_open(q) && (c0[p] != c0[q] || o0[p] != o0[q]);
      };
      size_t edges = 0;
      for (size_t idx = 0; idx < lat.size(); ++idx) {
        if (!lat.is_open(idx)) continue;
        edges += differ(idx, idx + 1) + differ(idx, idx + lat.stride_y());
      }
      size_t compared = 0, mismatches = 0, skipped = 0;
      for (size_t idx = 0; idx < lat.size(); ++idx) {
        if (!lat.is_open(idx)) continue;
        const size_t back = lat.nearest(rotate(-phi, lat.xh(idx)), lat.alpha(idx));
        if (back == Lattice::npos || !lat.is_open(back)) {
          ++skipped;  // the rotated-back point falls on the rim or the hole
          continue;
        }
        ++compared;
        if (c1[idx] == c0[back] && o1[idx] == o0[back]) continue;
        ++mismatches;
        bool band = false;
        for (long dj = -1; dj <= 1; ++dj)
          for (long di = -1; di <= 1; ++di) {
            const size_t n = back + dj * static_cast<long>(lat.stride_y()) + di;
            band |= differ(back, n) || !lat.is_open(n);
          }
        ASSERT_TRUE(band) << "turn " << phi << ": " << show_cell(lat, idx) << " is "
                          << cell_class_name(CellClass(c1[idx])) << "/" << o1[idx]
                          << ", its rotated-back nearest " << show_cell(lat, back) << " is "
                          << cell_class_name(CellClass(c0[back])) << "/" << o0[back]
                          << " with no other class next to it (" << space_name(spec.space) << ")";
      }
      std::printf(
          "[ stats    ] turn %+.2f rad %s: %zu cells compared, %zu mismatches, boundary %zu "
          "neighbour "
          "pairs (%.3f mismatches per pair), %zu skipped at the rim/hole\n",
          phi, space_name(spec.space), compared, mismatches, edges,
          edges ? static_cast<double>(mismatches) / edges : 0.0, skipped);
      EXPECT_LE(mismatches, edges / 2);
      EXPECT_GT(edges, 50u);
    }
  }
}

// ---- 5. prediction ----

namespace {

Object moving(MotionType type, const Vec2& p0, const Vec2& v0, double a0 = 0, double w0 = 0) {
  Object o = fixed_object(Role::target, sphere(0.03), p0, a0);
  o.motion.type = type;
  o.motion.velocity = v0;
  o.motion.angular_velocity = w0;
  return o;
}

Object waypoint_body(std::vector<Waypoint> w) {
  Object o = fixed_object(Role::obstacle, box(0.02, 0.2), w.front().position, w.front().angle);
  o.motion.type = MotionType::kinematic;
  o.motion.waypoints = std::move(w);
  return o;
}

// 1e-12 (m, m/s, rad): the closed forms and predict() evaluate the same few operations on values
// of O(1–10), in a different order at most: a few ulps of 10, i.e. < 1e-14.
constexpr double kTol = 1e-12;

void expect_state(const ObjectState& s, const Vec2& p, double a, const Vec2& v, double w,
                  const std::string& what) {
  EXPECT_NEAR((s.position - p).norm(), 0, kTol)
      << what << ": position " << show(s.position) << " vs " << show(p);
  EXPECT_NEAR(s.angle, a, kTol) << what;
  EXPECT_NEAR((s.velocity - v).norm(), 0, kTol)
      << what << ": velocity " << show(s.velocity) << " vs " << show(v);
  EXPECT_NEAR(s.angular_velocity, w, kTol) << what;
}

}  // namespace

TEST(Prediction, DynamicBodyIsTheBallisticClosedForm) {
  const Vec2 p0(0.58, 0.60), v0(-0.7, 2.3);
  const Object o = moving(MotionType::dynamic, p0, v0, 0.4);
  for (double t : {0.0, 0.013, 0.24, 0.5, 1.7, 4.0}) {
    const Vec2 p = p0 + v0 * t - 0.5 * kG * t * t * Vec2::UnitY();
    expect_state(predict(o, t, kG), p, 0.4, v0 - kG * t * Vec2::UnitY(), 0,
                 "dynamic t = " + num(t));
  }
  // Gravity is a parameter: zero gravity is a straight line.
  expect_state(predict(o, 0.8, 0.0), p0 + 0.8 * v0, 0.4, v0, 0, "no gravity");
}

TEST(Prediction, KinematicAndStaticBodies) {
  // Constant velocity and spin (no gravity: scripted bodies ignore it).
  const Object k = moving(MotionType::kinematic, Vec2(0.1, 0.2), Vec2(0.3, -0.4), 0.5, -2.0);
  for (double t : {0.0, 0.25, 1.5})
    expect_state(predict(k, t, kG), Vec2(0.1 + 0.3 * t, 0.2 - 0.4 * t), 0.5 - 2.0 * t,
                 Vec2(0.3, -0.4), -2.0, "kinematic t = " + num(t));
  // Static: stays put whatever its (ignored) velocity.
  Object s = moving(MotionType::fixed, Vec2(0.4, -0.1), Vec2(1.0, 1.0), 0.7, 3.0);
  for (double t : {0.0, 0.3, 10.0})
    expect_state(predict(s, t, kG), Vec2(0.4, -0.1), 0.7, Vec2::Zero(), 0, "static");
  // Timed waypoints: piecewise-linear in position and angle, velocity the slope of the piece;
  // before the first and after the last waypoint the body rests there (zero velocity).
  const Object w = waypoint_body(
      {{0.1, Vec2(0.0, 0.0), 0.0}, {0.3, Vec2(0.2, 0.4), 1.0}, {0.6, Vec2(0.2, 0.1), -0.5}});
  expect_state(predict(w, 0.0, kG), Vec2(0.0, 0.0), 0.0, Vec2::Zero(), 0,
               "before the first waypoint");
  expect_state(predict(w, 0.1, kG), Vec2(0.0, 0.0), 0.0, Vec2::Zero(), 0, "at the first waypoint");
  expect_state(predict(w, 0.15, kG), Vec2(0.05, 0.1), 0.25, Vec2(1.0, 2.0), 5.0, "first piece");
  expect_state(predict(w, 0.3, kG), Vec2(0.2, 0.4), 1.0, Vec2(1.0, 2.0), 5.0,
               "at the middle waypoint");
  expect_state(predict(w, 0.5, kG), Vec2(0.2, 0.2), 0.0, Vec2(0.0, -1.0), -5.0, "second piece");
  expect_state(predict(w, 0.6, kG), Vec2(0.2, 0.1), -0.5, Vec2::Zero(), 0, "at the last waypoint");
  expect_state(predict(w, 2.0, kG), Vec2(0.2, 0.1), -0.5, Vec2::Zero(), 0,
               "after the last waypoint");
}

TEST(Prediction, LostTimeIsTheRootOfTheClosedForm) {
  // z0 + vz t − g t²/2 = z_lost, the later root: t = (vz + √(vz² + 2g(z0 − z_lost)))/g.
  for (const Vec2& v0 : {Vec2(0, 0), Vec2(0.4, 1.5), Vec2(-0.2, -0.8)}) {
    Object o = moving(MotionType::dynamic, Vec2(0.58, 0.60), v0);
    o.lost_below = -0.05;
    const double h = 0.60 + 0.05, root = (v0.y() + std::sqrt(v0.y() * v0.y() + 2 * kG * h)) / kG;
    EXPECT_NEAR(lost_time(o, kG), root, 1e-12) << show(v0);
    EXPECT_NEAR(predict(o, lost_time(o, kG), kG).position.y(), -0.05, 1e-12) << show(v0);
  }
  // Ball of the Fig. 2 scenario: dropped at rest from 0.60 m, lost below −0.05 m: √(2·0.65/g) s.
  Object ball = moving(MotionType::dynamic, Vec2(0.58, 0.60), Vec2::Zero());
  ball.lost_below = -0.05;
  EXPECT_NEAR(lost_time(ball, kG), std::sqrt(2 * 0.65 / kG), 1e-15);
  // Never lost: no line, or a scripted body moving up; already below: lost at once.
  ball.lost_below = -kInf;
  EXPECT_EQ(lost_time(ball, kG), kInf);
  Object up = moving(MotionType::kinematic, Vec2(0, 0.2), Vec2(0.1, 0.3));
  up.lost_below = 0.0;
  EXPECT_EQ(lost_time(up, kG), kInf);
  Object down = moving(MotionType::kinematic, Vec2(0, 0.2), Vec2(0.1, -0.4));
  down.lost_below = 0.0;
  EXPECT_NEAR(lost_time(down, kG), 0.5, 1e-15);
  ball.lost_below = 0.7;
  EXPECT_EQ(lost_time(ball, kG), 0.0);
}

TEST(Prediction, LostTimeOfWaypointBodiesIsTheCrossingOfTheirPath) {
  // Regression (scenario.cpp): lost_time() stepped waypoint paths at 1 ms, from the Motion's
  // `position` (which waypoints override), up to the last waypoint time. It answered up to 1 ms
  // late, never lost a body whose crossing fell after the last step (this path ends below the line
  // and stays there, yet it was +inf), and lost at once a body whose Motion position was unset.
  Object w = waypoint_body(
      {{0.0, Vec2(0.3, 0.2), 0}, {0.0105, Vec2(0.3, 0.2), 0}, {0.0109, Vec2(0.3, -0.2), 0}});
  w.lost_below = 0.0;
  EXPECT_NEAR(lost_time(w, kG), 0.0107, 1e-15);
  // Crossing inside the first piece: z = 0.5 − 2t reaches 0.1 at t = 0.2.
  Object v = waypoint_body({{0.0, Vec2(0, 0.5), 0}, {0.5, Vec2(0, -0.5), 0}});
  v.lost_below = 0.1;
  EXPECT_NEAR(lost_time(v, kG), 0.2, 1e-15);
  EXPECT_NEAR(predict(v, lost_time(v, kG), kG).position.y(), 0.1, 1e-15);
  // The path, not Motion::position, decides.
  v.motion.position = Vec2(0, -1);
  EXPECT_NEAR(lost_time(v, kG), 0.2, 1e-15);
  // A path that dips and comes back is lost at its first crossing; one that stays above, never.
  Object d =
      waypoint_body({{0.1, Vec2(0, 0.5), 0}, {0.3, Vec2(0, 0.0), 0}, {0.5, Vec2(0, 0.5), 0}});
  d.lost_below = 0.2;
  EXPECT_NEAR(lost_time(d, kG), 0.22, 1e-15);
  d.lost_below = -0.1;
  EXPECT_EQ(lost_time(d, kG), kInf);
  // After advance() the crossing moves by the same time.
  d.lost_below = 0.2;
  EXPECT_NEAR(lost_time(advance(d, 0.15, kG), kG), 0.07, 1e-15);
}

TEST(Prediction, AdvanceThenPredictIsPredictLater) {
  std::vector<Object> objs{
      moving(MotionType::dynamic, Vec2(0.58, 0.60), Vec2(0.3, 1.1), 0.2),
      moving(MotionType::kinematic, Vec2(0.1, 0.2), Vec2(0.3, -0.4), 0.5, -2.0),
      moving(MotionType::fixed, Vec2(0.4, -0.1), Vec2::Zero(), 0.7),
      waypoint_body(
          {{0.1, Vec2(0.0, 0.0), 0.0}, {0.3, Vec2(0.2, 0.4), 1.0}, {0.6, Vec2(0.2, 0.1), -0.5}}),
  };
  objs[0].lost_below = -0.05;
  for (const Object& o : objs)
    for (double t0 : {0.0, 0.05, 0.2, 0.45, 0.9}) {
      const Object a = advance(o, t0, kG);
      for (double t : {0.0, 0.07, 0.3, 0.8}) {
        const ObjectState s = predict(o, t0 + t, kG);
        expect_state(
            predict(a, t, kG), s.position, s.angle, s.velocity, s.angular_velocity,
            std::string(motion_name(o.motion.type)) + " t0 = " + num(t0) + " t = " + num(t));
      }
      if (std::isfinite(o.lost_below) && t0 < lost_time(o, kG)) {
        EXPECT_NEAR(lost_time(a, kG), lost_time(o, kG) - t0, 1e-12)
            << motion_name(o.motion.type) << " " << t0;
      }
    }
}

// ---- 6. presence ----

TEST(ExtendedPresence, TargetIsAbsentFromItsLostTimeOn) {
  const LimbModel m;
  Object ball = moving(MotionType::dynamic, Vec2(0.58, 0.60), Vec2::Zero());
  ball.lost_below = -0.05;
  Object late = ball;  // a second target thrown up, lost later
  late.motion.position = Vec2(-0.4, 0.3);
  late.motion.velocity = Vec2(0, 1.0);
  const double t_lost = lost_time(ball, kG), t_late = lost_time(late, kG);
  ASSERT_LT(t_lost, t_late);
  for (Narrowphase np : {Narrowphase::fast, Narrowphase::fcl}) {
    ExtendedOptions opt;
    opt.narrowphase = np;
    ExtendedObjects one(m, {ball}, kG, opt);
    // The hand straight through the ball's last position (0.58, −0.05).
    const Vec2 wrist(0.50, -0.05), tip(0.62, -0.05);
    one.set_time(t_lost - 1e-9);
    EXPECT_TRUE(one.present(0));
    EXPECT_TRUE(one.target_ahead());
    EXPECT_TRUE(one.any_present());
    EXPECT_EQ(one.hand_touch(wrist, tip).cls, CellClass::target);
    one.set_time(t_lost);
    EXPECT_FALSE(one.present(0));
    EXPECT_FALSE(one.target_ahead());
    EXPECT_FALSE(one.any_present());
    EXPECT_EQ(one.hand_touch(wrist, tip).cls, CellClass::free);
    EXPECT_TRUE(
        one.touches(forward_kinematics(m, joints({std::atan2(-0.05, 0.58), kPi, 0}))).empty());
    one.set_time(t_lost + 1.0);
    EXPECT_FALSE(one.present(0));
    EXPECT_FALSE(one.target_ahead());
    // set_time() is a pure function of t: going back brings the target back.
    one.set_time(0.0);
    EXPECT_TRUE(one.present(0));
    EXPECT_TRUE(one.target_ahead());

    ExtendedObjects two(m, {ball, late}, kG, opt);
    two.set_time(0.5 * (t_lost + t_late));
    EXPECT_FALSE(two.present(0));
    EXPECT_TRUE(two.present(1));
    EXPECT_TRUE(two.target_ahead());
    two.set_time(t_late);
    EXPECT_FALSE(two.target_ahead());
    EXPECT_FALSE(two.any_present());
  }
}

TEST(ExtendedPresence, ObstaclesAreNeverLost) {
  // Regression (extended.cpp): lost_below is a target's (scenario.hpp: "a target whose centre falls
  // below this height is lost"), but ExtendedObjects dropped any object past its lost time, so a
  // falling obstacle given a lost_below vanished from the planner's images while still there.
  const LimbModel m;
  Object rock = moving(MotionType::dynamic, Vec2(0.3, 0.3), Vec2::Zero());
  rock.role = Role::obstacle;
  rock.lost_below = 0.1;
  const double t = lost_time(rock, kG);
  ExtendedObjects ext(m, {rock}, kG);
  ext.set_time(t + 0.05);
  EXPECT_TRUE(ext.present(0));
  EXPECT_FALSE(ext.target_ahead());
  const Vec2 c = predict(rock, t + 0.05, kG).position;
  EXPECT_EQ(ext.hand_touch(c - Vec2(0.06, 0), c + Vec2(0.06, 0)).cls, CellClass::obstacle);
}

TEST(ExtendedClearUntil, NothingComesNearBeforeThePromisedTime) {
  // clear_until() lets the wave skip front cells whose arm and hand are clear for certain. The
  // independent check is the queries themselves: at every later time before the promise, on the
  // lattice's own wrist positions, arm_touch() must be −1 and hand_may_touch() false. Objects: a
  // thrown ball, a spinning kinematic bar, a box on a waypoint path and a fixed capsule; with and
  // without a speed allowance and a ground plane. The promise must also be useful (not always now).
  const LimbModel m;
  LatticeSpec spec;
  spec.space = Space::H2;
  spec.r = 40;
  const Lattice lat(m, spec);
  Object ball = moving(MotionType::dynamic, Vec2(0.1, 0.7), Vec2(1.5, 0.5));
  ball.role = Role::target;
  Object bar = moving(MotionType::kinematic, Vec2(-0.3, 0.2), Vec2(0.8, 0.0), 0.3, 4.0);
  bar.shape = box(0.02, 0.3);
  Object path = fixed_object(Role::obstacle, box(0.05, 0.05), Vec2(0, 0));
  path.motion.type = MotionType::kinematic;
  path.motion.waypoints = {{0.0, Vec2(0.5, -0.3), 0.0}, {0.2, Vec2(0.2, -0.2), 1.0}, {0.5, Vec2(0.4, 0.1), 0.0}};
  const Object cap = fixed_object(Role::obstacle, capsule(0.02, 0.2), Vec2(-0.2, -0.4), 0.7);
  std::mt19937_64 rng(11);
  size_t promised = 0, checked = 0, cases = 0;
  for (const double slack : {0.0, 0.02})
    for (const double ground : {-std::numeric_limits<double>::infinity(), -0.35}) {
      ExtendedOptions opt;
      opt.time_slack = slack;
      opt.ground_z = ground;
      opt.obstacle_margin = 0.01;
      opt.target_margin = 0.005;
      ExtendedObjects ext(m, {ball, bar, path, cap}, kG, opt), probe(m, {ball, bar, path, cap}, kG, opt);
      std::uniform_real_distribution<double> T(0.0, 0.45), F(0.0, 1.0);
      for (int n = 0; n < 40; ++n) {
        const double t = T(rng);
        ext.set_time(t);
        for (size_t idx = 0; idx < lat.plane_size(); idx += 7) {
          if (!lat.open()[idx]) continue;
          const Vec2& e = lat.elbow_at(idx);
          const Vec2& w = lat.wrist_at(idx);
          const Aabb2 armbox{Vec2(0, 0).cwiseMin(e).cwiseMin(w), Vec2(0, 0).cwiseMax(e).cwiseMax(w)};
          const double until = ext.clear_until(armbox);
          ++cases;
          ASSERT_GE(until, t);
          EXPECT_LE(until, t + ExtendedObjects::kClearAhead + 1e-12);
          if (until <= t) continue;
          ++promised;
          for (double f : {0.0, F(rng), F(rng), 0.999}) {
            probe.set_time(t + f * (until - t));
            ++checked;
            ASSERT_EQ(probe.arm_touch(e, w), -1) << "t " << t << " until " << until << " f " << f;
            ASSERT_FALSE(probe.hand_may_touch(w)) << "t " << t << " until " << until << " f " << f;
          }
        }
      }
    }
  // Four objects around the limb, two of them fast (the ball up to ≈ 6 m/s), leave few arms far
  // from all of them: ≈ 3.4% of the cases here get a promise.
  EXPECT_GT(promised, cases / 100) << "the bound should clear the arms far from every object";
  EXPECT_GT(checked, 1000u);
}

// ---- limbs of 2 to 5 segments ----

TEST(ExtendedN, ClassifyOfAnyLimbIsTheRuleAppliedToItsSegmentTouches) {
  // classify() of a limb of n segments against the outcome rule applied to touches(), the list of
  // every (object, segment) pair in contact: an obstacle on any segment or a target on the upper
  // arm or forearm makes the pose an obstacle; else a target on the hand or a finger makes it a
  // target; else it is free. Objects are random shapes placed near random points of the limb so
  // that every class occurs often; both narrowphases; margins on, so the inflated radii count. The
  // rule and classify() use the same capsule tests, so they must agree on every case.
  for (int n = 2; n <= kMaxSegments; ++n) {
    const LimbModel m = default_limb(n);
    Rng rng(700 + static_cast<uint64_t>(n));
    int counts[3] = {0, 0, 0};
    for (int it = 0; it < 1500; ++it) {
      JointVec q = JointVec::Zero(n);
      for (int k = 0; k < n; ++k) q[k] = rng.u(m.limits[static_cast<size_t>(k)].lo, m.limits[static_cast<size_t>(k)].hi);
      const LimbPose p = forward_kinematics(m, q);
      std::vector<Object> objs;
      const int count = rng.i(1, 3);
      for (int o = 0; o < count; ++o) {
        const int seg = rng.i(0, n - 1);
        const Vec2 near = p.point[static_cast<size_t>(seg)] + rng.u(0, 1) * (p.point[static_cast<size_t>(seg + 1)] - p.point[static_cast<size_t>(seg)]) +
                          Vec2(rng.u(-0.06, 0.06), rng.u(-0.06, 0.06));
        const ShapeType t = static_cast<ShapeType>(rng.i(0, 3));
        objs.push_back(fixed_object(rng.coin(0.5) ? Role::target : Role::obstacle, random_shape(rng, t), near, rng.u(-kPi, kPi)));
      }
      ExtendedOptions opt;
      opt.obstacle_margin = 0.004;
      opt.target_margin = 0.002;
      for (const Narrowphase np : {Narrowphase::fast, Narrowphase::fcl}) {
        opt.narrowphase = np;
        ExtendedObjects ext(m, objs, kG, opt);
        bool obstacle = false, target = false;
        for (const SegmentTouch& st : ext.touches(p)) {
          const bool on_target = objs[static_cast<size_t>(st.object)].role == Role::target;
          if (!on_target || st.segment < Segment::hand) obstacle = true;
          else target = true;
        }
        const CellClass want = obstacle ? CellClass::obstacle : (target ? CellClass::target : CellClass::free);
        const Touch got = ext.classify(p);
        ASSERT_EQ(got.cls, want) << n << " segments, case " << it << (np == Narrowphase::fcl ? " (fcl)" : " (fast)");
        if (want != CellClass::free) {
          ASSERT_GE(got.object, 0);
        }
        ++counts[static_cast<int>(want)];
      }
    }
    // Every class is exercised (so the test can fail in each direction; about 100 free, a few
    // hundred target and the rest obstacle poses of the 3000), except that a limb without a hand
    // has nothing that may touch a target.
    EXPECT_GT(counts[0], 50) << n << " segments";
    EXPECT_GT(counts[2], 50) << n << " segments";
    if (n == 2) {
      EXPECT_EQ(counts[1], 0);
    } else {
      EXPECT_GT(counts[1], 50) << n << " segments";
    }
  }
}

TEST(ExtendedN, TheGroundUnderAFingerAndTheReachOfTheFingers) {
  // A finger dipped below world.ground_z is an obstacle pose even when the hand is above it; and
  // the reach that hand_may_touch() promises covers the fingers: an object the fingertip reaches
  // is never ruled out at that wrist.
  const LimbModel m = default_limb(4);
  ExtendedOptions opt;
  // Straight down from the shoulder with the finger bent further down: the wrist is at z = −0.6.
  JointVec q = joints({-kPi / 2 + 0.6, kPi, 0.0, -1.2});
  LimbPose p = forward_kinematics(m, q);
  opt.ground_z = std::min(p.wrist.y(), p.point[3].y()) - m.radius - 0.001;  // the palm clears it
  ExtendedObjects e2(m, {}, kG, opt);
  ASSERT_GT(p.point[3].y(), p.tip.y()) << "the finger must point down past the palm";
  ASSERT_LE(p.tip.y() - m.radius, opt.ground_z) << "the fingertip must dip below the ground";
  EXPECT_EQ(e2.classify(p).cls, CellClass::obstacle);
  EXPECT_EQ(e2.classify(p).object, kGroundObject);
  opt.ground_z = p.tip.y() - m.radius - 0.001;  // below everything
  ExtendedObjects e3(m, {}, kG, opt);
  EXPECT_EQ(e3.classify(p).cls, CellClass::free);
  // The straight hand's tip is 0.12 m from the wrist: a small ball there is within reach.
  q = joints({0.0, kPi, 0.0, 0.0});
  p = forward_kinematics(m, q);
  ExtendedObjects ball(m, {fixed_object(Role::target, sphere(0.005), p.tip + Vec2(0.01, 0))}, kG, {});
  EXPECT_TRUE(ball.hand_may_touch(p.wrist));
  EXPECT_EQ(ball.classify(p).cls, CellClass::target);
}
