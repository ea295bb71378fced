#pragma once

#include <optional>
#include <string>

#include "palpa/haptics/trajectory.h"

namespace palpa::haptics {

// A scripted session as keyframes, in JSON: what an instructor writes instead of a CSV.
//
//   {"start": {"position_mm": [0, 0, 80], "orientation_wxyz": [1, 0, 0, 0]},
//    "steps": [
//      {"grasp_at_mm": [0, 0, 46], "approach_s": 0.2},   move there, then close the grasp
//      {"move_mm": [0, 0, 20], "over_s": 1.0},            straight line, relative
//      {"twist_deg": 45, "axis": [0, 0, 1], "over_s": 0.5},  about the tip, world axis
//      {"hold_s": 0.5},
//      {"grip_N": 3},                                     the jaws' pinch force from now on
//      {"grip_N": 12, "over_s": 1.0},                     or ramped to it, linearly
//      {"release": true},
//      {"hold_s": 0.5}]}
//
// It becomes a Trajectory whose rows are the keyframes (twists split into turns of at most
// 90 degrees so that the slerp between rows goes the scripted way), sampled at 1 kHz like the
// CSV. A grip_N may also ride on any other step, setting the grip from the step's start;
// without any the tool's own grip applies. Throws palpa::LoadError naming the file, and the line of
// a JSON syntax error or the step and field that are wrong.
Trajectory loadKeyframeScript(const std::string& path);
Trajectory parseKeyframeScript(const std::string& text, const std::string& name);

// A two-handed script: {"left": {"start": ..., "steps": [...]}, "right": {...}}, each hand a
// keyframe script as above on the same clock (both start at t = 0; the shorter holds its last
// pose). A one-handed script (no "left" or "right") is the left hand's alone. Errors name the
// file, the hand and the step.
struct HandScripts {
  Trajectory left;
  std::optional<Trajectory> right;  // absent: a one-handed script
};
HandScripts loadHandScripts(const std::string& path);
HandScripts parseHandScripts(const std::string& text, const std::string& name);

}  // namespace palpa::haptics
