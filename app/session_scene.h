#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "organ_options.h"
#include "palpa/core/servo_sample.h"
#include "palpa/data/scenario.h"
#include "palpa/data/session_store.h"
#include "palpa/haptics/device.h"
#include "palpa/haptics/device_info.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/servo_loop.h"
#include "palpa/haptics/tool_machine.h"

namespace palpa::app {

// A recorded session with what it ran on: its samples, its scenario snapshot, and the organ
// with the material it recorded (unless `organOverride` names another one).
struct SessionScene {
  data::SessionInfo info;
  std::vector<core::ServoSample> samples;
  std::optional<data::Scenario> scenario;  // absent for a session recorded without one
  std::string organName;
  MeshSourceOptions source;  // how the organ's mesh file was scaled
  ResolvedOrgan organ;
};
// Throws LoadError naming the database (or server) for an unknown session or one without
// samples.
SessionScene loadSessionScene(const data::SessionSource& store, std::int64_t session,
                              const std::string& organOverride, const MeshSourceOptions& source);
// The organ's material as a session recorded it (organEntryJson), over the catalog's.
void applyOrganSnapshot(const std::string& organJson, organs::OrganEntry& entry);

// What a session records of its run beyond the store's columns (SessionStart::parametersJson):
// the organ as named, how its mesh file was scaled, and the device's figures, so that a replay
// loads the same mesh and applies the same safety limits.
nlohmann::json sessionParameters(const std::string& organName, const MeshSourceOptions& source,
                                 const haptics::DeviceInfo& device);
// The device a session ran with: its recorded figures, else (older sessions) by name.
haptics::DeviceInfo sessionDevice(const data::SessionInfo& info);

// The mouse stylus' figures: the PHANToM Premium's force limits (what a trainee will hold),
// with a workspace that encloses the organ, 60 mm beyond it on every side, about the device
// origin at its centre (sessionServo).
haptics::DeviceInfo mouseDeviceInfo(const core::TriangleMesh& mesh);

// The tools and the loop as every session runs them, so that a replay reproduces it: the
// scenario's tool (grasp, or probe for a probe task), the organ's material, and the device's
// origin at the centre of the organ's bounds.
haptics::ToolSettings sessionTools(const data::Scenario* scenario, const organs::OrganEntry& organ,
                                   bool buildBeside);
haptics::ServoSettings sessionServo(const core::TriangleMesh& mesh);

// A scripted device per hand of `hands` (the left first), and in `ticks` the 1 kHz ticks the
// longer hand's script takes.
std::vector<std::unique_ptr<haptics::Device>> scriptedDevices(haptics::HandScripts hands,
                                                              const haptics::DeviceInfo& info,
                                                              std::uint64_t& ticks);

}  // namespace palpa::app
