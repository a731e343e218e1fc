// Replays every input a fuzzer ever broke (tests/fuzz/regressions/<target>/) and every seed of its
// corpus through the same body the libFuzzer target runs (tests/fuzz/body_*.hpp), so a fixed bug
// stays fixed in the ordinary test suite. Each input must keep the body's invariants (no violation,
// no exception) and either be accepted or be refused with at least one problem that says where
// (a line number; for a config, a reason). The expected number of regression inputs per target is
// written here, so a file that goes missing (or a directory that is misnamed) fails the test.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "fuzz/body_config.hpp"
#include "fuzz/body_csv.hpp"
#include "fuzz/body_scenario.hpp"
#include "fuzz/body_set.hpp"
#include "fuzz/body_suite.hpp"
#include "test_files.hpp"

namespace fs = std::filesystem;
using limbwave::fuzz::Verdict;

namespace {

struct Target {
  std::string name;
  std::function<Verdict(const std::string&)> body;
  size_t regressions;                    // inputs expected in tests/fuzz/regressions/<name>/
  std::vector<std::string> seeds;        // corpus folders (relative to the source tree)
  std::vector<std::string> good_seeds;   // of those, the ones whose every file must be accepted
  bool positioned = true;                // a refusal names a line (false: a config, which has none)
};

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {
      {"scenario", limbwave::fuzz::scenario_body, 1, {"assets/scenarios", "assets/limbs"}, {"assets/scenarios"}},
      {"suite", limbwave::fuzz::suite_body, 0, {"assets/suites"}, {"assets/suites"}},
      {"set", limbwave::fuzz::set_body, 2, {"tests/fuzz/corpus/set"}, {}},
      {"config", limbwave::fuzz::config_body, 1, {"tests/fuzz/corpus/config"}, {}, false},
      {"csv", limbwave::fuzz::csv_body, 3, {"tests/fuzz/corpus/csv"}, {"tests/fuzz/corpus/csv"}},
  };
  return t;
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> v;
  if (!fs::is_directory(dir)) return v;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "README.md") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

// Runs one input; fails the test on a violation, or on a refusal that says nowhere what is wrong.
void replay(const Target& t, const fs::path& file, bool must_accept) {
  SCOPED_TRACE(t.name + " body on " + file.string());
  const Verdict v = t.body(limbwave::testing_files::slurp(file));
  for (const std::string& s : v.violations) ADD_FAILURE() << "invariant broken: " << s;
  if (must_accept) {
    EXPECT_TRUE(v.accepted) << "a shipped, valid input is refused (" << v.problems << " problem(s))";
  }
  if (!v.accepted) {
    EXPECT_GE(v.problems, 1u) << "refused without a word";
    if (t.positioned) {
      EXPECT_GE(v.positioned, 1u) << "refused, but no problem names a line";
    }
  }
}

}  // namespace

TEST(FuzzReplay, EveryRegressionInputKeepsItsTargetsInvariants) {
  const fs::path root = fs::path(LIMBWAVE_SOURCE_DIR) / "tests/fuzz/regressions";
  for (const Target& t : targets()) {
    const auto files = files_in(root / t.name);
    EXPECT_EQ(files.size(), t.regressions) << "regression inputs of " << t.name << " in " << (root / t.name);
    for (const fs::path& f : files) replay(t, f, false);
  }
  // Every folder there belongs to a target (an input kept under a misspelt name would never run).
  for (const auto& e : fs::directory_iterator(root)) {
    if (!e.is_directory()) continue;
    const auto& ts = targets();
    EXPECT_TRUE(std::any_of(ts.begin(), ts.end(), [&](const Target& t) { return t.name == e.path().filename(); }))
        << e.path() << " is no fuzz target's regression folder";
  }
}

TEST(FuzzReplay, EverySeedKeepsItsTargetsInvariants) {
  for (const Target& t : targets()) {
    size_t n = 0;
    for (const std::string& dir : t.seeds) {
      const bool good = std::find(t.good_seeds.begin(), t.good_seeds.end(), dir) != t.good_seeds.end();
      for (const fs::path& f : files_in(fs::path(LIMBWAVE_SOURCE_DIR) / dir)) {
        replay(t, f, good);
        ++n;
      }
    }
    EXPECT_GE(n, 1u) << "no seed for " << t.name;
  }
}
