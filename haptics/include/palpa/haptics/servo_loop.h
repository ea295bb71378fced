#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/spsc_ring.h"
#include "palpa/core/triple_buffer.h"
#include "palpa/haptics/damage_log.h"
#include "palpa/haptics/device.h"
#include "palpa/haptics/force_safety.h"
#include "palpa/haptics/period_stats.h"
#include "palpa/haptics/servo_sample.h"
#include "palpa/haptics/tool_machine.h"

namespace palpa::haptics {

struct ServoSettings {
  double period_s = 1e-3;              // 1 kHz
  bool realtimePriority = true;        // try SCHED_FIFO; fall back quietly when not permitted
  int priority = 80;                   // SCHED_FIFO priority when permitted
  std::size_t ringCapacity = 1 << 16;  // samples: 65 s at 1 kHz before a stalled recorder loses any
  // Where the device's origin sits in the scene [mm]: the workspace safety checks is the
  // device's, moved there.
  Eigen::Vector3d deviceOrigin_mm = Eigen::Vector3d::Zero();
};

struct ServoStats {
  std::uint64_t ticks = 0;
  std::uint64_t missedTicks = 0;    // deadlines passed while the loop was late
  std::uint64_t ringOverflows = 0;  // samples the recorder was too slow to take
  std::uint64_t unreadTicks = 0;    // the device gave no state
  bool realtimePriority = false;    // SCHED_FIFO was granted
  bool deviceClock = false;         // the device's own scheduler drives the ticks
  PeriodSummary period;             // between tick starts
  PeriodSummary busy;               // a tick's own work
};

// The haptic servo loop: each tick reads the device, runs the tools, steps the lattice,
// filters the wrench through safety and sends it, then publishes the lattice state and its
// newest sample to the render side (triple buffers) and the sample to the recorder (ring).
// None of the hand-offs can block: a full ring drops the sample and counts it. tick()
// allocates nothing, takes no lock and logs nothing.
//
// Two hands share one lattice: when a hand closes its jaws while the other hand grasps with
// its jaws (on one organ the tissue model's graded lattice covers it all, so any two grips
// overlap), its jaws join the other's lattice as a second grip (core::SecondGrip) instead of
// building a lattice of their own. Both grips then act in one solve, and each hand's wrench
// is its own bond's: each feels what the other does to the tissue. The joined hand's tools
// sit out while it holds; it lets go when its button opens, or when the lattice's own hand
// lets go (the lattice relaxes without it). The second grip is embedded on the tick that
// joins, in room the lattice made for it when it was built: joining allocates nothing either.
//
// start() runs the ticks on the device's own servo clock when it has one, else on a thread of
// its own that sleeps to absolute deadlines (clock_nanosleep, TIMER_ABSTIME) so that the
// period does not drift; a deadline already passed is counted as missed and skipped, never
// caught up in a burst. Without start(), tick() may be called directly (offline runs).
class ServoLoop {
 public:
  // Throws std::invalid_argument for a period outside 10 us .. 1 s. The probe's wall
  // stiffness is capped at 60% of the device's maximum stiffness, and the grasps' solver
  // steps by period_s (the tools' own solver time step is overridden).
  ServoLoop(Device& device, const core::MeshBvh& bvh, const ToolSettings& tools,
            const ServoSettings& settings = {});
  // Two hands, each with its own device, tools and safety, run in the same tick: the left
  // first, then the right; each tick pushes the left's sample, then the right's (hand 1). When
  // both hands' tools hold lattices, the render side gets the left's. The loop runs on the
  // left device's servo clock when it has one.
  ServoLoop(Device& left, Device& right, const core::MeshBvh& bvh, const ToolSettings& leftTools,
            const ToolSettings& rightTools, const ServoSettings& settings = {});
  ~ServoLoop();
  ServoLoop(const ServoLoop&) = delete;
  ServoLoop& operator=(const ServoLoop&) = delete;

  void start();
  void stop() noexcept;
  bool running() const noexcept { return m_running.load(std::memory_order_acquire); }

  void tick() noexcept;

  // The recorder's side of the sample ring.
  core::SpscRing<ServoSample>& samples() noexcept { return m_samples; }
  // The render side's lattice state; slots hold the largest lattice the settings can build.
  core::TripleBuffer<core::LatticeSnapshot>& lattice() noexcept { return m_lattice; }
  // The render side's newest sample of a hand (for its tool, force arrow and HUD): take(), then
  // front(). Every tick publishes each hand's sample it pushes into the ring, whether or not
  // the ring had room for it; a hand the loop does not have publishes none.
  core::TripleBuffer<core::ServoSample>& latestSample(int hand = 0) noexcept {
    return m_latestSample[hand];
  }
  // Any thread: every crush and tear so far (the bruises), none missed between frames.
  const DamageLog& damage() const noexcept { return m_damage; }
  // Render side: the lattice and marked triangles of the newest grasp (takes a lock).
  std::shared_ptr<const GraspModel> latestModel() const {
    return m_hands[0]->tools.builder().latestModel();
  }

  // Any thread after start() has returned; exact after stop().
  ServoStats stats() const;
  // The servo thread's own: read them only while the loop is stopped, or from the tick.
  // Hand 0 is the left (a one-handed loop's only), 1 the right.
  int handCount() const noexcept { return m_handCount; }
  const ToolMachine& tools(int hand = 0) const noexcept { return m_hands[hand]->tools; }
  ToolMachine& tools(int hand = 0) noexcept { return m_hands[hand]->tools; }
  const ForceSafety& safety(int hand = 0) const noexcept { return m_hands[hand]->safety; }
  std::uint64_t tickCount() const noexcept { return m_ticks.load(std::memory_order_relaxed); }

 private:
  // One hand: its device, tools and safety, and what this tick read and rendered.
  struct Hand {
    Hand(Device& device, const core::MeshBvh& bvh, const ToolSettings& tools,
         const ServoSettings& settings);
    Device& device;
    ToolMachine tools;
    ForceSafety safety;
    DeviceState state;
    bool read = false;
    ToolOutput tool;
    SafetyOutput safe;
    // Joined to the other hand's lattice: its jaws are the lattice's second grip.
    bool joined = false;
    bool buttonWas = false;  // at the last tick, for the joining press
  };

  static void deviceTick(void* context) noexcept;
  void run();
  void allocateSnapshots(const ToolSettings& tools, const core::MeshBvh& bvh);
  // Runs the hand's tools on what its device read, and sends the filtered wrench.
  void act(Hand& hand, double dt) noexcept;
  // Two hands: a hand whose jaws close while the other holds a jaw grasp joins its lattice;
  // a joined hand lets go. Before the tools run, so that both grips are placed for the solve.
  void joinOrLeave(int hand) noexcept;
  // A joined hand after the solve: its bond's wrench, through its safety, to its device.
  void actJoined(Hand& hand, double dt) noexcept;
  // The hand's sample of this tick (busy_us and period_us are the tick's, set by tick()).
  void fillSample(const Hand& hand, int index, std::uint64_t tickIndex,
                  ServoSample& sample) const noexcept;

  ServoSettings m_settings;
  std::unique_ptr<Hand> m_hands[kMaxHands];
  int m_handCount = 1;
  core::SpscRing<ServoSample> m_samples;
  core::TripleBuffer<core::LatticeSnapshot> m_lattice;
  core::TripleBuffer<core::ServoSample> m_latestSample[kMaxHands];
  DamageLog m_damage;
  PeriodStats m_period;
  PeriodStats m_busy;
  std::uint64_t m_publishedGrasp = 0;
  std::int64_t m_lastStart_ns = -1;
  std::atomic<std::uint64_t> m_ticks{0};
  std::atomic<std::uint64_t> m_missed{0};
  std::atomic<std::uint64_t> m_unread{0};
  std::atomic<bool> m_running{false};
  std::atomic<bool> m_realtime{false};
  bool m_deviceClock = false;
  std::thread m_thread;
};

}  // namespace palpa::haptics
