#include "session_scene.h"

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
}

SessionScene loadSessionScene(data::SessionStore& store, const std::string& dbPath,
                              std::int64_t session, const std::string& organOverride,
                              const MeshSourceOptions& source) {
  SessionScene s;
  s.info = store.session(session);
  s.samples = store.samples(session);
  if (s.samples.empty()) {
    throw LoadError(dbPath, 0, "session " + std::to_string(session) + " has no samples");
  }
  if (!s.info.scenarioJson.empty()) {
    s.scenario = data::parseScenario(s.info.scenarioJson, "session " + std::to_string(session));
  }
  s.organName = organOverride;
  if (s.organName.empty() && !s.info.parametersJson.empty()) {
    s.organName = json::parse(s.info.parametersJson).value("organ", s.info.organ);
  }
  if (s.organName.empty()) s.organName = s.info.organ;
  s.organ = resolveOrgan(s.organName, source, 0.0);
  if (organOverride.empty() && !s.info.organJson.empty()) {
    applyOrganSnapshot(s.info.organJson, s.organ.entry);
  }
  return s;
}

haptics::ToolSettings sessionTools(const data::Scenario* scenario, const organs::OrganEntry& organ,
                                   bool buildBeside) {
  haptics::ToolSettings tools;
  tools.mode = scenario != nullptr && scenario->task.kind == data::TaskKind::Probe
                   ? haptics::ToolMode::Probe
                   : haptics::ToolMode::Grasp;
  tools.buildBeside = buildBeside;
  organs::applyMaterial(organ, tools.grasp);
  return tools;
}

haptics::ServoSettings sessionServo(const core::TriangleMesh& mesh) {
  haptics::ServoSettings servo;
  servo.deviceOrigin_mm =
      0.5 * (mesh.positions().rowwise().minCoeff() + mesh.positions().rowwise().maxCoeff());
  return servo;
}

}  // namespace palpa::app
