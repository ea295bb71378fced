#include "session_finish.h"

#include <cstdio>

namespace palpa::app {

data::Score finishSession(data::SessionStore& store, std::int64_t session,
                          const data::Scenario& scenario, bool interrupted, bool lost,
                          std::vector<data::Metric>& metrics) {
  const std::vector<core::ServoSample> samples = store.samples(session);
  metrics = data::computeMetrics(samples, scenario);
  const data::Score score = data::scoreSession(metrics, scenario);
  data::addHandScores(metrics, scenario);
  store.writeScore(session, metrics, score.total, data::scoreJson(score));
  store.endSession(session, interrupted ? "interrupted" : lost ? "failed" : "completed");
  return score;
}

void printScore(const data::Score& score, const std::vector<data::Metric>& metrics) {
  // raw: the item's points for a completed task; x done: the task's completion applied to them.
  std::printf("  %-12s %7s %9s %7s %7s %7s  %s\n", "rubric", "weight", "subscore", "raw", "x done",
              "points", "why");
  for (const data::ScoreItem& item : score.items) {
    std::printf("  %-12s %7.2f %9.2f %7.1f %7.2f %7.1f  %s\n", item.name.c_str(), item.weight,
                item.subscore, item.rawPoints, item.factor, item.points, item.reason.c_str());
  }
  std::printf("  score %.1f / 100 (task %.0f%% done%s)\n", score.total, 100.0 * score.completion,
              score.completion < 1.0 ? "; the other items count in proportion" : "");
  std::printf("  metrics:");
  int column = 0;
  for (const data::Metric& m : metrics) {
    std::printf("%s%s %.4g %s", column++ % 3 == 0 ? "\n    " : ";  ", m.name.c_str(), m.value,
                m.unit.c_str());
  }
  std::printf("\n");
}

}  // namespace palpa::app
