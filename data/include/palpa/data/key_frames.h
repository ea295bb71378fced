#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"

namespace palpa::data {

// One moment of a run worth a picture, by sample index.
struct KeyFrame {
  std::string name;  // rest, pulled (or pressed), twisted, peak_force, slip, bruise, end
  std::uint64_t tick = 0;
};
// rest: the first sample; pulled: where the tip first comes within 1% of its largest
// distance from where the grasp (or contact) started, if over 2 mm (pressed for a probe);
// twisted: likewise for the turn from the grasp's orientation, if over 5 degrees;
// peak_force: the largest force in the tissue; slip: the first slip (kSlipped), if any;
// bruise: the first crush or tear (kCrushed, kTorn), if any; end: the last sample.
std::vector<KeyFrame> chooseKeyFrames(std::span<const core::ServoSample> samples);

}  // namespace palpa::data
