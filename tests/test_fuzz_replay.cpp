// Replays every input the fuzzer ever crashed on (tests/fuzz/regressions/) and every asset file
// through the fuzz harness: each must load or be refused with diagnostics, never crash.
#include <gtest/gtest.h>

#include <filesystem>

#include "fuzz/fuzz_body.hpp"
#include "test_files.hpp"

namespace fs = std::filesystem;

TEST(FuzzReplay, RegressionsAndAssetsLoadOrAreRefused) {
  size_t n = 0;
  for (const char* dir : {"/tests/fuzz/regressions", "/assets/scenarios", "/assets/suites", "/assets/limbs"}) {
    const fs::path d = fs::path(LIMBWAVE_SOURCE_DIR) / (dir + 1);
    if (!fs::exists(d)) continue;
    for (const auto& e : fs::directory_iterator(d)) {
      if (!e.is_regular_file() || e.path().filename() == "README.md") continue;
      SCOPED_TRACE(e.path().string());
      limbwave::fuzz::run_one(limbwave::testing_files::slurp(e.path()));
      ++n;
    }
  }
  EXPECT_GT(n, 10u);
}
