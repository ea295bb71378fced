#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "palpa/core/triangle_mesh.h"
#include "palpa/haptics/servo_loop.h"
#include "palpa/haptics/tool_machine.h"

namespace palpa::app::bench {

// Grasp the top of the organ, pull 10 mm, twist 45 degrees, hold and let go, every 3 s, for
// as long as `seconds`: each cycle starts a new lattice. The probe instead presses 8 mm into
// the top and comes back out. A keyframe script (JSON text).
std::string cycleScript(const core::TriangleMesh& mesh, double seconds, haptics::ToolMode tool);

// The render side as a busy renderer has it, until `running` turns false: redraws as fast as
// it can, taking the newest lattice state and moving the surface by Coons interpolation each
// time. Counts the surface updates.
void busyRenderLoop(haptics::ServoLoop& loop, const core::TriangleMesh& mesh,
                    const std::atomic<bool>& running, std::uint64_t& updates);

}  // namespace palpa::app::bench
