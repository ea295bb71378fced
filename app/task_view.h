#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"
#include "palpa/core/triangle_mesh.h"
#include "palpa/ui/organ_view.h"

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

// A recorded session's task on a replayed view, as the trainee saw it live: the marker, and at
// each replayed sample the tool's cues, the instruction, the countdown, the safe-force bar and
// the progress of the samples so far.
class TaskReplay {
 public:
  // Keeps references to the scenario and the samples, which must outlive it.
  TaskReplay(const data::Scenario& scenario, const core::TriangleMesh& mesh, double capture_mm,
             std::span<const core::ServoSample> samples);
  TaskReplay(data::Scenario&&, const core::TriangleMesh&, double,
             std::span<const core::ServoSample>) = delete;
  void attach(ui::OrganView& view) const;
  // The HUD's task fields and the cues (the tool free) for samples[index]; the progress on view.
  ui::ToolCues apply(std::size_t index, ui::OrganView& view, ui::HudState& hud) const;

 private:
  const data::Scenario& m_scenario;
  ui::ToolCueFinder m_finder;
  ui::TaskMarker m_marker;
  std::span<const core::ServoSample> m_samples;
  std::vector<double> m_progress;  // task_progress of samples[0..k], #samples
  std::string m_instruction;
};

}  // namespace palpa::app
