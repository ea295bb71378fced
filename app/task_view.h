#pragma once

#include <string>

#include "palpa/data/metrics.h"
#include "palpa/data/scenario.h"
#include "palpa/ui/task_marker.h"
#include "palpa/ui/tool_cues.h"

namespace palpa::app {

// The scenario's task as the view draws it, its ring lying on the organ's surface at the target.
ui::TaskMarker taskMarker(const data::Scenario& scenario, const ui::ToolCueFinder& surface);
// The task in one line, e.g. "Grasp inside the yellow ring and pull 20 mm up, under 2.0 N, in 8 s".
std::string taskInstruction(const data::Scenario& scenario);
// The end-of-session card: the total, then each rubric item with its points, its most and its
// reason, as `palpa score` prints them; `closing` is its last line (e.g. "press any key").
std::string scoreCardText(const data::Scenario& scenario, const data::Score& score,
                          const std::string& closing);

}  // namespace palpa::app
