#pragma once

#include <cstdint>

namespace palpa::core {

// What the tool is doing.
enum class ToolState : std::uint8_t {
  Free,      // nothing touched: zero force
  Building,  // a lattice is being built beside the loop: zero force until it is handed over
  Grasping,  // the button holds the tissue
  Probing,   // the tip pushes the surface, without the button
  Relaxing,  // let go: the lattice settles back to rest and is then dropped
};

// What happened in one tick, as bits.
enum ToolEvent : std::uint32_t {
  kGraspStarted = 1u << 0,
  kGraspEnded = 1u << 1,
  kGraspMissed = 1u << 2,  // the button closed with no surface within the capture distance
  kBuildFailed = 1u << 3,  // the region held no usable lattice
  kContactStarted = 1u << 4,
  kContactEnded = 1u << 5,
  kLatticeDropped = 1u << 6,  // relaxed to rest and freed
  kDeviceUnread = 1u << 7,    // the device gave no new state this tick
  // A lattice build's result reached the tools this tick: beside the loop, the tick it was
  // handed over (1-5 ticks after the request); inline, the tick that asked for it. A replay
  // hands each build over on its recorded tick (haptics::handoverTicks).
  kBuildHandedOver = 1u << 8,
};

const char* toolStateName(ToolState state) noexcept;

struct EventName {
  std::uint32_t bit;
  const char* name;
};

// What the force safety did in one tick, as bits.
enum SafetyEvent : std::uint32_t {
  kClamped = 1u << 0,         // the force exceeded the current clamp
  kSustainedLoad = 1u << 1,   // the clamp is below peak because of sustained load
  kRateLimited = 1u << 2,     // the force changed faster than maxForceStep allows
  kBadPose = 1u << 3,         // a NaN or infinite pose: zero force
  kOutOfWorkspace = 1u << 4,  // zero force
  kBadWrench = 1u << 5,       // the simulation gave a non-finite wrench: zero force
  kWatchdog = 1u << 6,        // the simulation missed ticks: the force fades out
  kTorqueClamped = 1u << 7,
};

// The safety bits' names, as reports and the session's events give them.
inline constexpr EventName kSafetyEventNames[] = {
    {kClamped, "clamped"},   {kSustainedLoad, "sustained_load"},    {kRateLimited, "rate_limited"},
    {kBadPose, "bad_pose"},  {kOutOfWorkspace, "out_of_workspace"}, {kBadWrench, "bad_wrench"},
    {kWatchdog, "watchdog"}, {kTorqueClamped, "torque_clamped"}};

// One servo tick as the recorder gets it: plain data, copied through the ring from the servo
// loop (haptics) to the session store (data). Force and torque
// are what was rendered (after safety); the simulation's own are beside them.
struct ServoSample {
  std::uint64_t tick = 0;
  double time_s = 0.0;                   // the device's clock
  double position_mm[3] = {};            // tip
  double orientation[4] = {1, 0, 0, 0};  // w, x, y, z
  std::uint32_t buttons = 0;
  double force_mN[3] = {};
  double torque_mNmm[3] = {};
  double simForce_mN[3] = {};
  double simTorque_mNmm[3] = {};
  ToolState tool = ToolState::Free;
  std::uint32_t toolEvents = 0;    // ToolEvent bits
  std::uint32_t safetyEvents = 0;  // SafetyEvent bits
  float period_us = 0.0f;          // since the previous tick started
  float busy_us = 0.0f;            // this tick's own work
  std::uint64_t graspId = 0;       // which lattice; 0: none
  double maxStrain = 0.0;          // the tissue's strain at the grip (core::Grasp::gripStrain)
};

}  // namespace palpa::core
