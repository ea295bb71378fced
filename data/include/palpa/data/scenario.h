#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "palpa/core/grasp.h"

namespace palpa::data {

enum class TaskKind {
  Retract,  // grasp near a point and pull it `distance_mm` along `direction`
  Twist,    // grasp near a point and turn it `angle_deg` about `direction`
  Probe,    // press the surface near a point `distance_mm` deep
};

struct ScenarioTask {
  TaskKind kind = TaskKind::Retract;
  Eigen::Vector3d target_mm = Eigen::Vector3d::Zero();   // where to grasp or press
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit: pull, twist axis, press
  double distance_mm = 20.0;                             // retract or press depth
  double angle_deg = 45.0;                               // twist
  double tolerance_mm = 10.0;  // how near the target the grasp must be taken
};

// A training scenario (data/scenarios/NAME.json):
//   {"name": "liver_retract", "description": "...", "organ": "liver",
//    "task": {"kind": "retract", "target_mm": [x, y, z], "direction": [0, 0, 1],
//             "distance_mm": 20, "tolerance_mm": 10},
//    "limits": {"safe_force_N": 2.0, "time_s": 8},
//    "script": "../scripts/liver_retract.json",
//    "rough_script": "../scripts/liver_retract_rough.json",
//    "weights": {"completion": 35, "force": 25, "time": 10, "economy": 10,
//                "smoothness": 5, "tissue": 5, "damage": 10}}
// `script` (relative to the file) is a careful run, which `palpa score` plays when it is given
// no input of its own; `rough_script` a rough one (fast, overshooting, over the safe force),
// `palpa score --rough`. Weights are normalised to sum to 1; weights without "damage" (written
// before it was an item) give it a tenth of the total, so that every rubric grades damage.
// `"model": "paper"` runs the scenario on the paper's method instead of the tissue model (the
// default); it is part of the session's snapshot, so replays and rescoring use the model the
// session ran.
struct Scenario {
  std::string name;
  std::string description;
  std::string organ;
  ScenarioTask task;
  double safeForce_mN = 2000.0;
  double timeLimit_s = 10.0;
  std::string scriptPath;       // absolute, or empty
  std::string roughScriptPath;  // absolute, or empty
  core::GraspModel model = core::GraspModel::Tissue;
  std::map<std::string, double> weights;
  std::string sourcePath;  // the file it came from
};

// Throw palpa::LoadError naming the file and, for a JSON syntax error, the line, or the field.
Scenario loadScenario(const std::string& path);
Scenario parseScenario(const std::string& text, const std::string& path);
// The scenario as JSON text, for the session's snapshot.
std::string scenarioJson(const Scenario& scenario);
// data/scenarios (or $PALPA_DATA_DIR/scenarios): the built-in ones, by name.
std::vector<std::string> builtInScenarioNames();
// A built-in name or a file path.
Scenario resolveScenario(const std::string& nameOrFile);

}  // namespace palpa::data
