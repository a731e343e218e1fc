// Catch-rate campaigns (`limbwave bench`): suites × controllers × trials, each trial in its own
// child process, one CSV row per finished trial, and a summary with 95% Wilson intervals.
//
// Campaign directory (--out DIR), owned by one process at a time (an flock on DIR, held from
// before campaign.json is written until the campaign ends; a second bench or merge into DIR is
// refused with exit 2 instead of rewriting trials.csv with only its own rows):
//   campaign.json  what the campaign is: seed, user --set, suites (name, file, fingerprint, trials),
//                  controllers (label, plugin, config JSON), shard. Re-running into DIR checks that
//                  the new command describes the same campaign (same seed, --set, suite contents
//                  and controller configs for the names they share) and refuses otherwise.
//   trials.csv     one row per finished trial, columns kCsvColumns (units: s, rad, m, ms). Rows are
//                  appended as trials finish, each one write() of a whole line followed by
//                  fdatasync(), so a kill at any instant leaves every finished trial readable; a
//                  truncated last line (no newline) is dropped when the campaign starts again. When
//                  every requested trial is recorded the file is rewritten sorted by (suite,
//                  controller, trial) (write to a temporary file, fsync, rename).
//   summary.json   per suite × controller: counts per outcome and per failure class, catch rate with
//                  its 95% Wilson score interval, collision and miss rates, error and timeout counts,
//                  the catch rate among feasible trials (an index some controller caught), the
//                  oracle's feasible fraction (when a controller whose plugin is `oracle` ran the
//                  suite), and a "timing" member (medians of plan and wall time) — the only part that
//                  differs between identical runs. Per suite: trials, feasible, the oracle's catches
//                  and its gap (the indices another controller caught and the oracle missed), and
//                  every pair of controllers on the trials both ran (only A caught, only B caught,
//                  exact two-sided McNemar p).
//   summary.md     the same as a Markdown table.
//   catch_rates.png  bar chart of the catch rates with interval whiskers (OpenCV).
//
// Process model: the parent draws the trials (suite.hpp) and forks one child per trial, at most
// --jobs at a time. The child runs run_trial() and writes one JSON line to its pipe; the parent
// turns it into a row. A child killed by a signal becomes a `controller-error` row naming the
// signal; one still running after --timeout wall seconds is SIGKILLed and becomes a `timeout`
// row. The parent never dlopens a controller itself (a plugin's threads would make fork() unsafe):
// a first child loads every plugin and creates one instance per suite to check names and configs.
// Children get their own process group (a terminal's Ctrl-C reaches only the parent, which then
// ends them), die with the parent (PR_SET_PDEATHSIG), and dump no core.
//
// Determinism: trial i of suite S is a pure function of (S, i, seed, controller, config): the draw
// and its noise seed come from (S's name, seed, i) only, and each trial runs in a fresh process.
// Shards: --shard k/n runs the trials with index % n == k - 1 (every controller of a trial index in
// the same shard); `bench merge` unions shard directories into a result identical to the unsharded
// run (the timing columns aside).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "limbwave/sim/trial.hpp"

namespace limbwave::sim {

/// Header of trials.csv, in order.
extern const std::vector<std::string> kCsvColumns;
/// Columns that measure wall-clock time and so differ between identical runs.
bool is_timing_column(const std::string& column);

/// One row of trials.csv. Numbers that a trial did not produce are NaN (written as empty fields).
struct TrialRow {
  std::string suite, controller;  ///< suite name; controller label (plugin[@tag])
  int trial = 0;                  ///< 0-based trial index within the suite
  uint64_t seed = 0;              ///< the trial's observation-noise seed (from suite, campaign seed, trial)
  std::string outcome;            ///< caught, collided, missed, controller-error, physics-error, timeout
  double contact_time = std::nan("");   ///< s
  double hand_angle = std::nan("");     ///< absolute hand direction at the contact, rad
  double min_clearance = std::nan("");  ///< m
  int plans = -1;                       ///< -1: unknown (the trial process died)
  double plan_ms_median = std::nan(""), plan_ms_max = std::nan("");  ///< ms (timing)
  double wall_ms = std::nan("");                                     ///< ms (timing)
  std::string reason;       ///< one sentence (newlines become spaces)
  std::string state_hash;   ///< final world state hash, 16 hex digits ("" when the process died)
  std::string scenario;     ///< the base scenario file of the draw
  std::string overrides;    ///< the drawn --set values joined by "; "
  std::string failure;      ///< missed/collided: the failure class (TrialResult::failure), else empty
};

/// The row as one CSV line ending in '\n' (RFC 4180 quoting; no newline inside).
std::string csv_line(const TrialRow& r);
/// The header line, ending in '\n'.
std::string csv_header_line();
/// Parses a line written by csv_line (without its '\n'); nullopt with `why` on malformed input.
std::optional<TrialRow> parse_csv_line(const std::string& line, std::string* why = nullptr);
/// Sorts by (suite, controller, trial): the order every comparison and summary uses.
void sort_rows(std::vector<TrialRow>& rows);

/// A trials.csv as read back.
struct TrialsFile {
  bool exists = false;
  std::vector<TrialRow> rows;
  size_t dropped_bytes = 0;         ///< a truncated last line (no newline) that was dropped
  std::vector<std::string> errors;  ///< unreadable header or rows (the file is not trusted then)
};
/// Reads trials.csv; with `repair`, truncates the file to drop a partial last line.
TrialsFile read_trials_csv(const std::string& path, bool repair);

/// A two-sided confidence interval for a binomial proportion.
struct Interval {
  double lo = 0, hi = 1;
};
/// Wilson score interval of k successes in n trials at normal quantile z (1.96 → 95%);
/// n = 0 gives [0, 1].
Interval wilson_interval(int k, int n, double z = 1.959963984540054);
/// Exact two-sided McNemar test of paired outcomes: given the trials only A caught (`only_a`) and
/// only B caught (`only_b`), the probability under "A and B catch equally" (each discordant trial a
/// fair coin) of a split at least as uneven: min(1, 2 · P[Binomial(only_a + only_b, ½) ≤ min]).
/// 1 when there is no discordant trial.
double mcnemar_exact_p(int only_a, int only_b);

/// One suite × controller of a campaign.
struct GroupSummary {
  std::string suite, controller;
  int trials = 0;
  int caught = 0, collided = 0, missed = 0, controller_error = 0, physics_error = 0, timeout = 0;
  double catch_rate = 0;
  Interval catch_ci;
  double collision_rate = 0, miss_rate = 0;
  // A trial index is *feasible* when any controller of the campaign caught it (the oracle or another).
  int feasible_trials = 0, feasible_caught = 0;  ///< this controller's trials at feasible indices
  double feasible_catch_rate = std::nan("");
  Interval feasible_ci;
  // When a controller whose plugin is `oracle` ran this suite.
  bool has_oracle = false;
  int oracle_trials = 0, oracle_feasible = 0;  ///< the oracle's trials and catches in this suite
  double feasible_fraction = std::nan("");     ///< oracle_feasible / oracle_trials
  std::map<std::string, int> failures;         ///< failure class → trials (missed and collided rows)
  double plan_ms_median = std::nan("");  ///< median over trials of the per-trial median plan time (timing)
  double wall_ms_median = std::nan("");  ///< timing
};

/// One suite of a campaign, across its controllers.
struct SuiteSummary {
  std::string suite;
  int trials = 0;       ///< distinct trial indices
  int feasible = 0;     ///< indices some controller caught
  std::string oracle;   ///< label of its oracle ("" if none ran)
  int oracle_caught = 0;
  /// Indices some other controller caught and the oracle did not: where the "ceiling" is not one.
  std::vector<int> oracle_gap;
  /// Every pair of controllers on the trials both ran (a before b by label): the paired comparison
  /// that overlapping Wilson intervals cannot make.
  struct Pair {
    std::string a, b;
    int both_ran = 0, only_a = 0, only_b = 0;  ///< trials both ran; caught by a and not b; by b and not a
    double p = 1;                              ///< mcnemar_exact_p(only_a, only_b)
  };
  std::vector<Pair> pairs;
};

/// Groups sorted by (suite, controller); rows in any order.
std::vector<GroupSummary> summarize(const std::vector<TrialRow>& rows);
/// Suites sorted by name; rows in any order.
std::vector<SuiteSummary> summarize_suites(const std::vector<TrialRow>& rows);
nlohmann::ordered_json summary_json(const std::vector<GroupSummary>& groups, const std::vector<SuiteSummary>& suites,
                                    uint64_t seed);
std::string summary_markdown(const std::vector<GroupSummary>& groups, const std::vector<SuiteSummary>& suites,
                             uint64_t seed);
/// JSON text (ending in '\n') of a summary or a campaign.json: text that is not UTF-8 (a path or a
/// label taken as bytes, a row read from a damaged trials.csv) is written with U+FFFD in place of its
/// bad bytes, not thrown as nlohmann's type_error 316 after the campaign has run.
std::string json_text(const nlohmann::ordered_json& j, int indent = 2);
/// Writes the catch-rate bar chart; false if OpenCV cannot write the file.
bool write_catch_rate_chart(const std::vector<GroupSummary>& groups, const std::string& path);

/// What report.html is made of: the rows (the page is computed from them, like summary.md), the
/// chart's PNG bytes (embedded as a data: URL; empty = none), the campaign.json (controllers'
/// plugins and configs and the campaign's --set, for the replay command of each lost trial; null =
/// replay with the label's plugin and no config) and the recorded videos (row key "suite\ncontroller\ntrial"
/// → path relative to the campaign folder).
struct ReportInputs {
  std::vector<TrialRow> rows;
  uint64_t seed = 0;
  std::string chart_png;
  nlohmann::ordered_json manifest;
  std::map<std::string, std::string> videos;
};
/// The campaign as one self-contained HTML page (no script, no outside file but the videos it links):
/// the chart, per suite the catch rates, the ceiling and the paired comparisons, the failure classes,
/// and every lost trial with the `limbwave run` command that replays it.
std::string report_html(const ReportInputs& in);
/// Where `bench --videos` puts a trial's video, relative to the campaign folder:
/// videos/SUITE__CONTROLLER__TRIAL.mp4 (characters other than [A-Za-z0-9@._-] become '_').
std::string video_file_name(const std::string& suite, const std::string& controller, int trial);

/// One controller of a campaign: `label` names its rows; `plugin` is what ControllerPlugin::load
/// gets (the label up to an '@', so one plugin can run with several configs: test-faulty@crash).
struct ControllerSpec {
  std::string label, plugin;
  std::string config = "{}";  ///< JSON object text
};

/// A `limbwave bench` command. Unset optionals come from DIR/campaign.json with `resume`, else defaults.
struct CampaignArgs {
  std::vector<std::string> suites;  ///< suite files (or names of assets/suites/NAME.yaml under the cwd)
  std::vector<std::string> controllers;  ///< labels
  std::vector<std::pair<std::string, std::string>> configs;  ///< label → JSON text
  std::optional<int> trials;    ///< per suite; default each suite's own `trials`
  std::optional<int> jobs;      ///< default: the usable core count
  std::optional<uint64_t> seed;  ///< default 0
  std::optional<std::string> shard;  ///< "k/n"
  std::optional<double> timeout;     ///< s of wall time per trial; default 120
  std::vector<std::string> sets;     ///< --set for every drawn trial (after the suite's values)
  std::string out;
  bool resume = false;
  bool progress = true;  ///< the progress line on stderr
  /// Trial videos into DIR/videos (video_file_name): "" or "none", "lost" (every trial not caught,
  /// recorded by running it a second time — a trial is deterministic), "all". Not part of the
  /// campaign's identity: a resume may ask for other videos.
  std::string videos;
};

/// Runs (or resumes) a campaign. Exit status: 0 every requested trial recorded, 1 interrupted or
/// cannot write, 2 bad input. Messages go to `err`, the final summary table to `out`.
int run_campaign(const CampaignArgs& args, std::ostream& out, std::ostream& err);

/// `limbwave bench merge DIR... --out DIR`: the union of shard directories of one campaign, rows
/// sorted and the summary recomputed. Exit status as run_campaign.
int merge_campaigns(const std::vector<std::string>& dirs, const std::string& out_dir, std::ostream& out,
                    std::ostream& err);

/// Folders where a NAME of `kind` ("suites" or "scenarios") is looked for, in order: ./assets/KIND,
/// KIND/ under each folder of $LIMBWAVE_DATA_PATH (':'-separated), the installed
/// share/limbwave/assets/KIND (next to the executable, then the configured prefix), the source tree's.
std::vector<std::string> data_dirs(const std::string& kind);
/// `arg` if it is a file, else NAME(.yaml) in data_dirs(kind); "" if neither.
std::string resolve_data_file(const std::string& kind, const std::string& arg);

/// The first key that some object of the JSON text names twice ("" if none, or if it is not JSON):
/// a parser keeps the last silently, so `{"h": 1, "h": 2}` would look like a config that took 1.
std::string duplicate_json_key(const std::string& text);

/// A controller config as a campaign records it: the JSON text re-emitted compactly (keys sorted),
/// or nullopt with `why` ("must be a JSON object, ...", "names the key 'h' twice ...", "is not valid
/// JSON: ...") completing "the config of 'gcm-h2' ...".
std::optional<std::string> normalise_config(const std::string& text, std::string& why);

/// One trial as `limbwave run` runs it: run_trial() in a child process, as bench runs each trial,
/// so that a controller that crashes the process ends the trial as `controller-error` (the signal
/// named) and one that hangs inside a step is killed shortly after `opt.wall_timeout` (when > 0)
/// and ends it as `timeout`. Either way there is a record (steps and state hash then unknown).
struct IsolatedTrial {
  bool started = false;  ///< false: the controller or scenario could not be set up (`error` says why)
  std::string error;
  nlohmann::ordered_json record;  ///< result_json(…, with timing) of the trial
  int video_frames = 0;
  std::string trace_csv;  ///< TrialResult::trace_csv (with TrialOptions::trace)
};
IsolatedTrial run_trial_isolated(const Scenario& s, const std::string& controller, const TrialOptions& opt);

/// Writes `text` to `path` so that a failure is seen and leaves no half-written file in place of a
/// good one: a regular file (or a new one) through a temporary in the same folder, fsync and rename;
/// anything else (/dev/stdout, a FIFO) directly, every write checked. False with `why` on failure.
bool write_file_checked(const std::string& path, const std::string& text, std::string& why);

}  // namespace limbwave::sim
