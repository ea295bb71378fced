#include "session_view.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <system_error>
#include <utility>

#include "palpa/core/load_error.h"
#include "palpa/core/surface_follower.h"

namespace palpa::app {
namespace {

Eigen::Vector3d positionOf(const core::ServoSample& s) {
  return {s.position_mm[0], s.position_mm[1], s.position_mm[2]};
}

Eigen::Quaterniond orientationOf(const core::ServoSample& s) {
  return Eigen::Quaterniond(s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3])
      .normalized();
}

}  // namespace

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

std::span<const ui::Bruise> SessionBruises::upTo(std::uint64_t tick) const {
  const auto end = std::upper_bound(ticks.begin(), ticks.end(), tick);
  return std::span<const ui::Bruise>(bruises.data(), static_cast<std::size_t>(end - ticks.begin()));
}

SessionBruises sessionBruises(const ReplaySource& source) {
  SessionBruises out;
  const std::vector<core::ServoSample>& samples = *source.samples;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if ((samples[k].toolEvents & (core::kCrushed | core::kTorn)) != 0) out.ticks.push_back(k);
  }
  if (out.ticks.empty()) return out;
  const std::vector<haptics::CapturedFrame> frames = haptics::captureReplay(
      *source.bvh, source.tools, source.servo, samples, source.device, out.ticks);
  core::SurfaceFollower follower(*source.mesh);
  for (const haptics::CapturedFrame& frame : frames) {
    // The surface as the replay shows it on the damage's tick; the organ at rest without a
    // lattice.
    const core::SurfaceModel* surface = nullptr;
    if (frame.model != nullptr && frame.lattice.nodes > 0) {
      const core::FollowStatus status =
          follower.follow(frame.lattice, frame.model->lattice, frame.model->marked);
      if (status == core::FollowStatus::Attached || status == core::FollowStatus::Moved) {
        surface = &follower.surface();
      }
    }
    const core::ServoSample& s = samples[frame.tick];
    ui::Bruise bruise;
    bruise.at_mm = ui::restPointOf(
        surface, Eigen::Vector3d(s.contact_mm[0], s.contact_mm[1], s.contact_mm[2]));
    bruise.severity = s.damage;
    bruise.tear = (s.toolEvents & core::kTorn) != 0;
    bruise.radius_mm = source.tools.grasp.jawRadius_mm;
    out.bruises.push_back(bruise);
  }
  return out;
}

void makeKeyFrameFolder(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw LoadError(dir, 0, "cannot create the folder: " + error.message());
}

std::vector<std::string> writeKeyFrames(const ReplaySource& source, const std::string& dir,
                                        const ui::ViewOptions& options, bool lattice) {
  makeKeyFrameFolder(dir);
  const std::vector<data::KeyFrame> keys = data::chooseKeyFrames(*source.samples);
  std::vector<std::uint64_t> ticks;
  for (const data::KeyFrame& k : keys) ticks.push_back(k.tick);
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
  const SessionBruises bruises = sessionBruises(source);
  std::vector<std::string> paths;
  for (const data::KeyFrame& key : keys) {
    for (const haptics::CapturedFrame& frame : frames) {
      if (frame.tick != key.tick) continue;
      ui::HudState hud;
      hud.scenario = source.scenario;
      hud.notice = key.name;
      showFrame(out.view, out.scene, frame, frame.sample, hud, task ? &*task : nullptr,
                static_cast<std::size_t>(key.tick));
      out.view.setBruises(bruises.upTo(key.tick));
      const std::string path = (std::filesystem::path(dir) / (key.name + ".png")).string();
      out.view.saveImage(path);
      paths.push_back(path);
    }
  }
  return paths;
}

}  // namespace palpa::app
