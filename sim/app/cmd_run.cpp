// limbwave run: one headless closed-loop trial; prints a one-line summary, writes the result JSON.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"

namespace limbwave::app {

namespace {

struct RunArgs {
  std::string scenario, controller, out, video, config = "{}", expect;
  std::vector<std::string> sets;
  uint64_t seed = 0;
  double timeout = 0;
};

int run(const RunArgs& a) {
  const sim::LoadResult lr = sim::load_scenario_file(a.scenario, a.sets);
  if (!lr.ok()) {
    std::cerr << lr.report();
    return 2;
  }
  sim::TrialOptions opt;
  opt.seed = a.seed;
  opt.config = a.config;
  opt.video = a.video;
  opt.wall_timeout = a.timeout;
  sim::TrialResult r;
  try {
    r = sim::run_trial(*lr.scenario, a.controller, opt);
  } catch (const sim::PluginError& e) {
    std::cerr << "limbwave run: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "limbwave run: " << e.what() << "\n";
    return 2;
  }
  std::ostringstream line;
  line << std::fixed << std::setprecision(3) << r.scenario << " / " << r.controller << " (seed " << r.seed
       << "): " << sim::outcome_name(r.outcome);
  if (std::isfinite(r.contact_time))
    line << " at t = " << r.contact_time << " s, hand angle " << std::setprecision(1) << r.hand_angle * 180 / M_PI << " deg";
  line << std::setprecision(1) << "; " << r.plans << " plan(s)";
  if (!r.plan_ms.empty()) {
    double mx = 0;
    for (double m : r.plan_ms) mx = std::max(mx, m);
    line << ", max " << mx << " ms";
  }
  line << std::setprecision(1) << ", min clearance " << (std::isfinite(r.min_clearance) ? r.min_clearance * 1000 : -1)
       << " mm, max tracking error " << r.max_tracking_error * 1000 << " mm — " << r.reason;
  std::cout << line.str() << "\n";
  if (!a.out.empty()) {
    std::ofstream f(a.out);
    f << sim::result_json(r).dump(2) << "\n";
    if (!f) {
      std::cerr << "limbwave run: cannot write " << a.out << "\n";
      return 1;
    }
    std::cout << "  result: " << a.out << "\n";
  }
  if (!a.video.empty()) std::cout << "  video: " << a.video << " (" << r.video_frames << " frames)\n";
  if (!a.expect.empty() && a.expect != sim::outcome_name(r.outcome)) {
    std::cerr << "limbwave run: expected outcome '" << a.expect << "', got '" << sim::outcome_name(r.outcome) << "'\n";
    return 1;
  }
  return 0;
}

}  // namespace

void add_run(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* sub = app.add_subcommand("run", "One headless closed-loop trial in the Bullet world");
  sub->add_option("--scenario", a->scenario, "Scenario YAML file")->required()->check(CLI::ExistingFile);
  sub->add_option("--controller", a->controller,
                  "Controller plugin: a name (gcm-h3, gcm-h2, pf-khatib, ...) or a path to a .so")->required();
  sub->add_option("--set", a->sets, "Override a scenario field, key.path=value (repeatable)");
  sub->add_option("--seed", a->seed, "Seed of the observation noise");
  sub->add_option("--config", a->config, "Controller config, a JSON object (default {})");
  sub->add_option("--out", a->out, "Write the result JSON here");
  sub->add_option("--video", a->video, "Write the workspace over time (.mp4 or .avi)");
  sub->add_option("--timeout", a->timeout, "End the trial as 'timeout' after this many wall seconds (0 = never)");
  sub->add_option("--expect", a->expect, "Exit 1 unless the outcome is this one")
      ->check(CLI::IsMember({"caught", "collided", "missed", "controller-error", "physics-error", "timeout"}));
  sub->footer("Exit status: 0 when the trial ran (whatever its outcome, unless --expect), 2 for bad input.");
  sub->callback([a, &exit_code] { exit_code = run(*a); });
}

}  // namespace limbwave::app
