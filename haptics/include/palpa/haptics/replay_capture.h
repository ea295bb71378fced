#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/haptics/device_info.h"
#include "palpa/haptics/grasp_builder.h"
#include "palpa/haptics/servo_loop.h"
#include "palpa/haptics/servo_sample.h"
#include "palpa/haptics/tool_machine.h"

namespace palpa::haptics {

// One replayed tick, kept for review: what the loop sent and the lattice as it was.
struct CapturedFrame {
  std::uint64_t tick = 0;         // index into the samples
  core::ServoSample sample;       // the replayed tick's sample
  core::LatticeSnapshot lattice;  // positions 3 x nodes (exactly `nodes` columns, compact);
                                  // graspId 0 and nodes 0 when there is no lattice
  std::shared_ptr<const GraspModel> model;  // that grasp's lattice and marked triangles; null
                                            // when none
};

// Replays `samples` (one per tick, as recorded) through an inline ServoLoop with a ReplayDevice
// and inline grasp builds, each handed over on its recorded tick (tools.handoverTicks is set
// from the samples, so a live session is reproduced exactly, as an offline one is; a recording
// without handover bits builds on the tick that asks), and keeps the lattice state after each tick
// listed in `ticks` (indices into samples; out-of-range ones are ignored, a repeated one is kept
// once). The frames come in ascending tick order, and the replay stops after the last tick asked
// for. Offline: it allocates freely, and throws what the loop's constructor throws.
std::vector<CapturedFrame> captureReplay(const core::MeshBvh& bvh, ToolSettings tools,
                                         const ServoSettings& servo,
                                         const std::vector<core::ServoSample>& samples,
                                         const DeviceInfo& info,
                                         std::span<const std::uint64_t> ticks);

}  // namespace palpa::haptics
