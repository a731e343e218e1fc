// Fuzz body of the trials.csv reader that `bench` resume and `bench merge` trust: any bytes as a
// campaign's trials.csv, read as resume reads it, each row parsed on its own too, and the rows
// summarised as the summary files are. Invariants: a row that parses is written back by csv_line
// to a line that parses to the same row (the writer and the reader agree); every refused line is
// named by its line number; the summary counts every row exactly once.
#pragma once

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "limbwave/sim/campaign.hpp"

namespace limbwave::fuzz {

inline void check_row_round_trip(const std::string& line, Verdict& v) {
  std::string why;
  const auto row = sim::parse_csv_line(line, &why);
  if (!row) {
    if (why.empty()) v.violate("a refused row without a reason");
    return;
  }
  std::string text = sim::csv_line(*row);
  text.pop_back();  // its '\n'
  std::string why2;
  const auto back = sim::parse_csv_line(text, &why2);
  if (!back) v.violate("csv_line wrote a row that parse_csv_line refuses (" + why2 + "): " + text);
  else if (std::string again = sim::csv_line(*back); again.substr(0, again.size() - 1) != text)
    v.violate("a row does not survive csv_line and parse_csv_line: " + text + " -> " + again);
}

inline void check_summary(const std::vector<sim::TrialRow>& rows, Verdict& v) {
  size_t counted = 0;
  for (const sim::GroupSummary& g : sim::summarize(rows)) {
    counted += static_cast<size_t>(g.trials);
    const int outcomes = g.caught + g.collided + g.missed + g.controller_error + g.physics_error + g.timeout;
    if (outcomes != g.trials)
      v.violate("group " + g.suite + "/" + g.controller + ": " + std::to_string(outcomes) + " outcomes in " +
                std::to_string(g.trials) + " trials");
    if (!(g.catch_ci.lo >= 0 && g.catch_ci.lo <= g.catch_rate && g.catch_rate <= g.catch_ci.hi && g.catch_ci.hi <= 1))
      v.violate("group " + g.suite + "/" + g.controller + ": catch rate outside its interval");
  }
  if (counted != rows.size()) v.violate(std::to_string(rows.size()) + " rows, " + std::to_string(counted) + " in the summary");
  const auto suites = sim::summarize_suites(rows);
  (void)sim::json_text(sim::summary_json(sim::summarize(rows), suites, 1));  // as write_summary writes summary.json
  (void)sim::summary_markdown(sim::summarize(rows), suites, 1);
}

inline Verdict csv_body(const std::string& text) {
  Verdict v;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) check_row_round_trip(line, v);
  const std::filesystem::path path = scratch() / "trials.csv";
  if (!put_file(path, text)) {
    v.violate("cannot write the scratch file " + path.string());
    return v;
  }
  const sim::TrialsFile t = sim::read_trials_csv(path.string(), false);
  v.accepted = t.exists && t.errors.empty();
  v.problems = t.errors.size();
  for (const std::string& e : t.errors) {
    // "PATH:LINE: what"
    const std::string rest = e.rfind(path.string() + ":", 0) == 0 ? e.substr(path.string().size() + 1) : "";
    const size_t digits = rest.find_first_not_of("0123456789");
    if (digits == 0 || digits == std::string::npos || rest[digits] != ':') v.violate("an error without PATH:LINE: " + e);
    else ++v.positioned;
  }
  if (!t.exists) v.violate("the file just written does not exist for the reader");
  if (t.dropped_bytes > text.size()) v.violate("dropped more bytes than the file has");
  if (t.errors.empty()) check_summary(t.rows, v);
  return v;
}

}  // namespace limbwave::fuzz
