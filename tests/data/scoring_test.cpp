// The scoring rubric: each subscore at its breakpoints, weights normalised, total = sum of the
// points, only work done counting (every item but completion scaled by the task's completion),
// and the JSON breakdown; sessions with no contact, half a task and a whole one, recorded into
// a real session database and scored from what it reads back.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "palpa/data/metrics.h"
#include "palpa/data/scenario.h"
#include "palpa/data/session_store.h"
#include "store_test_support.h"

namespace palpa::data {
namespace {

Scenario scenario() {
  Scenario s;
  s.name = "test_retract";
  s.organ = "sphere";
  s.task.kind = TaskKind::Retract;
  s.task.distance_mm = 20.0;
  s.safeForce_mN = 2000.0;
  s.timeLimit_s = 8.0;
  s.weights = {{"completion", 40}, {"force", 25},     {"time", 10},
               {"economy", 10},    {"smoothness", 5}, {"tissue", 10}};
  return s;
}

// What a flawless session measures.
std::vector<Metric> perfect() {
  return {{"completion_time_s", 5.0, "s"},  {"path_length_mm", 40.0, "mm"},
          {"economy_of_motion", 1.0, "1"},  {"peak_force_N", 1.2, "N"},
          {"mean_force_N", 0.8, "N"},       {"rms_force_N", 0.9, "N"},
          {"time_above_safe_s", 0.0, "s"},  {"force_time_above_safe_Ns", 0.0, "N*s"},
          {"peak_torque_Nmm", 3.0, "N*mm"}, {"max_strain", 0.1, "1"},
          {"grasp_count", 1.0, "1"},        {"rms_jerk_mmps3", 0.0, "mm/s^3"},
          {"slip_count", 0.0, "1"},         {"crush_count", 0.0, "1"},
          {"crush_severity", 0.0, "1"},     {"tear_count", 0.0, "1"},
          {"max_damage", 0.0, "1"},         {"task_progress", 1.0, "1"}};
}

std::vector<Metric> with(std::vector<Metric> metrics, const std::string& name, double value) {
  for (Metric& m : metrics) {
    if (m.name == name) m.value = value;
  }
  return metrics;
}

const ScoreItem& item(const Score& score, const std::string& name) {
  for (const ScoreItem& i : score.items) {
    if (i.name == name) return i;
  }
  throw std::runtime_error("no item " + name);
}

double subscore(const std::vector<Metric>& metrics, const std::string& name,
                const Scenario& s = scenario()) {
  return item(scoreSession(metrics, s), name).subscore;
}

TEST(ScoringTest, PerfectMetricsScoreOneHundred) {
  const Score score = scoreSession(perfect(), scenario());
  EXPECT_NEAR(score.total, 100.0, 1e-9);
  ASSERT_EQ(score.items.size(), 7u);
  const std::vector<std::string> names = {"completion", "force",  "time",  "economy",
                                          "smoothness", "tissue", "damage"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(score.items[i].name, names[i]);
    EXPECT_EQ(score.items[i].subscore, 1.0) << names[i];
    EXPECT_FALSE(score.items[i].reason.empty()) << names[i];
  }
  EXPECT_NEAR(item(score, "completion").weight, 0.4, 1e-12);
  EXPECT_NEAR(item(score, "smoothness").points, 5.0, 1e-12);
  // The task done in full: nothing is scaled, and no reason says it was.
  EXPECT_EQ(score.completion, 1.0);
  for (const ScoreItem& i : score.items) {
    EXPECT_EQ(i.factor, 1.0) << i.name;
    EXPECT_EQ(i.points, i.rawPoints) << i.name;
    EXPECT_EQ(i.reason.find("of the task done"), std::string::npos) << i.reason;
  }
}

TEST(ScoringTest, WeightsNormalise) {
  Scenario s = scenario();
  s.weights = {{"completion", 3}, {"force", 1}};  // the others weigh nothing
  const Score score = scoreSession(with(perfect(), "time_above_safe_s", 0.5), s);
  EXPECT_NEAR(item(score, "completion").weight, 0.75, 1e-12);
  EXPECT_NEAR(item(score, "force").weight, 0.25, 1e-12);
  EXPECT_EQ(item(score, "time").weight, 0.0);
  double sum = 0.0;
  for (const ScoreItem& i : score.items) sum += i.weight;
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // 0.5 s above of a 1 s budget: force 0.5, so 75 + 12.5.
  EXPECT_NEAR(score.total, 87.5, 1e-9);
  // Scaling every weight changes nothing.
  for (auto& [name, w] : s.weights) w *= 7.0;
  EXPECT_NEAR(scoreSession(with(perfect(), "time_above_safe_s", 0.5), s).total, 87.5, 1e-9);
  // No weights at all: the defaults, 35/25/10/10/5/5/10.
  s.weights.clear();
  const Score defaults = scoreSession(perfect(), s);
  EXPECT_NEAR(item(defaults, "completion").weight, 0.35, 1e-12);
  EXPECT_NEAR(item(defaults, "damage").weight, 0.10, 1e-12);
  EXPECT_NEAR(item(defaults, "force").weight, 0.25, 1e-12);
  EXPECT_NEAR(defaults.total, 100.0, 1e-9);
}

TEST(ScoringTest, CompletionAndEconomyAreTheirMetrics) {
  EXPECT_EQ(subscore(with(perfect(), "task_progress", 0.37), "completion"), 0.37);
  EXPECT_EQ(subscore(with(perfect(), "task_progress", 0.0), "completion"), 0.0);
  EXPECT_EQ(subscore(with(perfect(), "economy_of_motion", 0.62), "economy"), 0.62);
  const Score score = scoreSession(with(perfect(), "task_progress", 0.5), scenario());
  EXPECT_EQ(item(score, "completion").reason, "retracted 10 of 20 mm");
}

TEST(ScoringTest, ForceAtItsBreakpoints) {
  // Penalty seconds t_above + I / F_safe against a budget of an eighth of the 8 s limit.
  std::vector<Metric> m = perfect();
  EXPECT_EQ(subscore(m, "force"), 1.0);
  EXPECT_EQ(item(scoreSession(m, scenario()), "force").reason, "never above 2 N");
  m = with(with(m, "time_above_safe_s", 0.25), "force_time_above_safe_Ns", 0.0);
  EXPECT_NEAR(subscore(m, "force"), 0.75, 1e-12);
  // 0.25 s above with 0.5 N*s of excess at a 2 N safe force: 0.5 s of the 1.
  m = with(m, "force_time_above_safe_Ns", 0.5);
  EXPECT_NEAR(subscore(m, "force"), 0.5, 1e-12);
  // The budget used up, and beyond: 0.
  m = with(m, "time_above_safe_s", 0.75);
  EXPECT_NEAR(subscore(m, "force"), 0.0, 1e-12);
  m = with(m, "time_above_safe_s", 10.0);
  EXPECT_EQ(subscore(m, "force"), 0.0);
  m = with(with(with(perfect(), "time_above_safe_s", 1.2), "force_time_above_safe_Ns", 0.35),
           "peak_force_N", 3.1);
  EXPECT_EQ(item(scoreSession(m, scenario()), "force").reason,
            "1.2 s above 2 N, 0.35 N*s over it (peak 3.1 N)");
}

TEST(ScoringTest, TimeAtItsBreakpoints) {
  // 1 up to the 8 s limit, linear to 0 at 16 s.
  EXPECT_EQ(subscore(with(perfect(), "completion_time_s", 4.0), "time"), 1.0);
  EXPECT_EQ(subscore(with(perfect(), "completion_time_s", 8.0), "time"), 1.0);
  EXPECT_NEAR(subscore(with(perfect(), "completion_time_s", 12.0), "time"), 0.5, 1e-12);
  EXPECT_NEAR(subscore(with(perfect(), "completion_time_s", 16.0), "time"), 0.0, 1e-12);
  EXPECT_EQ(subscore(with(perfect(), "completion_time_s", 30.0), "time"), 0.0);
}

TEST(ScoringTest, SmoothnessAtItsReference) {
  // 1 / (1 + J / J0), J0 = 1e4 mm/s^3.
  EXPECT_EQ(subscore(with(perfect(), "rms_jerk_mmps3", 0.0), "smoothness"), 1.0);
  EXPECT_NEAR(subscore(with(perfect(), "rms_jerk_mmps3", 1e4), "smoothness"), 0.5, 1e-12);
  EXPECT_NEAR(subscore(with(perfect(), "rms_jerk_mmps3", 3e4), "smoothness"), 0.25, 1e-12);
}

TEST(ScoringTest, TissueAtItsBreakpoints) {
  // 1 up to a strain of 0.2, linear to 0 at 0.6.
  EXPECT_EQ(subscore(with(perfect(), "max_strain", 0.0), "tissue"), 1.0);
  EXPECT_EQ(subscore(with(perfect(), "max_strain", 0.2), "tissue"), 1.0);
  EXPECT_NEAR(subscore(with(perfect(), "max_strain", 0.4), "tissue"), 0.5, 1e-12);
  EXPECT_NEAR(subscore(with(perfect(), "max_strain", 0.6), "tissue"), 0.0, 1e-12);
  EXPECT_EQ(subscore(with(perfect(), "max_strain", 0.9), "tissue"), 0.0);
}

std::vector<Metric> flawed(double progress) {
  std::vector<Metric> m = perfect();
  m = with(m, "task_progress", progress);
  m = with(m, "time_above_safe_s", 0.125);
  m = with(m, "force_time_above_safe_Ns", 0.05);
  m = with(m, "completion_time_s", 10.0);
  m = with(m, "economy_of_motion", 0.7);
  m = with(m, "rms_jerk_mmps3", 4000.0);
  m = with(m, "max_strain", 0.3);
  return m;
}

// Damage: 1 without any, a quarter of a unit of severity per crush (1 at the threshold), 0
// once torn; slips cost nothing here but are told.
TEST(ScoringTest, DamageLosesAQuarterPerUnitOfCrushSeverityAndAllOfItToATear) {
  EXPECT_EQ(subscore(perfect(), "damage"), 1.0);
  const std::vector<Metric> crushed =
      with(with(perfect(), "crush_count", 1.0), "crush_severity", 1.5);
  EXPECT_NEAR(subscore(crushed, "damage"), 1.0 - 0.25 * 1.5, 1e-12);
  // A second crush costs more: severities add.
  const std::vector<Metric> twice =
      with(with(perfect(), "crush_count", 2.0), "crush_severity", 1.5 + 2.0);
  EXPECT_NEAR(subscore(twice, "damage"), 1.0 - 0.25 * 3.5, 1e-12);
  EXPECT_EQ(subscore(with(twice, "crush_severity", 4.0), "damage"), 0.0);
  EXPECT_EQ(subscore(with(perfect(), "tear_count", 1.0), "damage"), 0.0);
  EXPECT_EQ(subscore(with(perfect(), "slip_count", 2.0), "damage"), 1.0);
  Scenario s = scenario();
  s.weights["damage"] = 10.0;  // of 110
  const Score careful = scoreSession(perfect(), s);
  const Score rough = scoreSession(crushed, s);
  const Score torn = scoreSession(with(crushed, "tear_count", 1.0), s);
  EXPECT_NEAR(careful.total - rough.total, 100.0 * 10.0 / 110.0 * 0.375, 1e-9);
  // A tear fails the task too: the completion item scores 0 with the damage item.
  EXPECT_NEAR(careful.total - torn.total, 100.0 * (10.0 + s.weights.at("completion")) / 110.0,
              1e-9);
  EXPECT_EQ(item(torn, "completion").subscore, 0.0);
  EXPECT_EQ(item(torn, "completion").reason, "failed: the tissue tore");
  EXPECT_EQ(item(rough, "damage").reason, "1 crush (severity 1.5, 0.25 a unit)");
  EXPECT_EQ(item(scoreSession(with(crushed, "slip_count", 2.0), s), "damage").reason,
            "1 crush (severity 1.5, 0.25 a unit), 2 slips");
  EXPECT_EQ(item(torn, "damage").reason, "1 tear, 1 crush (severity 1.5, 0.25 a unit)");
  EXPECT_EQ(item(careful, "damage").reason, "no crush or tear");
  // Like every item but completion, scaled by the task done.
  const Score half = scoreSession(with(perfect(), "task_progress", 0.5), s);
  EXPECT_NEAR(item(half, "damage").points, 0.5 * item(careful, "damage").points, 1e-12);
}

TEST(ScoringTest, TotalIsTheSumOfThePoints) {
  const Score score = scoreSession(flawed(0.8), scenario());
  EXPECT_EQ(score.completion, 0.8);
  double sum = 0.0;
  for (const ScoreItem& i : score.items) {
    EXPECT_NEAR(i.rawPoints, i.weight * i.subscore * 100.0, 1e-12) << i.name;
    EXPECT_EQ(i.factor, i.name == "completion" ? 1.0 : 0.8) << i.name;
    EXPECT_NEAR(i.points, i.rawPoints * i.factor, 1e-12) << i.name;
    EXPECT_GE(i.subscore, 0.0);
    EXPECT_LE(i.subscore, 1.0);
    sum += i.points;
  }
  EXPECT_NEAR(score.total, sum, 1e-12);
  // By hand: 40 * 0.8 + 0.8 * (25 * (1 - 0.6 / 4) + 10 * 0.75 + 10 * 0.7 + 5 / 1.4 + 10 * 0.75).
  // (Before only work done counted, the 80% done scored the other items in full: 78.82.)
  EXPECT_NEAR(score.total, 32.0 + 0.8 * (21.25 + 7.5 + 7.0 + 5.0 / 1.4 + 7.5), 1e-9);
}

TEST(ScoringTest, HalfTheTaskEarnsHalfOfTheOtherItems) {
  // The same flaws with the task half done: completion grades the half itself (40 * 0.5), and
  // force, time, economy, smoothness and tissue earn half of what they would for the task done.
  const Score half = scoreSession(flawed(0.5), scenario());
  const Score whole = scoreSession(flawed(1.0), scenario());
  EXPECT_EQ(half.completion, 0.5);
  EXPECT_NEAR(item(half, "completion").points, 20.0, 1e-12);
  EXPECT_NEAR(item(half, "force").points, 0.5 * 25.0 * 0.85, 1e-12);             // 10.625
  EXPECT_NEAR(item(half, "time").points, 0.5 * 10.0 * 0.75, 1e-12);              // 3.75
  EXPECT_NEAR(item(half, "economy").points, 0.5 * 10.0 * 0.7, 1e-12);            // 3.5
  EXPECT_NEAR(item(half, "smoothness").points, 0.5 * 5.0 / 1.4, 1e-12);          // 1.786
  EXPECT_NEAR(item(half, "tissue").points, 0.5 * 10.0 * 0.75, 1e-12);            // 3.75
  EXPECT_NEAR(half.total, 20.0 + 10.625 + 3.75 + 3.5 + 2.5 / 1.4 + 3.75, 1e-9);  // 43.41
  for (std::size_t k = 1; k < half.items.size(); ++k) {
    const ScoreItem& i = half.items[k];
    EXPECT_EQ(i.subscore, whole.items[k].subscore) << i.name;  // graded as before
    EXPECT_EQ(i.rawPoints, whole.items[k].points) << i.name;   // what the whole task earns
    EXPECT_NEAR(i.points, 0.5 * whole.items[k].points, 1e-12) << i.name;
    EXPECT_EQ(i.factor, 0.5) << i.name;
  }
  EXPECT_NEAR(whole.total, 40.0 + 21.25 + 7.5 + 7.0 + 5.0 / 1.4 + 7.5, 1e-9);
  EXPECT_EQ(item(half, "force").reason,
            "0.125 s above 2 N, 0.05 N*s over it (peak 1.2 N) (x 0.5: 50% of the task done)");
  EXPECT_EQ(item(half, "completion").reason, "retracted 10 of 20 mm");
  EXPECT_EQ(item(half, "completion").factor, 1.0);
}

TEST(ScoringTest, NoProgressScoresNothing) {
  // Flawless handling of a task never begun earns nothing; progress beyond the task counts as
  // the task done, and a negative or missing one as none.
  for (double progress : {0.0, -0.3}) {
    const Score score = scoreSession(with(perfect(), "task_progress", progress), scenario());
    EXPECT_EQ(score.total, 0.0) << progress;
    EXPECT_EQ(score.completion, 0.0);
    for (const ScoreItem& i : score.items) {
      EXPECT_EQ(i.points, 0.0) << i.name;
      EXPECT_EQ(i.factor, i.name == "completion" ? 1.0 : 0.0) << i.name;
    }
    EXPECT_EQ(item(score, "force").subscore, 1.0);
    EXPECT_NEAR(item(score, "force").rawPoints, 25.0, 1e-12);
    EXPECT_EQ(item(score, "force").reason, "never above 2 N (x 0: none of the task done)");
  }
  std::vector<Metric> noProgress = perfect();
  noProgress.pop_back();  // task_progress
  EXPECT_EQ(scoreSession(noProgress, scenario()).total, 0.0);
  EXPECT_NEAR(scoreSession(with(perfect(), "task_progress", 1.7), scenario()).total, 100.0, 1e-9);
}

TEST(ScoringTest, MissingMetricsScoreZero) {
  const std::vector<Metric> none;
  const Score score = scoreSession(none, scenario());
  EXPECT_EQ(score.total, 0.0);
  for (const ScoreItem& i : score.items) EXPECT_EQ(i.subscore, 0.0) << i.name;
}

TEST(ScoringTest, JsonHoldsTotalAndItems) {
  const Score score = scoreSession(with(perfect(), "task_progress", 0.5), scenario());
  const nlohmann::json doc = nlohmann::json::parse(scoreJson(score));
  EXPECT_NEAR(doc.at("total").get<double>(), score.total, 1e-12);
  ASSERT_EQ(doc.at("items").size(), 7u);
  const nlohmann::json& first = doc.at("items")[0];
  EXPECT_EQ(first.at("name"), "completion");
  EXPECT_NEAR(first.at("weight").get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(first.at("subscore").get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(first.at("points").get<double>(), 20.0, 1e-12);
  EXPECT_NEAR(first.at("raw_points").get<double>(), 20.0, 1e-12);
  EXPECT_EQ(first.at("completion_factor").get<double>(), 1.0);
  EXPECT_EQ(first.at("reason"), "retracted 10 of 20 mm");
  EXPECT_EQ(doc.at("completion").get<double>(), 0.5);
  const nlohmann::json& force = doc.at("items")[1];
  EXPECT_EQ(force.at("name"), "force");
  EXPECT_NEAR(force.at("raw_points").get<double>(), 25.0, 1e-12);
  EXPECT_EQ(force.at("completion_factor").get<double>(), 0.5);
  EXPECT_NEAR(force.at("points").get<double>(), 12.5, 1e-12);
  EXPECT_EQ(force.at("reason"), "never above 2 N (x 0.5: 50% of the task done)");
  EXPECT_NEAR(doc.at("total").get<double>(), 20.0 + 0.5 * 60.0, 1e-12);
}

// Sessions from samples, recorded into a real session database and scored from what it reads
// back, as `palpa score` does.

using core::ServoSample;
using core::ToolState;

ServoSample tick(int k, const Eigen::Vector3d& p, ToolState tool = ToolState::Free,
                 std::uint32_t events = 0) {
  ServoSample s;
  s.tick = static_cast<std::uint64_t>(k);
  s.time_s = 1e-3 * k;
  s.position_mm[0] = p.x();
  s.position_mm[1] = p.y();
  s.position_mm[2] = p.z();
  s.tool = tool;
  s.toolEvents = events;
  return s;
}

struct Recorded {
  Score score;               // from the metrics of the samples read back
  double stored = -1.0;      // the session's score in the database
  nlohmann::json breakdown;  // and its breakdown
};

Recorded recordAndScore(const std::vector<ServoSample>& samples, const Scenario& scenario) {
  test::TempDir dir;
  Recorded out;
  SessionStore store(dir.file("palpa.db"));
  SessionStart start = test::sessionStart("trainee");
  start.scenario = scenario.name;
  start.scenarioJson = scenarioJson(scenario);
  const std::int64_t session = store.beginSession(start);
  store.appendSamples(session, samples);
  const std::vector<Metric> metrics = computeMetrics(store.samples(session), scenario);
  out.score = scoreSession(metrics, scenario);
  store.writeScore(session, metrics, out.score.total, scoreJson(out.score));
  store.endSession(session, "completed");
  out.stored = store.session(session).score.value_or(-1.0);
  out.breakdown = nlohmann::json::parse(store.breakdown(session));
  return out;
}

// The tool in the air, never grasping nor touching: from 40 mm above the target 25 mm down
// towards it, then 24 mm sideways, in 2 s: a path of about 49 mm, as in the session of the
// issue (which scored 44.8 for it).
std::vector<ServoSample> inTheAir(const Eigen::Vector3d& target) {
  std::vector<ServoSample> out;
  const Eigen::Vector3d top = target + Eigen::Vector3d(0, 0, 40);
  for (int k = 0; k < 1000; ++k) out.push_back(tick(k, top - Eigen::Vector3d(0, 0, 0.025 * k)));
  const Eigen::Vector3d low = top - Eigen::Vector3d(0, 0, 25);
  for (int k = 0; k < 1000; ++k) {
    out.push_back(tick(1000 + k, low + Eigen::Vector3d(0.024 * (k + 1), 0, 0)));
  }
  return out;
}

TEST(ScoringTest, NoContactScoresZeroForEveryScenarioKind) {
  std::set<TaskKind> kinds;
  for (const std::string& name : builtInScenarioNames()) {
    const Scenario scenario = resolveScenario(name);
    kinds.insert(scenario.task.kind);
    const Recorded r = recordAndScore(inTheAir(scenario.task.target_mm), scenario);
    EXPECT_EQ(r.score.total, 0.0) << name;
    EXPECT_EQ(r.stored, 0.0) << name;
    EXPECT_EQ(r.score.completion, 0.0) << name;
    double raw = 0.0;
    for (const ScoreItem& i : r.score.items) {
      EXPECT_EQ(i.points, 0.0) << name << " " << i.name;
      raw += i.rawPoints;
    }
    // What the rubric paid for it before only work done counted: force never above the safe
    // force, no strain, well within the time, and some economy and smoothness.
    const ScoreItem& force = item(r.score, "force");
    EXPECT_EQ(force.subscore, 1.0) << name;
    EXPECT_NEAR(force.rawPoints, 100.0 * force.weight, 1e-12) << name;
    EXPECT_EQ(item(r.score, "tissue").subscore, 1.0) << name;
    EXPECT_EQ(item(r.score, "time").subscore, 1.0) << name;
    EXPECT_GT(item(r.score, "economy").rawPoints, 0.0) << name;
    EXPECT_GT(raw, 45.0) << name;
    EXPECT_EQ(force.reason, "never above 2 N (x 0: none of the task done)") << name;
    // The stored breakdown says the same.
    EXPECT_EQ(r.breakdown.at("total").get<double>(), 0.0) << name;
    EXPECT_EQ(r.breakdown.at("completion").get<double>(), 0.0) << name;
    EXPECT_EQ(item(r.score, "damage").subscore, 1.0) << name;
    ASSERT_EQ(r.breakdown.at("items").size(), 7u) << name;
    for (const nlohmann::json& i : r.breakdown.at("items")) {
      EXPECT_EQ(i.at("points").get<double>(), 0.0) << name << " " << i.at("name");
      EXPECT_EQ(i.at("completion_factor").get<double>(), i.at("name") == "completion" ? 1.0 : 0.0)
          << name << " " << i.at("name");
    }
  }
  EXPECT_EQ(kinds, (std::set<TaskKind>{TaskKind::Retract, TaskKind::Twist, TaskKind::Probe}));
}

TEST(ScoringTest, ContactThatIsNotTheTaskScoresZero) {
  // Touching the liver at the target without grasping it, for a retract or a twist; a full
  // 20 mm pull, but grasped 30 mm beside the target (tolerance 10 mm); and, for the probe, a
  // grasp pushed 8 mm in instead of a press: none of it is the task, so all of it scores 0.
  const Scenario retract = resolveScenario("liver_retract");
  const Scenario twist = resolveScenario("liver_twist");
  const Scenario probe = resolveScenario("kidney_probe");
  std::vector<ServoSample> touch;
  for (int k = 0; k <= 500; ++k) {
    touch.push_back(tick(k, retract.task.target_mm - Eigen::Vector3d(0, 0, 0.004 * k),
                         k < 500 ? ToolState::Probing : ToolState::Free,
                         k == 0     ? core::kContactStarted
                         : k == 500 ? core::kContactEnded
                                    : 0u));
  }
  std::vector<ServoSample> beside;
  for (int k = 0; k <= 1000; ++k) {
    beside.push_back(tick(k, retract.task.target_mm + Eigen::Vector3d(30, 0, 0.02 * k),
                          k < 1000 ? ToolState::Grasping : ToolState::Relaxing,
                          k == 0      ? core::kGraspStarted
                          : k == 1000 ? core::kGraspEnded
                                      : 0u));
  }
  std::vector<ServoSample> grasped;
  for (int k = 0; k <= 1000; ++k) {
    grasped.push_back(tick(k, probe.task.target_mm + 0.008 * k * probe.task.direction,
                           k < 1000 ? ToolState::Grasping : ToolState::Relaxing,
                           k == 0      ? core::kGraspStarted
                           : k == 1000 ? core::kGraspEnded
                                       : 0u));
  }
  const std::vector<std::pair<const std::vector<ServoSample>*, const Scenario*>> cases = {
      {&touch, &retract}, {&touch, &twist}, {&beside, &retract}, {&grasped, &probe}};
  for (const auto& [samples, scenario] : cases) {
    const Recorded r = recordAndScore(*samples, *scenario);
    EXPECT_EQ(r.score.total, 0.0) << scenario->name;
    EXPECT_EQ(r.stored, 0.0) << scenario->name;
    for (const ScoreItem& i : r.score.items) EXPECT_EQ(i.points, 0.0) << i.name;
    EXPECT_GT(item(r.score, "force").rawPoints, 0.0) << scenario->name;
  }
}

// The scenario's task done to `fraction` at its target, steadily: a pull or press of that
// part of the distance, or a twist of that part of the angle, at constant speed over 1 s
// (1000 ticks), let go at the end, against 1.5 N of tissue force but for 0.2 s in the middle
// at 3 N (1 N over the safe force).
std::vector<ServoSample> taskDone(const ScenarioTask& task, double fraction) {
  const bool probe = task.kind == TaskKind::Probe;
  const ToolState holding = probe ? ToolState::Probing : ToolState::Grasping;
  const ToolState after = probe ? ToolState::Free : ToolState::Relaxing;
  const std::uint32_t startBit = probe ? core::kContactStarted : core::kGraspStarted;
  const std::uint32_t endBit = probe ? core::kContactEnded : core::kGraspEnded;
  const double kPi = 3.14159265358979323846;
  const int ticks = 1000;
  std::vector<ServoSample> out;
  for (int k = 0; k <= ticks; ++k) {
    const double s = fraction * k / ticks;
    Eigen::Vector3d p = task.target_mm;
    if (task.kind != TaskKind::Twist) p += s * task.distance_mm * task.direction;
    ServoSample sample = tick(k, p, k < ticks ? holding : after,
                              k == 0       ? startBit
                              : k == ticks ? endBit
                                           : 0u);
    if (task.kind == TaskKind::Twist) {
      const Eigen::Quaterniond q(
          Eigen::AngleAxisd(s * task.angle_deg * kPi / 180.0, task.direction));
      sample.orientation[0] = q.w();
      sample.orientation[1] = q.x();
      sample.orientation[2] = q.y();
      sample.orientation[3] = q.z();
    }
    const double force_mN = k >= 400 && k < 600 ? 3000.0 : 1500.0;
    for (int i = 0; i < 3; ++i) sample.simForce_mN[i] = -force_mN * task.direction[i];
    out.push_back(sample);
  }
  return out;
}

TEST(ScoringTest, HalfATaskEarnsHalfOfTheOtherItemsForEveryScenarioKind) {
  // Done cleanly (economy, time, smoothness and tissue 1) but 0.2 s above the safe force with
  // 0.2 N*s over it: a penalty of 0.2 + 0.2 / 2 = 0.3 s of a budget of an eighth of the time
  // limit, so force 1 - 0.3 / 1 = 0.7 for the liver's and sphere's 8 s, 1 - 0.3 / 0.75 = 0.6 for
  // the kidney's 6 s. Half the task: completion grades the half, and every other item earns
  // half its points.
  //   liver and sphere: 40 * 0.5 + 0.5 * (25 * 0.7 + 10 + 10 + 5 + 10) = 46.25
  //   kidney:           35 * 0.5 + 0.5 * (30 * 0.6 + 10 + 10 + 5 + 10) = 44
  // The task done in full scores as it did before: 92.5 and 88.
  std::set<TaskKind> kinds;
  for (const std::string& name : builtInScenarioNames()) {
    const Scenario scenario = resolveScenario(name);
    kinds.insert(scenario.task.kind);
    const double force = 1.0 - 0.3 / (0.125 * scenario.timeLimit_s);
    const bool kidney = scenario.timeLimit_s == 6.0;
    EXPECT_NEAR(force, kidney ? 0.6 : 0.7, 1e-12) << name;
    // The metrics integrate the force between samples, so a step from 1.5 to 3 N may count a
    // part of one 1 ms tick more or less: 1e-3 of the force subscore, 0.05 points.
    const double pointTolerance = 0.05, forceTolerance = 1e-3;
    const Recorded half = recordAndScore(taskDone(scenario.task, 0.5), scenario);
    const Recorded whole = recordAndScore(taskDone(scenario.task, 1.0), scenario);
    EXPECT_NEAR(half.score.completion, 0.5, 1e-9) << name;
    EXPECT_NEAR(half.score.total, kidney ? 44.0 : 46.25, pointTolerance) << name;
    EXPECT_NEAR(half.stored, half.score.total, 1e-12) << name;
    EXPECT_EQ(whole.score.completion, 1.0) << name;
    EXPECT_NEAR(whole.score.total, kidney ? 88.0 : 92.5, pointTolerance) << name;
    for (std::size_t k = 0; k < half.score.items.size(); ++k) {
      const ScoreItem& h = half.score.items[k];
      const ScoreItem& w = whole.score.items[k];
      const double subscore = h.name == "completion" ? 0.5 : h.name == "force" ? force : 1.0;
      EXPECT_NEAR(h.subscore, subscore, forceTolerance) << name << " " << h.name;
      EXPECT_NEAR(h.points, 0.5 * w.points, 1e-6) << name << " " << h.name;
      EXPECT_EQ(w.factor, 1.0) << name << " " << h.name;
      EXPECT_EQ(w.points, w.rawPoints) << name << " " << h.name;
      if (h.name != "completion") {
        EXPECT_NEAR(h.factor, 0.5, 1e-9) << name << " " << h.name;
        EXPECT_NEAR(h.rawPoints, w.rawPoints, 1e-6) << name << " " << h.name;
        EXPECT_NE(h.reason.find("50% of the task done"), std::string::npos) << h.reason;
      }
    }
    // The breakdown in the database holds the raw points and the factor for each item.
    const nlohmann::json& stored = half.breakdown.at("items")[1];
    EXPECT_EQ(stored.at("name"), "force");
    EXPECT_NEAR(stored.at("raw_points").get<double>(),
                100.0 * item(half.score, "force").weight * force, pointTolerance);
    EXPECT_NEAR(stored.at("completion_factor").get<double>(), 0.5, 1e-9);
    EXPECT_NEAR(stored.at("points").get<double>(), 50.0 * item(half.score, "force").weight * force,
                pointTolerance);
  }
  EXPECT_EQ(kinds, (std::set<TaskKind>{TaskKind::Retract, TaskKind::Twist, TaskKind::Probe}));
}

}  // namespace
}  // namespace palpa::data
