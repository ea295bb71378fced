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

ServoLoop::ServoLoop(Device& device, const core::MeshBvh& bvh, const ToolSettings& tools,
                     const ServoSettings& settings)
    : m_device(device),
      m_settings(checked(settings)),
      m_tools(bvh, fitToLoop(tools, device.info(), m_settings.period_s)),
      m_safety(placedLimits(device.info(), settings.deviceOrigin_mm)),
      m_samples(settings.ringCapacity) {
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
    m_deviceClock = m_device.startServo(&ServoLoop::deviceTick, this);
    if (!m_deviceClock) m_thread = std::thread([this] { run(); });
  } catch (...) {
    m_running.store(false);
    throw;
  }
}

void ServoLoop::stop() noexcept {
  if (!m_running.exchange(false)) return;
  if (m_deviceClock) {
    m_device.stopServo();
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

void ServoLoop::tick() noexcept {
  const std::int64_t start = nowNs();
  const double period_us =
      m_lastStart_ns >= 0 ? 1e-3 * static_cast<double>(start - m_lastStart_ns) : 0.0;
  if (m_lastStart_ns >= 0) m_period.add(period_us);
  m_lastStart_ns = start;
  const double dt = m_settings.period_s;

  const bool read = m_device.read(m_state);
  if (!read) m_unread.fetch_add(1, std::memory_order_relaxed);
  ToolOutput tool = m_tools.update(m_state);
  if (!read) tool.events |= kDeviceUnread;
  // A grasp may start with the tissue already stretched; a probe's force starts from zero.
  if ((tool.events & kGraspStarted) != 0) m_safety.startRamp();
  const SafetyOutput safe = m_safety.filter(m_state.pose, tool.wrench, tool.fresh && read, dt);
  m_device.setWrench(safe.wrench);

  const std::uint64_t tickIndex = m_ticks.load(std::memory_order_relaxed);
  const core::Grasp* grasp = m_tools.grasp();
  const std::uint64_t graspId = m_tools.graspId();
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

  ServoSample sample;
  sample.tick = tickIndex;
  sample.time_s = m_state.time_s;
  copy3(m_state.pose.position, sample.position_mm);
  sample.orientation[0] = m_state.pose.orientation.w();
  sample.orientation[1] = m_state.pose.orientation.x();
  sample.orientation[2] = m_state.pose.orientation.y();
  sample.orientation[3] = m_state.pose.orientation.z();
  sample.buttons = m_state.buttons;
  copy3(safe.wrench.force, sample.force_mN);
  copy3(safe.wrench.torque, sample.torque_mNmm);
  copy3(tool.wrench.force, sample.simForce_mN);
  copy3(tool.wrench.torque, sample.simTorque_mNmm);
  sample.tool = m_tools.state();
  sample.toolEvents = tool.events;
  sample.safetyEvents = safe.events;
  sample.graspId = graspId;
  if (grasp != nullptr) sample.maxStrain = grasp->gripStrain();
  copy3(m_tools.proxy(), sample.contact_mm);
  sample.grip_mN = tool.grip_mN;
  sample.damage = tool.damage;
  // Only a tick that stepped has iterations of its own (a bad pose skips the step).
  if (grasp != nullptr && tool.stepped) {
    sample.cgIterations = static_cast<std::uint32_t>(grasp->lastStep().iterations);
  }
  const std::int64_t end = nowNs();
  sample.busy_us = static_cast<float>(1e-3 * static_cast<double>(end - start));
  sample.period_us = static_cast<float>(period_us);
  m_busy.add(sample.busy_us);
  // A plain copy into the producer's own slot and an index swap: no allocation, no wait.
  m_latestSample.back() = sample;
  m_latestSample.publish();
  m_samples.push(sample);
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
