// The effort bias among DoF (the paper's γ0 of eq. 17): how the motion of one catch shares between
// the wrist and the arm as γ0 grows, on one scenario (default: the Fig. 2 falling ball).
//   effort_bias [--scenario F] [--controller gcm-h3] OUT.csv OUT.png
// For each γ0 in 0.005 … 0.5 m²/rad²: the first map's trajectory (t = 0) gives the wrist's turning
// Σ|Δα| (rad) and the wrist point's travel Σ‖Δx_h‖ (m); the closed-loop Bullet trial gives the
// outcome, the contact time and the hand angle. planner.h follows the wave's monotone bound, which
// falls with γ0 (the α coupling γ = Δx²/(γ0·Δα²) grows): h = min(scenario h, 0.98 · bound).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "limbwave/gcm.hpp"
#include "limbwave/lattice.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"
#include "limbwave/wave.hpp"

using namespace limbwave;

namespace {

struct Row {
  double gamma0 = 0, h = 0, turn = 0, travel = 0, contact = std::nan(""), hand_deg = std::nan("");
  std::string outcome, plan;
};

// One panel: y against log10(γ0), one or two series with their own colours; values may be NaN.
void panel(cv::Mat& img, cv::Rect box, const std::vector<Row>& rows, const std::string& title,
           const std::vector<std::pair<std::string, double Row::*>>& series, const std::vector<cv::Scalar>& colours) {
  double lo = 1e300, hi = -1e300;
  for (const auto& [name, m] : series)
    for (const Row& r : rows)
      if (std::isfinite(r.*m)) lo = std::min(lo, r.*m), hi = std::max(hi, r.*m);
  if (!(hi > lo)) hi = lo + 1;
  const double pad = 0.1 * (hi - lo);
  lo -= pad;
  hi += pad;
  const double x0 = std::log10(rows.front().gamma0), x1 = std::log10(rows.back().gamma0);
  const auto px = [&](double g, double y) {
    return cv::Point(box.x + static_cast<int>(box.width * (std::log10(g) - x0) / (x1 - x0)),
                     box.y + box.height - static_cast<int>(box.height * (y - lo) / (hi - lo)));
  };
  cv::rectangle(img, box, cv::Scalar(200, 200, 200));
  for (int k = 0; k <= 4; ++k) {
    const double y = lo + (hi - lo) * k / 4;
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", y);
    cv::putText(img, b, cv::Point(box.x - 55, px(rows.front().gamma0, y).y + 5), cv::FONT_HERSHEY_SIMPLEX, 0.42,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (const Row& r : rows) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", r.gamma0);
    cv::putText(img, b, cv::Point(px(r.gamma0, lo).x - 14, box.y + box.height + 20), cv::FONT_HERSHEY_SIMPLEX, 0.42,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(img, title, cv::Point(box.x, box.y - 12), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (size_t s = 0; s < series.size(); ++s) {
    const auto m = series[s].second;
    cv::Point prev(-1, -1);
    for (const Row& r : rows) {
      if (!std::isfinite(r.*m)) continue;
      const cv::Point p = px(r.gamma0, r.*m);
      cv::circle(img, p, 4, colours[s], -1, cv::LINE_AA);
      if (prev.x >= 0) cv::line(img, prev, p, colours[s], 2, cv::LINE_AA);
      prev = p;
    }
    cv::putText(img, series[s].first, cv::Point(box.x + 10, box.y + 20 + 20 * static_cast<int>(s)), cv::FONT_HERSHEY_SIMPLEX,
                0.45, colours[s], 1, cv::LINE_AA);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario = LIMBWAVE_SOURCE_DIR "/assets/scenarios/fig2_falling_ball.yaml", controller = "gcm-h3";
  std::vector<std::string> out;
  for (int a = 1; a < argc; ++a) {
    const std::string s = argv[a];
    if (s == "--scenario" && a + 1 < argc) scenario = argv[++a];
    else if (s == "--controller" && a + 1 < argc) controller = argv[++a];
    else out.push_back(s);
  }
  if (out.size() != 2) {
    std::cerr << "usage: effort_bias [--scenario F] [--controller gcm-h3] OUT.csv OUT.png\n";
    return 2;
  }
  std::vector<Row> rows;
  for (const double g : {0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5}) {
    Row row;
    row.gamma0 = g;
    const std::string gs = "limb.gamma0=" + std::to_string(g);
    const sim::LoadResult base = sim::load_scenario_file(scenario, {gs, "planner.h=0.01"});
    if (!base.ok()) {
      std::cerr << base.report();
      return 2;
    }
    const Scenario& b = *base.scenario;
    if (b.planner.space != Space::H3) {
      std::cerr << "effort_bias: " << scenario << " plans in H2, where there is no wrist to bias\n";
      return 2;
    }
    const Lattice lat(b.limb, {Space::H3, b.planner.r ? b.planner.r : 64, b.planner.K, b.planner.alpha_star});
    const double bound = max_monotone_h(b.planner.stencil, b.planner.d0, lat.gamma(), true);
    const sim::LoadResult plain = sim::load_scenario_file(scenario, {gs});
    const double h_file = plain.ok() ? plain.scenario->planner.h : 0.4;
    row.h = std::min(h_file, 0.98 * bound);
    const sim::LoadResult lr = sim::load_scenario_file(scenario, {gs, "planner.h=" + std::to_string(row.h)});
    if (!lr.ok()) {
      std::cerr << lr.report();
      return 2;
    }
    const Scenario& sc = *lr.scenario;
    GcmPlanner planner(sc.limb, sc.planner);
    const double horizon = sc.planner.horizon > 0 ? sc.planner.horizon : sc.world.duration;
    const Plan p = planner.plan(sc.initial, sc.objects, sc.world.gravity, horizon, sc.world.ground_z);
    row.plan = plan_status_name(p.status);
    const auto& pts = p.trajectory.points;
    for (size_t i = 1; i < pts.size(); ++i) {
      row.turn += std::abs(pts[i].alpha - pts[i - 1].alpha);
      row.travel += (pts[i].xh - pts[i - 1].xh).norm();
    }
    const sim::TrialResult tr = sim::run_trial(sc, controller);
    row.outcome = sim::outcome_name(tr.outcome);
    row.contact = tr.outcome == sim::Outcome::caught ? tr.contact_time * 1000 : std::nan("");
    row.hand_deg = tr.outcome == sim::Outcome::caught ? tr.hand_angle * 180 / M_PI : std::nan("");
    std::printf("gamma0 %-6g h %.3f  first map: %s, wrist turns %.3f rad, wrist point travels %.3f m;  trial: %s",
                g, row.h, row.plan.c_str(), row.turn, row.travel, row.outcome.c_str());
    if (std::isfinite(row.contact)) std::printf(" at %.0f ms, hand angle %.1f deg", row.contact, row.hand_deg);
    std::printf("\n");
    rows.push_back(row);
  }
  std::ofstream csv(out[0]);
  csv << "gamma0,h,first_plan,wrist_turn_rad,wrist_travel_m,outcome,contact_ms,hand_angle_deg\n";
  for (const Row& r : rows)
    csv << r.gamma0 << "," << r.h << "," << r.plan << "," << r.turn << "," << r.travel << "," << r.outcome << ","
        << r.contact << "," << r.hand_deg << "\n";
  if (!csv) {
    std::cerr << "effort_bias: cannot write " << out[0] << "\n";
    return 1;
  }
  cv::Mat img(460, 1100, CV_8UC3, cv::Scalar(255, 255, 255));
  panel(img, cv::Rect(80, 60, 420, 320), rows, "first plan: wrist turn (rad) and wrist travel (m)",
        {{"sum |d alpha|, rad", &Row::turn}, {"sum |d x_wrist|, m", &Row::travel}}, {{200, 60, 20}, {40, 160, 40}});
  panel(img, cv::Rect(640, 60, 420, 320), rows, "closed loop: hand angle at the catch (deg)", {{"hand angle, deg", &Row::hand_deg}},
        {{30, 30, 220}});
  cv::putText(img, "gamma0 (m^2/rad^2, log scale): the cost of turning the wrist against moving the arm", cv::Point(230, 440),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!cv::imwrite(out[1], img)) {
    std::cerr << "effort_bias: cannot write " << out[1] << "\n";
    return 1;
  }
  std::cout << "wrote " << out[0] << " and " << out[1] << "\n";
  return 0;
}
