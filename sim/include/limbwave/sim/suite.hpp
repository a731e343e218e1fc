// Suites (assets/suites/*.yaml): a base scenario plus seeded distributions over its fields. A
// campaign draws trial i of suite S with campaign seed K as the base scenario loaded with `--set`
// overrides drawn from an RNG seeded from (S's name, K, i) only, so every trial can be re-drawn
// anywhere, in any order, by any process.
//
// File format (YAML; problems are reported as FILE:LINE:COL like scenario files; unknown keys are
// errors):
//
//   # what this suite probes (a comment, required by convention, not parsed)
//   suite: free-fall              # name: letters, digits, '-', '_', '.'; it seeds the draws
//   description: one line
//   base: ../scenarios/fig2_falling_ball.yaml   # relative to the suite file
//   trials: 200                   # default trial count of a campaign (bench --trials overrides)
//   vary:                         # key = a --set path of the base scenario, in FILE units (m, s, deg)
//     objects.ball.motion.position: {uniform: [[0.45, 0.55], [0.75, 0.65]]}  # lists: per-component lo, hi
//     objects.ball.motion.velocity: {normal: [[0, 0], [0.2, 0.1]], clip: [[-1, -1], [1, 1]]}  # mean, sigma
//     limb.initial.shoulder: {uniform: [-80, -40]}
//     observation.position_sigma: {choice: [0, 0.002, 0.005], weights: [2, 1, 1]}  # weights optional
//     world.duration: 0.6         # any other value is a constant; a constant map is {const: {...}}
//
// A mixture suite replaces `base` and `vary` by `components:`, a list of {name, weight, base, vary};
// each trial first picks a component by weight, then draws its `vary` entries.
//
// Semantics:
// - Entries are drawn in file order. `uniform` is uniform on [lo, hi] per component; `normal` is
//   Gaussian per component, and `clip` CLAMPS it into [lo, hi] (numpy.clip, not a truncated
//   normal). Drawn numbers are rounded to 9 significant digits (and kept inside their bounds) so the
//   override text is short and is exactly the value used.
// - The RNG is splitmix64, its distributions are written out here (not <random>'s, whose output
//   differs between standard libraries): same (suite name, seed, trial) → same scenario on any
//   machine.
// - A draw the scenario validator refuses (e.g. a ball inside the limb) is re-drawn with the attempt
//   number in the seed, up to kMaxDrawAttempts; then draw() throws SuiteError naming the suite and
//   the trial. Format problems (a path that is not a scenario field, a value of the wrong type) are
//   found when the suite loads, by loading the base with representative values of every entry.
// - The observation-noise seed of trial i is derived from (name, seed, i) too, independent of the
//   attempt, and is the same for every controller (paired comparisons see the same noise).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "limbwave/scenario.hpp"
#include "limbwave/sim/scenario_io.hpp"

namespace limbwave::sim {

/// How many times a refused draw is re-drawn before draw() gives up.
constexpr int kMaxDrawAttempts = 100;

/// How one `vary` entry produces its value, in the base scenario's file units (m, s, deg).
struct Distribution {
  enum class Kind { constant, uniform, normal, choice };
  Kind kind = Kind::constant;
  bool list = false;                 ///< uniform/normal: the value is a list [a, b, ...], else a number
  std::vector<double> lo, hi;        ///< uniform: bounds per component; normal: clip bounds (empty = none)
  std::vector<double> mean, sigma;   ///< normal, per component
  std::vector<std::string> options;  ///< choice: each option as YAML flow text; constant: its one value
  std::vector<double> weights;       ///< choice: relative weights (all 1 when not given)
};

/// One `vary` entry: a --set path of the base scenario and the distribution of its value.
struct Variation {
  std::string key;  ///< e.g. objects.ball.motion.position
  Distribution dist;
  int line = 0, col = 0;              ///< of the key in the suite file (1-based)
  int value_line = 0, value_col = 0;  ///< of its value
};

/// One base scenario with its variations; a mixture suite has several, picked by weight per trial.
struct SuiteComponent {
  std::string name;       ///< "" in a plain (one-component) suite
  double weight = 1;
  std::string base;       ///< path of the base scenario, resolved from the suite file's folder
  std::string base_text;  ///< its YAML text, read once when the suite loads
  std::vector<Variation> vary;
};

struct Suite {
  std::string name, description, file;
  int trials = 100;  ///< default trial count of a campaign
  std::vector<SuiteComponent> components;
  std::vector<std::string> overrides;  ///< user --set, applied to every draw after the suite's (they win)
  /// Hash of the suite text, the base texts and the user overrides: a campaign directory refuses
  /// to mix trials of two different suites that share a name.
  uint64_t fingerprint = 0;
};

struct LoadSuiteResult {
  std::optional<Suite> suite;
  std::vector<Diagnostic> diagnostics;
  bool ok() const { return suite.has_value() && diagnostics.empty(); }
  /// Every diagnostic, one per line.
  std::string report() const;
};

/// Loads a suite file; `overrides` (key.path=value) are applied to every draw after the suite's own.
LoadSuiteResult load_suite_file(const std::string& path, const std::vector<std::string>& overrides = {});

/// Whether the file parses as a YAML map with a top-level `suite` key (how `validate` tells suites
/// from scenarios).
bool is_suite_file(const std::string& path);

/// A suite that cannot produce a trial (every draw refused).
struct SuiteError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One drawn trial.
struct TrialDraw {
  Scenario scenario;
  uint64_t noise_seed = 0;             ///< TrialOptions::seed of the trial
  int component = 0;                   ///< index into Suite::components
  int attempts = 1;                    ///< draws made (1 = the first was accepted)
  std::vector<std::string> overrides;  ///< the suite's drawn key=value, then the user's
  std::string base;                    ///< the base scenario file
  /// The same overrides joined by "; " (the `overrides` column of a campaign's trials.csv).
  std::string overrides_text() const;
  /// Arguments of `limbwave run` that reproduce this trial: --scenario BASE --seed N --set 'k=v' ...
  std::string run_arguments() const;
};

/// Draws trial `trial` (0-based) of the suite for campaign seed `seed`. Throws SuiteError.
TrialDraw draw(const Suite& suite, int trial, uint64_t seed);

/// draw() returning only the scenario (and optionally the noise seed and the overrides text).
Scenario draw_trial(const Suite& suite, int trial, uint64_t seed, uint64_t* noise_seed = nullptr,
                    std::string* overrides_text = nullptr);

/// The 64-bit seed of stream `purpose` (0 = the draw, 1 = observation noise) of one draw attempt:
/// splitmix64 chained over FNV-1a(name), seed, trial, attempt, purpose.
uint64_t suite_stream_seed(const std::string& name, uint64_t seed, int trial, int attempt, uint64_t purpose);

/// The distribution in words, e.g. "uniform [0.45, 0.55] .. [0.75, 0.65]".
std::string describe(const Distribution& d);

/// A few lines describing the suite: its base(s) and each variation.
std::string describe_suite(const Suite& s);

}  // namespace limbwave::sim
