// `limbwave bench`: a catch-rate campaign (suites × controllers × trials, each trial in a child
// process), and `limbwave bench merge` of shard directories. The work is in sim/src/campaign.cpp
// (rows: trials_csv.cpp, statistics: campaign_summary.cpp, chart: campaign_chart.cpp); this file
// only turns the command line into CampaignArgs.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "limbwave/sim/campaign.hpp"

namespace limbwave::app {

namespace {

struct BenchOptions {
  sim::CampaignArgs args;
  std::vector<std::string> configs;  // NAME=JSON
  int trials = 0, jobs = 0;
  uint64_t seed = 0;
  std::string shard;
  double timeout = 0;
  bool no_progress = false;
  std::vector<std::string> merge_dirs;
  std::string merge_out;
};

// --config NAME=JSON and --config-NAME JSON (the second form arrives as extra arguments).
bool collect_configs(BenchOptions& o, const std::vector<std::string>& extras) {
  for (const std::string& c : o.configs) {
    const size_t eq = c.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::cerr << "limbwave bench: --config expects NAME=JSON, e.g. --config 'gcm-h2={\"replan_period\": 0.05}', got '"
                << c << "'\n";
      return false;
    }
    o.args.configs.emplace_back(c.substr(0, eq), c.substr(eq + 1));
  }
  for (size_t i = 0; i < extras.size(); ++i) {
    const std::string& x = extras[i];
    const std::string prefix = "--config-";
    if (x.rfind(prefix, 0) != 0 || x.size() == prefix.size()) {
      std::cerr << "limbwave bench: unexpected argument '" << x << "' (see limbwave bench --help)\n";
      return false;
    }
    const std::string rest = x.substr(prefix.size());
    const size_t eq = rest.find('=');
    if (eq != std::string::npos) {
      o.args.configs.emplace_back(rest.substr(0, eq), rest.substr(eq + 1));
    } else if (i + 1 < extras.size()) {
      o.args.configs.emplace_back(rest, extras[++i]);
    } else {
      std::cerr << "limbwave bench: " << x << " needs a JSON value\n";
      return false;
    }
  }
  return true;
}

}  // namespace

void add_bench(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* sub = app.add_subcommand("bench", "a catch-rate campaign: suites x controllers x trials, in parallel");
  sub->allow_extras();  // --config-<controller> JSON
  sub->add_option("--suite", o->args.suites, "suite files, or NAMEs: NAME.yaml in ./assets/suites, $LIMBWAVE_DATA_PATH/suites, then the installed and the source assets")
      ->type_name("FILE...");
  sub->add_option("--controllers", o->args.controllers,
                  "controllers, comma-separated: plugin names or .so paths, each optionally tagged @TAG to run one plugin "
                  "with several configs (gcm-h2,test-faulty@crash)")
      ->delimiter(',')
      ->type_name("A,B,...");
  CLI::Option* trials = sub->add_option("--trials", o->trials, "trials per suite (default: each suite's `trials`)");
  CLI::Option* jobs = sub->add_option("--jobs,-j", o->jobs, "trials run at once, one process each (default: the core count)");
  CLI::Option* seed = sub->add_option("--seed", o->seed,
                                      "campaign seed, 0 to 2^64 - 1; every draw derives from (suite, seed, trial) (default 0)")
                          ->transform(seed_check());
  sub->add_option("--out", o->args.out, "campaign directory (created; re-running into it resumes)")->type_name("DIR");
  CLI::Option* shard = sub->add_option("--shard", o->shard, "run only trial indices i with i % n == k-1")->type_name("k/n");
  sub->add_flag("--resume", o->args.resume,
                "continue the campaign in --out DIR, taking every argument not given from DIR/campaign.json");
  sub->add_option("--config", o->configs, "controller config, NAME=JSON (repeatable); or --config-NAME JSON")
      ->type_name("NAME=JSON");
  CLI::Option* timeout = sub->add_option("--timeout", o->timeout,
                                         "wall seconds a trial may take before it is killed and recorded as timeout (default 120)");
  sub->add_option("--set", o->args.sets, "override a field of every drawn trial, key.path=value (after the suite's draws)")
      ->type_name("KEY=VALUE");
  sub->add_flag("--no-progress", o->no_progress, "no progress line on stderr");
  sub->add_option("--videos", o->args.videos,
                  "record trial videos into DIR/videos, linked from DIR/report.html: none (default), lost (every "
                  "trial not caught, run a second time with the camera on) or all")
      ->check(CLI::IsMember({"none", "lost", "all"}))
      ->type_name("WHICH");
  sub->footer(
      "Writes DIR/trials.csv (one row per trial, appended as trials finish), DIR/summary.json, DIR/summary.md and "
      "DIR/catch_rates.png and DIR/report.html (one self-contained page: the chart, the tables, every lost trial with the command that replays it). A crashing controller ends its trial as controller-error (the signal named), a hanging "
      "one as timeout; the campaign goes on.\n"
      "Exit status: 0 when every trial is recorded (whatever its outcome), 1 if interrupted or a file cannot be "
      "written, 2 for bad input.\nSee benchmarks/CAMPAIGNS.md.");

  CLI::App* merge = sub->add_subcommand("merge", "combine shard directories of one campaign into one result");
  merge->add_option("dirs", o->merge_dirs, "shard directories")->required()->type_name("DIR...");
  merge->add_option("--out", o->merge_out, "merged campaign directory")->required()->type_name("DIR");
  merge->callback([o, &exit_code] {
    try {
      exit_code = sim::merge_campaigns(o->merge_dirs, o->merge_out, std::cout, std::cerr);
    } catch (const std::exception& e) {
      std::cerr << "limbwave bench merge: " << e.what() << "\n";
      exit_code = 1;
    }
  });

  sub->callback([o, sub, merge, trials, jobs, seed, shard, timeout, &exit_code] {
    if (merge->parsed()) return;
    if (!collect_configs(*o, sub->remaining())) {
      exit_code = 2;
      return;
    }
    sim::CampaignArgs& a = o->args;
    if (trials->count() && o->trials < 1) {  // as a suite's `trials: 0` is refused
      std::cerr << "limbwave bench: --trials must be >= 1 (got " << o->trials << ")\n";
      exit_code = 2;
      return;
    }
    if (trials->count()) a.trials = o->trials;
    if (jobs->count()) a.jobs = o->jobs;
    if (seed->count()) a.seed = o->seed;
    if (shard->count()) a.shard = o->shard;
    if (timeout->count()) a.timeout = o->timeout;
    a.progress = !o->no_progress;
    try {
      exit_code = sim::run_campaign(a, std::cout, std::cerr);
    } catch (const std::exception& e) {
      std::cerr << "limbwave bench: " << e.what() << "\n";
      exit_code = 1;
    }
  });
}

}  // namespace limbwave::app
