// The JSON keyframe script: each step lands where it says, when it says, and bad scripts name
// the step and the field.
#include "palpa/haptics/keyframe_script.h"

#include <gtest/gtest.h>

#include <cmath>

#include "palpa/core/load_error.h"

namespace palpa::haptics {
namespace {

const char* kScript = R"({
  "start": {"position_mm": [0, 0, 80]},
  "steps": [
    {"grasp_at_mm": [0, 0, 46], "approach_s": 0.2},
    {"move_mm": [0, 0, 20], "over_s": 1.0},
    {"twist_deg": 45, "axis": [0, 0, 1], "over_s": 0.5},
    {"hold_s": 0.5},
    {"release": true},
    {"hold_s": 0.5}
  ]
})";

double angleAboutZ(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q);
  return aa.angle() * (aa.axis().z() >= 0 ? 1.0 : -1.0);
}

TEST(KeyframeScript, StepsLandWhereAndWhenTheySay) {
  const Trajectory t = parseKeyframeScript(kScript, "script.json");
  // 0.2 s approach, 1 ms to close, 1 s move, 0.5 s twist, 0.5 s hold, 1 ms to open, 0.5 s.
  EXPECT_NEAR(t.endTime(), 2.702, 1e-12);
  EXPECT_EQ(t.sample(0.0).pose.position, Eigen::Vector3d(0, 0, 80));
  EXPECT_NEAR((t.sample(0.1).pose.position - Eigen::Vector3d(0, 0, 63)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(t.sample(0.2).button);  // arrived, not yet closed
  EXPECT_TRUE(t.sample(0.201).button);
  // Halfway through the move: 10 mm up from the grasp point.
  EXPECT_NEAR((t.sample(0.701).pose.position - Eigen::Vector3d(0, 0, 56)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((t.sample(1.201).pose.position - Eigen::Vector3d(0, 0, 66)).norm(), 0.0, 1e-12);
  // The twist: 22.5 degrees halfway, 45 at its end, and the tip stays put.
  EXPECT_NEAR(angleAboutZ(t.sample(1.451).pose.orientation), M_PI / 8, 1e-12);
  EXPECT_NEAR(angleAboutZ(t.sample(1.701).pose.orientation), M_PI / 4, 1e-12);
  EXPECT_NEAR((t.sample(1.6).pose.position - Eigen::Vector3d(0, 0, 66)).norm(), 0.0, 1e-12);
  EXPECT_TRUE(t.sample(2.2).button);
  EXPECT_FALSE(t.sample(2.202).button);
  EXPECT_NEAR(angleAboutZ(t.sample(2.7).pose.orientation), M_PI / 4, 1e-12);
}

TEST(KeyframeScript, AtOneKilohertzTheMotionIsSmooth) {
  const Trajectory t = parseKeyframeScript(kScript, "script.json");
  // The fastest scripted motion is the 34 mm approach in 0.2 s: 0.17 mm per 1 ms tick.
  double largestStep = 0.0;
  for (int k = 1; k <= static_cast<int>(std::lround(t.endTime() * 1000)); ++k) {
    const Eigen::Vector3d a = t.sample((k - 1) * 1e-3).pose.position;
    const Eigen::Vector3d b = t.sample(k * 1e-3).pose.position;
    largestStep = std::max(largestStep, (b - a).norm());
  }
  EXPECT_NEAR(largestStep, 0.17, 1e-9);
}

TEST(KeyframeScript, AnEasedMoveFollowsTheMinimumJerkProfile) {
  // 20 mm up in 1 s: at rest at both ends, 10 mm at the middle (the profile's symmetry), peak
  // speed 1.875 x the mean (15/8), and the landing exact. An eased twist alike.
  const Trajectory t = parseKeyframeScript(R"({"start": {"position_mm": [0, 0, 0]}, "steps": [
      {"move_mm": [0, 0, 20], "over_s": 1.0, "ease": true},
      {"twist_deg": 90, "over_s": 1.0, "ease": true}]})",
                                           "eased.json");
  auto z = [&](double time) { return t.sample(time).pose.position.z(); };
  EXPECT_NEAR(z(0.5), 10.0, 1e-9);
  EXPECT_NEAR(z(1.0), 20.0, 1e-12);
  EXPECT_LT(z(0.01) / 0.01, 0.1);  // mm/s over the first 10 ms: 20 mm/s on a linear move
  EXPECT_LT((z(1.0) - z(0.99)) / 0.01, 0.1);
  double peak = 0.0;
  for (int k = 1; k <= 1000; ++k) peak = std::max(peak, (z(k * 1e-3) - z((k - 1) * 1e-3)) / 1e-3);
  EXPECT_NEAR(peak, 1.875 * 20.0, 0.5);
  EXPECT_NEAR(angleAboutZ(t.sample(1.5).pose.orientation), M_PI / 4, 1e-9);
  EXPECT_NEAR(angleAboutZ(t.sample(2.0).pose.orientation), M_PI / 2, 1e-12);
  EXPECT_LT(angleAboutZ(t.sample(1.01).pose.orientation), 1e-3);
  EXPECT_THROW(parseKeyframeScript(R"({"steps": [{"move_mm": [0, 0, 1], "over_s": 1, "ease": 1}]})",
                                   "bad.json"),
               LoadError);
}

TEST(KeyframeScript, ATwistBeyondHalfATurnGoesTheScriptedWay) {
  // 270 degrees in 0.3 s, 30 degrees every 1/30 s: a single slerp would take the short way,
  // -90 degrees.
  const Trajectory t = parseKeyframeScript(
      R"({"steps": [{"grasp_at_mm": [0, 0, 46]}, {"twist_deg": 270, "over_s": 0.3}]})", "t.json");
  const double start = 0.101;
  for (int k = 1; k <= 9; ++k) {
    const double expected = std::remainder(k * 30.0 * M_PI / 180.0, 2 * M_PI);
    EXPECT_NEAR(angleAboutZ(t.sample(start + k * 0.3 / 9).pose.orientation), expected, 1e-9)
        << k * 30 << " degrees";
  }
}

void expectError(const std::string& text, const std::string& mentions, int line = 0) {
  try {
    parseKeyframeScript(text, "bad.json");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), "bad.json");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(mentions), std::string::npos) << e.what();
  }
}

TEST(KeyframeScript, BadScriptsNameTheStepAndField) {
  expectError("{\n \"steps\": [\n  {\"hold_s\": }\n ]\n}", "not valid JSON", 3);
  expectError(R"({"steps": []})", "non-empty 'steps'");
  expectError(R"({"steps": [{"jump": 3}]})", "step 1: expected one of");
  expectError(R"({"steps": [{"hold_s": -1}]})", "step 1: 'hold_s' must be a positive number");
  expectError(R"({"steps": [{"move_mm": [0, 0], "over_s": 1}]})",
              "step 1: 'move_mm' must be three numbers");
  expectError(R"({"steps": [{"move_mm": [0, 0, 1]}]})", "step 1: 'over_s' must be a number");
  expectError(R"({"steps": [{"release": true}]})", "step 1: release without a grasp");
  expectError(R"({"steps": [{"grasp_at_mm": [0, 0, 1]}, {"grasp_at_mm": [0, 0, 1]}]})",
              "step 2: grasp while already grasping");
  expectError(R"({"steps": [{"twist_deg": 10, "axis": [0, 0, 0], "over_s": 1}]})",
              "step 1: 'axis' must not be zero");
  expectError(R"({"start": {"orientation_wxyz": [2, 0, 0, 0]}, "steps": [{"hold_s": 1}]})",
              "not a unit quaternion");
}

TEST(KeyframeScript, ATwoHandedScriptGivesEachHandItsOwnKeyframesOnOneClock) {
  const std::string two = std::string(R"({"left": )") + kScript +
                          R"(, "right": {"start": {"position_mm": [40, 0, 80]},
      "steps": [{"hold_s": 0.3}, {"move_mm": [0, 0, -30], "over_s": 0.4}]}})";
  const HandScripts hands = parseHandScripts(two, "two.json");
  ASSERT_TRUE(hands.right.has_value());
  EXPECT_NEAR(hands.left.endTime(), 2.702, 1e-12);  // as the one-handed script alone
  EXPECT_NEAR(hands.right->endTime(), 0.7, 1e-12);
  EXPECT_TRUE(hands.left.sample(0.201).button);
  EXPECT_NEAR((hands.right->sample(0.5).pose.position - Eigen::Vector3d(40, 0, 65)).norm(), 0.0,
              1e-12);
  EXPECT_FALSE(hands.right->sample(0.5).button);
  // A one-handed script is the left hand's alone.
  const HandScripts one = parseHandScripts(kScript, "one.json");
  EXPECT_FALSE(one.right.has_value());
  EXPECT_NEAR(one.left.endTime(), 2.702, 1e-12);
}

TEST(KeyframeScript, BadTwoHandedScriptsNameTheHandAndStep) {
  auto problem = [](const std::string& text) {
    try {
      parseHandScripts(text, "two.json");
    } catch (const LoadError& e) {
      EXPECT_EQ(e.file(), "two.json");
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string ok = R"({"steps": [{"hold_s": 1}]})";
  EXPECT_NE(problem(R"({"left": )" + ok + R"(, "right": {"steps": [{"hold_s": 1},
      {"move_mm": [0, 0], "over_s": 1}]}})")
                .find("right: step 2: 'move_mm' must be three numbers"),
            std::string::npos);
  EXPECT_NE(problem(R"({"left": )" + ok + "}").find("'right' is missing"), std::string::npos);
  EXPECT_NE(problem(R"({"left": )" + ok + R"(, "right": )" + ok + R"(, "middle": )" + ok + "}")
                .find("'middle': a two-handed script has only 'left' and 'right'"),
            std::string::npos);
}

TEST(KeyframeScript, GripNSetsTheGripFromItsStepOnAndRampsWithOverS) {
  const Trajectory t = parseKeyframeScript(R"({"start": {"position_mm": [0, 0, 80]}, "steps": [
    {"grasp_at_mm": [0, 0, 46], "approach_s": 0.2, "grip_N": 3},
    {"hold_s": 0.5},
    {"grip_N": 1.5},
    {"move_mm": [0, 0, 5], "over_s": 0.5},
    {"grip_N": 11.5, "over_s": 1.0},
    {"release": true}]})",
                                           "grip.json");
  EXPECT_EQ(t.sample(0.0).grip_N, 3.0);  // from the grasp step's start
  EXPECT_EQ(t.sample(0.7).grip_N, 3.0);
  EXPECT_EQ(t.sample(0.702).grip_N, 1.5);  // from the end of the hold on
  EXPECT_EQ(t.sample(1.2).grip_N, 1.5);
  // Ramped 10 N over 1 s from the move's end (1.201 s), a key per ms: 5 N up after 0.5 s.
  EXPECT_NEAR(t.sample(1.701).grip_N, 6.5, 0.011);
  EXPECT_NEAR(t.sample(2.2015).grip_N, 11.5, 1e-12);
  EXPECT_EQ(t.sample(1e9).grip_N, 11.5);
  EXPECT_FALSE(t.sample(1e9).button);
}

TEST(KeyframeScript, BadGripsNameTheStep) {
  expectError(R"({"steps": [{"hold_s": 1}, {"grip_N": -1}]})",
              "step 2: 'grip_N' must be a number of newtons, 0 or more");
  expectError(R"({"steps": [{"hold_s": 1, "grip_N": "NaN"}]})",
              "step 1: 'grip_N' must be a number of newtons, 0 or more");
  expectError(R"({"steps": [{"grip_N": 1e999}]})", "a number out of range");
  expectError(R"({"steps": [{"grip_N": [2]}]})", "step 1: 'grip_N' must be a number");
  expectError(R"({"steps": [{"grip_N": 2, "over_s": 1}]})",
              "step 1: a grip ramp ('over_s') needs an earlier grip_N");
  EXPECT_TRUE(std::isnan(parseKeyframeScript(R"({"steps": [{"hold_s": 1}]})", "none.json")
                             .sample(0.5)
                             .grip_N));  // none given: the tool's own
  expectError(R"({"steps": [{"grip_N": 2}, {"grip_N": 4, "over_s": 0}]})",
              "step 2: 'over_s' must be a positive number");
}

TEST(KeyframeScript, MissingFileIsNamed) {
  try {
    loadKeyframeScript("/nonexistent/script.json");
    ADD_FAILURE();
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/script.json");
  }
}

}  // namespace
}  // namespace palpa::haptics
