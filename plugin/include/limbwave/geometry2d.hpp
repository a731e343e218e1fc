// Exact 2-D distances between a limb segment and the planar object shapes. Everything the planner
// touches lies in the y = 0 plane and every extruded shape is centred on it, so these equal the
// 3-D distances FCL computes (tests/test_extended.cpp checks that they agree).
#pragma once

#include <algorithm>
#include <vector>

#include "limbwave/limb.hpp"
#include "limbwave/prediction.hpp"

namespace limbwave {

struct Aabb2 {
  Vec2 lo{0, 0}, hi{0, 0};
  bool overlaps(const Aabb2& o) const {
    return lo.x() <= o.hi.x() && o.lo.x() <= hi.x() && lo.y() <= o.hi.y() && o.lo.y() <= hi.y();
  }
  Aabb2 inflated(double m) const { return {lo - Vec2(m, m), hi + Vec2(m, m)}; }
};

/// Closest point of [a, b] to p; `frac` ∈ [0, 1] its position along the segment.
inline Vec2 closest_on_segment(const Vec2& p, const Vec2& a, const Vec2& b, double* frac = nullptr) {
  const Vec2 ab = b - a;
  const double L2 = ab.squaredNorm();
  const double s = L2 > 0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
  if (frac) *frac = s;
  return a + s * ab;
}
/// Distance from point p to segment [a, b], m.
double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b);
/// Distance between segments [a, b] and [c, d] (0 if they cross), m.
double segment_segment_distance(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d);
/// Distance from segment [a, b] to a convex polygon (counter-clockwise vertices); 0 if they overlap.
double segment_polygon_distance(const Vec2& a, const Vec2& b, const std::vector<Vec2>& poly);

/// A shape placed in the plane at one instant, in world coordinates.
struct PlacedShape {
  ShapeType type = ShapeType::sphere;
  Vec2 center{0, 0};
  double radius = 0;           ///< sphere, capsule
  Vec2 cap_a{0, 0}, cap_b{0, 0};  ///< capsule axis end points
  std::vector<Vec2> polygon;   ///< box and polygon: world vertices, counter-clockwise
  Aabb2 box;                   ///< tight bounds
};

PlacedShape place(const Shape& s, const ObjectState& st);
/// The same into `out`, reusing its storage (no allocation once the polygon capacity suffices).
void place_into(const Shape& s, const ObjectState& st, PlacedShape& out);
/// Distance between the segment [a, b] and the placed shape (0 when overlapping), m.
double segment_shape_distance(const Vec2& a, const Vec2& b, const PlacedShape& s);
/// Whether a world point lies inside (or on) the placed shape.
bool shape_contains(const PlacedShape& s, const Vec2& p);

}  // namespace limbwave
