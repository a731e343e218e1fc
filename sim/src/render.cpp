#include "limbwave/sim/render.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace limbwave::sim {

namespace {

cv::Vec3b bgr(const cv::Scalar& s) {
  return {static_cast<uchar>(s[0]), static_cast<uchar>(s[1]), static_cast<uchar>(s[2])};
}

// Jet-like colour of v ∈ [0, 1] (blue → cyan → yellow → red), as the paper's potential field.
cv::Vec3b jet(double v) {
  v = std::clamp(v, 0.0, 1.0);
  const double r = std::clamp(1.5 - std::abs(4 * v - 3), 0.0, 1.0);
  const double g = std::clamp(1.5 - std::abs(4 * v - 2), 0.0, 1.0);
  const double b = std::clamp(1.5 - std::abs(4 * v - 1), 0.0, 1.0);
  return {static_cast<uchar>(255 * b), static_cast<uchar>(255 * g), static_cast<uchar>(255 * r)};
}

// Picture of one level: pixel (row, col) ← cell (jp = ny − 1 − row, ip = col), cells in the disk only.
template <class F>
cv::Mat slice(const Lattice& lat, int level, int scale, F cell_colour) {
  const int n = 2 * lat.r() + 1;
  cv::Mat img(n, n, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int row = 0; row < n; ++row)
    for (int col = 0; col < n; ++col) {
      const int i = col - lat.r(), j = lat.r() - row;
      const size_t idx = lat.index(i, j, level);
      if (!lat.in_lattice()[idx]) continue;
      img.at<cv::Vec3b>(row, col) = lat.open()[idx] ? cell_colour(idx) : bgr(colour::closed);
    }
  cv::Mat big;
  cv::resize(img, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
  return big;
}

}  // namespace

cv::Mat render_gcm_slice(const Lattice& lat, const GcmData& ws, int level, int scale) {
  float bmax = 0;
  for (size_t i = 0; i < ws.b.size(); ++i)
    if (std::isfinite(ws.b[i])) bmax = std::max(bmax, ws.b[i]);
  if (bmax <= 0) bmax = 1;
  return slice(lat, level, scale, [&](size_t idx) -> cv::Vec3b {
    if (ws.flag[idx] & kCellFrozen)
      return bgr(ws.cls[idx] == static_cast<uint8_t>(CellClass::target) ? colour::target : colour::obstacle);
    if (!std::isfinite(ws.b[idx])) return {255, 255, 255};
    return jet(ws.b[idx] / bmax);
  });
}

cv::Mat render_wave_slice(const Lattice& lat, const float* u, const std::vector<uint8_t>& ext_cls, int level,
                          int scale) {
  return slice(lat, level, scale, [&](size_t idx) -> cv::Vec3b {
    if (!ext_cls.empty() && ext_cls[idx]) return {0, 0, 0};
    const float v = u[idx];
    if (v <= 0.f) return {255, 255, 255};
    return jet(0.15 + 0.85 * v);
  });
}

cv::Mat render_image_slice(const Lattice& lat, const std::vector<uint8_t>& ext_cls, int level, int scale) {
  return slice(lat, level, scale, [&](size_t idx) -> cv::Vec3b {
    if (ext_cls[idx] == static_cast<uint8_t>(CellClass::target)) return {30, 90, 30};
    if (ext_cls[idx]) return {0, 0, 0};
    return {255, 255, 255};
  });
}

void draw_path(cv::Mat& img, const Lattice& lat, const Trajectory& tr, int scale) {
  if (tr.points.empty()) return;
  auto px = [&](const Vec2& x) {
    const double c = x.x() / lat.cell_m() + lat.r(), r = lat.r() - x.y() / lat.cell_m();
    return cv::Point(static_cast<int>((c + 0.5) * scale), static_cast<int>((r + 0.5) * scale));
  };
  for (size_t i = 1; i < tr.points.size(); ++i)
    cv::line(img, px(tr.points[i - 1].xh), px(tr.points[i].xh), colour::path, 2, cv::LINE_AA);
  cv::circle(img, px(tr.points.front().xh), 2 * scale + 2, colour::start, -1, cv::LINE_AA);
  cv::arrowedLine(img, px(tr.points[tr.points.size() > 6 ? tr.points.size() - 6 : 0].xh), px(tr.points.back().xh),
                  colour::path, 2, cv::LINE_AA, 0, 0.5);
}

cv::Mat render_oblique(const Lattice& lat, const GcmData& ws, const Trajectory* tr, double alpha_star,
                       const Trajectory* rigid) {
  // Screen = (x, z) of the wrist plus α pushed up-right; voxels are painted far (high α) to near.
  const int W = 900, H = 760;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const double s = 280.0 / (lat.model().upper_arm() + lat.model().forearm());  // px per m of wrist motion
  const double span = lat.model().wrist().width();
  const double ax = 0.45 * 280 / std::max(span, 1e-9), ay = -0.30 * 280 / std::max(span, 1e-9);
  auto P = [&](const Vec2& x, double a) {
    const double da = a - lat.model().wrist().lo;
    return cv::Point2d(W * 0.36 + s * x.x() + ax * da, H * 0.62 - s * x.y() + ay * da);
  };
  // The α = α* plane as a translucent parallelogram over the wrist disk.
  {
    cv::Mat layer = img.clone();
    std::vector<cv::Point> poly;
    const double R = lat.model().upper_arm() + lat.model().forearm();
    for (int k = 0; k < 64; ++k) {
      const double ang = 2 * kPi * k / 64;
      poly.push_back(P(Vec2(R * std::cos(ang), R * std::sin(ang)), alpha_star));
    }
    cv::fillConvexPoly(layer, poly, cv::Scalar(120, 230, 255), cv::LINE_AA);
    cv::addWeighted(layer, 0.35, img, 0.65, 0, img);
  }
  const int levels = lat.levels();
  // Obstacles first (far levels to near), then the targets on top and larger: an effective target
  // is often a few cells inside a large obstacle cloud.
  for (int pass = 0; pass < 2; ++pass)
    for (int k = levels - 1; k >= 0; --k) {
      const double a = lat.alpha_of_level(k);
      for (int j = lat.r(); j >= -lat.r(); --j)
        for (int i = -lat.r(); i <= lat.r(); ++i) {
          const size_t idx = lat.index(i, j, k);
          if (!(ws.flag[idx] & kCellFrozen)) continue;
          const bool tgt = ws.cls[idx] == static_cast<uint8_t>(CellClass::target);
          if (tgt != (pass == 1)) continue;
          cv::Scalar c = tgt ? colour::target : colour::obstacle;
          const double shade = 0.55 + 0.45 * (levels - k) / levels;  // nearer levels brighter
          if (!tgt) c = cv::Scalar(c[0] * shade, c[1] * shade, c[2] * shade);
          cv::circle(img, P(lat.xh(idx), a), tgt ? 4 : 2, c, -1, cv::LINE_AA);
        }
    }
  if (rigid && !rigid->points.empty())
    for (size_t i = 1; i < rigid->points.size(); ++i)
      cv::line(img, P(rigid->points[i - 1].xh, alpha_star), P(rigid->points[i].xh, alpha_star), colour::rigid, 3, cv::LINE_AA);
  if (tr && !tr->points.empty()) {
    for (size_t i = 1; i < tr->points.size(); ++i)
      cv::line(img, P(tr->points[i - 1].xh, tr->points[i - 1].alpha), P(tr->points[i].xh, tr->points[i].alpha),
               colour::path, 3, cv::LINE_AA);
    cv::circle(img, P(tr->points.front().xh, tr->points.front().alpha), 8, colour::start, -1, cv::LINE_AA);
  }
  // Axes.
  const Vec2 o(-lat.model().upper_arm() - lat.model().forearm(), -lat.model().upper_arm() - lat.model().forearm());
  cv::arrowedLine(img, P(o, lat.model().wrist().lo), P(o + Vec2(0.2, 0), lat.model().wrist().lo), {0, 0, 0}, 1, cv::LINE_AA);
  cv::arrowedLine(img, P(o, lat.model().wrist().lo), P(o + Vec2(0, 0.2), lat.model().wrist().lo), {0, 0, 0}, 1, cv::LINE_AA);
  cv::arrowedLine(img, P(o, lat.model().wrist().lo), P(o, lat.model().wrist().hi), {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, "x1", P(o + Vec2(0.22, 0), lat.model().wrist().lo), cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, "x2", P(o + Vec2(0, 0.22), lat.model().wrist().lo), cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, "alpha", P(o, lat.model().wrist().hi) + cv::Point2d(5, 0), cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  return img;
}

cv::Mat montage(const std::vector<cv::Mat>& imgs, const std::vector<std::string>& captions, int cols) {
  if (imgs.empty()) return cv::Mat(10, 10, CV_8UC3, cv::Scalar(255, 255, 255));
  int cw = 0, ch = 0;
  for (const cv::Mat& m : imgs) {
    cw = std::max(cw, m.cols);
    ch = std::max(ch, m.rows);
  }
  const int cap = 28, rows = (static_cast<int>(imgs.size()) + cols - 1) / cols;
  cv::Mat out(rows * (ch + cap), cols * cw, CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t n = 0; n < imgs.size(); ++n) {
    const int r = static_cast<int>(n) / cols, c = static_cast<int>(n) % cols;
    imgs[n].copyTo(out(cv::Rect(c * cw, r * (ch + cap) + cap, imgs[n].cols, imgs[n].rows)));
    if (n < captions.size())
      cv::putText(out, captions[n], cv::Point(c * cw + 6, r * (ch + cap) + 20), cv::FONT_HERSHEY_SIMPLEX, 0.55,
                  {0, 0, 0}, 1, cv::LINE_AA);
  }
  return out;
}

cv::Point to_pixel(const WorkspaceView& v, const Vec2& p) {
  return {static_cast<int>(std::lround((p.x() - v.lo.x()) * v.px_per_m)),
          static_cast<int>(std::lround((v.hi.y() - p.y()) * v.px_per_m))};
}

namespace {

void draw_object(cv::Mat& img, const WorkspaceView& v, const Object& o, const ObjectState& st, double alpha) {
  const PlacedShape ps = place(o.shape, st);
  const cv::Scalar c = o.role == Role::target ? colour::ball : colour::bar;
  cv::Mat layer = img.clone();
  switch (ps.type) {
    case ShapeType::sphere:
      cv::circle(layer, to_pixel(v, ps.center), std::max(1, static_cast<int>(ps.radius * v.px_per_m)), c, -1, cv::LINE_AA);
      break;
    case ShapeType::capsule:
      cv::line(layer, to_pixel(v, ps.cap_a), to_pixel(v, ps.cap_b), c,
               std::max(1, static_cast<int>(2 * ps.radius * v.px_per_m)), cv::LINE_AA);
      break;
    case ShapeType::box:
    case ShapeType::polygon: {
      std::vector<cv::Point> pts;
      for (const Vec2& p : ps.polygon) pts.push_back(to_pixel(v, p));
      cv::fillConvexPoly(layer, pts, c, cv::LINE_AA);
      break;
    }
  }
  cv::addWeighted(layer, alpha, img, 1 - alpha, 0, img);
}

void draw_limb(cv::Mat& img, const WorkspaceView& v, const LimbModel& m, const JointVec& q, const cv::Scalar& c,
               double alpha) {
  const LimbPose p = forward_kinematics(m, q);
  const int th = std::max(2, static_cast<int>(2 * m.radius * v.px_per_m));
  cv::Mat layer = img.clone();
  // Every segment, the hand and its fingers lighter; a dot at every joint.
  for (int k = 0; k < p.segments; ++k)
    cv::line(layer, to_pixel(v, p.point[k]), to_pixel(v, p.point[k + 1]), k >= 2 ? c * 0.6 : c, th, cv::LINE_AA);
  for (int k = 0; k < p.segments; ++k) cv::circle(layer, to_pixel(v, p.point[k]), th / 3 + 1, {0, 0, 230}, -1, cv::LINE_AA);
  cv::addWeighted(layer, alpha, img, 1 - alpha, 0, img);
}

}  // namespace

cv::Mat render_workspace(const Scenario& s, const std::vector<ObjectState>& objects, const JointVec& q,
                         const std::vector<JointVec>& ghosts, const std::vector<Vec2>& tip_path,
                         const WorkspaceView& v, const std::string& caption, const std::vector<Vec2>& second_tip_path,
                         const JointVec* second_q) {
  const int W = static_cast<int>((v.hi.x() - v.lo.x()) * v.px_per_m), H = static_cast<int>((v.hi.y() - v.lo.y()) * v.px_per_m);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const LimbModel& m = s.limb;
  // Reach circles of the segments (the paper's dashed grey circles).
  for (double r : {m.upper_arm(), m.upper_arm() + m.forearm(), m.workspace_radius()})
    cv::circle(img, to_pixel(v, Vec2(0, 0)), static_cast<int>(r * v.px_per_m), {200, 200, 200}, 1, cv::LINE_AA);
  if (s.world.ground_z > v.lo.y())
    cv::rectangle(img, to_pixel(v, Vec2(v.lo.x(), s.world.ground_z)), to_pixel(v, Vec2(v.hi.x(), v.lo.y())),
                  {190, 210, 220}, -1);
  for (size_t i = 0; i < s.objects.size() && i < objects.size(); ++i) draw_object(img, v, s.objects[i], objects[i], 1.0);
  for (size_t g = 0; g < ghosts.size(); ++g)
    draw_limb(img, v, m, ghosts[g], {120, 120, 120}, 0.25 + 0.35 * g / std::max<size_t>(1, ghosts.size()));
  for (size_t i = 1; i < tip_path.size(); ++i)
    cv::line(img, to_pixel(v, tip_path[i - 1]), to_pixel(v, tip_path[i]), colour::path, 2, cv::LINE_AA);
  if (second_q) draw_limb(img, v, m, *second_q, colour::rigid, 0.55);
  for (size_t i = 1; i < second_tip_path.size(); ++i)
    cv::line(img, to_pixel(v, second_tip_path[i - 1]), to_pixel(v, second_tip_path[i]), colour::rigid, 2, cv::LINE_AA);
  draw_limb(img, v, m, q, colour::limb, 1.0);
  int y = 24;  // one line per '\n' of the caption
  for (size_t a = 0; a <= caption.size(); y += 24) {
    size_t b = caption.find('\n', a);
    if (b == std::string::npos) b = caption.size();
    cv::putText(img, caption.substr(a, b - a), {10, y}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
    a = b + 1;
  }
  return img;
}

}  // namespace limbwave::sim
