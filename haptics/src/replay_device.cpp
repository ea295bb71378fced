#include "palpa/haptics/replay_device.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace palpa::haptics {
namespace {

Eigen::Vector3d tipOf(const ServoSample& s) {
  return Eigen::Vector3d(s.position_mm[0], s.position_mm[1], s.position_mm[2]);
}

}  // namespace

ReplayDevice::ReplayDevice(std::vector<ServoSample> samples, DeviceInfo info)
    : m_samples(std::move(samples)),
      m_info(std::move(info)),
      m_recordsGrip(recordsGrip(m_samples)) {}

bool recordsGrip(std::span<const ServoSample> samples) noexcept {
  return std::any_of(samples.begin(), samples.end(), [](const ServoSample& s) {
    return std::isfinite(s.grip_mN) && s.grip_mN > 0.0;
  });
}

ToolSettings replayTools(ToolSettings tools, std::span<const ServoSample> samples) {
  if (recordsGrip(samples)) return tools;
  tools.gripForce_mN = std::numeric_limits<double>::infinity();
  // Off as the tools read them (a threshold of 0): an infinite grip's jaw pressure would
  // crush at once, and the strain at the grip was never checked.
  tools.grasp.jaws.crush_kPa = 0.0;
  tools.grasp.jaws.tearStrain = 0.0;
  return tools;
}

std::vector<std::uint64_t> handoverTicks(std::span<const ServoSample> samples) {
  std::vector<std::uint64_t> ticks;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if ((samples[k].toolEvents & kBuildHandedOver) != 0) ticks.push_back(k);
  }
  return ticks;
}

bool ReplayDevice::read(DeviceState& out) noexcept {
  if (m_samples.empty()) return false;
  // Past the end the stylus stays where the recording left it.
  const std::size_t k = m_next < m_samples.size() ? m_next : m_samples.size() - 1;
  const ServoSample& s = m_samples[k];
  out.time_s = s.time_s;
  out.pose.position = tipOf(s);
  out.pose.orientation =
      Eigen::Quaterniond(s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3]);
  out.buttons = s.buttons;
  if (m_recordsGrip) {
    // The jaws as recorded: fully the recorded pinch force, so that slip, crush and tear
    // replay on their ticks.
    out.gripper = 1.0;
    out.grip_mN = s.grip_mN;
  } else {
    // The jaws of the recording's time (replayTools): shut with the button, at once, on the
    // tools' infinite set grip (grip_mN NaN: the tools' own); open, 0 mN, since 0 times that
    // infinite grip would be NaN.
    const bool shut = (s.buttons & 1u) != 0;
    out.gripper = shut ? 1.0 : 0.0;
    out.grip_mN = shut ? std::numeric_limits<double>::quiet_NaN() : 0.0;
  }
  const double dt = k > 0 ? s.time_s - m_samples[k - 1].time_s : 0.0;
  out.velocity_mmps = dt > 0.0 ? Eigen::Vector3d((tipOf(s) - tipOf(m_samples[k - 1])) / dt)
                               : Eigen::Vector3d::Zero();
  if (m_next < m_samples.size()) ++m_next;
  return true;
}

int handCount(std::span<const ServoSample> samples) noexcept {
  int hands = 1;
  for (const ServoSample& s : samples) hands = std::max(hands, static_cast<int>(s.hand) + 1);
  return hands;
}

std::vector<ServoSample> handSamples(std::span<const ServoSample> samples, int hand) {
  std::vector<ServoSample> out;
  for (const ServoSample& s : samples) {
    if (s.hand == hand) out.push_back(s);
  }
  return out;
}

}  // namespace palpa::haptics
