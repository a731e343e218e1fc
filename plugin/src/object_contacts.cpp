#include "limbwave/object_contacts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "limbwave/geometry2d.hpp"
#include "limbwave/prediction.hpp"

namespace limbwave {
namespace {

Vec2 perp(const Vec2& r) { return {-r.y(), r.x()}; }  // ω × r in the x–z plane, ω about the body axis

// Signed distance from p to the surface of the placed shape (negative inside) and the outward unit
// normal at the nearest surface point.
double signed_distance(const Vec2& p, const PlacedShape& s, Vec2& n) {
  auto away = [&](const Vec2& q, double r) {
    const Vec2 d = p - q;
    const double L = d.norm();
    n = L > 1e-12 ? Vec2(d / L) : Vec2(0, 1);
    return L - r;
  };
  switch (s.type) {
    case ShapeType::sphere: return away(s.center, s.radius);
    case ShapeType::capsule: return away(closest_on_segment(p, s.cap_a, s.cap_b), s.radius);
    case ShapeType::box:
    case ShapeType::polygon: {
      const std::vector<Vec2>& P = s.polygon;
      const size_t m = P.size();
      bool inside = true;
      double deepest = -std::numeric_limits<double>::infinity(), nearest = std::numeric_limits<double>::infinity();
      Vec2 n_in(0, 1), n_out(0, 1);
      for (size_t i = 0; i < m; ++i) {
        const Vec2 a = P[i], b = P[(i + 1) % m], e = b - a;
        const double L = e.norm();
        if (L <= 0) continue;
        const Vec2 out(e.y() / L, -e.x() / L);  // counter-clockwise: the outward normal is on the right
        const double h = (p - a).dot(out);
        if (h > 0) inside = false;
        if (h > deepest) deepest = h, n_in = out;
        const double u = std::clamp((p - a).dot(e) / (L * L), 0.0, 1.0);
        const Vec2 d = p - (a + u * e);
        const double dl = d.norm();
        if (dl < nearest) nearest = dl, n_out = dl > 1e-12 ? Vec2(d / dl) : out;
      }
      if (inside) {
        n = n_in;
        return deepest;
      }
      n = n_out;
      return nearest;
    }
  }
  return std::numeric_limits<double>::infinity();
}

// A ball's flight as parabolic pieces, each starting at a contact (the first at the prediction's
// instant) with the state after it.
struct Ball {
  struct Piece {
    double t0;
    Vec2 p0, v0;
  };
  int index = -1;
  int contacts = 0;
  std::vector<Piece> pieces;
  const Piece& last() const { return pieces.back(); }
  Vec2 at(double t, double g) const { return at(last(), t, g); }
  Vec2 vel(double t, double g) const { return last().v0 + Vec2(0, -g * (t - last().t0)); }
  static Vec2 at(const Piece& q, double t, double g) {
    const double s = t - q.t0;
    return q.p0 + q.v0 * s + Vec2(0, -0.5 * g * s * s);
  }
  void restart(double t, const Vec2& p, const Vec2& v) { pieces.push_back({t, p, v}); }
};

}  // namespace

PredictedContacts predict_object_contacts(const std::vector<Object>& objects, double g, const ContactPrediction& opt) {
  PredictedContacts out;
  out.objects = objects;
  if (!(opt.horizon > 0) || !(opt.dt > 0) || !(opt.sample > 0)) return out;
  std::vector<Ball> balls;
  for (size_t i = 0; i < objects.size(); ++i) {
    const Object& o = objects[i];
    if (o.motion.type != MotionType::dynamic || o.shape.type != ShapeType::sphere) continue;
    Ball b;
    b.index = static_cast<int>(i);
    b.restart(0.0, o.motion.position, o.motion.velocity);
    balls.push_back(b);
  }
  if (balls.empty()) return out;
  std::vector<int> others;  // bodies a ball can meet that move by their own script
  for (size_t j = 0; j < objects.size(); ++j)
    if (objects[j].motion.type != MotionType::dynamic) others.push_back(static_cast<int>(j));

  // The gap between ball a and body j at time t (ball centres flown from their current state) and
  // the normal pointing from j towards a.
  PlacedShape placed;
  auto gap_body = [&](const Ball& a, int j, double t, Vec2& n, ObjectState& st) {
    st = predict(objects[static_cast<size_t>(j)], t, g);
    place_into(objects[static_cast<size_t>(j)].shape, st, placed);
    return signed_distance(a.at(t, g), placed, n) - objects[static_cast<size_t>(a.index)].shape.radius;
  };
  auto gap_ball = [&](const Ball& a, const Ball& b, double t, Vec2& n) {
    const Vec2 d = a.at(t, g) - b.at(t, g);
    const double L = d.norm();
    n = L > 1e-12 ? Vec2(d / L) : Vec2(0, 1);
    return L - objects[static_cast<size_t>(a.index)].shape.radius - objects[static_cast<size_t>(b.index)].shape.radius;
  };
  // The instant in (lo, hi] at which a gap that is positive at lo and not at hi closes.
  auto bisect = [](double lo, double hi, auto&& gap) {
    while (hi - lo > 1e-6) {
      const double mid = 0.5 * (lo + hi);
      (gap(mid) > 0 ? lo : hi) = mid;
    }
    return hi;
  };

  const int steps = static_cast<int>(std::ceil(opt.horizon / opt.dt - 1e-9));
  for (int k = 1; k <= steps; ++k) {
    const double t_prev = (k - 1) * opt.dt, t = std::min(k * opt.dt, opt.horizon);
    for (size_t ia = 0; ia < balls.size(); ++ia) {
      Ball& a = balls[ia];
      if (a.contacts >= opt.max_contacts) continue;
      const Object& oa = objects[static_cast<size_t>(a.index)];
      Vec2 n;
      ObjectState st;
      for (const int j : others) {
        if (gap_body(a, j, t, n, st) > 0) continue;
        const double tc = gap_body(a, j, t_prev, n, st) > 0 ? bisect(t_prev, t, [&](double s) { return gap_body(a, j, s, n, st); }) : t_prev;
        gap_body(a, j, tc, n, st);
        const Object& oj = objects[static_cast<size_t>(j)];
        const Vec2 pa = a.at(tc, g), va = a.vel(tc, g);
        const Vec2 r = pa - oa.shape.radius * n - st.position;  // the contact point on j, from j's origin
        const Vec2 vrel = va - (st.velocity + st.angular_velocity * perp(r));
        const double vn = vrel.dot(n);
        if (vn >= 0) continue;  // resting or separating: no impulse
        const double e = oa.restitution * oj.restitution, mu = oa.friction * oj.friction;
        const double dvn = -(1 + e) * vn;
        Vec2 dv = dvn * n;
        const Vec2 vt = vrel - vn * n;
        const double vtl = vt.norm();
        if (vtl > 1e-12) dv -= std::min(mu * dvn, (2.0 / 7.0) * vtl) * (vt / vtl);
        a.restart(tc, pa, va + dv);
        ++a.contacts;
        ++out.contacts;
        if (out.first < 0 || tc < out.first) out.first = tc;
        break;  // one contact per ball and step
      }
      for (size_t ib = ia + 1; ib < balls.size(); ++ib) {
        Ball& b = balls[ib];
        if (b.contacts >= opt.max_contacts || gap_ball(a, b, t, n) > 0) continue;
        const double tc = gap_ball(a, b, t_prev, n) > 0 ? bisect(t_prev, t, [&](double s) { return gap_ball(a, b, s, n); }) : t_prev;
        gap_ball(a, b, tc, n);
        const Vec2 pa = a.at(tc, g), pb = b.at(tc, g), va = a.vel(tc, g), vb = b.vel(tc, g);
        const double vn = (va - vb).dot(n);
        if (vn >= 0) continue;
        const Object& ob = objects[static_cast<size_t>(b.index)];
        const double ma = std::max(oa.mass, 1e-9), mb = std::max(ob.mass, 1e-9);
        const double J = -(1 + oa.restitution * ob.restitution) * vn / (1 / ma + 1 / mb);
        a.restart(tc, pa, va + (J / ma) * n);
        b.restart(tc, pb, vb - (J / mb) * n);
        ++a.contacts, ++b.contacts;
        out.contacts += 1;
        if (out.first < 0 || tc < out.first) out.first = tc;
      }
    }
  }
  // Knocked balls: their pieces sampled every opt.sample seconds, and at every contact, to the horizon.
  for (const Ball& a : balls) {
    if (a.pieces.size() < 2) continue;
    Motion& m = out.objects[static_cast<size_t>(a.index)].motion;
    m.type = MotionType::kinematic;
    m.velocity = a.pieces.front().v0;
    m.angular_velocity = 0;
    m.waypoints.clear();
    const int n = static_cast<int>(std::ceil(opt.horizon / opt.sample - 1e-9));
    size_t piece = 0;
    for (int k = 0; k <= n; ++k) {
      const double t = std::min(k * opt.sample, opt.horizon);
      while (piece + 1 < a.pieces.size() && a.pieces[piece + 1].t0 <= t) {
        ++piece;
        if (a.pieces[piece].t0 < t) m.waypoints.push_back({a.pieces[piece].t0, a.pieces[piece].p0, m.angle});
      }
      m.waypoints.push_back({t, Ball::at(a.pieces[piece], t, g), m.angle});
    }
  }
  return out;
}

}  // namespace limbwave
