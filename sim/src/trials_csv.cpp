// trials.csv: the row codec (RFC 4180 quoting, numbers in shortest round-trip form), the sort every
// comparison uses, and reading a file back with a truncated last line repaired (campaign.hpp).
#include "limbwave/sim/campaign.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "campaign_internal.hpp"
#include <fstream>
#include <optional>

#include "text.hpp"

namespace limbwave::sim {

const std::vector<std::string> kCsvColumns = {
    "suite",  "controller",     "trial",       "seed",    "outcome", "contact_time", "hand_angle", "min_clearance",
    "plans",  "plan_ms_median", "plan_ms_max", "wall_ms", "reason",  "state_hash",   "scenario",   "overrides",
    "failure"};

bool is_timing_column(const std::string& c) { return c == "plan_ms_median" || c == "plan_ms_max" || c == "wall_ms"; }

namespace {

std::string csv_field(const std::string& raw) {
  const std::string s = one_line(raw);
  const bool quote = s.find_first_of(",\"") != std::string::npos || (!s.empty() && (s.front() == ' ' || s.back() == ' '));
  if (!quote) return s;
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::optional<std::vector<std::string>> split_csv(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  size_t i = 0;
  while (true) {
    cur.clear();
    if (i < line.size() && line[i] == '"') {
      ++i;
      while (true) {
        if (i >= line.size()) return std::nullopt;  // unterminated quote
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            cur += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        cur += line[i++];
      }
      if (i < line.size() && line[i] != ',') return std::nullopt;
    } else {
      while (i < line.size() && line[i] != ',') {
        if (line[i] == '"') return std::nullopt;
        cur += line[i++];
      }
    }
    f.push_back(cur);
    if (i >= line.size()) break;
    ++i;  // the comma
  }
  return f;
}

}  // namespace

// ---------------------------------------------------------------- rows

std::string csv_header_line() {
  std::string s;
  for (size_t i = 0; i < kCsvColumns.size(); ++i) {
    if (i) s += ',';
    s += kCsvColumns[i];
  }
  return s + "\n";
}

std::string csv_line(const TrialRow& r) {
  const std::vector<std::string> f = {r.suite,
                                      r.controller,
                                      std::to_string(r.trial),
                                      std::to_string(r.seed),
                                      r.outcome,
                                      shortest(r.contact_time),
                                      shortest(r.hand_angle),
                                      shortest(r.min_clearance),
                                      r.plans >= 0 ? std::to_string(r.plans) : "",
                                      fixed(r.plan_ms_median, 3),
                                      fixed(r.plan_ms_max, 3),
                                      fixed(r.wall_ms, 1),
                                      r.reason,
                                      r.state_hash,
                                      r.scenario,
                                      r.overrides,
                                      r.failure};
  std::string s;
  for (size_t i = 0; i < f.size(); ++i) {
    if (i) s += ',';
    s += csv_field(f[i]);
  }
  return s + "\n";
}

std::optional<TrialRow> parse_csv_line(const std::string& line, std::string* why) {
  const auto f = split_csv(line);
  if (!f || f->size() != kCsvColumns.size()) {
    if (why)
      *why = f ? "expected " + std::to_string(kCsvColumns.size()) + " fields, got " + std::to_string(f->size())
               : std::string("malformed quoting");
    return std::nullopt;
  }
  const std::vector<std::string>& v = *f;
  TrialRow r;
  bool ok = true;
  r.suite = v[0];
  r.controller = v[1];
  r.trial = parse_int<int>(v[2], ok);
  r.seed = parse_int<uint64_t>(v[3], ok);
  r.outcome = v[4];
  r.contact_time = parse_num(v[5], ok);
  r.hand_angle = parse_num(v[6], ok);
  r.min_clearance = parse_num(v[7], ok);
  r.plans = v[8].empty() ? -1 : parse_int<int>(v[8], ok);
  r.plan_ms_median = parse_num(v[9], ok);
  r.plan_ms_max = parse_num(v[10], ok);
  r.wall_ms = parse_num(v[11], ok);
  r.reason = v[12];
  r.state_hash = v[13];
  r.scenario = v[14];
  r.overrides = v[15];
  r.failure = v[16];
  if (!ok || r.suite.empty() || r.controller.empty() || r.outcome.empty()) {
    if (why) *why = "a field does not parse (trial, seed and the numbers must be finite numbers; suite, controller and outcome must not be empty)";
    return std::nullopt;
  }
  // What the summaries count: an outcome they do not know would count as a trial of no outcome,
  // a negative index or plan count is no trial's.
  std::string outcomes;
  bool known = false;
  for (Outcome o : {Outcome::caught, Outcome::collided, Outcome::missed, Outcome::controller_error, Outcome::physics_error,
                    Outcome::timeout}) {
    known = known || r.outcome == outcome_name(o);
    outcomes += std::string(outcomes.empty() ? "" : ", ") + outcome_name(o);
  }
  const char* bad = !known ? "outcome" : r.trial < 0 ? "trial" : !v[8].empty() && r.plans < 0 ? "plans" : nullptr;
  if (bad) {
    if (why)
      *why = !known ? "outcome '" + r.outcome + "' is not one of " + outcomes
                    : std::string(bad) + " is negative (" + (r.trial < 0 ? v[2] : v[8]) + ")";
    return std::nullopt;
  }
  return r;
}

void sort_rows(std::vector<TrialRow>& rows) {
  std::stable_sort(rows.begin(), rows.end(), [](const TrialRow& a, const TrialRow& b) {
    return std::tie(a.suite, a.controller, a.trial) < std::tie(b.suite, b.controller, b.trial);
  });
}

TrialsFile read_trials_csv(const std::string& path, bool repair) {
  TrialsFile t;
  auto text = text::read_file(path);
  if (!text) return t;
  t.exists = true;
  if (!text->empty() && text->back() != '\n') {
    const size_t keep = text->rfind('\n') == std::string::npos ? 0 : text->rfind('\n') + 1;
    t.dropped_bytes = text->size() - keep;
    text->resize(keep);
    if (repair && ::truncate(path.c_str(), static_cast<off_t>(keep)) != 0)
      t.errors.push_back(path + ": cannot drop the truncated last line: " + std::strerror(errno));
  }
  std::istringstream in(*text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n == 1) {
      if (line + "\n" != csv_header_line())
        t.errors.push_back(path + ":1: not a limbwave trials file (expected the header " +
                           csv_header_line().substr(0, csv_header_line().size() - 1) + ")");
      continue;
    }
    std::string why;
    if (auto r = parse_csv_line(line, &why)) t.rows.push_back(std::move(*r));
    else t.errors.push_back(path + ":" + std::to_string(n) + ": unreadable row: " + why);
  }
  return t;
}

}  // namespace limbwave::sim
