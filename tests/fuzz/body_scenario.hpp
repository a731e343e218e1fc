// Fuzz body of the scenario loader: any bytes as a scenario file (assets/scenarios is its folder,
// so `include: ../limbs/default.yaml` resolves), then the validator on what loaded. Invariants:
// a refused file has diagnostics, each with FILE:LINE:COL; an accepted one has none, the
// validator agrees with the loader, and its JSON (how it crosses the plugin ABI) reads back to
// the same scenario.
#pragma once

#include <string>

#include "fuzz_common.hpp"
#include "limbwave/scenario_json.hpp"
#include "limbwave/sim/scenario_io.hpp"

namespace limbwave::fuzz {

/// An accepted scenario: the validator finds nothing the loader did not, and the JSON round trip
/// is exact (scenario_json.hpp promises equal bytes).
inline void check_accepted(const Scenario& s, Verdict& v) {
  for (const sim::Diagnostic& d : sim::validate_scenario(s)) v.violate("loaded, but the validator refuses it: " + d.str());
  const std::string json = scenario_to_json_text(s);
  if (scenario_to_json_text(scenario_from_json_text(json)) != json) v.violate("the scenario's JSON does not read back to it");
}

inline Verdict scenario_body(const std::string& text) {
  Verdict v;
  const sim::LoadResult r = sim::load_scenario_text(text, "fuzz.yaml", {}, LIMBWAVE_SOURCE_DIR "/assets/scenarios");
  check_diagnostics(r.diagnostics, true, v);
  check_outcome(r.ok(), r.diagnostics, v);
  if (r.scenario && r.diagnostics.empty()) check_accepted(*r.scenario, v);
  if (r.scenario && !r.diagnostics.empty()) v.violate("a scenario was returned with diagnostics");
  return v;
}

}  // namespace limbwave::fuzz
