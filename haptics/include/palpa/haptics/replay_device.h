#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "palpa/haptics/device.h"
#include "palpa/haptics/servo_sample.h"
#include "palpa/haptics/tool_machine.h"

namespace palpa::haptics {

// Plays back the stylus of a recorded session, one sample per read(): the pose, buttons, the
// jaws' grip (for a recording without one, the jaws of its time: see replayTools) and the
// device's clock as recorded, with the velocity the recording implies. Through a servo loop whose
// tools hand each build over on its recorded tick (ToolSettings::handoverTicks, from handoverTicks
// below) the same build reproduces the recorded forces exactly, of a live session too. The wrenches
// it is sent are kept, to compare with the recording.
class ReplayDevice final : public Device {
 public:
  ReplayDevice(std::vector<ServoSample> samples, DeviceInfo info);

  const DeviceInfo& info() const noexcept override { return m_info; }
  bool read(DeviceState& out) noexcept override;
  void setWrench(const core::Wrench& wrench) noexcept override { m_lastWrench = wrench; }

  bool finished() const noexcept { return m_next >= m_samples.size(); }
  std::size_t played() const noexcept { return m_next; }  // samples read so far
  const core::Wrench& lastWrench() const noexcept { return m_lastWrench; }

 private:
  std::vector<ServoSample> m_samples;
  DeviceInfo m_info;
  std::size_t m_next = 0;
  bool m_recordsGrip = false;  // recordsGrip(m_samples): the jaws replay the recorded grip
  core::Wrench m_lastWrench;
};

// Whether a recording carries its jaws' grip: some sample with a finite, positive grip_mN.
// Sessions recorded before the jaws (schema < 4) carry none: their grip_mN is NULL, read as
// NaN (or 0 in a session written without it); a replay of one records an infinite grip.
bool recordsGrip(std::span<const ServoSample> samples) noexcept;

// The tools to replay a recording with: the one place that decides how its jaws replay. A
// recording with its grip replays with `tools` as they are, the ReplayDevice giving the
// recorded grip, so that its slips, crushes and tears happen on their ticks. One without
// (recordsGrip false) replays with the jaws of its time, which held with an infinite grip and
// never slipped, crushed or tore, so that its replay and its score stay what they were: an
// infinite set grip (nothing slips out of it), crush and tear off. The ReplayDevice then
// closes the jaws at once with the button and opens them to 0 mN.
ToolSettings replayTools(ToolSettings tools, std::span<const ServoSample> samples);

// The ticks on which a recorded session's builds reached the tools: the indices of its samples
// with kBuildHandedOver, ascending, for ToolSettings::handoverTicks. Empty for a recording
// without the bit (made before it was recorded): its replay then builds inline.
std::vector<std::uint64_t> handoverTicks(std::span<const ServoSample> samples);

// The hands a recording has samples of (1 for a one-handed session), and one hand's samples in
// tick order: what a two-handed session's replay gives each hand's ReplayDevice.
int handCount(std::span<const ServoSample> samples) noexcept;
std::vector<ServoSample> handSamples(std::span<const ServoSample> samples, int hand);

}  // namespace palpa::haptics
