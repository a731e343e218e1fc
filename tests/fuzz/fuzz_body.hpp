// One fuzz input through the scenario loader (with --set overrides), the validator and the suite
// loader and drawer. Shared by the libFuzzer target and the replay test, so what the fuzzer found
// stays fixed in the ordinary test suite.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "limbwave/sim/scenario_io.hpp"
#include "limbwave/sim/suite.hpp"

namespace limbwave::fuzz {

inline void run_one(const std::string& text) {
  // The first byte picks an override set, so --set parsing is fuzzed too.
  static const std::vector<std::vector<std::string>> sets = {
      {}, {"planner.r=40"}, {"objects.0.motion.position=[0.5, 0.5]"}, {"limb.radius=0.02", "world.duration=0.2"}};
  const auto& ov = sets[text.empty() ? 0 : static_cast<unsigned char>(text[0]) % sets.size()];
  const auto r = sim::load_scenario_text(text, "fuzz.yaml", ov, LIMBWAVE_SOURCE_DIR "/assets/scenarios");
  if (r.ok()) (void)sim::validate_scenario(*r.scenario);
  (void)r.report();
  if (text.find("suite") == std::string::npos) return;
  // Suites are loaded from files (their base is a path relative to the file): a private temp file.
  static const std::string path = "/tmp/limbwave_fuzz_" + std::to_string(getpid()) + ".yaml";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
    const auto s = sim::load_suite_file(path);
    (void)s.report();
    if (s.ok()) {
      try {
        (void)sim::draw(*s.suite, 0, 1);
      } catch (const sim::SuiteError&) {
        // a suite whose every draw is refused is a reported error, not a crash
      }
    }
    std::remove(path.c_str());
  }
}

}  // namespace limbwave::fuzz
