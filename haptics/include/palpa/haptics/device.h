#pragma once

#include <cstdint>
#include <limits>

#include "palpa/core/pose.h"
#include "palpa/haptics/device_info.h"

namespace palpa::haptics {

// One reading of the stylus, in Palpa's units.
struct DeviceState {
  double time_s = 0.0;
  core::Pose pose;                                          // [mm], body to world
  Eigen::Vector3d velocity_mmps = Eigen::Vector3d::Zero();  // [mm/s]
  std::uint32_t buttons = 0;                                // bit 0: the grasp button
  // A gripper's or analogue button's reading, 0 open to 1 closed; NaN: the device has none (a
  // PHANToM's or the mouse's binary button), and the tool ramps its grip with the button.
  double gripper = std::numeric_limits<double>::quiet_NaN();
  // The pinch force the device asks for [mN] (a script's grip_N), in place of the tool's set
  // grip; NaN: the tool's.
  double grip_mN = std::numeric_limits<double>::quiet_NaN();
  bool grasp() const { return (buttons & 1u) != 0; }
};

// One servo tick, called by a device that owns the servo clock. Must not allocate or block.
using ServoTick = void (*)(void* context) noexcept;

// A haptic device as the servo loop sees it. read() and setWrench() run on the servo thread
// once per tick: they must not allocate, lock or block. A backend converts units at its edge.
class Device {
 public:
  virtual ~Device() = default;
  // A device whose driver runs its own servo thread (OpenHaptics' scheduler) calls `tick` once
  // per frame, between taking the frame's state and sending its force, and returns true; the
  // others return false and the loop runs its own 1 kHz thread.
  virtual bool startServo(ServoTick /*tick*/, void* /*context*/) { return false; }
  virtual void stopServo() noexcept {}
  virtual const DeviceInfo& info() const noexcept = 0;
  // The newest state; false when the device could not be read (the loop then renders zero).
  virtual bool read(DeviceState& out) noexcept = 0;
  // Force [mN] and, where the device renders it, torque [mN*mm].
  virtual void setWrench(const core::Wrench& wrench) noexcept = 0;
};

}  // namespace palpa::haptics
