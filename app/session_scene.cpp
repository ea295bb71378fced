#include "session_scene.h"

#include <algorithm>
#include <cmath>

#include "palpa/haptics/scripted_device.h"

#include <nlohmann/json.hpp>

#include "palpa/core/load_error.h"

namespace palpa::app {

using nlohmann::json;

void applyOrganSnapshot(const std::string& organJson, organs::OrganEntry& entry) {
  const json snapshot = json::parse(organJson);
  entry.youngsModulus_kPa = snapshot.value("E_kPa", entry.youngsModulus_kPa);
  entry.density_kgpm3 = snapshot.value("density_kg_m3", entry.density_kgpm3);
  entry.damping_per_s = snapshot.value("damping_per_s", entry.damping_per_s);
  entry.r0_mm = snapshot.value("r0_mm", entry.r0_mm);
  entry.alpha = snapshot.value("alpha", entry.alpha);
  entry.cellSize_mm = snapshot.value("cell_size_mm", entry.cellSize_mm);
  entry.regionCells = snapshot.value("region_cells", entry.regionCells);
  // A session recorded before the field existed ran the far field at cell_size_mm.
  entry.farCellSize_mm = snapshot.contains("far_cell_size_mm")
                             ? std::optional<double>(snapshot["far_cell_size_mm"].get<double>())
                             : std::nullopt;
}

SessionScene loadSessionScene(const data::SessionSource& store, std::int64_t session,
                              const std::string& organOverride, const MeshSourceOptions& source) {
  SessionScene s;
  s.info = store.session(session);
  s.samples = store.samples(session);
  if (s.samples.empty()) {
    throw LoadError(store.where(), 0, "session " + std::to_string(session) + " has no samples");
  }
  if (!s.info.scenarioJson.empty()) {
    s.scenario = data::parseScenario(s.info.scenarioJson, "session " + std::to_string(session));
  }
  s.organName = organOverride;
  if (s.organName.empty() && !s.info.parametersJson.empty()) {
    s.organName = json::parse(s.info.parametersJson).value("organ", s.info.organ);
  }
  if (s.organName.empty()) s.organName = s.info.organ;
  // The mesh file's scaling as recorded, unless the caller gives one.
  MeshSourceOptions recorded = source;
  if (organOverride.empty() && !s.info.parametersJson.empty()) {
    const json p = json::parse(s.info.parametersJson);
    recorded.units = p.value("units", source.units);
    recorded.scale = p.value("scale", source.scale);
    recorded.fit_mm = p.value("fit_mm", source.fit_mm);
  }
  s.source = recorded;
  s.organ = resolveOrgan(s.organName, recorded, 0.0);
  if (organOverride.empty() && !s.info.organJson.empty()) {
    applyOrganSnapshot(s.info.organJson, s.organ.entry);
  }
  return s;
}

json sessionParameters(const std::string& organName, const MeshSourceOptions& source,
                       const haptics::DeviceInfo& device) {
  const Eigen::Vector3d lo = device.workspace_mm.min(), hi = device.workspace_mm.max();
  return {{"organ", organName},
          {"units", source.units},
          {"scale", source.scale},
          {"fit_mm", source.fit_mm},
          {"device_info",
           {{"name", device.name},
            {"max_force_mN", device.maxForce_mN},
            {"continuous_force_mN", device.continuousForce_mN},
            {"max_stiffness_mNpmm", device.maxStiffness_mNpmm},
            {"max_torque_mNmm", device.maxTorque_mNmm},
            {"workspace_min_mm", {lo.x(), lo.y(), lo.z()}},
            {"workspace_max_mm", {hi.x(), hi.y(), hi.z()}}}}};
}

haptics::DeviceInfo sessionDevice(const data::SessionInfo& info) {
  if (!info.parametersJson.empty()) {
    const json p = json::parse(info.parametersJson);
    if (p.contains("device_info")) {
      const json& d = p["device_info"];
      haptics::DeviceInfo device;
      device.name = d.value("name", info.device);
      device.maxForce_mN = d.at("max_force_mN").get<double>();
      device.continuousForce_mN = d.at("continuous_force_mN").get<double>();
      device.maxStiffness_mNpmm = d.at("max_stiffness_mNpmm").get<double>();
      device.maxTorque_mNmm = d.at("max_torque_mNmm").get<double>();
      const std::vector<double> lo = d.at("workspace_min_mm").get<std::vector<double>>();
      const std::vector<double> hi = d.at("workspace_max_mm").get<std::vector<double>>();
      if (lo.size() != 3 || hi.size() != 3) {
        throw LoadError("session " + std::to_string(info.id), 0,
                        "its device_info workspace is not two 3-vectors");
      }
      device.workspace_mm = Eigen::AlignedBox3d(Eigen::Vector3d(lo[0], lo[1], lo[2]),
                                                Eigen::Vector3d(hi[0], hi[1], hi[2]));
      return device;
    }
  }
  const haptics::DeviceInfo touch = haptics::touchDevice();
  if (info.device.find(": " + touch.name) != std::string::npos) return touch;
  return haptics::phantomPremium15_6Dof();
}

haptics::DeviceInfo mouseDeviceInfo(const core::TriangleMesh& mesh) {
  haptics::DeviceInfo device = haptics::phantomPremium15_6Dof();
  device.name = "PHANToM Premium 1.5 limits";
  const Eigen::Vector3d half =
      0.5 * (mesh.positions().rowwise().maxCoeff() - mesh.positions().rowwise().minCoeff()) +
      Eigen::Vector3d::Constant(60.0);
  device.workspace_mm = Eigen::AlignedBox3d(-half, half);
  return device;
}

haptics::ToolSettings sessionTools(const data::Scenario* scenario, const organs::OrganEntry& organ,
                                   bool buildBeside) {
  haptics::ToolSettings tools;
  tools.mode = scenario != nullptr && scenario->task.kind == data::TaskKind::Probe
                   ? haptics::ToolMode::Probe
                   : haptics::ToolMode::Grasp;
  tools.buildBeside = buildBeside;
  organs::applyMaterial(organ, tools.grasp,
                        scenario != nullptr ? scenario->model : core::GraspModel::Tissue);
  return tools;
}

haptics::ServoSettings sessionServo(const core::TriangleMesh& mesh) {
  haptics::ServoSettings servo;
  servo.deviceOrigin_mm =
      0.5 * (mesh.positions().rowwise().minCoeff() + mesh.positions().rowwise().maxCoeff());
  return servo;
}

std::vector<std::unique_ptr<haptics::Device>> scriptedDevices(haptics::HandScripts hands,
                                                              const haptics::DeviceInfo& info,
                                                              std::uint64_t& ticks) {
  std::vector<haptics::Trajectory> trajectories{std::move(hands.left)};
  if (hands.right) trajectories.push_back(std::move(*hands.right));
  std::vector<std::unique_ptr<haptics::Device>> devices;
  ticks = 0;
  for (haptics::Trajectory& trajectory : trajectories) {
    const double span_s = trajectory.endTime() - trajectory.startTime();
    ticks =
        std::max<std::uint64_t>(ticks, static_cast<std::uint64_t>(std::llround(span_s / 1e-3)) + 1);
    devices.push_back(std::make_unique<haptics::ScriptedDevice>(std::move(trajectory), info));
  }
  return devices;
}

}  // namespace palpa::app
