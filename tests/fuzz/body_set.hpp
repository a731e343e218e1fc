// Fuzz body of the `--set` override parser: each line of the input is one override (as given to
// `limbwave run/validate/bench --set`), applied to the shipped fig2 scenario. Invariants: as for a
// scenario file (body_scenario.hpp), and every diagnostic about an override reads --set:N:COL
// with N the override's 1-based position and COL inside its text (or just past its end).
#pragma once

#include <string>
#include <vector>

#include "body_scenario.hpp"
#include "fuzz_common.hpp"
#include "limbwave/sim/scenario_io.hpp"

namespace limbwave::fuzz {

/// At most this many overrides per input: more only repeat what a few can do.
constexpr size_t kMaxOverrides = 16;

/// The input's lines (a final newline ends the last line; it does not start an empty override).
inline std::vector<std::string> override_lines(const std::string& text) {
  std::vector<std::string> out;
  size_t b = 0;
  while (b < text.size() && out.size() < kMaxOverrides) {
    const size_t e = std::min(text.find('\n', b), text.size());
    out.push_back(text.substr(b, e - b));
    b = e + 1;
  }
  return out;
}

inline Verdict set_body(const std::string& text) {
  static const std::string kFile = LIMBWAVE_SOURCE_DIR "/assets/scenarios/fig2_falling_ball.yaml";
  Verdict v;
  const std::vector<std::string> sets = override_lines(text);
  const sim::LoadResult r = sim::load_scenario_file(kFile, sets);
  check_diagnostics(r.diagnostics, true, v);
  check_outcome(r.ok(), r.diagnostics, v);
  for (const sim::Diagnostic& d : r.diagnostics) {
    if (d.file != "--set") continue;
    if (d.line < 1 || d.line > static_cast<int>(sets.size())) {
      v.violate("--set diagnostic names override " + std::to_string(d.line) + " of " + std::to_string(sets.size()) + ": " + d.str());
      continue;
    }
    const int len = static_cast<int>(sets[d.line - 1].size());
    if (d.col < 1 || d.col > len + 1)
      v.violate("--set diagnostic at column " + std::to_string(d.col) + " of a " + std::to_string(len) + "-character override: " + d.str());
  }
  if (r.ok()) check_accepted(*r.scenario, v);
  return v;
}

}  // namespace limbwave::fuzz
