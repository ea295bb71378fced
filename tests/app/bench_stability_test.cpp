// palpa bench's stability section at its quick size: the ten hard cases, in order, each
// passing, with no non-finite output and a finite force, and a summary that adds up.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "bench/bench_sections.h"

namespace palpa::app::bench {
namespace {

const std::vector<std::string> kNames = {"stiff_1MPa",
                                         "finger_jump",
                                         "twist_180",
                                         "thin_plate",
                                         "huge_triangles",
                                         "open_mesh",
                                         "grasp_at_lattice_edge",
                                         "degenerate_triangles",
                                         "nan_pose",
                                         "hold_10min"};

// One quick run shared by the tests (some seconds: the hold alone is 61,500 steps).
const nlohmann::json& quickRun() {
  static const nlohmann::json result = stability(BenchOptions{.quick = true});
  return result;
}

TEST(StabilityBench, ListsTheTenCasesInOrder) {
  const nlohmann::json& out = quickRun();
  ASSERT_TRUE(out.contains("cases"));
  ASSERT_EQ(out["cases"].size(), kNames.size()) << out.dump(2);
  for (std::size_t k = 0; k < kNames.size(); ++k) {
    EXPECT_EQ(out["cases"][k]["name"], kNames[k]);
  }
  EXPECT_EQ(out["total"], 10);
}

TEST(StabilityBench, EveryCasePasses) {
  const nlohmann::json& out = quickRun();
  for (const nlohmann::json& c : out["cases"]) {
    EXPECT_TRUE(c["pass"].get<bool>()) << c.dump(2);
  }
}

TEST(StabilityBench, NoNonFiniteOutputAndAFiniteForce) {
  // nan_pose feeds NaN poses, but counts non-finite outputs only: zero there too.
  for (const nlohmann::json& c : quickRun()["cases"]) {
    const std::string name = c["name"];
    EXPECT_EQ(c["nan_count"], 0) << name;
    EXPECT_TRUE(std::isfinite(c["max_force_mN"].get<double>())) << name;
    EXPECT_TRUE(std::isfinite(c["max_energy_uJ"].get<double>())) << name;
    EXPECT_GE(c["max_force_mN"].get<double>(), 0.0) << name;
    EXPECT_FALSE(c["criterion"].get<std::string>().empty()) << name;
  }
}

TEST(StabilityBench, EveryCaseRanSteps) {
  for (const nlohmann::json& c : quickRun()["cases"]) {
    EXPECT_GT(c["steps"].get<int>(), 0) << c["name"];
  }
  const nlohmann::json& hold = quickRun()["cases"][9];
  EXPECT_EQ(hold["simulated_s"].get<double>(), 60.0);
  EXPECT_GE(hold["steps"].get<int>(), 60000);
}

TEST(StabilityBench, SummaryAddsUp) {
  const nlohmann::json& out = quickRun();
  int passed = 0;
  for (const nlohmann::json& c : out["cases"]) passed += c["pass"].get<bool>() ? 1 : 0;
  EXPECT_EQ(out["passed"], passed);
  const std::string worst = out["worst"];
  bool named = false;
  for (const std::string& name : kNames) named = named || name == worst;
  EXPECT_TRUE(named) << worst;
  // A failing case, when there is one, is the worst.
  if (passed < 10) {
    for (const nlohmann::json& c : out["cases"]) {
      if (c["name"] == worst) {
        EXPECT_FALSE(c["pass"].get<bool>());
      }
    }
  }
}

}  // namespace
}  // namespace palpa::app::bench
