#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "palpa/data/metrics.h"

namespace palpa::data {
namespace {

// The rubric's breakpoints. None is from a study: references.md gives tissue-damage forces
// (the scenarios' safe force) and the metrics simulators use, not how to grade them, so these
// are assumptions to be calibrated against instructors' ratings.
//
// Force: the seconds above the safe force plus the excess impulse in seconds at the safe force
// (t_above + I_excess / F_safe) use up a budget of an eighth of the time limit (1 s of an 8 s
// task): the safe force is where grasped tissue is damaged, so a yank held over it for a
// second is no longer a small slip. Half the limit let a rough run lose 4 of 25 points.
constexpr double kForceBudgetOfLimit = 0.125;
// Time: full marks within the limit, none at this multiple of it.
constexpr double kTimeZeroAtLimits = 2.0;
// Smoothness: s = 1 / (1 + J / J0), J the RMS jerk with Palpa's 10 ms smoothing (metrics.cpp).
// J0 [mm/s^3] is the RMS jerk of a 10 Hz hand tremor of ~60 um amplitude (A w^3 / sqrt 2, less
// the smoothing's 5% at 10 Hz): a hand this unsteady scores 0.5. A minimum-jerk 20 mm reach in
// 1 s has an RMS jerk of sqrt(720) * 20 mm / (1 s)^3 ~ 540 mm/s^3 and scores 0.95; the built-in
// keyframe scripts, whose speed jumps at every keyframe, measure 2e4..8e4 and score 0.1..0.35.
constexpr double kJerkReference_mmps3 = 1e4;
// Tissue: the largest strain of the tissue at the grip over the session (the mean over a ball
// of the instrument's size, core::Grasp::gripStrain); full marks up to 20%, none from 60%.
constexpr double kStrainSafe = 0.2;
constexpr double kStrainZero = 0.6;

// Damage: 1 without any; each crush costs kCrushCost times its severity (the pressure over the
// crush threshold, 1 at it), so four crushes at the threshold leave nothing; a tear scores 0
// here and fails the task (the completion item scores 0 too). Slips do no damage and cost nothing
// here (the task's progress and time pay for them); the reason counts them.
constexpr double kCrushCost = 0.25;

constexpr std::array<const char*, 7> kItems = {"completion", "force",  "time",  "economy",
                                               "smoothness", "tissue", "damage"};
// The task criterion, the only one not scaled by the task's completion.
constexpr std::size_t kCompletionItem = 0;
// Used when the scenario gives no weights (its header's example).
constexpr std::array<double, 7> kDefaultWeights = {35, 25, 10, 10, 5, 5, 10};

std::string num(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

std::string percent(double fraction) {
  return num(std::round(100.0 * fraction)) + "%";
}

struct Graded {
  double subscore = 0.0;
  std::string reason;
};

Graded completion(std::span<const Metric> m, const Scenario& s) {
  const double p = metricValue(m, "task_progress");
  if (!std::isfinite(p)) return {0.0, "no task_progress"};
  const ScenarioTask& t = s.task;
  const double progress = std::clamp(p, 0.0, 1.0);
  // A torn organ is a failed task however far it was pulled (the other items keep the
  // progress as their factor, the damage item scores the tear).
  const double tears = metricValue(m, "tear_count");
  if (std::isfinite(tears) && tears > 0.0) return {0.0, "failed: the tissue tore"};
  switch (t.kind) {
    case TaskKind::Retract:
      return {progress,
              "retracted " + num(progress * t.distance_mm) + " of " + num(t.distance_mm) + " mm"};
    case TaskKind::Twist:
      return {progress,
              "twisted " + num(progress * t.angle_deg) + " of " + num(t.angle_deg) + " deg"};
    case TaskKind::Probe:
      return {progress,
              "pressed " + num(progress * t.distance_mm) + " of " + num(t.distance_mm) + " mm"};
  }
  return {progress, ""};
}

// s = clamp(1 - (t_above + I / F_safe) / (kForceBudgetOfLimit * T_limit), 0, 1).
Graded force(std::span<const Metric> m, const Scenario& s) {
  const double above = metricValue(m, "time_above_safe_s");
  const double impulse = metricValue(m, "force_time_above_safe_Ns");
  if (!std::isfinite(above) || !std::isfinite(impulse)) return {0.0, "no force metrics"};
  const double safe_N = s.safeForce_mN / 1000.0;
  const std::string safe = num(safe_N) + " N";
  if (!(above > 0.0) && !(impulse > 0.0)) return {1.0, "never above " + safe};
  const double penalty_s = above + impulse / safe_N;
  const double budget_s = kForceBudgetOfLimit * s.timeLimit_s;
  std::string reason = num(above) + " s above " + safe + ", " + num(impulse) + " N*s over it";
  const double peak = metricValue(m, "peak_force_N");
  if (std::isfinite(peak)) reason += " (peak " + num(peak) + " N)";
  return {std::clamp(1.0 - penalty_s / budget_s, 0.0, 1.0), reason};
}

// s = 1 up to the limit, then linear to 0 at kTimeZeroAtLimits times it.
Graded time(std::span<const Metric> m, const Scenario& s) {
  const double t = metricValue(m, "completion_time_s");
  if (!std::isfinite(t)) return {0.0, "no completion_time_s"};
  const double limit = s.timeLimit_s;
  const double score =
      std::clamp((kTimeZeroAtLimits * limit - t) / ((kTimeZeroAtLimits - 1.0) * limit), 0.0, 1.0);
  const std::string reason =
      num(t) + " s" + (t <= limit ? " within " : ", over ") + "the " + num(limit) + " s limit";
  return {score, reason};
}

Graded economy(std::span<const Metric> m) {
  const double e = metricValue(m, "economy_of_motion");
  if (!std::isfinite(e)) return {0.0, "no economy_of_motion"};
  const double path = metricValue(m, "path_length_mm");
  std::string reason = percent(std::clamp(e, 0.0, 1.0)) + " of the path was needed";
  if (std::isfinite(path)) reason = "path " + num(path) + " mm, " + reason;
  return {std::clamp(e, 0.0, 1.0), reason};
}

// s = 1 / (1 + J / J0).
Graded smoothness(std::span<const Metric> m) {
  const double j = metricValue(m, "rms_jerk_mmps3");
  if (!std::isfinite(j) || j < 0.0) return {0.0, "no rms_jerk_mmps3"};
  return {1.0 / (1.0 + j / kJerkReference_mmps3),
          "RMS jerk " + num(j) + " mm/s^3 (half marks at " + num(kJerkReference_mmps3) + ")"};
}

// s = clamp((kStrainZero - e) / (kStrainZero - kStrainSafe), 0, 1).
Graded tissue(std::span<const Metric> m) {
  const double e = metricValue(m, "max_strain");
  if (!std::isfinite(e)) return {0.0, "no max_strain"};
  const double score = std::clamp((kStrainZero - e) / (kStrainZero - kStrainSafe), 0.0, 1.0);
  return {score, "strain at the grip " + percent(e) + (e <= kStrainSafe ? " within " : ", over ") +
                     percent(kStrainSafe)};
}

// s = 0 after a tear, else clamp(1 - kCrushCost * sum of the crushes' severities, 0, 1).
Graded damage(std::span<const Metric> m) {
  const double crushes = metricValue(m, "crush_count");
  const double severity = metricValue(m, "crush_severity");
  const double tears = metricValue(m, "tear_count");
  if (!std::isfinite(crushes) || !std::isfinite(severity) || !std::isfinite(tears)) {
    return {0.0, "no damage metrics"};
  }
  const double slips = metricValue(m, "slip_count");
  const auto times = [](double n, const std::string& what) {
    return num(n) + " " + what + (n == 1.0 ? "" : what.back() == 'h' ? "es" : "s");
  };
  const std::string slipped =
      std::isfinite(slips) && slips > 0.0 ? ", " + times(slips, "slip") : "";
  const std::string crushed =
      times(crushes, "crush") + " (severity " + num(severity) + ", " + num(kCrushCost) + " a unit)";
  if (tears > 0.0) return {0.0, times(tears, "tear") + ", " + crushed + slipped};
  if (!(crushes > 0.0)) return {1.0, "no crush or tear" + slipped};
  return {std::clamp(1.0 - kCrushCost * severity, 0.0, 1.0), crushed + slipped};
}

// The fraction of the task done, 0..1, that scales every item but completion: the metric
// task_progress (the pulled distance, twist angle or press depth over the scenario's, for a
// grasp or probe contact taken within the target's tolerance; 0 without one), 0 if absent.
double taskCompletion(std::span<const Metric> m) {
  const double p = metricValue(m, "task_progress");
  return std::isfinite(p) ? std::clamp(p, 0.0, 1.0) : 0.0;
}

// What the scaled items' reasons say.
std::string completionNote(double fraction) {
  if (!(fraction > 0.0)) return "(x 0: none of the task done)";
  return "(x " + num(fraction) + ": " + num(100.0 * fraction) + "% of the task done)";
}

}  // namespace

double timeOut_s(const Scenario& scenario) {
  return kTimeZeroAtLimits * scenario.timeLimit_s;
}

Score scoreSession(std::span<const Metric> metrics, const Scenario& scenario) {
  // Weights by item name; a name the scenario leaves out weighs 0, and a scenario without any
  // weights uses the defaults.
  std::array<double, kItems.size()> weights{};
  double sum = 0.0;
  for (std::size_t i = 0; i < kItems.size(); ++i) {
    const auto it = scenario.weights.find(kItems[i]);
    weights[i] = it != scenario.weights.end() && std::isfinite(it->second) && it->second > 0.0
                     ? it->second
                     : 0.0;
    sum += weights[i];
  }
  if (!(sum > 0.0)) {
    weights = kDefaultWeights;
    sum = 0.0;
    for (double w : weights) sum += w;
  }

  const std::array<Graded, kItems.size()> graded = {completion(metrics, scenario),
                                                    force(metrics, scenario),
                                                    time(metrics, scenario),
                                                    economy(metrics),
                                                    smoothness(metrics),
                                                    tissue(metrics),
                                                    damage(metrics)};
  // Only work done counts: force, time, economy, smoothness, tissue and damage grade how the task
  // was done, so each earns its points in proportion to how much of it was (a session that never
  // took hold of the target earns nothing for keeping its force low). The completion item
  // grades that fraction itself and is not scaled again.
  Score score;
  score.completion = taskCompletion(metrics);
  const std::string done = completionNote(score.completion);
  for (std::size_t i = 0; i < kItems.size(); ++i) {
    ScoreItem item;
    item.name = kItems[i];
    item.weight = weights[i] / sum;
    item.subscore = graded[i].subscore;
    item.rawPoints = item.weight * item.subscore * 100.0;
    item.factor = i == kCompletionItem ? 1.0 : score.completion;
    item.points = item.rawPoints * item.factor;
    item.reason = graded[i].reason;
    if (item.factor < 1.0) item.reason += " " + done;
    score.total += item.points;
    score.items.push_back(std::move(item));
  }
  return score;
}

std::string scoreJson(const Score& score) {
  nlohmann::json items = nlohmann::json::array();
  for (const ScoreItem& item : score.items) {
    items.push_back({{"name", item.name},
                     {"weight", item.weight},
                     {"subscore", item.subscore},
                     {"raw_points", item.rawPoints},
                     {"completion_factor", item.factor},
                     {"points", item.points},
                     {"reason", item.reason}});
  }
  return nlohmann::json{{"total", score.total}, {"completion", score.completion}, {"items", items}}
      .dump();
}

void addHandScores(std::vector<Metric>& metrics, const Scenario& scenario) {
  for (int hand = 0; hand < 2; ++hand) {
    const std::vector<Metric> own = handMetrics(metrics, hand);
    if (own.empty()) continue;
    metrics.push_back(
        {std::string(handPrefix(hand)) + "score", scoreSession(own, scenario).total, "points"});
  }
}

}  // namespace palpa::data
