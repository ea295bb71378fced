// palpa bench, section 9: the jaws' thresholds reproduced by scripted ramps through the servo
// loop on the catalog's liver (its "jaws" entry): slip (the pull along the jaw plane raised at
// a fixed grip), crush (the grip raised) and tear (the pull raised), each reporting the value
// at which it happened against the set threshold.
#include <Eigen/Core>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <string>

#include "bench_sections.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/scripted_device.h"
#include "palpa/haptics/servo_loop.h"
#include "palpa/organs/organ_catalog.h"

namespace palpa::app::bench {
namespace {

using nlohmann::json;

// What a ramp saw: on the tick its event fired (or the slide began), the value it measures.
struct Ramp {
  double value = NAN;       // at the event
  double lastBelow = NAN;   // the tick before
  double slipOut_mm = NAN;  // slip: how far the jaws had slid when the tissue left them
  int ticks = 0;
};

// Grasps the top of the organ with `grip_N`, then plays `steps` (keyframe steps, JSON), ticking
// the loop until the script ends; `measure` reads the tools after each tick and returns true
// once the ramp has what it came for.
template <class Measure>
Ramp runRamp(const core::MeshBvh& bvh, const haptics::ToolSettings& tools,
             const Eigen::Vector3d& top, double grip_N, const json& steps, Measure measure) {
  json all = json::array();
  all.push_back({{"grasp_at_mm", {top.x(), top.y(), top.z() + 1.0}},
                 {"approach_s", 0.1},
                 {"grip_N", grip_N}});
  all.push_back({{"hold_s", 0.3}});  // the jaws close (0.2 s ramp)
  for (const json& s : steps) all.push_back(s);
  const json script = {{"start", {{"position_mm", {top.x(), top.y(), top.z() + 10.0}}}},
                       {"steps", all}};
  haptics::ScriptedDevice device(haptics::parseKeyframeScript(script.dump(), "jaw ramp"),
                                 haptics::phantomPremium15_6Dof());
  haptics::ServoLoop loop(device, bvh, tools);
  Ramp ramp;
  while (!device.finished()) {
    loop.tick();
    ++ramp.ticks;
    if (measure(loop, ramp)) break;
  }
  return ramp;
}

// This tick's sample, as the loop published it.
const core::ServoSample& lastSample(haptics::ServoLoop& loop) {
  loop.latestSample().take();
  return loop.latestSample().front();
}

json row(const char* what, const char* unit, double set, const Ramp& r) {
  return {{"threshold", what},
          {"unit", unit},
          {"set", set},
          {"reached", r.value},
          {"last_below", r.lastBelow},
          {"error_pct", 100.0 * (r.value / set - 1.0)},
          {"within_5pct", std::abs(r.value / set - 1.0) <= 0.05},
          {"ticks", r.ticks}};
}

}  // namespace

json jawThresholds(const BenchOptions& /*options*/) {
  const organs::OrganCatalog catalog = organs::OrganCatalog::standard();
  const organs::OrganEntry* liver = catalog.find("liver");
  if (liver == nullptr) throw std::runtime_error("the catalog has no liver");
  const organs::LoadedMesh mesh = organs::loadEntryMesh(*liver);
  const core::MeshBvh bvh(mesh.mesh);
  haptics::ToolSettings tools;
  tools.buildBeside = false;  // inline: reproducible
  organs::applyMaterial(*liver, tools.grasp);
  const core::JawSettings& jaws = tools.grasp.jaws;
  Eigen::Index highest = 0;
  mesh.mesh.positions().row(2).maxCoeff(&highest);
  const Eigen::Vector3d top = mesh.mesh.positions().col(highest);

  // Slip: held at 0.1 N, pulled 20 mm along x over 4 s; the pull along the jaw plane on the
  // first tick the jaws slid, against 2 mu F_grip, and the slide when the tissue left them.
  const double slipGrip_N = 0.1;
  const double hold_mN = 2.0 * jaws.friction() * 1e3 * slipGrip_N;
  double stillPull = 0.0;
  const Ramp slip = runRamp(
      bvh, tools, top, slipGrip_N, json::array({{{"move_mm", {20, 0, 0}}, {"over_s", 4.0}}}),
      [&](haptics::ServoLoop& loop, Ramp& r) {
        const core::Grasp* grasp = loop.tools().grasp();
        if (loop.tools().state() != haptics::ToolState::Grasping || grasp == nullptr) {
          // Let go: the tissue left the jaws after sliding its footprint's radius.
          if (!std::isnan(r.value) && std::isnan(r.slipOut_mm) && grasp != nullptr) {
            r.slipOut_mm = grasp->slip().norm();
          }
          return !std::isnan(r.slipOut_mm);
        }
        if (std::isnan(r.value)) {
          if (grasp->sliding()) {
            r.value = grasp->jawPull_mN();
            r.lastBelow = stillPull;
          } else {
            stillPull = grasp->jawPull_mN();
          }
        }
        return false;
      });

  // Crush: held at 1 N, the grip raised to 25 N over 3 s; the pressure at the crush, from the
  // grip the device recorded over the jaw's face (pi r^2).
  const double face_mm2 = std::numbers::pi * tools.grasp.jawRadius_mm * tools.grasp.jawRadius_mm;
  double lastPressure = 0.0;
  const Ramp crush = runRamp(
      bvh, tools, top, 1.0, json::array({{{"grip_N", 25.0}, {"over_s", 3.0}}}),
      [&](haptics::ServoLoop& loop, Ramp& r) {
        if (loop.tools().grasp() == nullptr || loop.tools().state() != haptics::ToolState::Grasping)
          return false;
        const core::ServoSample& s = lastSample(loop);
        if (s.toolEvents & haptics::kCrushed) {
          r.value = s.grip_mN / face_mm2;
          r.lastBelow = lastPressure;
          return true;
        }
        lastPressure = s.grip_mN / face_mm2;
        return false;
      });

  // Tear: held at the tool's 6.8 N, pulled 60 mm up over 6 s; the strain at the grip at the
  // tear.
  double lastStrain = 0.0;
  const Ramp tear = runRamp(bvh, tools, top, tools.gripForce_mN * 1e-3,
                            json::array({{{"move_mm", {0, 0, 60}}, {"over_s", 6.0}}}),
                            [&](haptics::ServoLoop& loop, Ramp& r) {
                              const core::ServoSample& s = lastSample(loop);
                              if (s.toolEvents & haptics::kTorn) {
                                r.value = s.damage * jaws.tearStrain;
                                r.lastBelow = lastStrain;
                                return true;
                              }
                              lastStrain = s.maxStrain;
                              return false;
                            });

  json rows = json::array({row("slip: pull along the jaw plane", "mN", hold_mN, slip),
                           row("crush: jaw pressure", "kPa", jaws.crush_kPa, crush),
                           row("tear: strain at the grip", "1", jaws.tearStrain, tear)});
  rows[0]["grip_mN"] = 1e3 * slipGrip_N;
  rows[0]["friction"] = jaws.friction();
  rows[0]["slipped_out_mm"] = slip.slipOut_mm;
  rows[0]["jaw_radius_mm"] = tools.grasp.jawRadius_mm;
  bool all = true;
  for (const json& r : rows) all = all && r["within_5pct"].get<bool>();
  return {{"organ", "liver"}, {"rows", rows}, {"all_within_5pct", all}};
}

}  // namespace palpa::app::bench
