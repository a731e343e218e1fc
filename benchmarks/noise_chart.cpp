// Draws catch rate against observation noise from one campaign summary per noise level:
//   noise_chart OUT.png "TITLE" SIGMA1=DIR1/summary.json SIGMA2=DIR2/summary.json ...
// One line per controller (its catch rate with 95% Wilson whiskers at each noise level).
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s OUT.png TITLE SIGMA=summary.json ...\n", argv[0]);
    return 2;
  }
  struct Pt {
    double x, y, lo, hi;
  };
  std::map<std::string, std::vector<Pt>> lines;
  double xmax = 0;
  for (int a = 3; a < argc; ++a) {
    const std::string arg = argv[a];
    const size_t eq = arg.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "bad argument '%s' (expected SIGMA=summary.json)\n", arg.c_str());
      return 2;
    }
    const double x = std::stod(arg.substr(0, eq));
    std::ifstream f(arg.substr(eq + 1));
    if (!f) {
      std::fprintf(stderr, "cannot read %s\n", arg.substr(eq + 1).c_str());
      return 2;
    }
    const nlohmann::json j = nlohmann::json::parse(f);
    for (const auto& g : j["groups"])
      lines[g["controller"]].push_back({x, g["catch_rate"], g["catch_rate_ci95"][0], g["catch_rate_ci95"][1]});
    xmax = std::max(xmax, x);
  }
  const int W = 900, H = 560, L = 80, R = 200, T = 50, B = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x, double y) {
    return cv::Point(L + static_cast<int>((W - L - R) * x / (xmax > 0 ? xmax : 1)), H - B - static_cast<int>((H - T - B) * y));
  };
  for (int k = 0; k <= 10; ++k) {
    cv::line(img, px(0, k / 10.0), px(xmax, k / 10.0), cv::Scalar(225, 225, 225), 1);
    cv::putText(img, std::to_string(k * 10) + "%", px(0, k / 10.0) + cv::Point(-55, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  const cv::Scalar palette[] = {{200, 60, 20}, {40, 160, 40}, {30, 30, 220}, {180, 40, 180}, {0, 150, 200}, {90, 90, 90}};
  int n = 0;
  for (auto& [name, pts] : lines) {
    std::sort(pts.begin(), pts.end(), [](const Pt& a, const Pt& b) { return a.x < b.x; });
    const cv::Scalar c = palette[n % 6];
    for (size_t i = 0; i < pts.size(); ++i) {
      cv::line(img, px(pts[i].x, pts[i].lo), px(pts[i].x, pts[i].hi), c, 1, cv::LINE_AA);
      cv::circle(img, px(pts[i].x, pts[i].y), 4, c, -1, cv::LINE_AA);
      if (i) cv::line(img, px(pts[i - 1].x, pts[i - 1].y), px(pts[i].x, pts[i].y), c, 2, cv::LINE_AA);
    }
    cv::putText(img, name, cv::Point(W - R + 20, T + 25 * n + 10), cv::FONT_HERSHEY_SIMPLEX, 0.55, c, 2, cv::LINE_AA);
    ++n;
  }
  for (const auto& [name, pts] : lines) {
    for (const Pt& p : pts) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", p.x * 1000);
      cv::putText(img, b, px(p.x, 0) + cv::Point(-10, 22), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    break;
  }
  cv::putText(img, "position noise sigma (mm); velocity noise 10x (mm/s)", cv::Point(L + 120, H - 20),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, argv[2], cv::Point(L, 30), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return cv::imwrite(argv[1], img) ? 0 : 1;
}
