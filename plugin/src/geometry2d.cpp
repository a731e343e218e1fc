#include "limbwave/geometry2d.hpp"

#include <algorithm>
#include <cmath>

namespace limbwave {

static double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) { return (p - closest_on_segment(p, a, b)).norm(); }

static bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

double segment_segment_distance(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  if (segments_cross(a, b, c, d)) return 0.0;
  return std::min({point_segment_distance(a, c, d), point_segment_distance(b, c, d),
                   point_segment_distance(c, a, b), point_segment_distance(d, a, b)});
}

static bool polygon_contains(const std::vector<Vec2>& poly, const Vec2& p) {
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i)
    if (cross(poly[(i + 1) % n] - poly[i], p - poly[i]) < 0) return false;
  return true;
}

double segment_polygon_distance(const Vec2& a, const Vec2& b, const std::vector<Vec2>& poly) {
  if (polygon_contains(poly, a) || polygon_contains(poly, b)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) d = std::min(d, segment_segment_distance(a, b, poly[i], poly[(i + 1) % n]));
  return d;
}

static Vec2 rot(double ang, const Vec2& v) {
  const double c = std::cos(ang), s = std::sin(ang);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

PlacedShape place(const Shape& s, const ObjectState& st) {
  PlacedShape p;
  place_into(s, st, p);
  return p;
}

void place_into(const Shape& s, const ObjectState& st, PlacedShape& p) {
  p.type = s.type;
  p.center = st.position;
  p.radius = 0;
  p.polygon.clear();
  auto bound_points = [&p](const Vec2* pts, size_t n, double pad) {
    p.box.lo = p.box.hi = pts[0];
    for (size_t i = 0; i < n; ++i) {
      p.box.lo = p.box.lo.cwiseMin(pts[i]);
      p.box.hi = p.box.hi.cwiseMax(pts[i]);
    }
    p.box = p.box.inflated(pad);
  };
  switch (s.type) {
    case ShapeType::sphere:
      p.radius = s.radius;
      p.box = {st.position - Vec2(s.radius, s.radius), st.position + Vec2(s.radius, s.radius)};
      break;
    case ShapeType::capsule: {
      p.radius = s.radius;
      const Vec2 axis = rot(st.angle, Vec2(0, 0.5 * s.length));
      p.cap_a = st.position - axis;
      p.cap_b = st.position + axis;
      const Vec2 ends[2] = {p.cap_a, p.cap_b};
      bound_points(ends, 2, s.radius);
      break;
    }
    case ShapeType::box: {
      const double hx = 0.5 * s.size.x(), hz = 0.5 * s.size.y();
      const Vec2 corners[4] = {Vec2(-hx, -hz), Vec2(hx, -hz), Vec2(hx, hz), Vec2(-hx, hz)};
      for (const Vec2& c : corners) p.polygon.push_back(st.position + rot(st.angle, c));
      bound_points(p.polygon.data(), p.polygon.size(), 0);
      break;
    }
    case ShapeType::polygon:
      for (const Vec2& v : s.vertices) p.polygon.push_back(st.position + rot(st.angle, v));
      bound_points(p.polygon.data(), p.polygon.size(), 0);
      break;
  }
}

double segment_shape_distance(const Vec2& a, const Vec2& b, const PlacedShape& s) {
  switch (s.type) {
    case ShapeType::sphere: return std::max(0.0, point_segment_distance(s.center, a, b) - s.radius);
    case ShapeType::capsule: return std::max(0.0, segment_segment_distance(a, b, s.cap_a, s.cap_b) - s.radius);
    case ShapeType::box:
    case ShapeType::polygon: return segment_polygon_distance(a, b, s.polygon);
  }
  return 0;
}

bool shape_contains(const PlacedShape& s, const Vec2& p) {
  switch (s.type) {
    case ShapeType::sphere: return (p - s.center).norm() <= s.radius;
    case ShapeType::capsule: return point_segment_distance(p, s.cap_a, s.cap_b) <= s.radius;
    case ShapeType::box:
    case ShapeType::polygon: return polygon_contains(s.polygon, p);
  }
  return false;
}

}  // namespace limbwave
