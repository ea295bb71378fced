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

// A bit and its name.
struct EventName {
  std::uint32_t bit;
  const char* name;
};

// Every tool event, once: X(enumerator, bit, name, recorded). The name is what the session's
// events and the dumps call it; `recorded` says whether the recorder writes a session event for
// it (a bit that is set most ticks, or that another event already tells, is not). Adding an
// event is one line here.
#define PALPA_TOOL_EVENTS(X)                                                                   \
  X(kGraspStarted, 0, "grasp_start", true)                                                     \
  X(kGraspEnded, 1, "grasp_end", true)                                                         \
  /* the button closed with no surface within the capture distance */                          \
  X(kGraspMissed, 2, "grasp_missed", true)                                                     \
  X(kBuildFailed, 3, "build_failed", false) /* the region held no usable lattice */            \
  X(kContactStarted, 4, "contact_start", true)                                                 \
  X(kContactEnded, 5, "contact_end", true)                                                     \
  X(kLatticeDropped, 6, "lattice_dropped", false) /* relaxed to rest and freed */              \
  X(kDeviceUnread, 7, "device_unread", false)     /* the device gave no new state this tick */ \
  /* a lattice build's result reached the tools this tick: beside the loop 1-5 ticks after */  \
  /* the request, inline the tick that asked for it; a replay hands each build over on its */  \
  /* recorded tick (haptics::handoverTicks) */                                                 \
  X(kBuildHandedOver, 8, "build_handed_over", false)                                           \
  /* the tissue slid out of the jaws: the pull along the jaw plane beat their friction */      \
  X(kSlipped, 9, "slip", true)                                                                 \
  /* the jaws' pressure (grip over footprint area) passed the tissue's crush threshold */      \
  X(kCrushed, 10, "crush", true)                                                               \
  /* the strain at the grip passed the tissue's tear threshold: the grasp lets go */           \
  X(kTorn, 11, "tear", true)

// What happened in one tick, as bits.
enum ToolEvent : std::uint32_t {
#define PALPA_TOOL_EVENT_BIT(id, bit, name, recorded) id = 1u << (bit),
  PALPA_TOOL_EVENTS(PALPA_TOOL_EVENT_BIT)
#undef PALPA_TOOL_EVENT_BIT
};

const char* toolStateName(ToolState state) noexcept;

// Every safety event, once: X(enumerator, bit, name), the name as reports and the session's
// events give it.
#define PALPA_SAFETY_EVENTS(X)                                                       \
  X(kClamped, 0, "clamped") /* the force exceeded the current clamp */               \
  /* the clamp is below peak because of sustained load */                            \
  X(kSustainedLoad, 1, "sustained_load")                                             \
  /* the force changed faster than maxForceStep allows */                            \
  X(kRateLimited, 2, "rate_limited")                                                 \
  X(kBadPose, 3, "bad_pose")                /* a NaN or infinite pose: zero force */ \
  X(kOutOfWorkspace, 4, "out_of_workspace") /* zero force */                         \
  /* the simulation gave a non-finite wrench: zero force */                          \
  X(kBadWrench, 5, "bad_wrench")                                                     \
  X(kWatchdog, 6, "watchdog") /* the simulation missed ticks: the force fades out */ \
  X(kTorqueClamped, 7, "torque_clamped")

// What the force safety did in one tick, as bits.
enum SafetyEvent : std::uint32_t {
#define PALPA_SAFETY_EVENT_BIT(id, bit, name) id = 1u << (bit),
  PALPA_SAFETY_EVENTS(PALPA_SAFETY_EVENT_BIT)
#undef PALPA_SAFETY_EVENT_BIT
};

// The names of the bits, in bit order.
inline constexpr EventName kToolEventNames[] = {
#define PALPA_TOOL_EVENT_NAME(id, bit, name, recorded) {id, name},
    PALPA_TOOL_EVENTS(PALPA_TOOL_EVENT_NAME)
#undef PALPA_TOOL_EVENT_NAME
};
inline constexpr EventName kSafetyEventNames[] = {
#define PALPA_SAFETY_EVENT_NAME(id, bit, name) {id, name},
    PALPA_SAFETY_EVENTS(PALPA_SAFETY_EVENT_NAME)
#undef PALPA_SAFETY_EVENT_NAME
};

// The tool events the recorder writes as session events.
inline constexpr std::uint32_t kRecordedToolEvents = 0u
#define PALPA_TOOL_EVENT_RECORDED(id, bit, name, recorded) | ((recorded) ? id : 0u)
    PALPA_TOOL_EVENTS(PALPA_TOOL_EVENT_RECORDED)
#undef PALPA_TOOL_EVENT_RECORDED
    ;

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
  // The solver's CG iterations this tick (core::Grasp::lastStep): a stutter in busy_us shows
  // here when the solver was what took the time. 0 without a lattice.
  std::uint32_t cgIterations = 0;
  // The jaws' pinch force [mN]: 0 open, the grip's set value once closed (ramped in between).
  double grip_mN = 0.0;
  // Where the tool meets the tissue [mm]: the jaws' footprint centre as held, the probe's
  // proxy while probing, else the tip.
  double contact_mm[3] = {};
  // The damage done this tick: the crush pressure or the tear strain over its threshold (>= 1
  // on the tick a kCrushed or kTorn event is set), else 0.
  double damage = 0.0;
  // Which hand's tool the sample is of: 0 the left (a one-handed session's only), 1 the right.
  // A two-handed loop records both hands' samples of a tick, the left first.
  std::uint8_t hand = 0;
};

// The hands a servo loop can run (ServoSample::hand).
inline constexpr int kMaxHands = 2;

// The tool holds or touches the tissue.
inline bool inContact(const ServoSample& s) noexcept {
  return s.tool == ToolState::Grasping || s.tool == ToolState::Probing;
}

// Whether `s` starts a contact after `previous` (null: nothing before): a touch, or a grasp on
// a lattice that is not the last sample's. A probe's contact goes on across its lattices'
// handovers (the penalty's to the first lattice, and each one built further along as the
// contact slides), which change the sample's graspId.
inline bool startsContact(const ServoSample* previous, const ServoSample& s) noexcept {
  if (!inContact(s)) return false;
  if (previous == nullptr || !inContact(*previous) || previous->tool != s.tool) return true;
  return s.tool == ToolState::Grasping && previous->graspId != s.graspId;
}

}  // namespace palpa::core
