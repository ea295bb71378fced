#pragma once

#include <cstdint>
#include <vector>

#include "palpa/data/metrics.h"
#include "palpa/data/scenario.h"
#include "palpa/data/session_store.h"

namespace palpa::app {

// Scores a recorded session from what the database holds, stores the score and ends the
// session as interrupted, failed (samples lost) or completed.
data::Score finishSession(data::SessionStore& store, std::int64_t session,
                          const data::Scenario& scenario, bool interrupted, bool lost,
                          std::vector<data::Metric>& metrics);
// The rubric table and the metrics, as `palpa score` prints them.
void printScore(const data::Score& score, const std::vector<data::Metric>& metrics);

}  // namespace palpa::app
