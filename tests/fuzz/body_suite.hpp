// Fuzz body of the suite loader and its draws: any bytes as a suite file in a folder laid out like
// assets/ (so `base: ../scenarios/fig2_falling_ball.yaml` resolves), then trials 0 and 1 drawn.
// Invariants: a refused suite has diagnostics, each with FILE:LINE:COL; a draw either gives a
// scenario the validator accepts or throws SuiteError (nothing else); the same trial drawn twice
// is the same draw (suite.hpp: a pure function of name, seed and index).
#pragma once

#include <string>

#include "fuzz_common.hpp"
#include "limbwave/sim/suite.hpp"

namespace limbwave::fuzz {

inline void check_draw(const sim::Suite& s, int trial, Verdict& v) {
  std::string first;
  for (int k = 0; k < 2; ++k) {
    try {
      const sim::TrialDraw d = sim::draw(s, trial, 1);
      for (const sim::Diagnostic& x : sim::validate_scenario(d.scenario))
        v.violate("trial " + std::to_string(trial) + " was drawn, but the validator refuses it: " + x.str());
      const std::string again = d.run_arguments() + " " + std::to_string(d.attempts);
      if (k == 1 && again != first) v.violate("trial " + std::to_string(trial) + " drawn twice differs: " + first + " / " + again);
      first = again;
    } catch (const sim::SuiteError& e) {
      if (std::string(e.what()).empty()) v.violate("a SuiteError without a message");
      if (k == 1 && !first.empty()) v.violate("trial " + std::to_string(trial) + " drawn once, refused the second time");
      first.clear();
    }
  }
}

inline Verdict suite_body(const std::string& text) {
  Verdict v;
  const std::filesystem::path path = scratch() / "suites" / "fuzz.yaml";
  if (!put_file(path, text)) {
    v.violate("cannot write the scratch file " + path.string());
    return v;
  }
  const sim::LoadSuiteResult r = sim::load_suite_file(path.string());
  check_diagnostics(r.diagnostics, true, v);
  check_outcome(r.ok(), r.diagnostics, v);
  if (r.suite && !r.diagnostics.empty()) v.violate("a suite was returned with diagnostics");
  if (r.ok())
    for (int trial : {0, 1}) check_draw(*r.suite, trial, v);
  return v;
}

}  // namespace limbwave::fuzz
