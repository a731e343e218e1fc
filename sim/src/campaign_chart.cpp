// The catch-rate bar chart of a campaign (catch_rates.png): suites × controllers with 95% Wilson
// whiskers, drawn with OpenCV.
#include "limbwave/sim/campaign.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "campaign_internal.hpp"
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace limbwave::sim {

bool write_catch_rate_chart(const std::vector<GroupSummary>& groups, const std::string& path) {
  std::vector<std::string> suites, ctrls;
  for (const GroupSummary& g : groups) {
    if (std::find(suites.begin(), suites.end(), g.suite) == suites.end()) suites.push_back(g.suite);
    if (std::find(ctrls.begin(), ctrls.end(), g.controller) == ctrls.end()) ctrls.push_back(g.controller);
  }
  std::sort(ctrls.begin(), ctrls.end());
  const cv::Scalar palette[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},  {189, 103, 148},
                                {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const int nc = std::max<int>(1, static_cast<int>(ctrls.size())), ns = std::max<int>(1, static_cast<int>(suites.size()));
  // Bars 22-34 px, clusters 44 px apart at least; a small campaign is widened to 760 px with
  // wider bars (up to 64 px) and gaps, so the chart never has an empty half.
  const int gap_in = 4, x0 = 78;
  int bar_w = nc > 6 ? 22 : 34, cluster_gap = 44;
  const int natural = ns * (nc * bar_w + (nc - 1) * gap_in) + (ns + 1) * cluster_gap;
  const int W = std::max(760, x0 + natural + 30), plot_w = W - x0 - 30;
  bar_w = std::clamp((plot_w - (ns + 1) * cluster_gap) / ns - (nc - 1) * gap_in, bar_w * nc, 64 * nc) / nc;
  const int cluster_w = nc * bar_w + (nc - 1) * gap_in;
  cluster_gap = (plot_w - ns * cluster_w) / (ns + 1);
  // Legend: entries flow left to right, wrapping.
  std::vector<std::pair<cv::Point, int>> legend;
  int lx = x0, ly = 62;
  for (int i = 0; i < static_cast<int>(ctrls.size()); ++i) {
    int base = 0;
    const int tw = cv::getTextSize(ctrls[i], font, 0.5, 1, &base).width + 40;
    if (lx + tw > W - 20 && lx > x0) {
      lx = x0;
      ly += 24;
    }
    legend.push_back({{lx, ly}, i});
    lx += tw;
  }
  const int y0 = ly + 34, plot_h = 320, H = y0 + plot_h + 86;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto ypix = [&](double v) { return y0 + static_cast<int>(std::lround(plot_h * (1 - std::clamp(v, 0.0, 1.0)))); };
  {
    const std::string title = "Catch rate by suite and controller (whiskers: 95% Wilson interval)";
    double scale = 0.65;
    int base = 0;
    while (cv::getTextSize(title, font, scale, 1, &base).width > W - 20 && scale > 0.35) scale -= 0.05;
    cv::putText(img, title, {10, 30}, font, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (const auto& [p, i] : legend) {
    cv::rectangle(img, {p.x, p.y - 12}, {p.x + 24, p.y + 2}, palette[i % 10], cv::FILLED);
    cv::putText(img, ctrls[i], {p.x + 30, p.y}, font, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (int t = 0; t <= 10; t += 2) {
    const int y = ypix(t / 10.0);
    cv::line(img, {x0, y}, {x0 + plot_w, y}, t == 0 ? cv::Scalar(0, 0, 0) : cv::Scalar(225, 225, 225), 1);
    const std::string lab = std::to_string(t * 10) + "%";
    int base = 0;
    const int tw = cv::getTextSize(lab, font, 0.45, 1, &base).width;
    cv::putText(img, lab, {x0 - 8 - tw, y + 5}, font, 0.45, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  cv::line(img, {x0, y0}, {x0, y0 + plot_h}, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, "catch rate", {8, y0 - 12}, font, 0.45, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  if (groups.empty())
    cv::putText(img, "no trials recorded", {x0 + 20, y0 + plot_h / 2}, font, 0.7, cv::Scalar(0, 0, 200), 1, cv::LINE_AA);
  for (int s = 0; s < static_cast<int>(suites.size()); ++s) {
    const int cx = x0 + cluster_gap + s * (cluster_w + cluster_gap);
    int nmin = 1 << 30, nmax = 0;
    for (int c = 0; c < static_cast<int>(ctrls.size()); ++c) {
      const auto g = std::find_if(groups.begin(), groups.end(),
                                  [&](const GroupSummary& x) { return x.suite == suites[s] && x.controller == ctrls[c]; });
      if (g == groups.end()) continue;
      nmin = std::min(nmin, g->trials);
      nmax = std::max(nmax, g->trials);
      const int bx = cx + c * (bar_w + gap_in);
      cv::rectangle(img, {bx, ypix(g->catch_rate)}, {bx + bar_w - 1, ypix(0)}, palette[c % 10], cv::FILLED);
      const int mx = bx + bar_w / 2, ylo = ypix(g->catch_ci.lo), yhi = ypix(g->catch_ci.hi);
      cv::line(img, {mx, ylo}, {mx, yhi}, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::line(img, {mx - 5, ylo}, {mx + 5, ylo}, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::line(img, {mx - 5, yhi}, {mx + 5, yhi}, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      const std::string v = std::to_string(static_cast<int>(std::lround(100 * g->catch_rate)));
      int base = 0;
      const cv::Size ts = cv::getTextSize(v, font, 0.4, 1, &base);
      cv::putText(img, v, {mx - ts.width / 2, yhi - 5}, font, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    // Suite name under its cluster, shrunk to fit the cluster and its gaps.
    double scale = 0.5;
    int base = 0;
    cv::Size ts = cv::getTextSize(suites[s], font, scale, 1, &base);
    while (ts.width > cluster_w + cluster_gap - 6 && scale > 0.3) {
      scale -= 0.05;
      ts = cv::getTextSize(suites[s], font, scale, 1, &base);
    }
    const int mid = cx + cluster_w / 2;
    cv::putText(img, suites[s], {mid - ts.width / 2, y0 + plot_h + 24}, font, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    if (nmax > 0) {
      const std::string n = nmin == nmax ? "n = " + std::to_string(nmax) : "n = " + std::to_string(nmin) + ".." + std::to_string(nmax);
      const cv::Size ns_ = cv::getTextSize(n, font, 0.4, 1, &base);
      cv::putText(img, n, {mid - ns_.width / 2, y0 + plot_h + 44}, font, 0.4, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
    }
  }
  try {
    return cv::imwrite(path, img);
  } catch (const cv::Exception&) {
    return false;
  }
}

}  // namespace limbwave::sim
