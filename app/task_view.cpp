#include "task_view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace palpa::app {
namespace {

// "up", "down", or the direction's components.
std::string directionWords(const Eigen::Vector3d& d) {
  if (d.z() > 0.98) return "up";
  if (d.z() < -0.98) return "down";
  char text[64];
  std::snprintf(text, sizeof text, "along (%.2f, %.2f, %.2f)", d.x(), d.y(), d.z());
  return text;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

}  // namespace

ui::TaskMarker taskMarker(const data::Scenario& scenario, const ui::ToolCueFinder& surface) {
  const data::ScenarioTask& task = scenario.task;
  ui::TaskMarker marker;
  const ui::ToolCues onSurface = surface.find(task.target_mm);
  marker.target_mm = std::isfinite(onSurface.distance_mm) ? onSurface.closestPoint : task.target_mm;
  marker.normal = onSurface.closestNormal;
  marker.direction = task.direction.normalized();
  marker.tolerance_mm = task.tolerance_mm;
  marker.distance_mm = task.distance_mm;
  marker.angle_rad = task.angle_deg * 3.14159265358979323846 / 180.0;
  marker.shape = task.kind == data::TaskKind::Twist ? ui::TaskShape::Arc : ui::TaskShape::Arrow;
  return marker;
}

std::string taskInstruction(const data::Scenario& scenario) {
  const data::ScenarioTask& task = scenario.task;
  std::string what;
  switch (task.kind) {
    case data::TaskKind::Retract:
      what = "Grasp inside the yellow ring and pull " + number(task.distance_mm) + " mm " +
             directionWords(task.direction);
      break;
    case data::TaskKind::Twist:
      what = "Grasp inside the yellow ring and turn " + number(task.angle_deg) + " degrees";
      break;
    case data::TaskKind::Probe:
      what = "Press inside the yellow ring " + number(task.distance_mm) + " mm deep";
      break;
  }
  char tail[96];
  std::snprintf(tail, sizeof tail, ", under %.1f N, in %s s", scenario.safeForce_mN / 1000.0,
                number(scenario.timeLimit_s).c_str());
  return what + tail;
}

std::string scoreCardText(const data::Scenario& scenario, const data::Score& score,
                          const std::string& closing) {
  char line[256];
  std::vector<std::string> lines;
  std::snprintf(line, sizeof line, "%s: score %.1f / 100, the task %.0f%% done",
                scenario.name.c_str(), score.total, 100.0 * score.completion);
  lines.push_back(line);
  lines.push_back("");
  for (const data::ScoreItem& item : score.items) {
    // The card's heading gives the share of the task done, which the reasons repeat.
    std::string reason = item.reason;
    const std::size_t repeat = reason.find(" (x ");
    if (repeat != std::string::npos) reason.erase(repeat);
    std::snprintf(line, sizeof line, "%-11s %5.1f / %4.1f  %s", item.name.c_str(), item.points,
                  100.0 * item.weight, reason.c_str());
    lines.push_back(line);
  }
  if (!closing.empty()) {
    lines.push_back("");
    lines.push_back(closing);
  }
  // Padded to one width: the view centres each line, so in a fixed-width font they align left.
  std::size_t width = 0;
  for (const std::string& l : lines) width = std::max(width, l.size());
  std::string text;
  for (const std::string& l : lines) text += l + std::string(width - l.size(), ' ') + "\n";
  text.pop_back();
  return text;
}

TaskReplay::TaskReplay(const data::Scenario& scenario, const core::TriangleMesh& mesh,
                       double capture_mm, std::span<const core::ServoSample> samples)
    : m_scenario(scenario),
      m_finder(mesh, capture_mm),
      m_marker(taskMarker(scenario, m_finder)),
      m_samples(samples),
      m_progress(data::taskProgressSoFar(samples, scenario.task)),
      m_instruction(taskInstruction(scenario)) {}

void TaskReplay::attach(ui::OrganView& view) const {
  view.setTask(&m_marker);
}

ui::ToolCues TaskReplay::apply(std::size_t index, ui::OrganView& view, ui::HudState& hud) const {
  if (m_samples.empty()) return {};
  index = std::min(index, m_samples.size() - 1);
  const core::ServoSample& s = m_samples[index];
  const double progress = m_progress[index];
  view.setTaskProgress(progress);
  hud.instruction = m_instruction;
  hud.timeLeft_s = m_scenario.timeLimit_s - (s.time_s - m_samples.front().time_s);
  hud.safeForce_N = m_scenario.safeForce_mN / 1000.0;
  hud.progress = progress;
  if (s.tool != core::ToolState::Free && s.tool != core::ToolState::Relaxing) return {};
  const ui::ToolCues cues =
      m_finder.find(Eigen::Vector3d(s.position_mm[0], s.position_mm[1], s.position_mm[2]));
  hud.distance_mm = cues.distance_mm;
  hud.inReach = cues.inReach;
  return cues;
}

}  // namespace palpa::app
