// palpa bench's jaw_thresholds section: each of slip, crush and tear, met by a scripted ramp
// through the servo loop on the liver, happens within 5% of the catalog's threshold, and
// only once the ramp has passed it.
#include <gtest/gtest.h>

#include <string>

#include "bench/bench_sections.h"

namespace palpa::app::bench {
namespace {

const nlohmann::json& run() {
  static const nlohmann::json result = jawThresholds(BenchOptions{.quick = true});
  return result;
}

TEST(JawThresholdsBench, SlipCrushAndTearEachHappenWithinFivePercentOfTheirThreshold) {
  const nlohmann::json& out = run();
  ASSERT_EQ(out["rows"].size(), 3u) << out.dump(2);
  const char* names[] = {"slip", "crush", "tear"};
  for (int k = 0; k < 3; ++k) {
    const nlohmann::json& r = out["rows"][k];
    EXPECT_EQ(r["threshold"].get<std::string>().rfind(names[k], 0), 0u) << r.dump(2);
    const double set = r["set"], reached = r["reached"], below = r["last_below"];
    EXPECT_NEAR(reached / set, 1.0, 0.05) << r.dump(2);
    EXPECT_GE(reached, set) << r.dump(2);  // it happened once passed, not before
    EXPECT_LT(below, set) << r.dump(2);
    EXPECT_TRUE(r["within_5pct"].get<bool>());
  }
  EXPECT_TRUE(out["all_within_5pct"].get<bool>());
  // The catalog liver's figures: profiled jaws at 0.1 N, 210 kPa, 76%.
  EXPECT_DOUBLE_EQ(out["rows"][0]["set"].get<double>(), 2.0 * 0.8 * 100.0);
  EXPECT_DOUBLE_EQ(out["rows"][1]["set"].get<double>(), 210.0);
  EXPECT_DOUBLE_EQ(out["rows"][2]["set"].get<double>(), 0.76);
}

TEST(JawThresholdsBench, TheTissueLeavesTheJawsAfterSlidingTheirRadius) {
  const nlohmann::json& slip = run()["rows"][0];
  const double radius = slip["jaw_radius_mm"];
  EXPECT_GT(slip["slipped_out_mm"].get<double>(), radius);
  EXPECT_LT(slip["slipped_out_mm"].get<double>(), 1.01 * radius);
}

}  // namespace
}  // namespace palpa::app::bench
