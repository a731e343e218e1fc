// Fuzz body of the `--config` JSON handling: any bytes as the JSON of a controller config, through
// what `run` and `bench` do with it (sim::duplicate_json_key, sim::normalise_config) and then through
// the GCM controller's own parser (gcm-h2, compiled into the target and created through its C ABI
// on fig2, as the plugin host creates it); the same bytes also as the scene JSON that crosses that
// ABI (scenario_from_json_text: the planner settings, limb, world and objects a plugin reads).
// Invariants: nothing but the documented exceptions; a normalised config is an object without a
// repeated key, and normalising it again changes nothing; the controller accepts the config `run`
// hands it exactly when it accepts the normalised one `bench` hands it, and says why it refuses;
// scene JSON that reads reads back to the same bytes.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "fuzz_common.hpp"
#include "limbwave/controller_abi.h"
#include "limbwave/scenario_json.hpp"
#include "limbwave/sim/campaign.hpp"

// The gcm-h2 plugin's entry point (plugin/controllers/gcm/gcm_controller.cpp, linked in).
extern "C" const lw_controller_api* limbwave_controller_api(void);

namespace limbwave::fuzz {

/// Creates gcm-h2 on fig2 with `config`: "" when it was created, else its error (never empty).
inline std::string create_gcm(const std::string& config) {
  static const std::string scene = [] {
    const sim::LoadResult r = sim::load_scenario_file(LIMBWAVE_SOURCE_DIR "/assets/scenarios/fig2_falling_ball.yaml",
                                                      {"planner.space=H2", "planner.r=40"});
    return r.ok() ? scenario_to_json_text(*r.scenario) : std::string();
  }();
  const lw_controller_api* api = limbwave_controller_api();
  char err[512] = "";
  void* c = api->create(scene.c_str(), config.c_str(), err, sizeof err);
  if (!c) return err[0] ? err : "(no message)";
  api->destroy(c);
  return {};
}

inline void check_scene_json(const std::string& text, Verdict& v) {
  Scenario s;
  try {
    s = scenario_from_json_text(text);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).empty()) v.violate("scene JSON refused without a message");
    return;
  }
  const std::string once = scenario_to_json_text(s);
  if (scenario_to_json_text(scenario_from_json_text(once)) != once) v.violate("scene JSON does not read back: " + once);
}

inline Verdict config_body(const std::string& text) {
  Verdict v;
  const std::string dup = sim::duplicate_json_key(text);
  std::string why;
  const auto norm = sim::normalise_config(text, why);
  v.accepted = norm.has_value();
  v.problems = norm ? 0 : 1;
  if (!norm && why.empty()) v.violate("a config refused without a reason");
  if (norm) {
    if (!dup.empty()) v.violate("normalised a config that names '" + dup + "' twice");
    std::string why2;
    const auto again = sim::normalise_config(*norm, why2);
    if (!again || *again != *norm) v.violate("normalising again changes it: " + *norm + " -> " + (again ? *again : why2));
    if (!nlohmann::json::parse(*norm).is_object()) v.violate("normalised to a non-object: " + *norm);
    // What `run` gives the controller (the text) and what `bench` gives it (the normalised text).
    if (text.find('\0') == std::string::npos) {
      const std::string as_run = create_gcm(text), as_bench = create_gcm(*norm);
      if (as_run.empty() != as_bench.empty())
        v.violate("gcm-h2 takes the config as run gives it " + (as_run.empty() ? "" : "(no: " + as_run + ") ") +
                  "but not as bench gives it " + (as_bench.empty() ? "" : "(no: " + as_bench + ")"));
    }
  }
  check_scene_json(text, v);
  return v;
}

}  // namespace limbwave::fuzz
