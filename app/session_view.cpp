#include "session_view.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <system_error>
#include <utility>

#include "palpa/core/load_error.h"

namespace palpa::app {
namespace {

bool inContact(const core::ServoSample& s) {
  return s.tool == core::ToolState::Grasping || s.tool == core::ToolState::Probing;
}

Eigen::Vector3d positionOf(const core::ServoSample& s) {
  return {s.position_mm[0], s.position_mm[1], s.position_mm[2]};
}

Eigen::Quaterniond orientationOf(const core::ServoSample& s) {
  return Eigen::Quaterniond(s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3])
      .normalized();
}

// The first index whose value comes within 1% of the largest, if that exceeds `least`.
std::int64_t firstNearPeak(const std::vector<double>& value, double least) {
  double peak = 0.0;
  for (double v : value) peak = std::max(peak, v);
  if (!(peak > least)) return -1;
  for (std::size_t k = 0; k < value.size(); ++k) {
    if (value[k] >= 0.99 * peak) return static_cast<std::int64_t>(k);
  }
  return -1;
}

}  // namespace

std::vector<KeyFrame> chooseKeyFrames(std::span<const core::ServoSample> samples) {
  std::vector<KeyFrame> frames;
  if (samples.empty()) return frames;
  frames.push_back({"rest", 0});
  const double pi = 3.14159265358979323846;
  std::vector<double> distance(samples.size(), 0.0), angle(samples.size(), 0.0);
  Eigen::Vector3d startPosition = Eigen::Vector3d::Zero();
  Eigen::Quaterniond startOrientation = Eigen::Quaterniond::Identity();
  bool probe = false;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const core::ServoSample& s = samples[k];
    if (!inContact(s)) continue;
    if (k == 0 || !inContact(samples[k - 1]) || samples[k - 1].graspId != s.graspId) {
      startPosition = positionOf(s);
      startOrientation = orientationOf(s);
    }
    probe = probe || s.tool == core::ToolState::Probing;
    distance[k] = (positionOf(s) - startPosition).norm();
    angle[k] = orientationOf(s).angularDistance(startOrientation);
  }
  const std::int64_t pulled = firstNearPeak(distance, 2.0);
  if (pulled >= 0)
    frames.push_back({probe ? "pressed" : "pulled", static_cast<std::uint64_t>(pulled)});
  const std::int64_t twisted = firstNearPeak(angle, 5.0 * pi / 180.0);
  if (twisted >= 0) frames.push_back({"twisted", static_cast<std::uint64_t>(twisted)});
  std::size_t peak = 0;
  double peakForce = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double f = Eigen::Vector3d(samples[k].simForce_mN[0], samples[k].simForce_mN[1],
                                     samples[k].simForce_mN[2])
                         .norm();
    if (f > peakForce) {
      peakForce = f;
      peak = k;
    }
  }
  if (peakForce > 0.0) frames.push_back({"peak_force", peak});
  frames.push_back({"end", samples.size() - 1});
  return frames;
}

void showFrame(ui::OrganView& view, ui::LatticeScene& scene, const haptics::CapturedFrame& frame,
               const core::ServoSample& s, ui::HudState hud, const TaskReplay* task,
               std::size_t index) {
  if (frame.model != nullptr && frame.lattice.nodes > 0) {
    scene.show(frame.lattice, frame.model->lattice, frame.model->marked);
  } else {
    scene.showRest();
  }
  core::Pose tip;
  tip.position = positionOf(s);
  tip.orientation = orientationOf(s);
  const ui::ToolCues cues = task != nullptr ? task->apply(index, view, hud) : ui::ToolCues{};
  const bool free = s.tool == core::ToolState::Free || s.tool == core::ToolState::Relaxing;
  view.setTool(tip, s.tool == core::ToolState::Grasping || s.tool == core::ToolState::Building,
               task != nullptr && free ? &cues : nullptr);
  const Eigen::Vector3d force(s.force_mN[0], s.force_mN[1], s.force_mN[2]);
  const Eigen::Vector3d torque(s.torque_mNmm[0], s.torque_mNmm[1], s.torque_mNmm[2]);
  view.setForce(tip.position, force);
  hud.force_N = 1e-3 * force.norm();
  hud.torque_Nmm = 1e-3 * torque.norm();
  hud.tissueForce_N =
      1e-3 * Eigen::Vector3d(s.simForce_mN[0], s.simForce_mN[1], s.simForce_mN[2]).norm();
  hud.time_s = s.time_s;
  hud.tool = core::toolStateName(s.tool);
  view.setHud(hud);
}

void showSupport(ui::OrganView& view, const haptics::ToolSettings& tools) {
  const core::Support& support = tools.grasp.support;
  view.setSupport(support.below ? support.z_mm : std::numeric_limits<double>::quiet_NaN());
}

namespace {

ui::ViewOptions offscreen(ui::ViewOptions options) {
  options.offscreen = true;
  return options;
}

}  // namespace

OffscreenView::OffscreenView(ui::ViewOptions options, const core::TriangleMesh& mesh, bool lattice)
    : view(offscreen(std::move(options))), scene(view, mesh) {
  view.showLattice(lattice);
  view.fitCamera();
}

void makeKeyFrameFolder(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw LoadError(dir, 0, "cannot create the folder: " + error.message());
}

std::vector<std::string> writeKeyFrames(const ReplaySource& source, const std::string& dir,
                                        const ui::ViewOptions& options, bool lattice) {
  makeKeyFrameFolder(dir);
  const std::vector<KeyFrame> keys = chooseKeyFrames(*source.samples);
  std::vector<std::uint64_t> ticks;
  for (const KeyFrame& k : keys) ticks.push_back(k.tick);
  std::sort(ticks.begin(), ticks.end());
  ticks.erase(std::unique(ticks.begin(), ticks.end()), ticks.end());
  const std::vector<haptics::CapturedFrame> frames = haptics::captureReplay(
      *source.bvh, source.tools, source.servo, *source.samples, source.device, ticks);
  OffscreenView out(options, *source.mesh, lattice);
  showSupport(out.view, source.tools);
  std::optional<TaskReplay> task;
  if (source.task != nullptr) {
    task.emplace(*source.task, *source.mesh, source.tools.grasp.captureDistance_mm,
                 *source.samples);
    task->attach(out.view);
  }
  std::vector<std::string> paths;
  for (const KeyFrame& key : keys) {
    for (const haptics::CapturedFrame& frame : frames) {
      if (frame.tick != key.tick) continue;
      ui::HudState hud;
      hud.scenario = source.scenario;
      hud.notice = key.name;
      showFrame(out.view, out.scene, frame, frame.sample, hud, task ? &*task : nullptr,
                static_cast<std::size_t>(key.tick));
      const std::string path = (std::filesystem::path(dir) / (key.name + ".png")).string();
      out.view.saveImage(path);
      paths.push_back(path);
    }
  }
  return paths;
}

}  // namespace palpa::app
