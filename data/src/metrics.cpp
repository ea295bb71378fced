#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "palpa/data/metrics.h"

namespace palpa::data {
namespace {

using core::ServoSample;
using core::ToolState;

constexpr double kPi = 3.14159265358979323846;
// The jerk's smoothing, in samples (10 ms at 1 kHz); see rmsJerk().
constexpr int kJerkLag = 10;

Eigen::Vector3d position(const ServoSample& s) {
  return Eigen::Vector3d(s.position_mm[0], s.position_mm[1], s.position_mm[2]);
}

Eigen::Quaterniond orientation(const ServoSample& s) {
  return Eigen::Quaterniond(s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3]);
}

double norm3(const double (&v)[3]) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

// The sampling step [s]: the median of the positive time steps, so that a lost sample or a
// late tick does not rescale the jerk. 1 ms (the servo rate) when there are none.
double samplingStep(std::span<const ServoSample> samples) {
  std::vector<double> steps;
  steps.reserve(samples.size());
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const double dt = samples[k].time_s - samples[k - 1].time_s;
    if (dt > 0.0) steps.push_back(dt);
  }
  if (steps.empty()) return 1e-3;
  const auto mid = steps.begin() + static_cast<long>(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  return *mid;
}

// The signed angle [rad] of the rotation from `from` to `to` about the unit axis `axis` (world
// frame): the twist part of the swing-twist decomposition of to * from^-1, in (-pi, pi].
double twistAngle(const Eigen::Quaterniond& from, const Eigen::Quaterniond& to,
                  const Eigen::Vector3d& axis) {
  Eigen::Quaterniond rel = to.normalized() * from.normalized().conjugate();
  if (rel.w() < 0.0) rel.coeffs() = -rel.coeffs();  // q and -q: the same rotation
  return 2.0 * std::atan2(rel.vec().dot(axis), rel.w());
}

// 0..1, see metrics.h. An episode starts at the sample that carries the start event (grasp for
// a retract or twist, probe contact for a probe), lasts while the tool stays in that state, and
// includes the sample that carries its end event (the pose the tissue was let go at); it counts
// only if its start point lies within tolerance_mm of the target. An episode already running
// at the first sample has no start point and does not count.
//   retract: max over the episode of (p - p0) . direction / distance_mm
//   twist:   max of the signed angle of q q0^-1 about direction (right-handed) / angle_deg
//   probe:   max of (p - p0) . direction / distance_mm, `direction` pointing into the tissue
// where p0, q0 are the tip's pose at the episode's start. The best episode counts.
// RMS of |jerk| [mm/s^3]. The third difference at the sampling step amplifies the device's
// position quantisation by 1/dt^3 (1e9 at 1 kHz), so the position is first smoothed by a
// moving average of kJerkLag samples applied three times. Since the first difference of a
// W-sample moving average is (p_k - p_{k-W}) / W, the smoothed third difference is exactly
//   j_k = (p_k - 3 p_{k-W} + 3 p_{k-2W} - p_{k-3W}) / (W dt)^3,
// the third difference at lag W (a 30 ms support, -3 dB near 26 Hz at 1 kHz: voluntary motion
// passes). A constant-velocity segment gives exactly zero (to rounding); a velocity step
// dv shows as a pulse of height up to dv / (W dt)^2 over the 3W samples after it. The RMS is
// over the samples that have a full, finite window (a bad pose is skipped); 0 without any.
// Lags are counted in samples, so a lost sample shortens one window by a tick.
double rmsJerk(std::span<const ServoSample> samples, double dt) {
  const std::size_t w = kJerkLag;
  if (samples.size() <= 3 * w) return 0.0;
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 3 * w; k < samples.size(); ++k) {
    const Eigen::Vector3d d3 = position(samples[k]) - 3.0 * position(samples[k - w]) +
                               3.0 * position(samples[k - 2 * w]) - position(samples[k - 3 * w]);
    if (!d3.allFinite()) continue;
    sum += d3.squaredNorm();
    ++count;
  }
  if (count == 0) return 0.0;
  return std::sqrt(sum / static_cast<double>(count)) / std::pow(static_cast<double>(w) * dt, 3);
}

struct AboveSafe {
  double time_s = 0.0;
  double excess_mNs = 0.0;  // integral of (|F| - safe) while above
};

// |F| is taken as linear between samples: each step's time above safe and its excess are those
// of the line through its two samples, cut where it crosses the safe force. Exact for a
// piecewise-linear force whose corners fall on samples.
AboveSafe aboveSafe(std::span<const ServoSample> samples, double safe_mN) {
  AboveSafe out;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const double dt = samples[k].time_s - samples[k - 1].time_s;
    if (!(dt > 0.0)) continue;
    const double a = norm3(samples[k - 1].simForce_mN) - safe_mN;
    const double b = norm3(samples[k].simForce_mN) - safe_mN;
    if (a > 0.0 && b > 0.0) {
      out.time_s += dt;
      out.excess_mNs += 0.5 * (a + b) * dt;
    } else if (a > 0.0 || b > 0.0) {
      const double high = std::max(a, b);
      const double fraction = high / (high - std::min(a, b));  // of dt spent above
      out.time_s += fraction * dt;
      out.excess_mNs += 0.5 * high * fraction * dt;
    }
  }
  return out;
}

// From the first sample to the last grasp or contact end; to the last sample if none ended or
// the tool is still in contact at the end (the task was not let go of).
double completionTime(std::span<const ServoSample> samples) {
  if (samples.empty()) return 0.0;
  double end = samples.back().time_s;
  if (!inContact(samples.back())) {
    for (std::size_t k = samples.size(); k-- > 0;) {
      if ((samples[k].toolEvents & (core::kGraspEnded | core::kContactEnded)) != 0) {
        end = samples[k].time_s;
        break;
      }
    }
  }
  return end - samples.front().time_s;
}

}  // namespace

std::vector<double> taskProgressSoFar(std::span<const ServoSample> samples,
                                      const ScenarioTask& task) {
  // Each grasp (or contact) from its start event while the tool holds, to its end event: its
  // progress is the most it achieved along the task's axis (or about it) from where it began,
  // as a share of the goal, if it began within the target's tolerance. The task's progress is
  // the best grasp's, so far.
  const bool probe = task.kind == TaskKind::Probe;
  const std::uint32_t startBit = probe ? core::kContactStarted : core::kGraspStarted;
  const std::uint32_t endBit = probe ? core::kContactEnded : core::kGraspEnded;
  const ToolState holding = probe ? ToolState::Probing : ToolState::Grasping;
  const Eigen::Vector3d axis = task.direction.normalized();
  const double goal =
      task.kind == TaskKind::Twist ? task.angle_deg * kPi / 180.0 : task.distance_mm;
  std::vector<double> progress(samples.size(), 0.0);
  double best = 0.0;
  std::size_t k = 0;
  while (k < samples.size()) {
    if ((samples[k].toolEvents & startBit) == 0 || samples[k].tool != holding) {
      progress[k++] = best;
      continue;
    }
    const Eigen::Vector3d p0 = position(samples[k]);
    const Eigen::Quaterniond q0 = orientation(samples[k]);
    const bool counts = (p0 - task.target_mm).norm() <= task.tolerance_mm;
    double achieved = 0.0;  // [mm] or [rad]
    std::size_t j = k;
    for (; j < samples.size(); ++j) {
      const ServoSample& s = samples[j];
      const bool ends = j > k && (s.toolEvents & endBit) != 0;
      if (j > k && !ends && (s.tool != holding || (s.toolEvents & startBit) != 0)) break;
      if (task.kind == TaskKind::Twist) {
        achieved = std::max(achieved, twistAngle(q0, orientation(s), axis));
      } else {
        achieved = std::max(achieved, (position(s) - p0).dot(axis));
      }
      // A share below 1e-9 is the round-off of a move across the task's axis (a 20 mm goal's
      // 2e-8 mm), not progress: the trainee's card would read "3.6e-14% of the task done".
      const double share = std::clamp(achieved / goal, 0.0, 1.0);
      if (counts && share > 1e-9) best = std::max(best, share);
      progress[j] = best;
      if (ends) {
        ++j;
        break;
      }
    }
    k = std::max(j, k + 1);
  }
  return progress;
}

namespace {

// One hand's metrics, from its own samples in tick order.
std::vector<Metric> oneHandMetrics(std::span<const core::ServoSample> samples,
                                   const Scenario& scenario) {
  const ScenarioTask& task = scenario.task;

  // Sum of |p_k - p_{k-1}|; a step to or from a bad (non-finite) pose is left out.
  double path_mm = 0.0;
  std::optional<Eigen::Vector3d> start_mm;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (!start_mm && position(samples[k]).allFinite()) start_mm = position(samples[k]);
    if (k == 0) continue;
    const Eigen::Vector3d step = position(samples[k]) - position(samples[k - 1]);
    if (step.allFinite()) path_mm += step.norm();
  }

  // Ideal path: straight from the start to the target, then the task's own travel: the pull
  // for a retract, none for a twist (it turns in place), and the press in and back out for a
  // probe (the contact ends only once the tip is back above its entry point). Economy =
  // ideal / actual in [0, 1]; not moving at all is ideal only when nothing had to be travelled.
  double economy = 0.0;
  if (start_mm) {
    const double approach_mm = (task.target_mm - *start_mm).norm();
    double travel_mm = task.distance_mm;
    if (task.kind == TaskKind::Twist) travel_mm = 0.0;
    if (task.kind == TaskKind::Probe) travel_mm = 2.0 * task.distance_mm;
    const double ideal_mm = approach_mm + travel_mm;
    if (path_mm > 0.0) {
      economy = std::clamp(ideal_mm / path_mm, 0.0, 1.0);
    } else {
      economy = ideal_mm > 0.0 ? 0.0 : 1.0;
    }
  }

  // Force statistics over the samples in contact: free motion renders nothing and would only
  // dilute the mean.
  double peakForce_mN = 0.0;
  double sumForce_mN = 0.0;
  double sumForce2_mN2 = 0.0;
  double peakTorque_mNmm = 0.0;
  std::size_t contacts = 0;
  double maxStrain = 0.0;
  int starts = 0;
  // The jaws' mistakes, one event bit a tick each: slips, and damage with its severity.
  int slips = 0, crushes = 0, tears = 0;
  double maxDamage = 0.0, crushSeverity = 0.0;
  for (const ServoSample& s : samples) {
    if (inContact(s)) {
      const double f = norm3(s.simForce_mN);
      peakForce_mN = std::max(peakForce_mN, f);
      sumForce_mN += f;
      sumForce2_mN2 += f * f;
      peakTorque_mNmm = std::max(peakTorque_mNmm, norm3(s.simTorque_mNmm));
      ++contacts;
    }
    if (std::isfinite(s.maxStrain)) maxStrain = std::max(maxStrain, s.maxStrain);
    starts += (s.toolEvents & core::kGraspStarted) != 0;
    starts += (s.toolEvents & core::kContactStarted) != 0;
    slips += (s.toolEvents & core::kSlipped) != 0;
    if ((s.toolEvents & (core::kCrushed | core::kTorn)) != 0) {
      // A damage without a finite severity counts at its threshold (1).
      const double severity = std::isfinite(s.damage) ? std::max(s.damage, 1.0) : 1.0;
      maxDamage = std::max(maxDamage, severity);
      if ((s.toolEvents & core::kCrushed) != 0) {
        ++crushes;
        crushSeverity += severity;
      }
      tears += (s.toolEvents & core::kTorn) != 0;
    }
  }
  const double n = static_cast<double>(std::max<std::size_t>(contacts, 1));
  // Time above safe counts every sample, in contact or not: any force above it is a violation.
  const AboveSafe above = aboveSafe(samples, scenario.safeForce_mN);

  // Report units: N = mN / 1000, N*mm = mN*mm / 1000.
  return {
      {"completion_time_s", completionTime(samples), "s"},
      {"path_length_mm", path_mm, "mm"},
      {"economy_of_motion", economy, "1"},
      {"peak_force_N", peakForce_mN / 1000.0, "N"},
      {"mean_force_N", sumForce_mN / n / 1000.0, "N"},
      {"rms_force_N", std::sqrt(sumForce2_mN2 / n) / 1000.0, "N"},
      {"time_above_safe_s", above.time_s, "s"},
      {"force_time_above_safe_Ns", above.excess_mNs / 1000.0, "N*s"},
      {"peak_torque_Nmm", peakTorque_mNmm / 1000.0, "N*mm"},
      {"max_strain", maxStrain, "1"},
      {"grasp_count", static_cast<double>(starts), "1"},
      {"slip_count", static_cast<double>(slips), "1"},
      {"crush_count", static_cast<double>(crushes), "1"},
      {"crush_severity", crushSeverity, "1"},
      {"tear_count", static_cast<double>(tears), "1"},
      {"max_damage", maxDamage, "1"},
      {"rms_jerk_mmps3", rmsJerk(samples, samplingStep(samples)), "mm/s^3"},
      {"task_progress", samples.empty() ? 0.0 : taskProgressSoFar(samples, task).back(), "1"},
  };
}

// Both hands together: what adds up across hands is summed (travel, time and impulse above the
// safe force, grasps, and the damage done: slips, crushes, their severity, tears), the rest is the
// worse hand's (the larger force, strain, jerk and time), and the task is done by whichever hand
// did it (the larger progress, and the smaller economy of the two: the pair moved no better than
// its worse hand).
double together(const std::string& name, double left, double right) {
  if (name == "path_length_mm" || name == "time_above_safe_s" ||
      name == "force_time_above_safe_Ns" || name == "grasp_count" || name == "slip_count" ||
      name == "crush_count" || name == "crush_severity" || name == "tear_count") {
    return left + right;
  }
  if (name == "economy_of_motion") return std::min(left, right);
  return std::max(left, right);
}

}  // namespace

const char* handPrefix(int hand) noexcept {
  return hand == 0 ? "left_" : "right_";
}

std::vector<Metric> computeMetrics(std::span<const core::ServoSample> samples,
                                   const Scenario& scenario) {
  bool twoHanded = false;
  for (const ServoSample& s : samples) twoHanded = twoHanded || s.hand != 0;
  if (!twoHanded) return oneHandMetrics(samples, scenario);
  std::vector<ServoSample> own[2];
  for (const ServoSample& s : samples) {
    if (s.hand < 2) own[s.hand].push_back(s);
  }
  const std::vector<Metric> left = oneHandMetrics(own[0], scenario);
  const std::vector<Metric> right = oneHandMetrics(own[1], scenario);
  std::vector<Metric> out;
  for (std::size_t k = 0; k < left.size(); ++k) {
    out.push_back(
        {left[k].name, together(left[k].name, left[k].value, right[k].value), left[k].unit});
  }
  for (int hand = 0; hand < 2; ++hand) {
    for (const Metric& m : hand == 0 ? left : right) {
      out.push_back({handPrefix(hand) + m.name, m.value, m.unit});
    }
  }
  return out;
}

std::vector<Metric> handMetrics(std::span<const Metric> metrics, int hand) {
  const std::string prefix = handPrefix(hand);
  std::vector<Metric> out;
  for (const Metric& m : metrics) {
    if (m.name.rfind(prefix, 0) == 0)
      out.push_back({m.name.substr(prefix.size()), m.value, m.unit});
  }
  return out;
}

double metricValue(std::span<const Metric> metrics, const std::string& name) {
  for (const Metric& m : metrics) {
    if (m.name == name) return m.value;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace palpa::data
