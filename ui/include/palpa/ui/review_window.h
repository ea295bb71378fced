#pragma once

#include <functional>

#include "palpa/ui/force_chart.h"
#include "palpa/ui/organ_view.h"
#include "palpa/ui/review_timeline.h"

namespace palpa::ui {

//   space: play / pause;   left, right: step 10 samples (shift: 100);   up, down: speed x2, /2
//   home, end: the start, the end;   the slider scrubs;   l: lattice;   q or Esc: quit
inline constexpr const char* kReviewControls =
    "space: play/pause  left/right: step  up/down: speed  slider: scrub  l: lattice  q: quit";

// Runs the review window: the view (options.chartShare leaves it the top), the chart below,
// a slider to scrub. About `fps` times a second it advances the timeline and calls
// `showTime(t)` to put the session's state at t on the view, then moves the chart's cursor.
void runReviewWindow(OrganView& view, ForceChart& chart, ReviewTimeline& timeline,
                     const std::function<void(double)>& showTime, double fps = 30.0);

}  // namespace palpa::ui
