// Plan time against the number of objects: the Fig. 2 falling ball with N = 0, 1, 2, 4 … 64
// obstacles around it (spheres of 2 cm, half static, half moving at 0.2 m/s), for gcm-h3, gcm-h2,
// the oracle and a potential field.
//   object_count OUT.csv OUT.png
// The GCM rows plan in process (GcmPlanner::plan, which is plan_gcm on its model and data; best of 3: wave steps, front queries and the
// stages after the wave); the oracle and pf-intercept rows are the first plan of a closed-loop
// Bullet trial (the wall time the plugin reports for it). Obstacles are placed on a golden-angle
// spiral over the limb's annulus, away from the limb's start pose and from the ball's fall line,
// and every scene passes validate_scenario.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "limbwave/gcm.hpp"
#include "limbwave/geometry2d.hpp"
#include "limbwave/limb.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"

using namespace limbwave;

namespace {

struct Row {
  int n = 0;
  double h3_ms = 0, h2_ms = 0, oracle_ms = 0, pf_ms = 0;
  double h3_build_ms = 0, h3_after_ms = 0;
  size_t h3_steps = 0, h3_queries = 0, h3_updates = 0;
};

// The scene: `base` with the first n candidate obstacles that keep it valid.
Scenario with_obstacles(const Scenario& base, int n) {
  Scenario s = base;
  const LimbPose p0 = forward_kinematics(s.limb, s.initial);
  const double golden = M_PI * (3 - std::sqrt(5.0));
  int placed = 0;
  for (int c = 0; placed < n && c < 4000; ++c) {
    const double r = 0.2 + 0.55 * std::sqrt((c + 0.5) / 400.0 - std::floor((c + 0.5) / 400.0));
    const Vec2 at(r * std::cos(c * golden), r * std::sin(c * golden));
    const double limb_gap = std::min({point_segment_distance(at, Vec2::Zero(), p0.elbow),
                                      point_segment_distance(at, p0.elbow, p0.wrist), point_segment_distance(at, p0.wrist, p0.tip)});
    const Vec2 ball = base.objects[0].motion.position;
    if (limb_gap < 0.08 || (std::abs(at.x() - ball.x()) < 0.08 && at.y() < ball.y() + 0.05)) continue;
    Object o;
    o.name = "obstacle" + std::to_string(placed);
    o.role = Role::obstacle;
    o.shape.type = ShapeType::sphere;
    o.shape.radius = 0.02;
    o.motion.position = at;
    if (placed % 2) {
      o.motion.type = MotionType::kinematic;
      o.motion.velocity = Vec2(0.2 * std::cos(c * 1.3), 0.2 * std::sin(c * 1.3));
    } else {
      o.motion.type = MotionType::fixed;
    }
    s.objects.push_back(o);
    if (!sim::validate_scenario(s).empty()) {
      s.objects.pop_back();
      continue;
    }
    ++placed;
  }
  if (placed < n) throw std::runtime_error("could place only " + std::to_string(placed) + " obstacles");
  return s;
}

double plan_best_of_3(const Scenario& s, Space space, Row* row) {
  PlannerSettings ps = s.planner;
  ps.space = space;
  if (space == Space::H2) ps.r = 0;  // the H2 default lattice
  GcmPlanner g(s.limb, ps);
  const double horizon = ps.horizon > 0 ? ps.horizon : s.world.duration;
  double best = 1e300;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const Plan p = g.plan(s.initial, s.objects, s.world.gravity, horizon, s.world.ground_z);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (ms < best && row) {
      row->h3_build_ms = p.info.build_ms;
      row->h3_after_ms = p.descend_ms + p.late_ms + p.refuge_ms;
      row->h3_steps = static_cast<size_t>(p.info.steps);
      row->h3_queries = p.info.queries;
      row->h3_updates = p.info.cell_updates;
    }
    best = std::min(best, ms);
  }
  return best;
}

double first_plan_ms(const Scenario& s, const std::string& controller) {
  const sim::TrialResult r = sim::run_trial(s, controller);
  return r.plan_ms.empty() ? std::nan("") : r.plan_ms.front();
}

void chart(const std::vector<Row>& rows, const std::string& path) {
  const int W = 900, H = 520, L = 90, R = 190, T = 50, B = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const double ylo = std::log10(0.01), yhi = std::log10(10000.0), xhi = std::log2(64.0) + 1;
  const auto px = [&](int n, double ms) {
    const double x = n == 0 ? 0 : std::log2(n) + 1;
    return cv::Point(L + static_cast<int>((W - L - R) * x / xhi),
                     H - B - static_cast<int>((H - T - B) * (std::log10(std::max(ms, 0.01)) - ylo) / (yhi - ylo)));
  };
  for (int e = -2; e <= 4; ++e) {
    const double v = std::pow(10.0, e);
    cv::line(img, px(0, v), px(64, v), cv::Scalar(225, 225, 225), 1);
    char b[16];
    std::snprintf(b, sizeof b, "%g ms", v);
    cv::putText(img, b, px(0, v) + cv::Point(-80, 5), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (const Row& r : rows)
    cv::putText(img, std::to_string(r.n), px(r.n, 0.01) + cv::Point(-8, 22), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0),
                1, cv::LINE_AA);
  const struct {
    const char* name;
    double Row::*m;
    cv::Scalar c;
  } series[] = {{"gcm-h3", &Row::h3_ms, {200, 60, 20}},
                {"gcm-h2", &Row::h2_ms, {40, 160, 40}},
                {"oracle", &Row::oracle_ms, {90, 90, 90}},
                {"pf-intercept", &Row::pf_ms, {30, 30, 220}}};
  int k = 0;
  for (const auto& s : series) {
    cv::Point prev(-1, -1);
    for (const Row& r : rows) {
      if (!std::isfinite(r.*s.m)) continue;
      const cv::Point p = px(r.n, r.*s.m);
      cv::circle(img, p, 4, s.c, -1, cv::LINE_AA);
      if (prev.x >= 0) cv::line(img, prev, p, s.c, 2, cv::LINE_AA);
      prev = p;
    }
    cv::putText(img, s.name, cv::Point(W - R + 20, T + 25 * k++ + 10), cv::FONT_HERSHEY_SIMPLEX, 0.55, s.c, 2, cv::LINE_AA);
  }
  cv::putText(img, "obstacles around the falling ball (half static, half moving)", cv::Point(L + 80, H - 20),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "plan time (first plan, log scale) against the number of objects", cv::Point(L, 30),
              cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write " + path);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: object_count OUT.csv OUT.png\n";
    return 2;
  }
  const sim::LoadResult lr = sim::load_scenario_file(LIMBWAVE_SOURCE_DIR "/assets/scenarios/fig2_falling_ball.yaml");
  if (!lr.ok()) {
    std::cerr << lr.report();
    return 2;
  }
  std::vector<Row> rows;
  try {
    for (const int n : {0, 1, 2, 4, 8, 16, 32, 64}) {
      const Scenario s = with_obstacles(*lr.scenario, n);
      Row r;
      r.n = n;
      r.h3_ms = plan_best_of_3(s, Space::H3, &r);
      r.h2_ms = plan_best_of_3(s, Space::H2, nullptr);
      r.oracle_ms = first_plan_ms(s, "oracle");
      r.pf_ms = first_plan_ms(s, "pf-intercept");
      std::printf("%2d obstacles: gcm-h3 %7.1f ms (wave %6.1f ms, %zu steps, %zu front queries, %zu cell updates; after %5.1f ms)"
                  "  gcm-h2 %6.1f ms  oracle %8.1f ms  pf-intercept %6.3f ms\n",
                  n, r.h3_ms, r.h3_build_ms, r.h3_steps, r.h3_queries, r.h3_updates, r.h3_after_ms, r.h2_ms, r.oracle_ms, r.pf_ms);
      std::fflush(stdout);
      rows.push_back(r);
    }
    std::ofstream csv(argv[1]);
    csv << "obstacles,gcm_h3_ms,gcm_h3_wave_ms,gcm_h3_after_wave_ms,gcm_h3_steps,gcm_h3_front_queries,gcm_h3_cell_updates,"
           "gcm_h2_ms,oracle_first_plan_ms,pf_intercept_first_plan_ms\n";
    for (const Row& r : rows)
      csv << r.n << "," << r.h3_ms << "," << r.h3_build_ms << "," << r.h3_after_ms << "," << r.h3_steps << "," << r.h3_queries
          << "," << r.h3_updates << "," << r.h2_ms << "," << r.oracle_ms << "," << r.pf_ms << "\n";
    if (!csv) throw std::runtime_error(std::string("cannot write ") + argv[1]);
    chart(rows, argv[2]);
  } catch (const std::exception& e) {
    std::cerr << "object_count: " << e.what() << "\n";
    return 1;
  }
  std::cout << "wrote " << argv[1] << " and " << argv[2] << "\n";
  return 0;
}
