// Campaigns: the Wilson interval, rows and summaries (in-process), and `limbwave bench` itself
// (run as a binary): determinism over job counts, shards merged equal to one run, resume after
// SIGKILL at random instants, crashing and hanging controllers, bad input.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "test_files.hpp"
#include "limbwave/sim/campaign.hpp"

using namespace limbwave::sim;
namespace fs = std::filesystem;
using limbwave::testing_files::slurp;
using limbwave::testing_files::temp_dir;

namespace {

const std::string kBin = LIMBWAVE_BINARY_DIR "/bin/limbwave";
const std::string kScenarios = LIMBWAVE_SOURCE_DIR "/assets/scenarios";

// Two small suites (short trials; the limb held still by test-hold drops some balls on the hand,
// some on the forearm, and misses others; gcm-h2 plans).
std::string tiny_suites() {
  static const std::string args = [] {
    const fs::path a = temp_dir() / "tiny.yaml", b = temp_dir() / "tiny-two.yaml";
    std::ofstream(a) << "# tiny: short drops above the limb\nsuite: tiny\nbase: " << kScenarios
                     << "/fig2_falling_ball.yaml\ntrials: 4\nvary:\n"
                        "  objects.ball.motion.position: {uniform: [[0.30, 0.25], [0.60, 0.45]]}\n"
                        "  objects.ball.lost_below: -0.3\n  world.duration: 0.3\n";
    std::ofstream(b) << "# tiny-two: two balls\nsuite: tiny-two\nbase: " << kScenarios
                     << "/two_balls.yaml\ntrials: 3\nvary:\n"
                        "  objects.other.motion.position: {uniform: [[0.30, 0.20], [0.60, 0.40]]}\n"
                        "  world.duration: 0.3\n";
    return a.string() + " " + b.string();
  }();
  return args;
}

struct BenchRun {
  int status = -1;
  std::string out;  // stdout and stderr
};

BenchRun bench(const std::string& args) {
  const fs::path log = temp_dir() / "bench.log";
  const int s = std::system((kBin + " bench " + args + " > " + log.string() + " 2>&1").c_str());
  return {WIFEXITED(s) ? WEXITSTATUS(s) : -1, slurp(log)};
}

// The rows of DIR/trials.csv without their timing columns, sorted: what must be identical.
std::vector<std::string> rows_of(const fs::path& dir) {
  const TrialsFile t = read_trials_csv((dir / "trials.csv").string(), false);
  EXPECT_TRUE(t.errors.empty());
  EXPECT_EQ(t.dropped_bytes, 0u);
  std::vector<std::string> v;
  for (TrialRow r : t.rows) {
    r.plan_ms_median = r.plan_ms_max = r.wall_ms = std::nan("");
    v.push_back(csv_line(r));
  }
  std::sort(v.begin(), v.end());
  return v;
}

// summary.json without the "timing" members.
nlohmann::json summary_of(const fs::path& dir) {
  nlohmann::json j = nlohmann::json::parse(slurp(dir / "summary.json"));
  for (auto& g : j["groups"]) g.erase("timing");
  return j;
}

}  // namespace

// ---------------------------------------------------------------- in-process

TEST(Campaign, WilsonIntervalMatchesHandComputedValues) {
  // Wilson score interval, p̂ = k/n, z = 1.959964 (95%):
  //   centre = (p̂ + z²/2n) / (1 + z²/n),  half = z √(p̂(1−p̂)/n + z²/4n²) / (1 + z²/n).
  // Worked by hand (z² = 3.841459):
  //   0/10:   centre = 0.192073/1.384146 = 0.138767 = half        → [0, 0.277533]
  //   5/10:   centre = 0.5, half = 1.416000 · √(0.025 + 0.009604) = 0.263407 → [0.236593, 0.763407]
  //   10/10:  mirror of 0/10                                      → [0.722467, 1]
  //   81/100: centre = 0.829207/1.038415 = 0.798532,
  //           half = 1.887456 · √(0.001539 + 0.000096) = 0.076320 → [0.722212, 0.874852]
  //   1/3:    → [0.061492, 0.792340]
  const struct {
    int k, n;
    double lo, hi;
  } ref[] = {{0, 10, 0.0, 0.277533}, {5, 10, 0.236593, 0.763407}, {10, 10, 0.722467, 1.0},
             {81, 100, 0.722212, 0.874852}, {1, 3, 0.061492, 0.792340}};
  for (const auto& r : ref) {
    const Interval w = wilson_interval(r.k, r.n);
    EXPECT_NEAR(w.lo, r.lo, 1e-6) << r.k << "/" << r.n;
    EXPECT_NEAR(w.hi, r.hi, 1e-6) << r.k << "/" << r.n;
  }
  EXPECT_EQ(wilson_interval(0, 10).lo, 0.0);  // exactly, not -1e-17
  EXPECT_EQ(wilson_interval(10, 10).hi, 1.0);
  EXPECT_EQ(wilson_interval(0, 0).lo, 0.0);   // no trials: no information
  EXPECT_EQ(wilson_interval(0, 0).hi, 1.0);
}

TEST(Campaign, RowsRoundTripAndATruncatedLastLineIsDropped) {
  TrialRow r;
  r.suite = "s";
  r.controller = "test-faulty@crash";
  r.trial = 7;
  r.seed = 18446744073709551615ull;
  r.outcome = "controller-error";
  r.contact_time = 0.1 + 0.2;  // not a short decimal: must survive exactly
  r.plans = 3;
  r.plan_ms_median = 1.5;
  r.reason = "a \"quoted\", comma'd\nmulti-line reason";
  r.overrides = "a=[1, 2]; b=c";
  const std::string line = csv_line(r);
  EXPECT_EQ(std::count(line.begin(), line.end(), '\n'), 1);  // one physical line
  const auto back = parse_csv_line(line.substr(0, line.size() - 1));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->controller, r.controller);
  EXPECT_EQ(back->seed, r.seed);
  EXPECT_EQ(back->contact_time, r.contact_time);
  EXPECT_TRUE(std::isnan(back->hand_angle));
  EXPECT_EQ(back->reason, "a \"quoted\", comma'd multi-line reason");
  EXPECT_EQ(back->overrides, r.overrides);
  EXPECT_EQ(csv_line(*back), line);
  // The timing columns are written with fixed decimals; a huge value kept all its digits only
  // after fuzz_csv found 1e63 cut to 63 digits (a thousandth of it). %.3f of a double is its exact
  // decimal expansion, so it reads back to the same double.
  TrialRow huge = r;
  huge.plan_ms_max = 1e70;
  huge.wall_ms = -DBL_MAX;
  const std::string hl = csv_line(huge);
  const auto hb = parse_csv_line(hl.substr(0, hl.size() - 1));
  ASSERT_TRUE(hb) << hl;
  EXPECT_EQ(hb->plan_ms_max, 1e70);
  EXPECT_EQ(hb->wall_ms, -DBL_MAX);

  const fs::path p = temp_dir() / "partial.csv";
  std::ofstream(p) << csv_header_line() << line << line.substr(0, 20);
  const TrialsFile t = read_trials_csv(p.string(), true);
  EXPECT_TRUE(t.errors.empty());
  EXPECT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.dropped_bytes, 20u);
  EXPECT_EQ(slurp(p), csv_header_line() + line);  // repaired on disk
  std::ofstream(p) << "not,a,trials,file\n";
  EXPECT_FALSE(read_trials_csv(p.string(), false).errors.empty());
}

TEST(Campaign, SummaryOfRowsWithBytesThatAreNotUtf8IsStillWritten) {
  // Found by fuzz_csv: a controller name read from a damaged trials.csv made summary_json's dump
  // throw (type_error 316) in resume and merge. The bad byte becomes U+FFFD (EF BF BD).
  TrialRow r;
  r.suite = "s";
  r.controller = "gcm\x80";
  r.outcome = "caught";
  const std::string text = json_text(summary_json(summarize({r}), summarize_suites({r}), 1));
  EXPECT_NE(text.find("\"controller\": \"gcm\xef\xbf\xbd\""), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
}

TEST(Campaign, RowsTheWriterCannotHaveWrittenAreRefused) {
  // Found by fuzz_csv: an unknown outcome was read and counted as a trial of no outcome (2 outcomes
  // in 3 trials in summary.json); inf and nan and negative counts were read and silently rewritten.
  TrialRow r;
  r.suite = "s";
  r.controller = "c";
  r.outcome = "caught";
  r.plans = 2;
  std::string good = csv_line(r);
  good.pop_back();
  ASSERT_TRUE(parse_csv_line(good));
  const auto field = [&good](size_t i, const std::string& value) {  // `good` with field i replaced
    std::vector<std::string> f;
    std::stringstream in(good);
    for (std::string x; std::getline(in, x, ',');) f.push_back(x);
    while (f.size() < kCsvColumns.size()) f.emplace_back();
    f.at(i) = value;
    std::string line;
    for (size_t k = 0; k < f.size(); ++k) line += (k ? "," : "") + f[k];
    return line;
  };
  const struct {
    size_t column;
    std::string value, says;
  } cases[] = {
      {4, "cuaght", "outcome 'cuaght' is not one of caught, collided, missed, controller-error, physics-error, timeout"},
      {2, "-1", "trial is negative (-1)"},
      {8, "-2", "plans is negative (-2)"},
      {8, "-1", "plans is negative (-1)"},
      {5, "inf", "finite numbers"},
      {6, "nan", "finite numbers"},
  };
  for (const auto& c : cases) {
    std::string why;
    const std::string line = field(c.column, c.value);
    EXPECT_FALSE(parse_csv_line(line, &why)) << line;
    EXPECT_NE(why.find(c.says), std::string::npos) << line << ": " << why;
  }
  // And a file with such a row is not trusted by resume or merge: the error names its line.
  const fs::path p = temp_dir() / "unknown_outcome.csv";
  std::ofstream(p) << csv_header_line() << good << "\n" << field(4, "cuaght") << "\n";
  const TrialsFile t = read_trials_csv(p.string(), false);
  ASSERT_EQ(t.errors.size(), 1u);
  EXPECT_NE(t.errors[0].find(p.string() + ":3: unreadable row: outcome 'cuaght'"), std::string::npos) << t.errors[0];
}

TEST(Campaign, SummaryCountsOutcomesFeasibilityAndTheOracleGap) {
  std::vector<TrialRow> rows;
  const auto add = [&](const std::string& c, int i, const std::string& o, const std::string& failure = "") {
    TrialRow r;
    r.suite = "s";
    r.controller = c;
    r.trial = i;
    r.outcome = o;
    r.failure = failure;
    rows.push_back(r);
  };
  // The oracle catches trials 0-2 of 5; "a" catches 0, 1 and 4; "b" times out once. Feasible (some
  // controller caught it): 0, 1, 2, 4. The oracle's gap: trial 4 (a caught it, the oracle did not).
  for (int i = 0; i < 5; ++i) add("oracle", i, i < 3 ? "caught" : "missed", i < 3 ? "" : "never-planned");
  const char* const fa[] = {"", "", "hit-while-moving", "late", ""};
  int i = 0;
  for (const char* o : {"caught", "caught", "collided", "missed", "caught"}) add("a", i, o, fa[i]), ++i;
  i = 0;
  for (const char* o : {"caught", "timeout", "controller-error", "missed", "missed"}) add("b", i++, o, o[0] == 'm' ? "no-approach" : "");
  std::reverse(rows.begin(), rows.end());  // order must not matter
  const auto g = summarize(rows);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].controller, "a");
  EXPECT_EQ(g[0].trials, 5);
  EXPECT_EQ(g[0].caught, 3);
  EXPECT_DOUBLE_EQ(g[0].catch_rate, 0.6);
  EXPECT_DOUBLE_EQ(g[0].collision_rate, 0.2);
  EXPECT_NEAR(g[0].catch_ci.lo, wilson_interval(3, 5).lo, 0);
  ASSERT_TRUE(g[0].has_oracle);
  EXPECT_DOUBLE_EQ(g[0].feasible_fraction, 0.6);  // the oracle caught 3 of 5
  EXPECT_EQ(g[0].feasible_trials, 4);             // 0, 1, 2, 4
  EXPECT_EQ(g[0].feasible_caught, 3);             // 0, 1, 4
  EXPECT_EQ(g[0].failures.at("hit-while-moving"), 1);
  EXPECT_EQ(g[0].failures.at("late"), 1);
  EXPECT_EQ(g[1].controller, "b");
  EXPECT_EQ(g[1].timeout, 1);
  EXPECT_EQ(g[1].controller_error, 1);
  EXPECT_EQ(g[1].feasible_caught, 1);
  EXPECT_EQ(g[1].failures.at("no-approach"), 2);
  EXPECT_EQ(g[1].failures.count("timeout"), 0u) << "faults are outcomes, not failure classes";
  EXPECT_EQ(g[2].controller, "oracle");
  EXPECT_EQ(g[2].feasible_caught, 3);
  const auto su = summarize_suites(rows);
  ASSERT_EQ(su.size(), 1u);
  EXPECT_EQ(su[0].trials, 5);
  EXPECT_EQ(su[0].feasible, 4);
  EXPECT_EQ(su[0].oracle, "oracle");
  EXPECT_EQ(su[0].oracle_caught, 3);
  EXPECT_EQ(su[0].oracle_gap, std::vector<int>{4});
  const auto j = summary_json(g, su, 3);
  EXPECT_EQ(j["groups"][1]["errors"], 1);
  EXPECT_EQ(j["groups"][1]["outcomes"]["timeout"], 1);
  EXPECT_NEAR(j["groups"][0]["feasible"]["catch_rate"].get<double>(), 3.0 / 4, 1e-15);
  EXPECT_EQ(j["groups"][0]["failures"]["late"], 1);
  EXPECT_EQ(j["suites"][0]["oracle_gap"], 1);
  EXPECT_EQ(j["suites"][0]["oracle_gap_trials"], nlohmann::json::array({4}));
  EXPECT_TRUE(summary_json(summarize({rows[0]}), summarize_suites({rows[0]}), 0)["groups"][0].contains("oracle"));
  const std::string md = summary_markdown(g, su, 3);
  EXPECT_NE(md.find("| s | a | 5 | 60.0% ["), std::string::npos) << md;
  EXPECT_NE(md.find("| s | 5 | 4 | 3 | 1 | 4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("hit-while-moving"), std::string::npos) << md;
  // Without an oracle there is no gap to report, and feasibility still comes from the union.
  std::vector<TrialRow> no_oracle;
  for (const TrialRow& r : rows)
    if (r.controller != "oracle") no_oracle.push_back(r);
  const auto su2 = summarize_suites(no_oracle);
  EXPECT_TRUE(su2[0].oracle.empty());
  EXPECT_TRUE(su2[0].oracle_gap.empty());
  EXPECT_EQ(su2[0].feasible, 3);  // 0, 1, 4
  // Pairs, by label: (a, b): a alone caught 1 and 4, b alone none; (a, oracle): a alone 4, the
  // oracle alone 2; (b, oracle): the oracle alone 1 and 2.
  ASSERT_EQ(su[0].pairs.size(), 3u);
  EXPECT_EQ(su[0].pairs[0].a, "a");
  EXPECT_EQ(su[0].pairs[0].b, "b");
  EXPECT_EQ(su[0].pairs[0].both_ran, 5);
  EXPECT_EQ(su[0].pairs[0].only_a, 2);
  EXPECT_EQ(su[0].pairs[0].only_b, 0);
  EXPECT_DOUBLE_EQ(su[0].pairs[0].p, 0.5);  // 2 · (1/2)^2
  EXPECT_EQ(su[0].pairs[1].b, "oracle");
  EXPECT_EQ(su[0].pairs[1].only_a, 1);
  EXPECT_EQ(su[0].pairs[1].only_b, 1);
  EXPECT_EQ(su[0].pairs[2].only_a, 0);
  EXPECT_EQ(su[0].pairs[2].only_b, 2);
  EXPECT_EQ(j["suites"][0]["pairs"][0]["only_a"], 2);
  EXPECT_NE(md.find("| s | a | b | 5 | 2 | 0 | 0.5000 |"), std::string::npos) << md;
}

TEST(Campaign, McNemarExactPMatchesTheBinomialTail) {
  // p = min(1, 2 · Σ_{i ≤ min(b, c)} C(b + c, i) / 2^(b + c)), computed here by hand.
  EXPECT_DOUBLE_EQ(mcnemar_exact_p(0, 0), 1.0);             // no discordant trial: no evidence
  EXPECT_DOUBLE_EQ(mcnemar_exact_p(1, 1), 1.0);             // 2 · 3/4 capped at 1
  EXPECT_DOUBLE_EQ(mcnemar_exact_p(5, 0), 2.0 / 32);        // 2 · 1/2^5
  EXPECT_DOUBLE_EQ(mcnemar_exact_p(0, 5), 2.0 / 32);        // symmetric
  EXPECT_NEAR(mcnemar_exact_p(8, 2), 2.0 * (1 + 10 + 45) / 1024, 1e-15);
  // free-fall of the issue: only gcm-h3 caught 21, only pf-intercept 2: 2 · (1 + 23 + 253) / 2^23.
  EXPECT_NEAR(mcnemar_exact_p(21, 2), 554.0 / 8388608, 1e-15);
  // Far in the tail the terms are tiny but finite (lgamma, not factorials): 2 / 2^200.
  EXPECT_NEAR(mcnemar_exact_p(200, 0) / std::ldexp(2.0, -200), 1.0, 1e-9);
}

// ---------------------------------------------------------------- the command

TEST(Bench, SameCommandSameRowsForAnyJobCount) {
  const fs::path a = temp_dir() / "det_a", b = temp_dir() / "det_b", c = temp_dir() / "det_c";
  const std::string common = "--suite " + tiny_suites() + " --controllers test-hold,gcm-h2 --seed 11";
  const BenchRun ra = bench(common + " --jobs 2 --out " + a.string());
  ASSERT_EQ(ra.status, 0) << ra.out;
  // stderr is not a terminal here: plain progress lines.
  EXPECT_NE(ra.out.find("trials/s"), std::string::npos) << ra.out;
  EXPECT_NE(ra.out.find("ETA"), std::string::npos) << ra.out;
  EXPECT_EQ(ra.out.find('\r'), std::string::npos);
  ASSERT_EQ(bench(common + " --jobs 1 --out " + b.string()).status, 0);
  ASSERT_EQ(bench(common + " --jobs 2 --out " + c.string()).status, 0);
  const auto rows = rows_of(a);
  EXPECT_EQ(rows.size(), 2u * (4 + 3));
  EXPECT_EQ(rows, rows_of(b));
  EXPECT_EQ(rows, rows_of(c));
  EXPECT_EQ(summary_of(a), summary_of(b));
  // Trials of a suite share their draw across controllers; the outcomes are not all alike.
  const TrialsFile t = read_trials_csv((a / "trials.csv").string(), false);
  std::set<std::string> outcomes;
  for (const TrialRow& r : t.rows) {
    outcomes.insert(r.outcome);
    EXPECT_EQ(r.state_hash.size(), 16u) << r.reason;
    EXPECT_FALSE(r.overrides.empty());
  }
  EXPECT_GE(outcomes.size(), 2u);
  // The finished file is sorted by (suite, controller, trial).
  std::vector<TrialRow> sorted = t.rows;
  sort_rows(sorted);
  for (size_t i = 0; i < sorted.size(); ++i) EXPECT_EQ(csv_line(sorted[i]), csv_line(t.rows[i]));
  // The summary and its chart.
  const nlohmann::json s = summary_of(a);
  ASSERT_EQ(s["groups"].size(), 4u);
  for (const auto& g : s["groups"]) {
    EXPECT_GE(g["catch_rate"].get<double>(), g["catch_rate_ci95"][0].get<double>());
    EXPECT_LE(g["catch_rate"].get<double>(), g["catch_rate_ci95"][1].get<double>());
  }
  EXPECT_NE(slurp(a / "summary.md").find("| tiny | gcm-h2 | 4 |"), std::string::npos);
  const cv::Mat png = cv::imread((a / "catch_rates.png").string());
  ASSERT_FALSE(png.empty());
  EXPECT_GE(png.cols, 600);
  // Running the same command again finds every trial recorded and changes nothing.
  const BenchRun again = bench(common + " --jobs 2 --out " + a.string());
  EXPECT_EQ(again.status, 0) << again.out;
  EXPECT_NE(again.out.find("0 trial(s) to run"), std::string::npos) << again.out;
  EXPECT_EQ(rows_of(a), rows);
}

TEST(Bench, ShardsMergeIntoTheUnshardedRun) {
  const fs::path whole = temp_dir() / "sh_whole", s1 = temp_dir() / "sh_1", s2 = temp_dir() / "sh_2",
                 merged = temp_dir() / "sh_merged";
  const std::string common = "--suite " + tiny_suites() + " --controllers test-hold,gcm-h2 --seed 5 --jobs 2";
  ASSERT_EQ(bench(common + " --out " + whole.string()).status, 0);
  ASSERT_EQ(bench(common + " --shard 1/2 --out " + s1.string()).status, 0);
  ASSERT_EQ(bench(common + " --shard 2/2 --out " + s2.string()).status, 0);
  // The rule: trial index % n == k - 1.
  for (const auto& [dir, parity] : {std::pair(s1, 0), std::pair(s2, 1)})
    for (const TrialRow& r : read_trials_csv((dir / "trials.csv").string(), false).rows) EXPECT_EQ(r.trial % 2, parity);
  const BenchRun m = bench("merge " + s2.string() + " " + s1.string() + " --out " + merged.string());
  ASSERT_EQ(m.status, 0) << m.out;
  EXPECT_EQ(rows_of(merged), rows_of(whole));
  EXPECT_EQ(summary_of(merged), summary_of(whole));
  EXPECT_TRUE(fs::exists(merged / "catch_rates.png"));
  // Shards of different campaigns do not merge.
  const fs::path other = temp_dir() / "sh_other";
  ASSERT_EQ(bench("--suite " + tiny_suites() + " --controllers test-hold --seed 6 --trials 1 --out " + other.string()).status, 0);
  EXPECT_EQ(bench("merge " + s1.string() + " " + other.string() + " --out " + (temp_dir() / "sh_bad").string()).status, 2);
}

TEST(Bench, ResumesAfterSigkillAtRandomInstants) {
  const fs::path ref = temp_dir() / "kill_ref", dir = temp_dir() / "kill";
  const std::string suite = (temp_dir() / "tiny.yaml").string();
  tiny_suites();
  const std::vector<std::string> argv_s = {kBin, "bench", "--suite", suite, "--controllers", "test-hold,gcm-h2",
                                           "--trials", "12", "--jobs", "2", "--seed", "3", "--out", dir.string()};
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(bench("--suite " + suite + " --controllers test-hold,gcm-h2 --trials 12 --jobs 2 --seed 3 --out " + ref.string()).status, 0);
  const double whole_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  // Kills at random instants, each after 15-40% of an uninterrupted run's time, so that a few
  // happen on any machine; the generator is seeded so the test is repeatable.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> delay_ms(0.15 * whole_ms, 0.40 * whole_ms);
  int kills = 0;
  bool finished = false;
  for (int round = 0; round < 12 && !finished; ++round) {
    std::vector<char*> argv;
    for (const std::string& s : argv_s) argv.push_back(const_cast<char*>(s.c_str()));
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, 1);
      ::dup2(null, 2);
      ::execv(kBin.c_str(), argv.data());
      ::_exit(127);
    }
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(delay_ms(rng)));
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      finished = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      continue;
    }
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    ++kills;
    // Once, leave a torn last line as a kill in the middle of a write would.
    if (round == 1 && fs::exists(dir / "trials.csv")) std::ofstream(dir / "trials.csv", std::ios::app) << "tiny,test-hold,7,12";
  }
  EXPECT_GE(kills, 3) << "the campaign finished before it could be interrupted: make it longer";
  const BenchRun last = bench("--resume --out " + dir.string());
  ASSERT_EQ(last.status, 0) << last.out;
  const auto rows = rows_of(dir);
  std::set<std::string> keys;
  for (const TrialRow& r : read_trials_csv((dir / "trials.csv").string(), false).rows)
    EXPECT_TRUE(keys.insert(r.suite + "/" + r.controller + "/" + std::to_string(r.trial)).second) << "twice: " << r.trial;
  EXPECT_EQ(keys.size(), 24u);
  EXPECT_EQ(rows, rows_of(ref));
  EXPECT_EQ(summary_of(dir), summary_of(ref));
}

TEST(Bench, CrashingAndHangingControllersBecomeRowsAndTheCampaignGoesOn) {
  const fs::path dir = temp_dir() / "faults";
  const std::string suite = (temp_dir() / "tiny.yaml").string();
  tiny_suites();
  const BenchRun r = bench("--suite " + suite +
                      " --controllers test-hold,test-faulty@crash,test-faulty@hang,test-faulty@nan,test-faulty@error"
                      " --trials 2 --jobs 2 --timeout 2"
                      " --config-test-faulty@crash '{\"mode\": \"crash\", \"at\": 0.05}'"
                      " --config 'test-faulty@hang={\"mode\": \"hang\", \"at\": 0.05}'"
                      " --config 'test-faulty@nan={\"mode\": \"nan\", \"at\": 0.05}'"
                      " --config 'test-faulty@error={\"mode\": \"error\", \"at\": 0.05}' --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const TrialsFile t = read_trials_csv((dir / "trials.csv").string(), false);
  ASSERT_EQ(t.rows.size(), 10u);
  for (const TrialRow& row : t.rows) {
    if (row.controller == "test-faulty@nan") {
      EXPECT_EQ(row.outcome, "controller-error");
      EXPECT_NE(row.reason.find("non-finite"), std::string::npos) << row.reason;
    } else if (row.controller == "test-faulty@error") {
      EXPECT_EQ(row.outcome, "controller-error");
      EXPECT_NE(row.reason.find("failing on purpose"), std::string::npos) << row.reason;
    } else if (row.controller == "test-faulty@crash") {
      EXPECT_EQ(row.outcome, "controller-error");
      EXPECT_NE(row.reason.find("SIGSEGV"), std::string::npos) << row.reason;
    } else if (row.controller == "test-faulty@hang") {
      EXPECT_EQ(row.outcome, "timeout");
      EXPECT_NE(row.reason.find("--timeout of 2 s"), std::string::npos) << row.reason;
      EXPECT_GE(row.wall_ms, 2000);
    } else {
      EXPECT_TRUE(row.outcome == "caught" || row.outcome == "collided" || row.outcome == "missed") << row.outcome;
      EXPECT_EQ(row.state_hash.size(), 16u);
    }
  }
  const nlohmann::json s = summary_of(dir);
  for (const auto& g : s["groups"]) {
    if (g["controller"] == "test-faulty@crash") {
      EXPECT_EQ(g["errors"], 2);
    }
    if (g["controller"] == "test-faulty@hang") {
      EXPECT_EQ(g["timeouts"], 2);
    }
  }
}

TEST(Bench, BadInputIsRefusedWithExitTwo) {
  const std::string suite = (temp_dir() / "tiny.yaml").string();
  tiny_suites();
  const std::string out = " --out " + (temp_dir() / "bad").string();
  const struct {
    std::string args;
    const char* says;
  } cases[] = {
      {"--suite /nonexistent/suite.yaml --controllers test-hold" + out, "unknown suite"},
      {"--suite no-such-suite --controllers test-hold" + out, "nor no-such-suite.yaml in assets/suites"},
      {"--suite " + suite + " --controllers test-hold,no-such-controller" + out, "unknown controller 'no-such-controller'"},
      {"--suite " + suite + " --controllers test-hold --shard 0/2" + out, "--shard"},
      {"--suite " + suite + " --controllers test-hold --shard 3/2" + out, "--shard"},
      {"--suite " + suite + " --controllers test-hold --shard x" + out, "--shard"},
      {"--suite " + suite + " --controllers test-hold --config 'test-hold={oops'" + out, "not valid JSON"},
      {"--suite " + suite + " --controllers test-hold --config 'gcm-h2={}'" + out, "not in --controllers"},
      {"--suite " + suite + " --controllers test-hold --config-test-hold '{\"q\": 3}'" + out, "cannot run suite"},
      {"--suite " + suite + " --controllers test-hold --set world.durashun=1" + out, "--set:1:7"},
      {"--suite " + suite + " --controllers test-hold,test-hold" + out, "listed twice"},
      {"--controllers test-hold" + out, "--suite"},
      {"--suite " + suite + " --controllers test-hold --trials 0" + out, "--trials must be >= 1"},
      {"--suite " + suite + " --controllers test-hold --config 'test-hold={\"a\": 1, \"a\": 2}'" + out, "names the key 'a' twice"},
      {"--resume --out " + (temp_dir() / "never_ran").string(), "nothing to resume"},
      {"merge " + (temp_dir() / "never_ran").string() + " --out " + (temp_dir() / "m").string(), "no campaign here"},
      // A seed past 2^64 - 1 used to become 2^64 - 1 without a word, and -1 wrapped to it.
      {"--suite " + suite + " --controllers test-hold --seed 99999999999999999999999" + out, "--seed: 99999999999999999999999 is more than 64 bits"},
      {"--suite " + suite + " --controllers test-hold --seed -1" + out, "a seed is a decimal integer from 0 to 18446744073709551615"},
      // Such a label used to run every trial, then fail writing summary.json with nlohmann's type_error 316.
      {"--suite " + suite + " --controllers 'test-hold@caf\xe9'" + out, "the text is not UTF-8 (byte 0xE9 starts no UTF-8 character here) at byte 14"},
  };
  for (const auto& c : cases) {
    const BenchRun r = bench(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.args << "\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(temp_dir() / "bad" / "trials.csv"));  // nothing ran
  // A directory holds one campaign: another seed into it is refused.
  const std::string d = (temp_dir() / "one").string();
  ASSERT_EQ(bench("--suite " + suite + " --controllers test-hold --trials 1 --out " + d).status, 0);
  const BenchRun other = bench("--suite " + suite + " --controllers test-hold --trials 1 --seed 9 --out " + d);
  EXPECT_EQ(other.status, 2);
  EXPECT_NE(other.out.find("seed differs"), std::string::npos) << other.out;
  EXPECT_EQ(bench("--help").status, 0);
}

TEST(Bench, ACampaignFolderHasOneWriterAtATime) {
  // Two campaigns into one --out used to rewrite trials.csv with only their own rows, both exit 0.
  // Here the first one is this test, holding the folder's lock: the second must refuse, and say why.
  tiny_suites();
  const std::string suite = (temp_dir() / "tiny.yaml").string();
  const fs::path d = temp_dir() / "locked";
  fs::create_directories(d);
  const int fd = ::open(d.c_str(), O_RDONLY | O_DIRECTORY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const BenchRun second = bench("--suite " + suite + " --controllers test-hold --trials 1 --no-progress --out " + d.string());
  EXPECT_EQ(second.status, 2) << second.out;
  EXPECT_NE(second.out.find("another limbwave bench is writing into it"), std::string::npos) << second.out;
  EXPECT_FALSE(fs::exists(d / "trials.csv"));
  ::close(fd);  // released: the same command now runs
  EXPECT_EQ(bench("--suite " + suite + " --controllers test-hold --trials 1 --no-progress --out " + d.string()).status, 0);
  EXPECT_EQ(rows_of(d).size(), 1u);
}

TEST(Bench, SuiteAndScenarioNamesResolveAwayFromTheRepositoryRoot) {
  // Used to work only from the repository root ("unknown suite" anywhere else): a NAME is looked
  // for in ./assets/suites, $LIMBWAVE_DATA_PATH/suites, the installed assets and the source assets.
  const fs::path here = temp_dir() / "elsewhere";
  fs::create_directories(here / "mine" / "suites");
  tiny_suites();
  fs::copy_file(temp_dir() / "tiny.yaml", here / "mine" / "suites" / "mytiny.yaml", fs::copy_options::overwrite_existing);
  const auto run_in = [&](const std::string& env, const std::string& args, const fs::path& out) {
    const std::string cmd = "cd " + here.string() + " && " + env + " " + kBin + " bench --no-progress --jobs 1 " + args +
                            " --out " + out.string() + " > " + (here / "log").string() + " 2>&1";
    return std::system(cmd.c_str());
  };
  // A shipped suite by name, from a folder without assets: the source tree's copy.
  ASSERT_EQ(run_in("", "--suite free-fall --controllers test-hold --trials 1 --set world.duration=0.05", here / "a"), 0)
      << slurp(here / "log");
  const nlohmann::json a = nlohmann::json::parse(slurp(here / "a" / "campaign.json"));
  EXPECT_EQ(fs::canonical(a["suites"][0]["file"].get<std::string>()),
            fs::canonical(fs::path(LIMBWAVE_SOURCE_DIR) / "assets" / "suites" / "free-fall.yaml"));
  // A user's own folder of suites through LIMBWAVE_DATA_PATH.
  ASSERT_EQ(run_in("LIMBWAVE_DATA_PATH=" + (here / "mine").string(), "--suite mytiny --controllers test-hold --trials 1", here / "b"), 0)
      << slurp(here / "log");
  // Scenarios by name too, for run (and map).
  EXPECT_EQ(std::system(("cd " + here.string() + " && " + kBin + " run --scenario fig2_falling_ball --controller test-hold > " +
                         (here / "log").string() + " 2>&1").c_str()),
            0)
      << slurp(here / "log");
  EXPECT_NE(slurp(here / "log").find("fig2_falling_ball / test-hold"), std::string::npos) << slurp(here / "log");
  // And an unknown name says where it looked.
  EXPECT_NE(run_in("", "--suite no-such --controllers test-hold --trials 1", here / "c"), 0);
  EXPECT_NE(slurp(here / "log").find("nor no-such.yaml in assets/suites"), std::string::npos) << slurp(here / "log");
}

TEST(Bench, ControllersCommandListsEveryPluginAndTheUnusableWithWhy) {
  const fs::path log = temp_dir() / "controllers.log";
  ASSERT_EQ(std::system((kBin + " controllers --paths > " + log.string() + " 2>&1").c_str()), 0) << slurp(log);
  const std::string out = slurp(log);
  // Each built controller by name with the joints it drives (the ABI table's dof: 2 = the host
  // locks the wrist, 3 = every joint of the limb, whatever their number).
  for (const char* want : {"gcm-h3  (drives every joint)", "gcm-h2  (the host locks the wrist)", "gcm-h4  (drives every joint)",
                           "oracle  (drives every joint, knows the future, plays its plans in the physics)", "pf-khatib  (drives every joint)",
                           "/plugins/limbwave-gcm-h3.so", "search folders, in order:"})
    EXPECT_NE(out.find(want), std::string::npos) << want << "\n" << out;
  // The test plugin built for ABI 42 is listed, not hidden, and says why it cannot be used.
  EXPECT_NE(out.find("test-wrong-abi  (unusable)  "), std::string::npos) << out;
  EXPECT_NE(out.find("ABI version 42"), std::string::npos) << out;
}

namespace {

std::string html_unescape(std::string s) {
  const std::pair<const char*, const char*> ents[] = {{"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&#39;", "'"}, {"&amp;", "&"}};
  for (const auto& [e, c] : ents)
    for (size_t p = 0; (p = s.find(e, p)) != std::string::npos; p += std::strlen(c)) s.replace(p, std::strlen(e), c);
  return s;
}

// A headless Chromium or Chrome on PATH, or "".
std::string headless_browser() {
  for (const char* b : {"chromium", "chromium-browser", "google-chrome", "google-chrome-stable"})
    if (std::system(("command -v " + std::string(b) + " > /dev/null 2>&1").c_str()) == 0) return b;
  return "";
}

}  // namespace

TEST(Bench, ReportIsOneSelfContainedPageWhoseReplayCommandsReproduceEveryLostTrial) {
  const fs::path dir = temp_dir() / "report";
  fs::remove_all(dir);
  const BenchRun b = bench("--suite " + tiny_suites() + " --controllers test-hold,gcm-h2 --seed 5 -j2 --no-progress --videos lost --out " +
                           dir.string());
  ASSERT_EQ(b.status, 0) << b.out;
  const std::string html = slurp(dir / "report.html");
  ASSERT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  // Self-contained: no script, and nothing loaded from elsewhere but the chart as a data: URL; the
  // only links are to the videos this campaign recorded.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("src=\"data:image/png;base64,"), std::string::npos);
  for (size_t p = 0; (p = html.find("src=\"", p)) != std::string::npos; ++p)
    EXPECT_EQ(html.compare(p, 16, "src=\"data:image/"), 0) << html.substr(p, 60);
  const TrialsFile t = read_trials_csv((dir / "trials.csv").string(), false);
  std::map<std::string, const TrialRow*> lost;  // "controller trial suite" → row
  for (const TrialRow& r : t.rows)
    if (r.outcome != "caught") lost[r.suite + " " + r.controller + " " + std::to_string(r.trial)] = &r;
  ASSERT_GE(lost.size(), 3u) << "test-hold drops balls: the campaign must lose some trials";
  // Every lost trial has its row, its replay command and (--videos lost) its video; the command run
  // as printed gives the row's final state hash again, bit for bit.
  int replayed = 0;
  size_t p = 0;
  for (const auto& [key, r] : lost) {
    const std::string video = video_file_name(r->suite, r->controller, r->trial);
    EXPECT_TRUE(fs::is_regular_file(dir / video)) << video;
    EXPECT_NE(html.find("<a href=\"" + video + "\">video</a>"), std::string::npos) << key;
  }
  while ((p = html.find("<code>limbwave run ", p)) != std::string::npos) {
    const size_t e = html.find("</code>", p);
    const std::string cmd = html_unescape(html.substr(p + 6, e - p - 6));
    p = e;
    const fs::path out = dir / "replay.json";
    ASSERT_EQ(std::system((LIMBWAVE_BINARY_DIR "/bin/" + cmd + " --no-timing --out " + out.string() + " > /dev/null 2>&1").c_str()), 0)
        << cmd;
    const nlohmann::json j = nlohmann::json::parse(slurp(out));
    bool found = false;
    for (const auto& [key, r] : lost)
      if (r->state_hash == j["final_state_hash"].get<std::string>() && r->outcome == j["outcome"].get<std::string>()) found = true;
    EXPECT_TRUE(found) << cmd << " gave " << j["outcome"] << " " << j["final_state_hash"];
    ++replayed;
  }
  EXPECT_EQ(replayed, static_cast<int>(lost.size()));
  // The counts of the page are the rows': each group's "N lost" line.
  std::map<std::string, int> per_group;
  for (const auto& [key, r] : lost) ++per_group[r->suite + " · " + r->controller];
  for (const auto& [g, n] : per_group)
    EXPECT_NE(html.find("<summary>" + g + ": " + std::to_string(n) + " lost</summary>"), std::string::npos) << g;
}

TEST(Bench, ReportRendersInAHeadlessBrowser) {
  const std::string browser = headless_browser();
  if (browser.empty()) GTEST_SKIP() << "no chromium, chromium-browser or google-chrome on PATH";
  const fs::path dir = temp_dir() / "report-browser";
  fs::remove_all(dir);
  const BenchRun b = bench("--suite " + tiny_suites() + " --controllers test-hold,gcm-h2 --seed 5 -j2 --no-progress --out " + dir.string());
  ASSERT_EQ(b.status, 0) << b.out;
  const std::string flags = " --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1200,1600 ";
  const fs::path dom = dir / "dom.html", shot = dir / "shot.png";
  const std::string url = "file://" + fs::absolute(dir / "report.html").string();
  ASSERT_EQ(std::system((browser + flags + "--dump-dom " + url + " > " + dom.string() + " 2> /dev/null").c_str()), 0);
  // The browser parsed the page into the tables it was meant to hold: a table per suite and the lost trials.
  const std::string d = slurp(dom);
  EXPECT_NE(d.find("<h3 id=\"suite-tiny\">"), std::string::npos);
  EXPECT_NE(d.find("<h3 id=\"suite-tiny-two\">"), std::string::npos);
  EXPECT_NE(d.find("<h2>Lost trials</h2>"), std::string::npos);
  ASSERT_EQ(std::system((browser + flags + "--screenshot=" + shot.string() + " " + url + " > /dev/null 2>&1").c_str()), 0);
  // The embedded chart was decoded and drawn: its first controller's bar colour (RGB 31, 119, 180,
  // write_catch_rate_chart's palette[0]) covers many pixels of the screenshot. Exact colour: the
  // browser draws the PNG unscaled (the page is narrower than the window), so no pixel is blended.
  const cv::Mat img = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  int bar = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) bar += img.at<cv::Vec3b>(y, x) == cv::Vec3b(180, 119, 31);
  EXPECT_GT(bar, 2000) << "the chart's bars are not on the screenshot";
}
