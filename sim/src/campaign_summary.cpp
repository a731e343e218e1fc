// A campaign's statistics: Wilson intervals, the per-group and per-suite summaries (the ceiling and
// its gap, the exact McNemar pairs, the failure classes), and summary.json / summary.md.
#include "limbwave/sim/campaign.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "campaign_internal.hpp"

#include "text.hpp"

namespace limbwave::sim {

// ---------------------------------------------------------------- summary

Interval wilson_interval(int k, int n, double z) {
  if (n <= 0) return {0, 1};
  const double p = static_cast<double>(k) / n, z2 = z * z, nn = n;
  const double denom = 1 + z2 / nn;
  const double centre = (p + z2 / (2 * nn)) / denom;
  const double half = z * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / denom;
  // At k = 0 and k = n the bound is exactly 0 or 1; rounding must not move it off.
  return {k <= 0 ? 0.0 : std::max(0.0, centre - half), k >= n ? 1.0 : std::min(1.0, centre + half)};
}

namespace {
std::string plugin_of(const std::string& label) { return label.substr(0, label.find('@')); }
}  // namespace

namespace {
// The oracle of each suite: the first controller (in label order) whose plugin is `oracle`.
std::map<std::string, std::string> oracle_labels(const std::vector<TrialRow>& rows) {
  std::map<std::string, std::string> label;
  for (const TrialRow& r : rows)
    if (plugin_of(r.controller) == "oracle" && (!label.count(r.suite) || r.controller < label[r.suite]))
      label[r.suite] = r.controller;
  return label;
}
}  // namespace

std::vector<GroupSummary> summarize(const std::vector<TrialRow>& in) {
  std::vector<TrialRow> rows = in;
  sort_rows(rows);
  const std::map<std::string, std::string> oracle_label = oracle_labels(rows);
  std::map<std::string, std::map<int, bool>> oracle;  // suite → trial → caught
  std::map<std::string, std::set<int>> feasible;      // suite → trials some controller caught
  for (const TrialRow& r : rows) {
    if (auto it = oracle_label.find(r.suite); it != oracle_label.end() && it->second == r.controller)
      oracle[r.suite][r.trial] = r.outcome == "caught";
    if (r.outcome == "caught") feasible[r.suite].insert(r.trial);
  }

  std::vector<GroupSummary> out;
  std::map<std::pair<std::string, std::string>, std::vector<const TrialRow*>> groups;
  for (const TrialRow& r : rows) groups[{r.suite, r.controller}].push_back(&r);
  for (const auto& [key, rs] : groups) {
    GroupSummary g;
    g.suite = key.first;
    g.controller = key.second;
    g.trials = static_cast<int>(rs.size());
    std::vector<double> plan, wall;
    const std::set<int>& fs = feasible[g.suite];
    for (const TrialRow* r : rs) {
      const std::string& o = r->outcome;
      g.caught += o == "caught";
      g.collided += o == "collided";
      g.missed += o == "missed";
      g.controller_error += o == "controller-error";
      g.physics_error += o == "physics-error";
      g.timeout += o == "timeout";
      if ((o == "missed" || o == "collided") && !r->failure.empty()) ++g.failures[r->failure];
      if (fs.count(r->trial)) {
        ++g.feasible_trials;
        g.feasible_caught += o == "caught";
      }
      plan.push_back(r->plan_ms_median);
      wall.push_back(r->wall_ms);
    }
    g.catch_rate = g.trials ? static_cast<double>(g.caught) / g.trials : 0;
    g.catch_ci = wilson_interval(g.caught, g.trials);
    g.collision_rate = g.trials ? static_cast<double>(g.collided) / g.trials : 0;
    g.miss_rate = g.trials ? static_cast<double>(g.missed) / g.trials : 0;
    g.plan_ms_median = median(plan);
    g.wall_ms_median = median(wall);
    g.feasible_catch_rate = g.feasible_trials ? static_cast<double>(g.feasible_caught) / g.feasible_trials : std::nan("");
    g.feasible_ci = wilson_interval(g.feasible_caught, g.feasible_trials);
    if (const auto it = oracle.find(g.suite); it != oracle.end()) {
      g.has_oracle = true;
      g.oracle_trials = static_cast<int>(it->second.size());
      for (const auto& [i, c] : it->second) g.oracle_feasible += c;
      g.feasible_fraction = g.oracle_trials ? static_cast<double>(g.oracle_feasible) / g.oracle_trials : std::nan("");
    }
    out.push_back(g);
  }
  return out;
}

double mcnemar_exact_p(int only_a, int only_b) {
  const int n = only_a + only_b, k = std::min(only_a, only_b);
  if (n <= 0) return 1.0;
  // Σ_{i ≤ k} C(n, i) / 2^n in logarithms (n is a few hundred at most; lgamma keeps it finite).
  double tail = 0;
  for (int i = 0; i <= k; ++i)
    tail += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) - n * std::log(2.0));
  return std::min(1.0, 2.0 * tail);
}

namespace {

// The pairs of a suite: controller → trial → caught, compared on the trials both ran.
std::vector<SuiteSummary::Pair> paired(const std::map<std::string, std::map<int, bool>>& by_ctrl) {
  std::vector<SuiteSummary::Pair> out;
  for (auto a = by_ctrl.begin(); a != by_ctrl.end(); ++a)
    for (auto b = std::next(a); b != by_ctrl.end(); ++b) {
      SuiteSummary::Pair p;
      p.a = a->first;
      p.b = b->first;
      for (const auto& [i, ca] : a->second) {
        const auto it = b->second.find(i);
        if (it == b->second.end()) continue;
        ++p.both_ran;
        p.only_a += ca && !it->second;
        p.only_b += !ca && it->second;
      }
      p.p = mcnemar_exact_p(p.only_a, p.only_b);
      out.push_back(p);
    }
  return out;
}

}  // namespace

std::vector<SuiteSummary> summarize_suites(const std::vector<TrialRow>& rows) {
  const std::map<std::string, std::string> oracle_label = oracle_labels(rows);
  std::map<std::string, std::map<int, std::pair<bool, bool>>> at;  // suite → trial → (oracle caught, another caught)
  std::map<std::string, std::set<int>> oracle_ran;
  std::map<std::string, std::map<std::string, std::map<int, bool>>> caught;  // suite → controller → trial → caught
  for (const TrialRow& r : rows) {
    caught[r.suite][r.controller][r.trial] = r.outcome == "caught";
    auto& e = at[r.suite][r.trial];
    const auto it = oracle_label.find(r.suite);
    const bool is_oracle = it != oracle_label.end() && it->second == r.controller;
    if (is_oracle) oracle_ran[r.suite].insert(r.trial);
    if (r.outcome != "caught") continue;
    (is_oracle ? e.first : e.second) = true;
  }
  std::vector<SuiteSummary> out;
  for (const auto& [suite, trials] : at) {
    SuiteSummary s;
    s.suite = suite;
    s.trials = static_cast<int>(trials.size());
    if (const auto it = oracle_label.find(suite); it != oracle_label.end()) s.oracle = it->second;
    for (const auto& [i, c] : trials) {
      s.feasible += c.first || c.second;
      s.oracle_caught += c.first;
      if (!s.oracle.empty() && oracle_ran[suite].count(i) && !c.first && c.second) s.oracle_gap.push_back(i);
    }
    s.pairs = paired(caught[suite]);
    out.push_back(s);
  }
  return out;
}

std::string json_text(const nlohmann::ordered_json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

nlohmann::ordered_json summary_json(const std::vector<GroupSummary>& groups, const std::vector<SuiteSummary>& suites,
                                    uint64_t seed) {
  nlohmann::ordered_json j;
  j["format"] = "limbwave-campaign-summary/2";
  j["seed"] = seed;
  j["interval"] = "Wilson score interval, 95% (z = 1.959964)";
  j["groups"] = nlohmann::ordered_json::array();
  for (const GroupSummary& g : groups) {
    nlohmann::ordered_json e;
    e["suite"] = g.suite;
    e["controller"] = g.controller;
    e["trials"] = g.trials;
    e["outcomes"] = {{"caught", g.caught},           {"collided", g.collided},           {"missed", g.missed},
                     {"controller-error", g.controller_error}, {"physics-error", g.physics_error}, {"timeout", g.timeout}};
    e["catch_rate"] = g.catch_rate;
    e["catch_rate_ci95"] = {g.catch_ci.lo, g.catch_ci.hi};
    e["collision_rate"] = g.collision_rate;
    e["miss_rate"] = g.miss_rate;
    e["errors"] = g.controller_error + g.physics_error;
    e["timeouts"] = g.timeout;
    e["failures"] = nlohmann::ordered_json::object();
    for (const auto& [k, n] : g.failures) e["failures"][k] = n;
    e["feasible"] = {{"trials", g.feasible_trials},
                     {"caught", g.feasible_caught},
                     {"catch_rate", num(g.feasible_catch_rate)},
                     {"catch_rate_ci95", {g.feasible_ci.lo, g.feasible_ci.hi}}};
    if (g.has_oracle)
      e["oracle"] = {{"trials", g.oracle_trials}, {"caught", g.oracle_feasible}, {"caught_fraction", num(g.feasible_fraction)}};
    else e["oracle"] = nullptr;
    e["timing"] = {{"plan_ms_median", num(g.plan_ms_median)}, {"wall_ms_median", num(g.wall_ms_median)}};
    j["groups"].push_back(e);
  }
  j["suites"] = nlohmann::ordered_json::array();
  for (const SuiteSummary& s : suites) {
    nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
    for (const SuiteSummary::Pair& p : s.pairs)
      pairs.push_back({{"a", p.a}, {"b", p.b}, {"trials", p.both_ran}, {"only_a", p.only_a}, {"only_b", p.only_b},
                       {"mcnemar_p", p.p}});
    j["suites"].push_back({{"suite", s.suite},
                           {"trials", s.trials},
                           {"feasible", s.feasible},
                           {"oracle", s.oracle.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(s.oracle)},
                           {"oracle_caught", s.oracle_caught},
                           {"oracle_gap", s.oracle_gap.size()},
                           {"oracle_gap_trials", s.oracle_gap},
                           {"pairs", pairs}});
  }
  j["pairs_test"] = "exact two-sided McNemar test on the trials both controllers ran (only_a, only_b: caught by one only)";
  return j;
}

std::string summary_markdown(const std::vector<GroupSummary>& groups, const std::vector<SuiteSummary>& suites,
                             uint64_t seed) {
  std::ostringstream o;
  o << "# Campaign summary (seed " << seed << ")\n\n"
    << "Catch rate with its 95% Wilson score interval; every trial counts (errors and timeouts are not catches). "
       "errors = controller-error + physics-error. A trial is feasible when any controller of the campaign caught "
       "it; \"if feasible\" is the catch rate on those trials. Plan time: median over trials of each trial's median "
       "plan time.\n\n"
    << "| suite | controller | trials | catch rate [95% CI] | collided | missed | errors | timeouts "
       "| catch rate if feasible | plan ms (median) |\n"
    << "|---|---|---:|---|---:|---:|---:|---:|---|---:|\n";
  for (const GroupSummary& g : groups) {
    o << "| " << g.suite << " | " << g.controller << " | " << g.trials << " | " << pct(g.catch_rate) << " ["
      << fixed(100 * g.catch_ci.lo, 1) << ", " << fixed(100 * g.catch_ci.hi, 1) << "] | " << pct(g.collision_rate) << " | "
      << pct(g.miss_rate) << " | " << g.controller_error + g.physics_error << " | " << g.timeout << " | "
      << pct(g.feasible_catch_rate) << " (" << g.feasible_caught << "/" << g.feasible_trials << ") | "
      << (std::isfinite(g.plan_ms_median) ? fixed(g.plan_ms_median, 2) : "–") << " |\n";
  }
  o << "\n## The ceiling\n\nPer suite: the feasible trials, what the oracle caught, and its gap — the trials another "
       "controller caught and the oracle missed (0 when the oracle is a ceiling).\n\n"
    << "| suite | trials | feasible | oracle caught | oracle gap | gap trials |\n|---|---:|---:|---:|---:|---|\n";
  for (const SuiteSummary& s : suites) {
    std::string list;
    for (const int i : s.oracle_gap) list += (list.empty() ? "" : ", ") + std::to_string(i);
    o << "| " << s.suite << " | " << s.trials << " | " << s.feasible << " | "
      << (s.oracle.empty() ? std::string("–") : std::to_string(s.oracle_caught)) << " | "
      << (s.oracle.empty() ? std::string("–") : std::to_string(s.oracle_gap.size())) << " | " << (list.empty() ? "–" : list)
      << " |\n";
  }
  o << "\n## Paired comparisons\n\nOn the trials both controllers ran: how many only A caught, only B caught, and "
       "the exact two-sided McNemar p (the chance of a split at least this uneven if A and B caught equally). "
       "Paired trials separate controllers whose intervals overlap.\n\n"
    << "| suite | A | B | trials | only A | only B | p |\n|---|---|---|---:|---:|---:|---:|\n";
  for (const SuiteSummary& s : suites)
    for (const SuiteSummary::Pair& p : s.pairs) {
      char pv[32];
      std::snprintf(pv, sizeof pv, p.p < 1e-4 ? "%.1e" : "%.4f", p.p);
      o << "| " << s.suite << " | " << p.a << " | " << p.b << " | " << p.both_ran << " | " << p.only_a << " | " << p.only_b
        << " | " << pv << " |\n";
    }
  std::set<std::string> classes;
  for (const GroupSummary& g : groups)
    for (const auto& [k, n] : g.failures) classes.insert(k);
  if (!classes.empty()) {
    o << "\n## Why trials were lost\n\nMissed and collided trials by failure class (sim/src/trial.cpp, "
         "failure_class).\n\n| suite | controller |";
    for (const std::string& k : classes) o << " " << k << " |";
    o << "\n|---|---|";
    for (size_t i = 0; i < classes.size(); ++i) o << "---:|";
    o << "\n";
    for (const GroupSummary& g : groups) {
      o << "| " << g.suite << " | " << g.controller << " |";
      for (const std::string& k : classes) {
        const auto it = g.failures.find(k);
        o << " " << (it == g.failures.end() ? 0 : it->second) << " |";
      }
      o << "\n";
    }
  }
  return o.str();
}

}  // namespace limbwave::sim
