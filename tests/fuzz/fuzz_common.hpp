// What the fuzz bodies share: the verdict on one input and the invariants every loader keeps.
// Each body (body_*.hpp) runs one input through one part of limbwave and returns a Verdict; the
// libFuzzer target aborts on a violated invariant (so the input is saved as a crash), the replay
// test (tests/test_fuzz_replay.cpp) fails on it. A body never catches what it should not: an
// exception other than the documented one escapes and is a crash in the fuzzer and a failure in
// the replay.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "limbwave/sim/scenario_io.hpp"

namespace limbwave::fuzz {

/// What became of one input.
struct Verdict {
  bool accepted = false;                ///< loaded (or parsed) without a problem
  size_t problems = 0;                  ///< diagnostics (or error lines) given for it
  size_t positioned = 0;                ///< of those, how many name a line (FILE:LINE:COL or FILE:LINE)
  std::vector<std::string> violations;  ///< broken invariants: each one is a bug
  void violate(std::string what) { violations.push_back(std::move(what)); }
};

/// Every diagnostic names a file and says something; with `need_position` (the input was text,
/// so every problem in it has a place) it also has a line and a column.
inline void check_diagnostics(const std::vector<sim::Diagnostic>& ds, bool need_position, Verdict& v) {
  v.problems += ds.size();
  for (const sim::Diagnostic& d : ds) {
    if (d.line > 0 && d.col > 0) ++v.positioned;
    if (d.file.empty() || d.message.empty()) v.violate("a diagnostic without a file or a message: '" + d.str() + "'");
    if (need_position && (d.line <= 0 || d.col <= 0)) v.violate("a diagnostic without a position: '" + d.str() + "'");
  }
}

/// A refused input has at least one diagnostic, an accepted one none.
inline void check_outcome(bool accepted, const std::vector<sim::Diagnostic>& ds, Verdict& v) {
  v.accepted = accepted;
  if (accepted && !ds.empty()) v.violate("accepted with " + std::to_string(ds.size()) + " diagnostic(s)");
  if (!accepted && ds.empty()) v.violate("refused without a diagnostic");
}

/// A private scratch folder of this process, /tmp/limbwave_fuzz_<pid> (or under /dev/shm when it
/// exists, so the per-input files cost no disk writes), laid out like assets/: `scenarios` and
/// `limbs` link to the shipped ones, so a suite written to `suites/` finds its base
/// `../scenarios/...` exactly as in the repository.
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    namespace fs = std::filesystem;
    const fs::path root = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    const fs::path d = root / ("limbwave_fuzz_" + std::to_string(::getpid()));
    std::error_code ec;
    fs::create_directories(d / "suites", ec);
    for (const char* sub : {"scenarios", "limbs"})
      if (!fs::exists(d / sub)) fs::create_directory_symlink(fs::path(LIMBWAVE_SOURCE_DIR) / "assets" / sub, d / sub, ec);
    // Removed at exit (the fuzzer exits through exit() after -runs or -max_total_time); remove_all
    // removes the two links, never what they point at.
    std::atexit([] {
      std::error_code e;
      std::filesystem::remove_all(scratch(), e);
    });
    return d;
  }();
  return dir;
}

/// Writes `text` to `path`; false if it could not.
inline bool put_file(const std::filesystem::path& path, const std::string& text) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  return std::fclose(f) == 0 && ok;
}

/// The fuzzer's end of a body: a violated invariant is a crash, with the reasons on stderr.
inline void abort_on_violation(const Verdict& v) {
  if (v.violations.empty()) return;
  for (const std::string& s : v.violations) std::fprintf(stderr, "limbwave fuzz: invariant broken: %s\n", s.c_str());
  std::abort();
}

}  // namespace limbwave::fuzz
