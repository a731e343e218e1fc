// Loading scenario YAML files (assets/scenarios/*.yaml) into limbwave::Scenario, with every problem
// reported as `FILE:LINE:COL: message`.
//
// File format (the canonical examples are assets/scenarios/fig2_falling_ball.yaml and
// assets/limbs/default.yaml):
// - Units: metres, seconds, kilograms, hertz, and DEGREES for every angle (deg/s for angular
//   speeds). The loader converts angles to radians; nothing else is rescaled.
// - Top-level keys: name, description, limb, world, objects, planner, observation. Omitted keys
//   keep the defaults written in plugin/include/limbwave/scenario.hpp (and only there).
// - `limb: {include: PATH}` loads a limb description file (PATH relative to the including file; it
//   may itself include another). Keys written beside `include` override the included ones; maps
//   are merged key by key (so `initial: {wrist: 10}` keeps the included shoulder and elbow).
// - Shape and motion fields that the chosen type does not use are errors (a `radius` on a box
//   is a mistake, not a no-op). A kinematic body follows either a constant velocity
//   (position, angle, velocity, angular_velocity) or `waypoints` (at least two, t strictly
//   increasing from t >= 0); with waypoints its initial pose is the first waypoint.
// - Lattice rule: a cell, (upper_arm + forearm) / r metres, may be at most four capsule
//   diameters (8 × limb.radius) wide. Beyond that, configurations sampled at cell centres are
//   spaced so far apart, relative to the limb's thickness, that the extended images of thin
//   objects break up and the wave can pass through them.
// - `--set key.path=value` overrides edit the YAML tree before decoding, so they are checked
//   exactly like the file. Path elements are map keys; in `objects` an element is an index or an
//   object name. The value is parsed as YAML. Overrides apply before the limb include is merged,
//   so they win over included values. Their diagnostics read `--set:N:COL`, where N is the
//   override's 1-based position in the list and COL the 1-based column in its text.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "limbwave/scenario.hpp"

namespace limbwave::sim {

/// One problem found in a scenario file, its include, or a --set override.
struct Diagnostic {
  std::string file;  ///< as given by the caller (or "--set")
  int line = 0;      ///< 1-based; 0 when the problem has no position (e.g. unreadable file)
  int col = 0;       ///< 1-based
  std::string message;
  /// True for a physical-validation refusal (the values decode but describe an impossible scene,
  /// e.g. a ball inside the limb); false for a format problem (syntax, unknown key, wrong type).
  /// Suites re-draw a refused random draw but report a format problem as an error in the suite.
  bool physical = false;
  /// "FILE:LINE:COL: message" (or "FILE: message" without a position).
  std::string str() const;
};

/// Every diagnostic's str(), one per line (empty for none).
std::string report(const std::vector<Diagnostic>& diagnostics);

/// A decoded scenario, present only when no problem was found.
struct LoadResult {
  std::optional<Scenario> scenario;
  std::vector<Diagnostic> diagnostics;
  /// True when the scenario decoded and validated without any diagnostic.
  bool ok() const { return scenario.has_value() && diagnostics.empty(); }
  /// Every diagnostic, one per line (empty when ok()).
  std::string report() const;
};

/// Loads the scenario file at `path`, after applying "key.path=value" overrides.
LoadResult load_scenario_file(const std::string& path, const std::vector<std::string>& overrides = {});

/// Loads a scenario from YAML text; diagnostics name `display_name`, includes resolve from `base_dir`.
LoadResult load_scenario_text(const std::string& yaml, const std::string& display_name,
                              const std::vector<std::string>& overrides = {},
                              const std::string& base_dir = ".");

/// Problems of an already decoded scenario (physical validation only, no positions: file
/// "scenario", line 0). Useful for scenarios built in code or by a suite's random draws.
std::vector<Diagnostic> validate_scenario(const Scenario& s);

}  // namespace limbwave::sim
