// The key frames `palpa score --images` renders, chosen from the samples: rest, the pull, the
// peak force, the first slip and the first crush or tear, the end.
#include "palpa/data/key_frames.h"

#include <gtest/gtest.h>

#include <vector>

namespace palpa::data {
namespace {

using core::ServoSample;
using core::ToolState;

// A grasp at tick 10 on the sphere's top, pulled 0.05 mm a tick up to tick 90, let go there.
std::vector<ServoSample> pull() {
  std::vector<ServoSample> samples(100);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    ServoSample& s = samples[k];
    s.tick = k;
    s.time_s = 1e-3 * static_cast<double>(k);
    const bool held = k >= 10 && k <= 90;
    s.tool = held ? ToolState::Grasping : ToolState::Free;
    s.graspId = held ? 1 : 0;
    s.position_mm[2] = 45.0 + 0.05 * static_cast<double>(std::min<std::size_t>(k, 90) -
                                                         std::min<std::size_t>(k, 10));
    s.simForce_mN[2] = held ? 10.0 * static_cast<double>(k) : 0.0;
  }
  samples[10].toolEvents = core::kGraspStarted;
  samples[90].toolEvents = core::kGraspEnded;
  return samples;
}

std::vector<std::string> names(const std::vector<KeyFrame>& frames) {
  std::vector<std::string> out;
  for (const KeyFrame& f : frames) out.push_back(f.name);
  return out;
}

TEST(KeyFrames, ACarefulRunHasNoSlipNorBruise) {
  const std::vector<KeyFrame> frames = chooseKeyFrames(pull());
  EXPECT_EQ(names(frames), (std::vector<std::string>{"rest", "pulled", "peak_force", "end"}));
  EXPECT_EQ(frames[2].tick, 90u);
}

TEST(KeyFrames, TheFirstSlipAndTheFirstCrushOrTearGetAFrameEach) {
  std::vector<ServoSample> samples = pull();
  samples[30].toolEvents |= core::kSlipped;
  samples[35].toolEvents |= core::kSlipped;
  samples[50].toolEvents |= core::kCrushed;
  samples[50].damage = 1.2;
  samples[70].toolEvents |= core::kTorn;
  const std::vector<KeyFrame> frames = chooseKeyFrames(samples);
  ASSERT_EQ(names(frames),
            (std::vector<std::string>{"rest", "pulled", "peak_force", "slip", "bruise", "end"}));
  EXPECT_EQ(frames[3].tick, 30u);
  EXPECT_EQ(frames[4].tick, 50u);
  // A tear alone is a bruise too.
  samples[50].toolEvents = 0;
  EXPECT_EQ(chooseKeyFrames(samples)[4].tick, 70u);
}

}  // namespace
}  // namespace palpa::data
