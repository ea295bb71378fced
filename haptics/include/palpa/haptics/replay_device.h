#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "palpa/haptics/device.h"
#include "palpa/haptics/servo_sample.h"

namespace palpa::haptics {

// Plays back the stylus of a recorded session, one sample per read(): the pose, buttons, the
// jaws' grip (when the recording has one: sessions before schema 4 do not, and their replay
// ramps the tool's own) and the device's clock as recorded, with the velocity the recording
// implies. Through a servo loop whose tools hand each build over on its recorded tick
// (ToolSettings::handoverTicks, from handoverTicks below) the same build reproduces the recorded
// forces exactly, of a live session too. The wrenches it is sent are kept, to compare with the
// recording.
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
  bool m_recordedGrip = false;  // some sample has a grip: the jaws replay it
  core::Wrench m_lastWrench;
};

// The ticks on which a recorded session's builds reached the tools: the indices of its samples
// with kBuildHandedOver, ascending, for ToolSettings::handoverTicks. Empty for a recording
// without the bit (made before it was recorded): its replay then builds inline.
std::vector<std::uint64_t> handoverTicks(std::span<const ServoSample> samples);

// The hands a recording has samples of (1 for a one-handed session), and one hand's samples in
// tick order: what a two-handed session's replay gives each hand's ReplayDevice.
int handCount(std::span<const ServoSample> samples) noexcept;
std::vector<ServoSample> handSamples(std::span<const ServoSample> samples, int hand);

}  // namespace palpa::haptics
