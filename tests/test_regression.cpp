// Catch-rate regression tests (ctest label "regression"; run alone with `scripts/test.sh -L regression`).
//
// A fixed, seeded subset of the evaluation suites — trials 0..29 of seed 1, which are exactly the
// first 30 trials of the full campaign below — runs through `limbwave bench`. For each suite ×
// controller the subset's catch rate must stay at or above a threshold: the lower end of the 95%
// Wilson interval that a subset of 30 trials would show at the full campaign's rate, i.e. the
// full rate minus the spread a 30-trial sample has. Then the paper's claims as orderings.
//
// The full rates (caught of 200) come from the campaign in benchmarks/results/eval-seed1/ (README
// "Campaigns": `limbwave bench --suite free-fall hidden-ball thrown moving-obstacle two-balls dodge
// --controllers gcm-h3,gcm-h3@paper,gcm-h2,pf-khatib,pf-intercept,pf-dynamic,oracle
// --config 'gcm-h3@paper={"mode": "paper"}' --trials 200 --seed 1`, 2026-12-19/20, the
// GCM rows re-run 2026-12-25; the 2-core AMD EPYC of this project), via tests/regression_rates.inc.
// Regenerate both together (tests/make_regression_rates.py writes the .inc from the campaign's
// summary.json; its python@intercept row is left out here: the python plugin is optional).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <vector>

#include "limbwave/sim/campaign.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kSubset = 30;

struct Full {
  const char* suite;
  const char* controller;
  int caught;  // of 200 in the full campaign
};

// clang-format off
const Full kFull[] = {
#include "regression_rates.inc"  // {suite, controller, caught of 200}
};
// clang-format on

}  // namespace

TEST(CatchRates, SubsetStaysAboveTheFullCampaignLessItsSpread) {
  const fs::path out = fs::path(LIMBWAVE_BINARY_DIR) / "regression-campaign";
  fs::remove_all(out);
  std::string suites, controllers;
  std::map<std::string, int> seen_s, seen_c;
  for (const Full& f : kFull) {
    if (seen_s[f.suite]++ == 0) suites += std::string(" ") + f.suite;
    if (seen_c[f.controller]++ == 0) controllers += std::string(controllers.empty() ? "" : ",") + f.controller;
  }
  const std::string cmd = std::string("cd ") + LIMBWAVE_SOURCE_DIR + " && " + LIMBWAVE_BINARY_DIR +
                          "/bin/limbwave bench --no-progress --suite" + suites + " --controllers " + controllers +
                          " --config 'gcm-h3@paper={\"mode\": \"paper\"}' --trials " + std::to_string(kSubset) +
                          " --seed 1 --out " + out.string() + " > " + (out.string() + ".log") + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n(see " << out.string() << ".log)";
  std::ifstream f(out / "summary.json");
  ASSERT_TRUE(f) << "no summary.json";
  const nlohmann::json j = nlohmann::json::parse(f);
  std::map<std::pair<std::string, std::string>, int> caught;
  for (const auto& g : j["groups"]) caught[{g["suite"], g["controller"]}] = g["outcomes"]["caught"].get<int>();
  for (const Full& r : kFull) {
    const int k = caught.at({r.suite, r.controller});
    const double full = r.caught / 200.0;
    const int k_at_full = static_cast<int>(std::lround(full * kSubset));
    const double threshold = limbwave::sim::wilson_interval(k_at_full, kSubset).lo;
    EXPECT_GE(k / double(kSubset), threshold - 1e-12)
        << r.suite << " × " << r.controller << ": " << k << "/" << kSubset << " caught; the full campaign caught "
        << r.caught << "/200, so at least " << threshold * 100 << "% was expected";
  }
  // The oracle is a ceiling: no trial of the subset that some controller caught is missed by it
  // (the full campaign's gap is 0 on every suite but dodge, where it is trial 49 — outside this
  // subset — which gcm-h2 caught in closed loop and every catch of the oracle's search collides
  // with the stone in its physics rollout; summary.md "The ceiling").
  for (const auto& su : j["suites"]) {
    const std::string name = su["suite"].get<std::string>();
    EXPECT_EQ(su["oracle_gap"].get<int>(), 0)
        << name << ": the oracle missed trials " << su["oracle_gap_trials"].dump() << " that another controller caught";
  }
  // The paper's claims, as orderings on the same trials.
  auto at = [&](const char* s, const char* c) { return caught.at({s, c}); };
  EXPECT_GE(at("hidden-ball", "gcm-h3"), at("hidden-ball", "gcm-h2")) << "a bending wrist reaches what a rigid one reaches";
  EXPECT_GT(at("hidden-ball", "gcm-h3"), at("hidden-ball", "pf-khatib"));
  EXPECT_GT(at("moving-obstacle", "gcm-h3"), at("moving-obstacle", "pf-khatib"));
  // Time-evolving situations: on dodge the GCM steps aside and waits where every field is hit, and
  // the extended mode (waiting, refuges, threat re-plans) beats the paper's causality as printed.
  for (const char* pf : {"pf-khatib", "pf-intercept", "pf-dynamic"})
    EXPECT_GT(at("dodge", "gcm-h3"), at("dodge", pf)) << "gcm-h3 dodges better than " << pf;
  EXPECT_GT(at("dodge", "gcm-h3"), at("dodge", "gcm-h3@paper")) << "waiting and dodging beat the paper-faithful mode";
}
