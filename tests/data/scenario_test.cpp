// Scenarios: the built-in ones load and their scripts achieve their tasks, fields parse with
// their units, and every wrong file is a LoadError naming the file and the field or line.
#include "palpa/data/scenario.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "palpa/core/load_error.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/data/metrics.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/scripted_device.h"
#include "palpa/haptics/servo_loop.h"

namespace palpa::data {
namespace {

namespace fs = std::filesystem;

const char* kValid = R"({
  "name": "custom",
  "description": "a test",
  "organ": "sphere",
  "task": {"kind": "retract", "target_mm": [1, 2, 45], "direction": [0, 0, 2],
           "distance_mm": 15, "tolerance_mm": 5},
  "limits": {"safe_force_N": 1.5, "time_s": 6},
  "script": "../scripts/pull.json",
  "weights": {"completion": 50, "force": 50}
})";

// The problem text of the LoadError that parsing `text` throws, or nullopt; checks the file.
std::optional<LoadError> parseError(const std::string& text,
                                    const std::string& path = "/tmp/bad/scenario.json") {
  try {
    parseScenario(text, path);
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), path);
    return e;
  }
  return std::nullopt;
}

// kValid with `from` replaced by `to`.
std::string edited(const std::string& from, const std::string& to) {
  std::string text = kValid;
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

void expectFieldError(const std::string& text, const std::string& field) {
  const std::optional<LoadError> e = parseError(text);
  ASSERT_TRUE(e.has_value()) << "no error for " << field;
  EXPECT_NE(std::string(e->what()).find(field), std::string::npos) << e->what();
  EXPECT_NE(std::string(e->what()).find("/tmp/bad/scenario.json"), std::string::npos);
}

TEST(ScenarioTest, ParsesEveryFieldInItsUnits) {
  const Scenario s = parseScenario(kValid, "/data/scenarios/custom.json");
  EXPECT_EQ(s.name, "custom");
  EXPECT_EQ(s.description, "a test");
  EXPECT_EQ(s.organ, "sphere");
  EXPECT_EQ(s.task.kind, TaskKind::Retract);
  EXPECT_EQ(s.task.target_mm, Eigen::Vector3d(1, 2, 45));
  EXPECT_EQ(s.task.direction, Eigen::Vector3d(0, 0, 1));  // normalised
  EXPECT_EQ(s.task.distance_mm, 15.0);
  EXPECT_EQ(s.task.tolerance_mm, 5.0);
  EXPECT_EQ(s.safeForce_mN, 1500.0);  // N in the file, mN inside
  EXPECT_EQ(s.timeLimit_s, 6.0);
  EXPECT_EQ(s.scriptPath, "/data/scripts/pull.json");  // relative to the scenario's folder
  EXPECT_EQ(s.weights.size(), 3u);                     // and damage, a tenth of the total
  EXPECT_EQ(s.weights.at("force"), 50.0);
  EXPECT_NEAR(s.weights.at("damage") * 10.0,
              s.weights.at("force") + s.weights.at("completion") + s.weights.at("damage"), 1e-9);
  EXPECT_EQ(s.sourcePath, "/data/scenarios/custom.json");
}

TEST(ScenarioTest, OptionalFieldsTakeTheirDefaults) {
  const Scenario s = parseScenario(R"({"name": "t", "organ": "liver",
      "task": {"kind": "twist", "target_mm": [0, 0, 0], "angle_deg": 30},
      "limits": {"safe_force_N": 2, "time_s": 8}})",
                                   "t.json");
  EXPECT_EQ(s.task.kind, TaskKind::Twist);
  EXPECT_EQ(s.task.angle_deg, 30.0);
  EXPECT_EQ(s.task.direction, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(s.task.tolerance_mm, 10.0);
  EXPECT_TRUE(s.description.empty());
  EXPECT_TRUE(s.scriptPath.empty());
  EXPECT_TRUE(s.roughScriptPath.empty());
  EXPECT_TRUE(s.weights.empty());
  EXPECT_EQ(s.model, core::GraspModel::Tissue);
}

// Weights written before damage was an item (an old file, a session's snapshot) give it a tenth
// of the rubric, the others keeping their proportions; the snapshot then carries it.
TEST(ScenarioTest, WeightsWithoutDamageGiveItATenth) {
  const Scenario s = parseScenario(R"({"name": "t", "organ": "liver",
      "task": {"kind": "retract", "target_mm": [0, 0, 0], "distance_mm": 20},
      "limits": {"safe_force_N": 2, "time_s": 8},
      "weights": {"completion": 40, "force": 25, "time": 10, "economy": 10,
                  "smoothness": 5, "tissue": 10}})",
                                   "old.json");
  ASSERT_EQ(s.weights.count("damage"), 1u);
  double total = 0.0;
  for (const auto& [item, w] : s.weights) total += w;
  EXPECT_NEAR(s.weights.at("damage") / total, 0.1, 1e-12);
  EXPECT_NEAR(s.weights.at("completion") / total, 0.9 * 0.4, 1e-12);
  const Scenario again = parseScenario(scenarioJson(s), "snapshot");
  EXPECT_EQ(again.weights, s.weights);
  EXPECT_THROW(parseScenario(R"({"name": "t", "organ": "liver",
      "task": {"kind": "retract", "target_mm": [0, 0, 0], "distance_mm": 20},
      "limits": {"safe_force_N": 2, "time_s": 8}, "weights": {"damage": -1}})",
                             "bad.json"),
               LoadError);
}

TEST(ScenarioTest, TheModelIsTissueOrPaperAndKeptInTheSnapshot) {
  const std::string base = R"({"name": "t", "organ": "liver",
      "task": {"kind": "twist", "target_mm": [0, 0, 0], "angle_deg": 30},
      "limits": {"safe_force_N": 2, "time_s": 8}, "model": )";
  const Scenario paper = parseScenario(base + R"("paper"})", "t.json");
  EXPECT_EQ(paper.model, core::GraspModel::Paper);
  EXPECT_EQ(parseScenario(scenarioJson(paper), "snapshot.json").model, core::GraspModel::Paper);
  EXPECT_EQ(parseScenario(base + R"("tissue"})", "t.json").model, core::GraspModel::Tissue);
  try {
    parseScenario(base + R"("fem"})", "t.json");
    FAIL() << "an unknown model was accepted";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("model"), std::string::npos) << e.what();
  }
}

TEST(ScenarioTest, RoundTripsThroughItsJson) {
  const Scenario s = parseScenario(kValid, "/data/scenarios/custom.json");
  const Scenario back = parseScenario(scenarioJson(s), "/elsewhere/snapshot.json");
  EXPECT_EQ(back.name, s.name);
  EXPECT_EQ(back.description, s.description);
  EXPECT_EQ(back.organ, s.organ);
  EXPECT_EQ(back.task.kind, s.task.kind);
  EXPECT_EQ(back.task.target_mm, s.task.target_mm);
  EXPECT_EQ(back.task.direction, s.task.direction);
  EXPECT_EQ(back.task.distance_mm, s.task.distance_mm);
  EXPECT_EQ(back.task.tolerance_mm, s.task.tolerance_mm);
  EXPECT_EQ(back.safeForce_mN, s.safeForce_mN);
  EXPECT_EQ(back.timeLimit_s, s.timeLimit_s);
  EXPECT_EQ(back.scriptPath, s.scriptPath);  // absolute, so it survives the move
  EXPECT_EQ(back.weights, s.weights);
}

TEST(ScenarioTest, MissingFieldsAreNamed) {
  expectFieldError(edited(R"("organ": "sphere",)", ""), "'organ'");
  expectFieldError(edited(R"("distance_mm": 15,)", ""), "'task.distance_mm'");
  expectFieldError(edited(R"(, "time_s": 6)", ""), "'limits.time_s'");
  expectFieldError(edited(R"("kind": "retract", )", ""), "'task.kind'");
  expectFieldError(edited(R"("target_mm": [1, 2, 45], )", ""), "'task.target_mm'");
  expectFieldError(R"({"name": "x", "organ": "sphere",
      "task": {"kind": "twist", "target_mm": [0, 0, 0]}, "limits": {"safe_force_N": 2, "time_s": 8}})",
                   "'task.angle_deg'");
  expectFieldError(R"({"name": "x", "organ": "sphere",
      "task": {"kind": "probe", "target_mm": [0, 0, 0], "distance_mm": 5}})",
                   "'limits'");
}

TEST(ScenarioTest, UnknownFieldsAreNamed) {
  expectFieldError(edited(R"("name": "custom",)", R"("name": "custom", "colour": "red",)"),
                   "'colour'");
  expectFieldError(edited(R"("tolerance_mm": 5)", R"("tolerance_mm": 5, "speed": 2)"),
                   "'task.speed'");
  expectFieldError(edited(R"("time_s": 6)", R"("time_s": 6, "peak_N": 3)"), "'limits.peak_N'");
  expectFieldError(edited(R"("force": 50)", R"("force": 50, "style": 1)"), "'weights.style'");
  // A retract has no angle: it would be ignored silently.
  expectFieldError(edited(R"("tolerance_mm": 5)", R"("tolerance_mm": 5, "angle_deg": 30)"),
                   "'task.angle_deg'");
}

TEST(ScenarioTest, OutOfRangeAndWrongTypesAreNamed) {
  expectFieldError(edited(R"("safe_force_N": 1.5)", R"("safe_force_N": -1)"),
                   "'limits.safe_force_N'");
  expectFieldError(edited(R"("safe_force_N": 1.5)", R"("safe_force_N": 1500)"),
                   "'limits.safe_force_N'");  // mN written for N
  expectFieldError(edited(R"("time_s": 6)", R"("time_s": 0)"), "'limits.time_s'");
  expectFieldError(edited(R"("distance_mm": 15)", R"("distance_mm": 1e4)"), "'task.distance_mm'");
  expectFieldError(edited(R"("tolerance_mm": 5)", R"("tolerance_mm": -5)"), "'task.tolerance_mm'");
  expectFieldError(edited(R"("direction": [0, 0, 2])", R"("direction": [0, 0, 0])"),
                   "'task.direction'");
  expectFieldError(edited(R"("direction": [0, 0, 2])", R"("direction": [0, 2])"),
                   "'task.direction'");
  expectFieldError(edited(R"("kind": "retract")", R"("kind": "pull")"), "'task.kind'");
  expectFieldError(edited(R"("organ": "sphere")", R"("organ": 3)"), "'organ'");
  expectFieldError(edited(R"("force": 50)", R"("force": -50)"), "'weights.force'");
  expectFieldError(edited(R"("completion": 50, "force": 50)", R"("completion": 0)"), "'weights'");
}

TEST(ScenarioTest, SyntaxErrorsGiveTheLine) {
  // The missing comma is on line 3 (after "description" on line 3, before "organ" on line 4:
  // the parser stops at "organ", line 4).
  const std::optional<LoadError> e = parseError(edited(R"("a test",)", R"("a test")"));
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->line(), 4);
  EXPECT_NE(std::string(e->what()).find("/tmp/bad/scenario.json:4:"), std::string::npos)
      << e->what();
  const std::optional<LoadError> first = parseError("{\"name\": }");
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->line(), 1);
  const std::optional<LoadError> truncated = parseError("{\n\"name\": \"x\",\n");
  ASSERT_TRUE(truncated.has_value());
  EXPECT_EQ(truncated->line(), 3);
}

TEST(ScenarioTest, MissingFilesAndNamesAreLoadErrors) {
  try {
    loadScenario("/nonexistent/scenario.json");
    ADD_FAILURE() << "no error";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/scenario.json");
  }
  try {
    resolveScenario("no_such_scenario");
    ADD_FAILURE() << "no error";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), "no_such_scenario");
    EXPECT_NE(std::string(e.what()).find("sphere_retract"), std::string::npos) << e.what();
  }
}

TEST(ScenarioTest, AllBuiltInScenariosLoad) {
  const std::vector<std::string> names = builtInScenarioNames();
  for (const char* expected : {"kidney_probe", "liver_retract", "liver_twist", "sphere_retract"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const Scenario s = resolveScenario(name);
    EXPECT_EQ(s.name, name);
    EXPECT_FALSE(s.description.empty());
    // An organ of the built-in catalog.
    EXPECT_TRUE(fs::exists(fs::path(PALPA_SOURCE_DIR) / "data" / "organs" / (s.organ + ".json")))
        << s.organ;
    ASSERT_FALSE(s.scriptPath.empty());
    EXPECT_NO_THROW(haptics::loadKeyframeScript(s.scriptPath));
    ASSERT_FALSE(s.roughScriptPath.empty());
    EXPECT_NO_THROW(haptics::loadKeyframeScript(s.roughScriptPath));
    EXPECT_FALSE(s.weights.empty());
    // Damage is a tenth of every built-in rubric, given in the file itself.
    double total = 0.0;
    for (const auto& [item, w] : s.weights) total += w;
    EXPECT_EQ(total, 100.0);
    ASSERT_EQ(s.weights.count("damage"), 1u);
    EXPECT_EQ(s.weights.at("damage"), 10.0);
    // The same file by path.
    EXPECT_EQ(resolveScenario(s.sourcePath).name, name);
  }
}

TEST(ScenarioTest, PalpaDataDirMovesTheBuiltInFolder) {
  const fs::path dir =
      fs::temp_directory_path() / ("palpa_scenario_test_" + std::to_string(::getpid()));
  fs::create_directories(dir / "scenarios");
  std::ofstream(dir / "scenarios" / "custom.json") << kValid;
  std::ofstream(dir / "scenarios" / "notes.txt") << "not a scenario";
  const char* before = std::getenv("PALPA_DATA_DIR");
  const std::optional<std::string> saved =
      before != nullptr ? std::optional<std::string>(before) : std::nullopt;
  ::setenv("PALPA_DATA_DIR", dir.c_str(), 1);
  const std::vector<std::string> names = builtInScenarioNames();
  std::optional<Scenario> custom;
  try {
    custom = resolveScenario("custom");
  } catch (const LoadError&) {
  }
  if (saved) {
    ::setenv("PALPA_DATA_DIR", saved->c_str(), 1);
  } else {
    ::unsetenv("PALPA_DATA_DIR");
  }
  fs::remove_all(dir);
  EXPECT_EQ(names, std::vector<std::string>{"custom"});
  ASSERT_TRUE(custom.has_value());
  EXPECT_EQ(custom->scriptPath, (dir / "scripts" / "pull.json").string());
}

TEST(ScenarioTest, SphereScriptAchievesItsTask) {
  // The built-in sphere scenario's own script, through the real pipeline: scripted device,
  // servo loop, tools with inline lattice builds, on the paper's sphere (radius 45 mm).
  const Scenario scenario = resolveScenario("sphere_retract");
  const core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  const core::MeshBvh bvh(mesh);
  haptics::ScriptedDevice device(haptics::loadKeyframeScript(scenario.scriptPath),
                                 haptics::phantomPremium15_6Dof());
  haptics::ToolSettings tools;
  tools.buildBeside = false;  // inline lattice builds: reproducible
  haptics::ServoLoop loop(device, bvh, tools);
  while (!device.finished()) loop.tick();
  std::vector<core::ServoSample> samples(loop.tickCount());
  samples.resize(loop.samples().pop(samples.data(), samples.size()));
  ASSERT_EQ(samples.size(), loop.tickCount());

  const std::vector<Metric> m = computeMetrics(samples, scenario);
  EXPECT_GE(metricValue(m, "task_progress"), 0.95);
  EXPECT_EQ(metricValue(m, "grasp_count"), 1.0);
  EXPECT_GT(metricValue(m, "peak_force_N"), 0.5);  // it pulled against the tissue
  EXPECT_GE(metricValue(m, "economy_of_motion"), 0.9);
  EXPECT_LE(metricValue(m, "completion_time_s"), scenario.timeLimit_s);
  const Score score = scoreSession(m, scenario);
  EXPECT_GT(score.total, 0.0);
  EXPECT_LE(score.total, 100.0);
}

}  // namespace
}  // namespace palpa::data
