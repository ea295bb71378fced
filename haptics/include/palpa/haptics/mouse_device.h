#pragma once

#include <atomic>
#include <cstdint>

#include "palpa/core/pose.h"
#include "palpa/core/triple_buffer.h"
#include "palpa/haptics/device.h"

namespace palpa::haptics {

// A device for when there is no haptic arm: the UI thread moves a target pose with the mouse
// and keyboard, and the servo thread reads a tip that follows it. Mouse events jump several mm
// at once, which a lattice stepped at 1 kHz would feel as a blow, so each read() moves the tip
// towards the newest target by at most kMaxSpeed_mmps * period and turns it by at most
// kMaxAngularSpeed_radps * period (along the slerp): the loop sees a smooth hand. The button
// acts at once, wherever the tip has got to.
//
// The UI hands its target over through a triple buffer (the UI the one producer, the servo
// thread the one consumer), so neither side waits, locks or allocates. The device renders
// nothing; the wrench it is sent is kept for the UI to show.
class MouseDevice final : public Device {
 public:
  // start_mm: the tip's initial position [mm] (world). period_s: the servo period the reads
  // come at [s]. Throws std::invalid_argument for a start that is not finite (or beyond 1e9 mm)
  // or a period that is not positive and finite.
  explicit MouseDevice(const Eigen::Vector3d& start_mm, DeviceInfo info = touchDevice(),
                       double period_s = 1e-3);

  // UI thread only (one writer). Non-finite input is ignored, and so is a move that would take
  // the target beyond 1e9 mm of the origin (where the step arithmetic would overflow).
  void moveBy(const Eigen::Vector3d& delta_mm) noexcept;  // world frame
  // About a world axis through the tip (its length does not matter; a zero axis is ignored).
  void twistBy(const Eigen::Vector3d& axis, double angle_rad) noexcept;
  void setGrasp(bool pressed) noexcept;
  core::Pose target() const noexcept { return m_target; }  // the UI's own copy of the target
  bool graspPressed() const noexcept { return m_grasp; }

  // Device (servo thread). read() reports time_s = (reads before this one) * period_s and
  // the velocity of this read's step; it never fails.
  const DeviceInfo& info() const noexcept override { return m_info; }
  bool read(DeviceState& out) noexcept override;
  void setWrench(const core::Wrench& wrench) noexcept override;

  // Any thread: the wrench the loop last sent [mN], [mN*mm]. Each component is atomic on its
  // own, so a read racing a tick may mix two ticks' components: good enough for a display.
  core::Wrench lastWrench() const noexcept;

  static constexpr double kMaxSpeed_mmps = 200.0;  // the tip approaches the target no faster
  static constexpr double kMaxAngularSpeed_radps = 3.0;

 private:
  // What crosses from the UI to the servo thread: copied whole, so never torn.
  struct Target {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
    std::uint32_t buttons = 0;
  };

  void publish() noexcept;  // UI: hands the current target to the servo thread

  DeviceInfo m_info;
  double m_period_s;
  // The UI thread's.
  core::Pose m_target;
  bool m_grasp = false;
  core::TripleBuffer<Target> m_targets;
  // The servo thread's.
  Target m_goal;
  core::Pose m_pose;
  std::uint64_t m_reads = 0;
  // Written by the servo thread, read by any.
  std::atomic<double> m_force[3];
  std::atomic<double> m_torque[3];
};

}  // namespace palpa::haptics
