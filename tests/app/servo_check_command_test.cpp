// `palpa servo-check`: the loop runs on its own thread with the scripted device and reports
// its rate, period percentiles, missed ticks and ring overflows. No timing is asserted (the
// machines are noisy); the counts must agree with each other.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "palpa_process.h"

namespace palpa::test {
namespace {

using nlohmann::json;
using ServoCheckCommand = CommandTest;

TEST_F(ServoCheckCommand, ReportsRatePeriodsAndEverySample) {
  // The paper's model, which steps in tens of microseconds: this checks the loop, its
  // recording and its report, and must keep 1 kHz under ASan too.
  const Result r =
      run("servo-check --seconds 0.6 --render --model paper --json " + path("servo.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("period [us]: p50"), std::string::npos) << r.output;
  const json doc = readJson(path("servo.json"));
  const std::uint64_t ticks = doc["ticks"];
  EXPECT_GT(ticks, 100u);
  // Every tick reached the recorder, none was lost or dropped.
  EXPECT_EQ(doc["samples_recorded"].get<std::uint64_t>(), ticks);
  EXPECT_EQ(doc["samples_lost"], 0);
  EXPECT_EQ(doc["ring_overflows"], 0);
  EXPECT_EQ(doc["period_us"]["count"].get<std::uint64_t>(), ticks - 1);
  EXPECT_LE(doc["period_us"]["p50"].get<double>(), doc["period_us"]["p99"].get<double>());
  EXPECT_LE(doc["period_us"]["p99"].get<double>(), doc["period_us"]["max"].get<double>() + 1.0);
  // A late tick is either run at once or counted as missed and skipped, so the ticks run and
  // the ticks missed together account for the run's wall time at 1 kHz.
  const std::uint64_t missed = doc["missed_ticks"];
  const double seconds = doc["seconds"];
  EXPECT_NEAR(static_cast<double>(ticks + missed) / seconds, 1000.0, 50.0)
      << ticks << " ticks and " << missed << " missed in " << seconds << " s";
  EXPECT_NEAR(doc["rate_hz"].get<double>(), static_cast<double>(ticks) / seconds, 1e-6);
  // The default cycle grasps the top of the sphere 0.3 s in, built beside the loop.
  EXPECT_EQ(doc["grasps"], 1);
  EXPECT_EQ(doc["lattice_build"], "beside");
  EXPECT_GE(doc["handover_ticks"]["max"].get<int>(), 1);
  EXPECT_GT(doc["peak_force_mN"].get<double>(), 10.0);
  EXPECT_EQ(doc["render"]["busy_thread"], true);
  // The surface follower moved the surface through the 0.3 s of the grasp.
  EXPECT_GT(doc["render"]["surface_updates"].get<std::uint64_t>(), 20u);
}

TEST_F(ServoCheckCommand, BadArgumentsFail) {
  EXPECT_NE(run("servo-check --seconds 0").exitCode, 0);
  EXPECT_NE(run("servo-check --device falcon").exitCode, 0);
  const Result missing = run("servo-check --seconds 0.2 --script " + path("none.json"));
  EXPECT_EQ(missing.exitCode, 2);
  EXPECT_NE(missing.output.find("none.json"), std::string::npos) << missing.output;
}

}  // namespace
}  // namespace palpa::test
