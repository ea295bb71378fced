#include "palpa/haptics/scripted_device.h"

namespace palpa::haptics {

ScriptedDevice::ScriptedDevice(Trajectory trajectory, DeviceInfo info, double dt_s)
    : m_trajectory(std::move(trajectory)), m_info(std::move(info)), m_dt(dt_s) {
  m_lastPosition = m_trajectory.sample(m_trajectory.startTime()).pose.position;
}

bool ScriptedDevice::read(DeviceState& out) noexcept {
  const double t = m_trajectory.startTime() + static_cast<double>(m_tick) * m_dt;
  const TrajectorySample s = m_trajectory.sample(t);
  out.time_s = t;
  out.pose = s.pose;
  out.velocity_mmps = m_tick == 0 ? Eigen::Vector3d::Zero()
                                  : Eigen::Vector3d((s.pose.position - m_lastPosition) / m_dt);
  out.buttons = s.button ? 1u : 0u;
  out.grip_mN = 1e3 * s.grip_N;  // NaN stays NaN: the tool's own grip
  m_lastPosition = s.pose.position;
  ++m_tick;
  return true;
}

}  // namespace palpa::haptics
