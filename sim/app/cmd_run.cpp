// limbwave run: one headless closed-loop trial; prints a one-line summary, writes the result JSON.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <algorithm>
#include <sstream>

#include "commands.hpp"
#include "limbwave/sim/campaign.hpp"
#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/trial.hpp"

namespace limbwave::app {

// A scenario file, or a NAME of assets/scenarios/NAME.yaml in the data folders (campaign.hpp,
// data_dirs); unresolved, the argument itself (the loader then says it cannot be read).
inline std::string scenario_file(const std::string& arg) {
  const std::string f = sim::resolve_data_file("scenarios", arg);
  return f.empty() ? arg : f;
}

namespace {

struct RunArgs {
  std::string scenario, controller, out, video, config = "{}", expect;
  std::vector<std::string> sets;
  uint64_t seed = 0;
  double timeout = 0;
  std::string trace;
  bool no_timing = false;
  bool out_given = false;
};

// The one-line summary, from the record (the trial ran in another process).
std::string summary_line(const nlohmann::ordered_json& j) {
  const auto number = [](const nlohmann::ordered_json& v) { return v.is_number() ? v.get<double>() : std::nan(""); };
  std::ostringstream line;
  line << std::fixed << std::setprecision(3) << j.value("scenario", "") << " / " << j.value("controller", "")
       << " (seed " << j.value("seed", uint64_t{0}) << "): " << j.value("outcome", "");
  const double contact = number(j["contact"]["time"]);
  if (std::isfinite(contact))
    line << " at t = " << contact << " s, hand angle " << std::setprecision(1)
         << number(j["contact"]["hand_angle"]) * 180 / M_PI << " deg";
  line << std::setprecision(1) << "; " << j["plans"].value("count", 0) << " plan(s)";
  double mx = -1;
  if (j.contains("timing"))
    for (const auto& m : j["timing"]["plan_ms"]) mx = std::max(mx, number(m));
  if (mx >= 0) line << ", max " << mx << " ms";
  // No clearance when no control step ran (a trial that failed at once): say so, not "-1 mm".
  const double clear = number(j["min_clearance"]);
  if (std::isfinite(clear)) line << ", min clearance " << clear * 1000 << " mm";
  else line << ", min clearance n/a";
  line << ", max tracking error " << number(j["tracking"]["max_wrist_error"]) * 1000 << " mm — " << j.value("reason", "");
  return line.str();
}

int run(const RunArgs& a) {
  if (a.out_given && a.out.empty()) {
    std::cerr << "limbwave run: --out needs a file name (got an empty one)\n";
    return 2;
  }
  if (const std::string dup = sim::duplicate_json_key(a.config); !dup.empty()) {
    std::cerr << "limbwave run: --config names the key '" << dup << "' twice (JSON keeps only the last; say it once)\n";
    return 2;
  }
  const sim::LoadResult lr = sim::load_scenario_file(scenario_file(a.scenario), a.sets);
  if (!lr.ok()) {
    std::cerr << lr.report();
    return 2;
  }
  sim::TrialOptions opt;
  opt.seed = a.seed;
  opt.config = a.config;
  opt.video = a.video;
  opt.wall_timeout = a.timeout;
  opt.overrides = a.sets;
  opt.trace = !a.trace.empty();
  // In a child process, as bench runs its trials: a crashing or hanging plugin ends the trial
  // (controller-error, timeout) instead of this process, and the record is still written.
  const sim::IsolatedTrial t = sim::run_trial_isolated(*lr.scenario, a.controller, opt);
  if (!t.started) {
    std::cerr << "limbwave run: " << t.error << "\n";
    return 2;
  }
  nlohmann::ordered_json record = t.record;
  std::cout << summary_line(record) << "\n";
  if (a.no_timing) record.erase("timing");
  if (!a.out.empty()) {
    std::string why;
    if (!sim::write_file_checked(a.out, record.dump(2) + "\n", why)) {
      std::cerr << "limbwave run: cannot write the result to " << a.out << ": " << why << "\n";
      return 1;
    }
    std::cout << "  result: " << a.out << "\n";
  }
  if (!a.trace.empty()) {
    std::string why;
    if (!sim::write_file_checked(a.trace, t.trace_csv, why)) {
      std::cerr << "limbwave run: cannot write the trace to " << a.trace << ": " << why << "\n";
      return 1;
    }
    std::cout << "  trace: " << a.trace << " (" << std::count(t.trace_csv.begin(), t.trace_csv.end(), '\n') - (t.trace_csv.empty() ? 0 : 1)
              << " control ticks)\n";
  }
  if (!a.video.empty()) {
    const nlohmann::ordered_json v = record.value("video", nlohmann::ordered_json::object());
    const std::string codec = v.value("codec", "");
    std::cout << "  video: " << a.video << " (" << t.video_frames << " frames, "
              << (codec == "avc1" ? std::string("H.264")
                  : codec == "mp4v" ? std::string("mp4v: this OpenCV could not write H.264; browsers will not play it")
                                    : codec.empty() ? std::string("codec unknown") : codec)
              << ")\n";
  }
  const std::string outcome = record.value("outcome", "");
  if (!a.expect.empty() && a.expect != outcome) {
    std::cerr << "limbwave run: expected outcome '" << a.expect << "', got '" << outcome << "'\n";
    return 1;
  }
  return 0;
}

}  // namespace

void add_run(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* sub = app.add_subcommand("run", "One headless closed-loop trial in the Bullet world");
  sub->add_option("--scenario", a->scenario, "Scenario YAML file, or a NAME: NAME.yaml in ./assets/scenarios, $LIMBWAVE_DATA_PATH/scenarios, the installed and the source assets")->required();
  sub->add_option("--controller", a->controller,
                  "Controller plugin: a name (gcm-h3, gcm-h2, pf-khatib, ...) or a path to a .so")->required();
  sub->add_option("--set", a->sets, "Override a scenario field, key.path=value (repeatable)");
  sub->add_option("--seed", a->seed, "Seed of the observation noise, a decimal integer from 0 to 2^64 - 1")->transform(seed_check());
  sub->add_option("--config", a->config, "Controller config, a JSON object (default {})");
  CLI::Option* out = sub->add_option("--out", a->out, "Write the result JSON here (through a temporary file and a rename)");
  sub->add_option("--trace", a->trace,
                  "Write a CSV row per control tick here: joints, commands, wrist and tip, clearance, plan id, every object's true state");
  sub->add_option("--video", a->video, "Write the workspace over time: .mp4 (H.264, plays in browsers) or .avi (MJPG)");
  sub->add_option("--timeout", a->timeout,
                  "End the trial as 'timeout' after this many wall seconds, even inside a hung controller step (0 = never)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--no-timing", a->no_timing,
                "Leave the 'timing' member out of the result JSON, so that two runs of one trial compare byte for byte");
  sub->add_option("--expect", a->expect, "Exit 1 unless the outcome is this one")
      ->check(CLI::IsMember({"caught", "collided", "missed", "controller-error", "physics-error", "timeout"}));
  sub->footer(
      "The trial runs in a child process: a controller that crashes ends it as controller-error, one that hangs as "
      "timeout (with --timeout), and the result JSON is written either way.\n"
      "Exit status: 0 when the trial ran (whatever its outcome, unless --expect), 1 when --expect fails or the result "
      "cannot be written, 2 for bad input.");
  sub->callback([a, out, &exit_code] {
    a->out_given = out->count() > 0;
    exit_code = run(*a);
  });
}

}  // namespace limbwave::app
