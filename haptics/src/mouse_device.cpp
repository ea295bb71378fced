#include "palpa/haptics/mouse_device.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace palpa::haptics {
namespace {

// A remainder this small is the rounding of the steps before, not motion still to make: the
// tip lands on the target instead of taking one more read for a step of a few ulps.
constexpr double kLand_mm = 1e-12;
constexpr double kLand_rad = 1e-12;
// No workspace is a kilometre across, let alone this: a target kept within it keeps the step
// arithmetic (differences, norms) finite.
constexpr double kMaxReach_mm = 1e9;

}  // namespace

MouseDevice::MouseDevice(const Eigen::Vector3d& start_mm, DeviceInfo info, double period_s)
    : m_info(std::move(info)), m_period_s(period_s) {
  if (!start_mm.allFinite() || start_mm.cwiseAbs().maxCoeff() > kMaxReach_mm) {
    throw std::invalid_argument("mouse device: the start must be finite and within 1e9 mm");
  }
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("mouse device: the period must be positive and finite");
  }
  m_target.position = start_mm;
  m_pose.position = start_mm;
  m_goal.position = start_mm;
  // Set-up, before either thread uses the buffer: every slot starts at the start, so that
  // whichever slot the first take() lands on holds a valid pose.
  for (int i = 0; i < 3; ++i) m_targets.slot(i) = m_goal;
}

void MouseDevice::moveBy(const Eigen::Vector3d& delta_mm) noexcept {
  if (!delta_mm.allFinite()) return;
  const Eigen::Vector3d moved = m_target.position + delta_mm;
  if (!moved.allFinite() || moved.cwiseAbs().maxCoeff() > kMaxReach_mm) return;
  m_target.position = moved;
  publish();
}

void MouseDevice::twistBy(const Eigen::Vector3d& axis, double angle_rad) noexcept {
  if (!axis.allFinite() || !std::isfinite(angle_rad)) return;
  const double length = axis.norm();
  if (!(length > 0.0) || !std::isfinite(length)) return;  // no direction to turn about
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(angle_rad, axis / length));
  // A world axis: the turn comes after the body-to-world orientation. Renormalised so that
  // thousands of small twists do not drift off the unit sphere.
  m_target.orientation = (turn * m_target.orientation).normalized();
  publish();
}

void MouseDevice::setGrasp(bool pressed) noexcept {
  m_grasp = pressed;
  publish();
}

void MouseDevice::publish() noexcept {
  Target& back = m_targets.back();
  back.position = m_target.position;
  back.orientation = m_target.orientation;
  back.buttons = m_grasp ? 1u : 0u;
  m_targets.publish();
}

bool MouseDevice::read(DeviceState& out) noexcept {
  if (m_targets.take()) m_goal = m_targets.front();

  const Eigen::Vector3d before = m_pose.position;
  const Eigen::Vector3d toGoal = m_goal.position - m_pose.position;
  const double distance = toGoal.norm();
  const double maxStep_mm = kMaxSpeed_mmps * m_period_s;
  if (distance <= maxStep_mm + kLand_mm) {
    m_pose.position = m_goal.position;
  } else {
    m_pose.position += (maxStep_mm / distance) * toGoal;
  }

  const double angle = m_pose.orientation.angularDistance(m_goal.orientation);
  const double maxTurn_rad = kMaxAngularSpeed_radps * m_period_s;
  if (angle <= maxTurn_rad + kLand_rad) {
    m_pose.orientation = m_goal.orientation;
  } else {
    m_pose.orientation =
        m_pose.orientation.slerp(maxTurn_rad / angle, m_goal.orientation).normalized();
  }

  out.time_s = static_cast<double>(m_reads) * m_period_s;
  out.pose = m_pose;
  out.velocity_mmps = (m_pose.position - before) / m_period_s;
  out.buttons = m_goal.buttons;
  ++m_reads;
  return true;
}

void MouseDevice::setWrench(const core::Wrench& wrench) noexcept {
  for (int i = 0; i < 3; ++i) {
    m_force[i].store(wrench.force[i], std::memory_order_relaxed);
    m_torque[i].store(wrench.torque[i], std::memory_order_relaxed);
  }
}

core::Wrench MouseDevice::lastWrench() const noexcept {
  core::Wrench w;
  for (int i = 0; i < 3; ++i) {
    w.force[i] = m_force[i].load(std::memory_order_relaxed);
    w.torque[i] = m_torque[i].load(std::memory_order_relaxed);
  }
  return w;
}

}  // namespace palpa::haptics
