#pragma once

#include <memory>
#include <string>

#include "palpa/core/surface_follower.h"
#include "palpa/core/triangle_mesh.h"
#include "palpa/haptics/servo_loop.h"
#include "palpa/haptics/tool_machine.h"

namespace palpa::app::bench {

// Grasp the top of the organ, pull 10 mm, twist 45 degrees, hold and let go, every 3 s, for
// as long as `seconds`: each cycle starts a new lattice. The probe instead presses 8 mm into
// the top and comes back out. A keyframe script (JSON text).
std::string cycleScript(const core::TriangleMesh& mesh, double seconds, haptics::ToolMode tool);

// The newest grasp the loop's builder has handed over, for a SurfaceFollower on its own thread.
core::FollowedGrasp newestGrasp(const haptics::ServoLoop& loop);

// The render side as a busy renderer has it: the one SurfaceFollower on its own thread, moving
// the surface as fast as it can from the newest lattice state (Coons interpolation) until it
// is stopped; its updates() count the surface updates.
std::unique_ptr<core::SurfaceFollower> startBusyRenderer(haptics::ServoLoop& loop,
                                                         const core::TriangleMesh& mesh);

}  // namespace palpa::app::bench
