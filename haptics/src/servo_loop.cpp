#include "palpa/haptics/servo_loop.h"

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <stdexcept>

namespace palpa::haptics {
namespace {

std::int64_t nowNs() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

timespec toTimespec(std::int64_t ns) noexcept {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  return ts;
}

void copy3(const Eigen::Vector3d& v, double* out) noexcept {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

// The snapshot slots are sized once for the largest lattice the settings can build.
int maxNodes(const core::GraspSettings& g, const core::MeshBvh& bvh) {
  return core::maxLatticeNodes(g, bvh.mesh().bounds());
}

// The probe's wall at no more than 60% of what the device can render stably, and the grasp's
// solver stepping by the loop's period, so that simulated time runs at the loop's rate
// whatever time step the grasp settings held.
ToolSettings fitToLoop(ToolSettings tools, const DeviceInfo& info, double period_s) {
  if (info.maxStiffness_mNpmm > 0.0) {
    tools.wallStiffness_mNpmm = std::min(tools.wallStiffness_mNpmm, 0.6 * info.maxStiffness_mNpmm);
  }
  tools.grasp.solver.timeStep_s = period_s;
  return tools;
}

const ServoSettings& checked(const ServoSettings& s) {
  if (!(s.period_s >= 1e-5 && s.period_s <= 1.0)) {
    throw std::invalid_argument("servo period must be between 10 us and 1 s");
  }
  return s;
}

SafetyLimits placedLimits(const DeviceInfo& info, const Eigen::Vector3d& origin_mm) {
  SafetyLimits limits = limitsFor(info);
  limits.workspace_mm.translate(origin_mm);
  return limits;
}

}  // namespace

ServoLoop::Hand::Hand(Device& d, const core::MeshBvh& bvh, const ToolSettings& t,
                      const ServoSettings& settings)
    : device(d),
      tools(bvh, fitToLoop(t, d.info(), settings.period_s)),
      safety(placedLimits(d.info(), settings.deviceOrigin_mm)) {}

ServoLoop::ServoLoop(Device& device, const core::MeshBvh& bvh, const ToolSettings& tools,
                     const ServoSettings& settings)
    : m_settings(checked(settings)), m_samples(settings.ringCapacity) {
  m_hands[0] = std::make_unique<Hand>(device, bvh, tools, m_settings);
  allocateSnapshots(tools, bvh);
}

ServoLoop::ServoLoop(Device& left, Device& right, const core::MeshBvh& bvh,
                     const ToolSettings& leftTools, const ToolSettings& rightTools,
                     const ServoSettings& settings)
    : m_settings(checked(settings)), m_handCount(2), m_samples(settings.ringCapacity) {
  m_hands[0] = std::make_unique<Hand>(left, bvh, leftTools, m_settings);
  m_hands[1] = std::make_unique<Hand>(right, bvh, rightTools, m_settings);
  allocateSnapshots(leftTools, bvh);
}

void ServoLoop::allocateSnapshots(const ToolSettings& tools, const core::MeshBvh& bvh) {
  for (int i = 0; i < 3; ++i) {
    m_lattice.slot(i).positions.setZero(3, maxNodes(tools.grasp, bvh));
  }
}

ServoLoop::~ServoLoop() {
  stop();
}

void ServoLoop::start() {
  if (m_running.exchange(true)) return;
  try {
    m_deviceClock = m_hands[0]->device.startServo(&ServoLoop::deviceTick, this);
    if (!m_deviceClock) m_thread = std::thread([this] { run(); });
  } catch (...) {
    m_running.store(false);
    throw;
  }
}

void ServoLoop::stop() noexcept {
  if (!m_running.exchange(false)) return;
  if (m_deviceClock) {
    m_hands[0]->device.stopServo();
  } else if (m_thread.joinable()) {
    m_thread.join();
  }
}

void ServoLoop::deviceTick(void* context) noexcept {
  static_cast<ServoLoop*>(context)->tick();
}

void ServoLoop::run() {
  if (m_settings.realtimePriority) {
    sched_param param{};
    param.sched_priority = m_settings.priority;
    // Needs CAP_SYS_NICE or an rtprio limit; without it the loop runs at normal priority.
    m_realtime.store(pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) == 0);
  }
  const std::int64_t period = static_cast<std::int64_t>(m_settings.period_s * 1e9);
  std::int64_t deadline = nowNs();
  while (m_running.load(std::memory_order_acquire)) {
    tick();
    deadline += period;
    const std::int64_t now = nowNs();
    if (now >= deadline + period) {
      // Late by whole periods: those ticks are lost, and the loop takes up the deadline still
      // ahead. A tick only a little late runs at once (the sleep returns immediately).
      const std::int64_t late = (now - deadline) / period;
      m_missed.fetch_add(static_cast<std::uint64_t>(late), std::memory_order_relaxed);
      deadline += late * period;
    }
    const timespec ts = toTimespec(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
}

void ServoLoop::act(Hand& hand, double dt) noexcept {
  hand.tool = hand.tools.update(hand.state);
  if (!hand.read) hand.tool.events |= kDeviceUnread;
  // A grasp may start with the tissue already stretched; a probe's force starts from zero.
  if ((hand.tool.events & kGraspStarted) != 0) hand.safety.startRamp();
  hand.safe =
      hand.safety.filter(hand.state.pose, hand.tool.wrench, hand.tool.fresh && hand.read, dt);
  hand.device.setWrench(hand.safe.wrench);
}

void ServoLoop::joinOrLeave(int index) noexcept {
  Hand& hand = *m_hands[index];
  ToolMachine& other = m_hands[1 - index]->tools;
  core::Grasp* shared = other.grasp();
  const bool held = other.state() == ToolState::Grasping && shared != nullptr;
  const bool button = hand.state.grasp() && hand.tools.settings().mode != ToolMode::Probe;
  hand.tool = ToolOutput{};
  if (hand.joined) {
    if (button && held && hand.read) {
      shared->placeSecondGrip(hand.state.pose);
      return;
    }
    // Let go, or the lattice's own hand did: the jaws leave the solve.
    if (shared != nullptr) shared->leaveSecondGrip();
    hand.joined = false;
    hand.tool.events |= kGraspEnded;
    return;
  }
  const ToolState own = hand.tools.state();
  const bool pressed = button && !hand.buttonWas;
  const core::Pose& tip = hand.state.pose;
  if (!pressed || !held || shared->secondGrip() != nullptr || !hand.read ||
      !tip.position.allFinite() || !tip.orientation.coeffs().allFinite() ||
      (own != ToolState::Free && own != ToolState::Relaxing)) {
    return;
  }
  // The footprint's bond in the other's lattice, in the room it keeps for it.
  if (!shared->joinSecondGrip(hand.state.pose)) return;  // out of reach: the hand's own tools
  shared->placeSecondGrip(hand.state.pose);
  hand.joined = true;
  hand.tool.events |= kGraspStarted;
  hand.safety.startRamp();
}

void ServoLoop::actJoined(Hand& hand, double dt) noexcept {
  const core::Grasp* shared = m_hands[&hand == m_hands[0].get() ? 1 : 0]->tools.grasp();
  if (hand.joined && shared != nullptr) {
    hand.tool.wrench = shared->secondGripWrench();
    hand.tool.fresh = shared->lastStepStatus() == core::StepStatus::Ok ||
                      shared->lastStepStatus() == core::StepStatus::NotConverged;
  }
  if (!hand.read) hand.tool.events |= kDeviceUnread;
  hand.safe =
      hand.safety.filter(hand.state.pose, hand.tool.wrench, hand.tool.fresh && hand.read, dt);
  hand.device.setWrench(hand.safe.wrench);
}

void ServoLoop::fillSample(const Hand& hand, int index, std::uint64_t tickIndex,
                           ServoSample& sample) const noexcept {
  const DeviceState& state = hand.state;
  const ToolMachine& tools = hand.tools;
  sample.tick = tickIndex;
  sample.hand = static_cast<std::uint8_t>(index);
  sample.time_s = state.time_s;
  copy3(state.pose.position, sample.position_mm);
  sample.orientation[0] = state.pose.orientation.w();
  sample.orientation[1] = state.pose.orientation.x();
  sample.orientation[2] = state.pose.orientation.y();
  sample.orientation[3] = state.pose.orientation.z();
  sample.buttons = state.buttons;
  copy3(hand.safe.wrench.force, sample.force_mN);
  copy3(hand.safe.wrench.torque, sample.torque_mNmm);
  copy3(hand.tool.wrench.force, sample.simForce_mN);
  copy3(hand.tool.wrench.torque, sample.simTorque_mNmm);
  sample.tool = tools.state();
  sample.toolEvents = hand.tool.events;
  sample.safetyEvents = hand.safe.events;
  sample.graspId = tools.graspId();
  const core::Grasp* grasp = tools.grasp();
  copy3(tools.proxy(), sample.contact_mm);
  sample.grip_mN = hand.tool.grip_mN;
  sample.damage = hand.tool.damage;
  if (hand.joined) {
    // Holding the other hand's lattice: its id, strain and solve are this hand's too.
    const ToolMachine& other = m_hands[1 - index]->tools;
    grasp = other.grasp();
    sample.tool = ToolState::Grasping;
    sample.graspId = other.graspId();
    copy3(state.pose.position, sample.contact_mm);
  }
  if (grasp != nullptr) sample.maxStrain = grasp->gripStrain();
  // Only a tick that stepped has iterations of its own (a bad pose skips the step).
  if (grasp != nullptr && hand.tool.stepped) {
    sample.cgIterations = static_cast<std::uint32_t>(grasp->lastStep().iterations);
  }
}

void ServoLoop::tick() noexcept {
  const std::int64_t start = nowNs();
  const double period_us =
      m_lastStart_ns >= 0 ? 1e-3 * static_cast<double>(start - m_lastStart_ns) : 0.0;
  if (m_lastStart_ns >= 0) m_period.add(period_us);
  m_lastStart_ns = start;
  const double dt = m_settings.period_s;

  for (int h = 0; h < m_handCount; ++h) {
    Hand& hand = *m_hands[h];
    hand.read = hand.device.read(hand.state);
    if (!hand.read) m_unread.fetch_add(1, std::memory_order_relaxed);
  }
  // A hand whose jaws hold the other's lattice sits its tools out: the other's step solves for
  // both grips, and its wrench is read after.
  bool joined[kMaxHands] = {};
  for (int h = 0; h < m_handCount && m_handCount > 1; ++h) {
    joinOrLeave(h);
    joined[h] = m_hands[h]->joined || (m_hands[h]->tool.events & kGraspEnded) != 0;
  }
  for (int h = 0; h < m_handCount; ++h) {
    if (joined[h]) {
      m_hands[h]->tools.sitOut(m_hands[h]->state);
    } else {
      act(*m_hands[h], dt);
    }
  }
  for (int h = 0; h < m_handCount; ++h) {
    Hand& hand = *m_hands[h];
    if (joined[h]) actJoined(hand, dt);
    hand.buttonWas = hand.state.grasp();
  }

  const std::uint64_t tickIndex = m_ticks.load(std::memory_order_relaxed);
  // The render side follows one lattice: the left hand's, else the right's.
  const ToolMachine* shown = &m_hands[0]->tools;
  if (shown->grasp() == nullptr && m_handCount > 1) shown = &m_hands[1]->tools;
  const core::Grasp* grasp = shown->grasp();
  const std::uint64_t graspId = shown->graspId();
  if (grasp != nullptr || m_publishedGrasp != 0) {
    core::LatticeSnapshot& snapshot = m_lattice.back();
    if (grasp != nullptr && grasp->lattice().nodeCount() <= snapshot.positions.cols()) {
      grasp->snapshot(snapshot);
    } else {
      snapshot.nodes = 0;
    }
    snapshot.tick = tickIndex;
    snapshot.graspId = graspId;
    m_lattice.publish();
    m_publishedGrasp = graspId;
  }

  ServoSample samples[kMaxHands];
  for (int h = 0; h < m_handCount; ++h) fillSample(*m_hands[h], h, tickIndex, samples[h]);
  const std::int64_t end = nowNs();
  for (int h = 0; h < m_handCount; ++h) {
    ServoSample& sample = samples[h];
    sample.busy_us = static_cast<float>(1e-3 * static_cast<double>(end - start));
    sample.period_us = static_cast<float>(period_us);
  }
  m_busy.add(samples[0].busy_us);
  for (int h = 0; h < m_handCount; ++h) {
    // A plain copy into the producer's own slot and an index swap: no allocation, no wait.
    m_latestSample[h].back() = samples[h];
    m_latestSample[h].publish();
    m_samples.push(samples[h]);
    m_damage.record(samples[h]);
  }
  m_ticks.store(tickIndex + 1, std::memory_order_relaxed);
}

ServoStats ServoLoop::stats() const {
  ServoStats s;
  s.ticks = m_ticks.load(std::memory_order_relaxed);
  s.missedTicks = m_missed.load(std::memory_order_relaxed);
  s.ringOverflows = m_samples.dropped();
  s.unreadTicks = m_unread.load(std::memory_order_relaxed);
  s.realtimePriority = m_realtime.load();
  s.deviceClock = m_deviceClock;
  s.period = m_period.summary();
  s.busy = m_busy.summary();
  return s;
}

}  // namespace palpa::haptics
