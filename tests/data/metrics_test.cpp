// Session metrics on synthetic 1 kHz sample sequences with known answers, and on the real
// pipeline (scripted device, servo loop, lattice) on the paper's sphere.
#include "palpa/data/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include "palpa/core/mesh_bvh.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/scripted_device.h"
#include "palpa/haptics/servo_loop.h"

namespace palpa::data {
namespace {

using core::ServoSample;
using core::ToolState;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;

Scenario retractScenario() {
  Scenario s;
  s.name = "test_retract";
  s.organ = "sphere";
  s.task.kind = TaskKind::Retract;
  s.task.target_mm = Eigen::Vector3d(0, 0, 45);
  s.task.direction = Eigen::Vector3d::UnitZ();
  s.task.distance_mm = 20.0;
  s.task.tolerance_mm = 10.0;
  s.safeForce_mN = 2000.0;
  s.timeLimit_s = 8.0;
  return s;
}

ServoSample sampleAt(int k, const Eigen::Vector3d& p, ToolState tool, std::uint32_t events = 0) {
  ServoSample s;
  s.tick = static_cast<std::uint64_t>(k);
  s.time_s = kDt * k;
  s.position_mm[0] = p.x();
  s.position_mm[1] = p.y();
  s.position_mm[2] = p.z();
  s.tool = tool;
  s.toolEvents = events;
  return s;
}

void setOrientation(ServoSample& s, const Eigen::Quaterniond& q) {
  s.orientation[0] = q.w();
  s.orientation[1] = q.x();
  s.orientation[2] = q.y();
  s.orientation[3] = q.z();
}

// The tissue's force; what was rendered to the hand is set apart, to show it is not used.
void setForce(ServoSample& s, const Eigen::Vector3d& f_mN) {
  s.simForce_mN[0] = f_mN.x();
  s.simForce_mN[1] = f_mN.y();
  s.simForce_mN[2] = f_mN.z();
  s.force_mN[0] = 0.5 * f_mN.x();
}

// Appends a grasp taken at `from` (sample index from samples.size()) that moves `step` per tick
// for `ticks` ticks, then lets go at the last position: ticks + 1 samples, constant velocity.
void appendPull(std::vector<ServoSample>& out, const Eigen::Vector3d& from,
                const Eigen::Vector3d& step, int ticks) {
  const int k0 = static_cast<int>(out.size());
  for (int k = 0; k <= ticks; ++k) {
    const Eigen::Vector3d p = from + static_cast<double>(k) * step;
    if (k == 0) {
      out.push_back(sampleAt(k0 + k, p, ToolState::Grasping, core::kGraspStarted));
    } else if (k == ticks) {
      out.push_back(sampleAt(k0 + k, p, ToolState::Relaxing, core::kGraspEnded));
    } else {
      out.push_back(sampleAt(k0 + k, p, ToolState::Grasping));
    }
  }
}

TEST(MetricsTest, StraightPullAtConstantSpeed) {
  // 20 mm at 20 mm/s from the target itself: 1000 ticks of 0.02 mm.
  std::vector<ServoSample> samples;
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 1000);
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_NEAR(metricValue(m, "path_length_mm"), 20.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "economy_of_motion"), 1.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "task_progress"), 1.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "completion_time_s"), 1.0, 1e-12);
  EXPECT_EQ(metricValue(m, "grasp_count"), 1.0);
  // Zero to rounding: 0.02 mm steps are not exact in binary, and the third difference divides
  // the rounding (~1e-14 mm) by (10 ms)^3.
  EXPECT_LT(metricValue(m, "rms_jerk_mmps3"), 1e-6);
}

// Two hands: the left pulls the task's 20 mm from the target with 1.5 N, the right pulls
// 10 mm elsewhere with 3 N. Each hand's metrics are its own; together, the travel and the
// grasps add up and the force is the harder hand's; the task is the left's.
TEST(MetricsTest, TwoHandsHaveMetricsAndScoresPerHandAndTogether) {
  std::vector<ServoSample> left, right;
  appendPull(left, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 1000);
  appendPull(right, Eigen::Vector3d(30, 0, 40), Eigen::Vector3d(0, 0, 0.01), 1000);
  std::vector<ServoSample> both;
  for (std::size_t k = 0; k < left.size(); ++k) {
    setForce(left[k], Eigen::Vector3d(0, 0, -1500));
    setForce(right[k], Eigen::Vector3d(0, 0, -3000));
    right[k].hand = 1;
    both.push_back(left[k]);
    both.push_back(right[k]);
  }
  const Scenario scenario = retractScenario();
  std::vector<Metric> m = computeMetrics(both, scenario);
  EXPECT_NEAR(metricValue(m, "left_path_length_mm"), 20.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "right_path_length_mm"), 10.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "path_length_mm"), 30.0, 1e-9);
  EXPECT_EQ(metricValue(m, "grasp_count"), 2.0);
  EXPECT_NEAR(metricValue(m, "left_peak_force_N"), 1.5, 1e-12);
  EXPECT_NEAR(metricValue(m, "peak_force_N"), 3.0, 1e-12);
  EXPECT_NEAR(metricValue(m, "right_time_above_safe_s"), metricValue(m, "time_above_safe_s"),
              1e-12);
  EXPECT_GT(metricValue(m, "right_time_above_safe_s"), 0.9);
  EXPECT_NEAR(metricValue(m, "left_task_progress"), 1.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "task_progress"), 1.0, 1e-9);
  // The left's own metrics are what a one-handed session of its samples gives.
  const std::vector<Metric> alone = computeMetrics(left, scenario);
  const std::vector<Metric> own = handMetrics(m, 0);
  ASSERT_EQ(own.size(), alone.size());
  for (std::size_t k = 0; k < own.size(); ++k) {
    EXPECT_EQ(own[k].name, alone[k].name);
    EXPECT_EQ(own[k].value, alone[k].value) << own[k].name;
  }
  EXPECT_TRUE(handMetrics(alone, 0).empty());  // a one-handed session has no hands' metrics
  // Scores per hand: the careful left scores more than the right, held over the safe force.
  addHandScores(m, scenario);
  EXPECT_EQ(metricValue(m, "left_score"), scoreSession(alone, scenario).total);
  EXPECT_GT(metricValue(m, "left_score"), metricValue(m, "right_score"));
}

// The damage both hands did adds up: two crushes of each hand are four, their severities
// summed; the worst single one is the larger hand's.
TEST(MetricsTest, TwoHandsDamageAddsUp) {
  std::vector<ServoSample> left, right;
  appendPull(left, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 500);
  appendPull(right, Eigen::Vector3d(30, 0, 40), Eigen::Vector3d(0, 0, 0.01), 500);
  for (std::vector<ServoSample>* hand : {&left, &right}) {
    for (const int k : {100, 200}) {
      (*hand)[k].toolEvents |= core::kCrushed;
      (*hand)[k].damage = hand == &left ? 1.0 : 1.5;
    }
  }
  right[300].toolEvents |= core::kSlipped;
  std::vector<ServoSample> both;
  for (std::size_t k = 0; k < left.size(); ++k) {
    right[k].hand = 1;
    both.push_back(left[k]);
    both.push_back(right[k]);
  }
  const std::vector<Metric> m = computeMetrics(both, retractScenario());
  EXPECT_EQ(metricValue(m, "crush_count"), 4.0);
  EXPECT_EQ(metricValue(m, "crush_severity"), 5.0);
  EXPECT_EQ(metricValue(m, "slip_count"), 1.0);
  EXPECT_EQ(metricValue(m, "tear_count"), 0.0);
  EXPECT_EQ(metricValue(m, "max_damage"), 1.5);
  EXPECT_EQ(metricValue(m, "left_crush_count"), 2.0);
}

TEST(MetricsTest, ProgressSoFarFollowsTheBestGraspTickByTick) {
  // A 10 mm pull from the target (half the task), a 30 mm pull from 15 mm beside it (outside
  // the tolerance: none), then a 16 mm pull back at the target: 0.5, held, then 0.8.
  std::vector<ServoSample> samples;
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 500);
  appendPull(samples, Eigen::Vector3d(15, 0, 45), Eigen::Vector3d(0, 0, 0.02), 1500);
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 800);
  const Scenario scenario = retractScenario();
  const std::vector<double> p = taskProgressSoFar(samples, scenario.task);
  ASSERT_EQ(p.size(), samples.size());
  EXPECT_NEAR(p[250], 0.25, 1e-9);  // 5 mm into the first pull
  EXPECT_NEAR(p[500], 0.5, 1e-9);
  EXPECT_NEAR(p[501 + 1500], 0.5, 1e-9);  // the pull beside the target adds nothing
  EXPECT_NEAR(p[2002 + 700], 0.7, 1e-9);
  EXPECT_NEAR(p.back(), 0.8, 1e-9);
  for (std::size_t k = 1; k < p.size(); ++k) ASSERT_GE(p[k], p[k - 1]) << k;
  // The metric is the last of them, on every prefix.
  for (const std::size_t n : {std::size_t{300}, std::size_t{1200}, samples.size()}) {
    const std::span<const ServoSample> prefix(samples.data(), n);
    EXPECT_DOUBLE_EQ(metricValue(computeMetrics(prefix, scenario), "task_progress"), p[n - 1]);
  }
}

TEST(MetricsTest, APullAcrossTheTasksAxisMakesNoProgress) {
  // 20 mm sideways from the target, the axis +z: the projection's round-off (a z that drifts
  // by 1e-13 mm) is no progress, and the card says "none of the task done".
  std::vector<ServoSample> samples;
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0.02, 0, 1e-16), 1000);
  const Scenario scenario = retractScenario();
  EXPECT_EQ(taskProgressSoFar(samples, scenario.task).back(), 0.0);
  EXPECT_EQ(metricValue(computeMetrics(samples, scenario), "task_progress"), 0.0);
  // A pull of a micron along it still counts.
  samples.clear();
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 1e-6), 1000);
  EXPECT_GT(taskProgressSoFar(samples, scenario.task).back(), 0.0);
}

TEST(MetricsTest, StraightPullWithExactStepsHasExactlyZeroJerk) {
  // Steps of 2^-6 mm are exact in binary: 1280 of them make 20 mm, and every difference
  // is exact, so path, economy, progress and jerk are exact too.
  std::vector<ServoSample> samples;
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.015625), 1280);
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_EQ(metricValue(m, "path_length_mm"), 20.0);
  EXPECT_EQ(metricValue(m, "economy_of_motion"), 1.0);
  EXPECT_EQ(metricValue(m, "task_progress"), 1.0);
  EXPECT_EQ(metricValue(m, "rms_jerk_mmps3"), 0.0);
}

TEST(MetricsTest, CubicMotionHasItsConstantJerk) {
  // p(t) = c t^3 along x: jerk 6c everywhere; the smoothed third difference is exact for
  // cubics, so the RMS is 6c whatever the smoothing window.
  const double c = 40.0;  // [mm/s^3]
  std::vector<ServoSample> samples;
  for (int k = 0; k <= 1000; ++k) {
    const double t = kDt * k;
    samples.push_back(sampleAt(k, Eigen::Vector3d(c * t * t * t, 0, 0), ToolState::Free));
  }
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_NEAR(metricValue(m, "rms_jerk_mmps3"), 6.0 * c, 1e-6 * 6.0 * c);
}

TEST(MetricsTest, JerkOfAVelocityStepStaysWithinItsWindow) {
  // At rest for 200 ticks, then 20 mm/s: the velocity step dv = 20 mm/s shows only in the
  // 3W - 1 smoothed samples after it (W = 10, the documented 10 ms window). Its energy is
  // sum_m g(m)^2 with g the lag-W third difference of a unit ramp, so
  //   RMS = (dv dt) / (W dt)^3 * sqrt(sum_m g(m)^2 / (n - 3W)).
  const int w = 10;
  const int rest = 200;
  const int moving = 300;
  const double step = 0.02;  // [mm] per tick
  std::vector<ServoSample> samples;
  for (int k = 0; k < rest + moving; ++k) {
    const double x = k < rest ? 0.0 : step * (k - rest + 1);
    samples.push_back(sampleAt(k, Eigen::Vector3d(x, 0, 0), ToolState::Free));
  }
  auto ramp = [](int m) { return std::max(0, m); };
  double energy = 0.0;
  for (int m = 1; m < 3 * w; ++m) {
    const double g = ramp(m) - 3 * ramp(m - w) + 3 * ramp(m - 2 * w) - ramp(m - 3 * w);
    energy += g * g;
  }
  const double n = static_cast<double>(samples.size() - 3 * w);
  const double expected = step / std::pow(w * kDt, 3) * std::sqrt(energy / n);
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_NEAR(metricValue(m, "rms_jerk_mmps3"), expected, 1e-6 * expected);
}

TEST(MetricsTest, TrianglePulseAboveTheSafeForce) {
  // |F| rises linearly from 0 to 3 N over 0.5 s and falls back over 0.5 s; safe 2 N. Above
  // 2 N for the top third of the triangle: 1/3 s, and the excess is a triangle of base 1/3 s
  // and height 1 N: 1/6 N*s. The crossings fall between samples; the linear interpolation is
  // exact for a piecewise-linear force whose corner (the peak) is a sample.
  std::vector<ServoSample> samples;
  for (int k = 0; k <= 1000; ++k) {
    ServoSample s = sampleAt(k, Eigen::Vector3d(0, 0, 45), ToolState::Grasping);
    const double f = 3000.0 * (1.0 - std::abs(s.time_s - 0.5) / 0.5);
    setForce(s, f * Eigen::Vector3d(0.6, 0.0, 0.8));
    samples.push_back(s);
  }
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_NEAR(metricValue(m, "time_above_safe_s"), 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "force_time_above_safe_Ns"), 1.0 / 6.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "peak_force_N"), 3.0, 1e-9);
  // The mean of a triangle is half its peak (to the trapezoid of the samples).
  EXPECT_NEAR(metricValue(m, "mean_force_N"), 1.5, 2e-3);
}

TEST(MetricsTest, TrianglePulseWithItsPeakBetweenSamples) {
  // The same pulse centred 0.4 ms off the sample grid: the crossings are still exact, the
  // sampled peak is cut by at most slope * dt, so the integral misses at most
  // (slope * dt) * dt / 2 = 6 N/s * 1e-3 s * 1e-3 s / 2.
  std::vector<ServoSample> samples;
  for (int k = 0; k <= 1001; ++k) {
    ServoSample s = sampleAt(k, Eigen::Vector3d(0, 0, 45), ToolState::Grasping);
    const double f = 3000.0 * std::max(0.0, 1.0 - std::abs(s.time_s - 0.5004) / 0.5);
    setForce(s, Eigen::Vector3d(0, 0, -f));
    samples.push_back(s);
  }
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  const double slope_Nps = 6.0;
  EXPECT_NEAR(metricValue(m, "force_time_above_safe_Ns"), 1.0 / 6.0, slope_Nps * kDt * kDt / 2);
  EXPECT_NEAR(metricValue(m, "time_above_safe_s"), 1.0 / 3.0, kDt * kDt);
  EXPECT_NEAR(metricValue(m, "peak_force_N"), 3.0, slope_Nps * kDt);
}

TEST(MetricsTest, ConstantForceStatistics) {
  // 1.5 N while grasping (as (0.9, 1.2, 0) N), nothing before and after: the free samples do
  // not dilute the statistics, and 1.5 N is below the 2 N safe force.
  std::vector<ServoSample> samples;
  for (int k = 0; k < 700; ++k) {
    const bool grasping = k >= 100 && k < 600;
    ServoSample s =
        sampleAt(k, Eigen::Vector3d(0, 0, 45), grasping ? ToolState::Grasping : ToolState::Free,
                 k == 100 ? core::kGraspStarted : 0u);
    if (grasping) setForce(s, Eigen::Vector3d(900, 1200, 0));
    s.simTorque_mNmm[2] = grasping ? 2500.0 : 0.0;
    samples.push_back(s);
  }
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_NEAR(metricValue(m, "peak_force_N"), 1.5, 1e-12);
  EXPECT_NEAR(metricValue(m, "mean_force_N"), 1.5, 1e-12);
  EXPECT_NEAR(metricValue(m, "rms_force_N"), 1.5, 1e-12);
  EXPECT_NEAR(metricValue(m, "peak_torque_Nmm"), 2.5, 1e-12);
  EXPECT_EQ(metricValue(m, "time_above_safe_s"), 0.0);
  EXPECT_EQ(metricValue(m, "force_time_above_safe_Ns"), 0.0);
}

std::vector<ServoSample> twist(double degrees, const Eigen::Vector3d& axis) {
  std::vector<ServoSample> samples;
  const int ticks = 1000;
  for (int k = 0; k <= ticks; ++k) {
    const double a = degrees * kPi / 180.0 * k / ticks;
    ServoSample s = sampleAt(k, Eigen::Vector3d(0, 0, 45),
                             k < ticks ? ToolState::Grasping : ToolState::Relaxing,
                             k == 0 ? core::kGraspStarted : (k == ticks ? core::kGraspEnded : 0u));
    setOrientation(s, Eigen::Quaterniond(Eigen::AngleAxisd(a, axis.normalized())));
    samples.push_back(s);
  }
  return samples;
}

TEST(MetricsTest, TwistProgressIsTheAngleAboutTheAxis) {
  Scenario scenario = retractScenario();
  scenario.task.kind = TaskKind::Twist;
  scenario.task.angle_deg = 45.0;
  EXPECT_NEAR(
      metricValue(computeMetrics(twist(45, Eigen::Vector3d::UnitZ()), scenario), "task_progress"),
      1.0, 1e-9);
  EXPECT_NEAR(
      metricValue(computeMetrics(twist(22.5, Eigen::Vector3d::UnitZ()), scenario), "task_progress"),
      0.5, 1e-9);
  // More than asked for is complete; about another axis, nothing; the other way, nothing
  // (the direction is a right-handed axis).
  EXPECT_EQ(
      metricValue(computeMetrics(twist(60, Eigen::Vector3d::UnitZ()), scenario), "task_progress"),
      1.0);
  EXPECT_NEAR(
      metricValue(computeMetrics(twist(45, Eigen::Vector3d::UnitX()), scenario), "task_progress"),
      0.0, 1e-9);
  EXPECT_EQ(
      metricValue(computeMetrics(twist(-45, Eigen::Vector3d::UnitZ()), scenario), "task_progress"),
      0.0);
  // Relative to the orientation at the grasp's start, not to the identity.
  std::vector<ServoSample> turned = twist(22.5, Eigen::Vector3d::UnitZ());
  const Eigen::Quaterniond start(Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()));
  for (ServoSample& s : turned) {
    const Eigen::Quaterniond q(s.orientation[0], s.orientation[1], s.orientation[2],
                               s.orientation[3]);
    setOrientation(s, q * start);
  }
  EXPECT_NEAR(metricValue(computeMetrics(turned, scenario), "task_progress"), 0.5, 1e-9);
}

TEST(MetricsTest, GraspCountCountsStarts) {
  std::vector<ServoSample> samples;
  for (int g = 0; g < 3; ++g) {
    appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.01), 100);
    for (int k = 0; k < 50; ++k) {
      samples.push_back(
          sampleAt(static_cast<int>(samples.size()), Eigen::Vector3d(0, 0, 46), ToolState::Free));
    }
  }
  samples.push_back(sampleAt(static_cast<int>(samples.size()), Eigen::Vector3d(0, 0, 44.9),
                             ToolState::Probing, core::kContactStarted));
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_EQ(metricValue(m, "grasp_count"), 4.0);
  // Three 1 mm pulls: progress is the best one, 1/20.
  EXPECT_NEAR(metricValue(m, "task_progress"), 0.05, 1e-9);
}

// Slips, crushes and tears are counted once per event bit; the crushes' severities add up, and
// the largest severity of either is max_damage.
TEST(MetricsTest, DamageEventsAreCountedWithTheirSeverity) {
  std::vector<ServoSample> samples;
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 500);
  const std::vector<Metric> clean = computeMetrics(samples, retractScenario());
  for (const char* name :
       {"slip_count", "crush_count", "crush_severity", "tear_count", "max_damage"}) {
    EXPECT_EQ(metricValue(clean, name), 0.0) << name;
  }
  samples[100].toolEvents |= core::kCrushed;
  samples[100].damage = 1.25;
  samples[200].toolEvents |= core::kCrushed;
  samples[200].damage = 2.5;
  samples[300].toolEvents |= core::kSlipped;
  samples[400].toolEvents |= core::kTorn;
  samples[400].damage = 1.75;
  samples[450].damage = 9.0;  // no event on the tick: not damage
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_EQ(metricValue(m, "slip_count"), 1.0);
  EXPECT_EQ(metricValue(m, "crush_count"), 2.0);
  EXPECT_EQ(metricValue(m, "crush_severity"), 3.75);
  EXPECT_EQ(metricValue(m, "tear_count"), 1.0);
  EXPECT_EQ(metricValue(m, "max_damage"), 2.5);
}

TEST(MetricsTest, GraspFarFromTheTargetMakesNoProgress) {
  // A clean 20 mm pull, but taken 30 mm beside the target (tolerance 10 mm).
  std::vector<ServoSample> samples;
  appendPull(samples, Eigen::Vector3d(30, 0, 45), Eigen::Vector3d(0, 0, 0.02), 1000);
  EXPECT_EQ(metricValue(computeMetrics(samples, retractScenario()), "task_progress"), 0.0);
  // Within the tolerance it counts; pushing down instead of pulling up does not.
  samples.clear();
  appendPull(samples, Eigen::Vector3d(9, 0, 45), Eigen::Vector3d(0, 0, 0.02), 1000);
  EXPECT_NEAR(metricValue(computeMetrics(samples, retractScenario()), "task_progress"), 1.0, 1e-9);
  samples.clear();
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, -0.02), 1000);
  EXPECT_EQ(metricValue(computeMetrics(samples, retractScenario()), "task_progress"), 0.0);
  // No grasp at all: no progress.
  samples.clear();
  for (int k = 0; k < 100; ++k) {
    samples.push_back(sampleAt(k, Eigen::Vector3d(0, 0, 45 + 0.2 * k), ToolState::Free));
  }
  EXPECT_EQ(metricValue(computeMetrics(samples, retractScenario()), "task_progress"), 0.0);
}

TEST(MetricsTest, ProbeProgressIsTheDepthBelowTheContactStart) {
  Scenario scenario = retractScenario();
  scenario.task.kind = TaskKind::Probe;
  scenario.task.direction = -Eigen::Vector3d::UnitZ();  // the press, into the tissue
  scenario.task.distance_mm = 8.0;
  auto press = [](double depth) {
    std::vector<ServoSample> samples;
    const int ticks = 500;
    for (int k = 0; k <= 2 * ticks; ++k) {
      const double d = depth * (1.0 - std::abs(k - ticks) / static_cast<double>(ticks));
      const std::uint32_t events =
          k == 0 ? core::kContactStarted : (k == 2 * ticks ? core::kContactEnded : 0u);
      samples.push_back(sampleAt(k, Eigen::Vector3d(0, 0, 45 - d),
                                 k < 2 * ticks ? ToolState::Probing : ToolState::Free, events));
    }
    return samples;
  };
  EXPECT_NEAR(metricValue(computeMetrics(press(8.0), scenario), "task_progress"), 1.0, 1e-9);
  EXPECT_NEAR(metricValue(computeMetrics(press(4.0), scenario), "task_progress"), 0.5, 1e-9);
  // In and back out: the ideal path of a probe from its target is twice the depth.
  EXPECT_NEAR(metricValue(computeMetrics(press(8.0), scenario), "economy_of_motion"), 1.0, 1e-9);
  // A grasp is not a probe.
  std::vector<ServoSample> grasp;
  appendPull(grasp, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, -0.01), 800);
  EXPECT_EQ(metricValue(computeMetrics(grasp, scenario), "task_progress"), 0.0);
  EXPECT_EQ(metricValue(computeMetrics(press(8.0), scenario), "grasp_count"), 1.0);
}

TEST(MetricsTest, EconomyIsTheIdealPathOverThePathTaken) {
  // From 20 mm above the target straight down to it, then the 20 mm pull: ideal = actual.
  std::vector<ServoSample> samples;
  for (int k = 0; k < 200; ++k) {
    samples.push_back(sampleAt(k, Eigen::Vector3d(0, 0, 65 - 0.1 * k), ToolState::Free));
  }
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 1000);
  EXPECT_NEAR(metricValue(computeMetrics(samples, retractScenario()), "economy_of_motion"), 1.0,
              1e-9);
  // A 10 mm detour out and back first: 60 mm for an ideal 40.
  std::vector<ServoSample> detour;
  for (int k = 0; k < 200; ++k) {
    const double x = 10.0 - std::abs(k - 100) * 0.1;
    detour.push_back(sampleAt(k, Eigen::Vector3d(x, 0, 65), ToolState::Free));
  }
  for (const ServoSample& s : samples) {
    ServoSample moved = s;
    moved.tick += 200;
    moved.time_s += 0.2;
    detour.push_back(moved);
  }
  const std::vector<Metric> m = computeMetrics(detour, retractScenario());
  EXPECT_NEAR(metricValue(m, "path_length_mm"), 60.0, 1e-9);
  EXPECT_NEAR(metricValue(m, "economy_of_motion"), 40.0 / 60.0, 1e-9);
}

TEST(MetricsTest, CompletionTimeEndsAtTheLastRelease) {
  std::vector<ServoSample> samples;
  for (int k = 0; k < 500; ++k) {
    samples.push_back(sampleAt(k, Eigen::Vector3d(0, 0, 46), ToolState::Free));
  }
  appendPull(samples, Eigen::Vector3d(0, 0, 46), Eigen::Vector3d(0, 0, 0.02), 1000);  // ends 1.5
  for (int k = 0; k < 500; ++k) {
    samples.push_back(
        sampleAt(static_cast<int>(samples.size()), Eigen::Vector3d(0, 0, 66), ToolState::Free));
  }
  EXPECT_NEAR(metricValue(computeMetrics(samples, retractScenario()), "completion_time_s"), 1.5,
              1e-12);
  // Still grasping at the end: the whole session.
  samples.resize(1200);
  EXPECT_NEAR(metricValue(computeMetrics(samples, retractScenario()), "completion_time_s"), 1.199,
              1e-12);
}

TEST(MetricsTest, StrainUnitsAndAbsentMetrics) {
  std::vector<ServoSample> samples;
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 100);
  samples[40].maxStrain = 0.31;
  samples[41].maxStrain = 0.12;
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_EQ(metricValue(m, "max_strain"), 0.31);
  EXPECT_TRUE(std::isnan(metricValue(m, "no_such_metric")));
  const std::map<std::string, std::string> units = {
      {"completion_time_s", "s"},  {"path_length_mm", "mm"},
      {"economy_of_motion", "1"},  {"peak_force_N", "N"},
      {"mean_force_N", "N"},       {"rms_force_N", "N"},
      {"time_above_safe_s", "s"},  {"force_time_above_safe_Ns", "N*s"},
      {"peak_torque_Nmm", "N*mm"}, {"max_strain", "1"},
      {"grasp_count", "1"},        {"rms_jerk_mmps3", "mm/s^3"},
      {"slip_count", "1"},         {"crush_count", "1"},
      {"crush_severity", "1"},     {"tear_count", "1"},
      {"max_damage", "1"},         {"task_progress", "1"}};
  ASSERT_EQ(m.size(), units.size());
  for (const Metric& metric : m) {
    ASSERT_TRUE(units.count(metric.name)) << metric.name;
    EXPECT_EQ(metric.unit, units.at(metric.name)) << metric.name;
    EXPECT_TRUE(std::isfinite(metric.value)) << metric.name;
  }
  // No samples: every metric is there, and zero.
  for (const Metric& metric : computeMetrics({}, retractScenario())) {
    EXPECT_EQ(metric.value, 0.0) << metric.name;
  }
}

TEST(MetricsTest, BadPosesAreLeftOut) {
  // A non-finite pose (the device glitched): the two steps around it are left out of the path,
  // and every metric stays finite.
  std::vector<ServoSample> samples;
  appendPull(samples, Eigen::Vector3d(0, 0, 45), Eigen::Vector3d(0, 0, 0.02), 1000);
  samples[500].position_mm[2] = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Metric> m = computeMetrics(samples, retractScenario());
  EXPECT_NEAR(metricValue(m, "path_length_mm"), 20.0 - 2 * 0.02, 1e-9);
  EXPECT_NEAR(metricValue(m, "task_progress"), 1.0, 1e-9);
  for (const Metric& metric : m) EXPECT_TRUE(std::isfinite(metric.value)) << metric.name;
}

// The real pipeline on the paper's sphere: scripted device, servo loop, inline lattice builds.
std::vector<ServoSample> runOnSphere(const char* script) {
  const core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  const core::MeshBvh bvh(mesh);
  haptics::ScriptedDevice device(haptics::parseKeyframeScript(script, "inline.json"),
                                 haptics::phantomPremium15_6Dof());
  haptics::ToolSettings tools;
  tools.buildBeside = false;  // inline lattice builds: reproducible
  haptics::ServoLoop loop(device, bvh, tools);
  while (!device.finished()) loop.tick();
  std::vector<ServoSample> samples(loop.tickCount());
  samples.resize(loop.samples().pop(samples.data(), samples.size()));
  return samples;
}

TEST(MetricsTest, PipelineTwistOnTheSphere) {
  Scenario scenario = retractScenario();
  scenario.task.kind = TaskKind::Twist;
  scenario.task.angle_deg = 45.0;
  const std::vector<ServoSample> samples = runOnSphere(R"({"start": {"position_mm": [0, 0, 60]},
    "steps": [{"grasp_at_mm": [0, 0, 46], "approach_s": 0.2},
              {"twist_deg": 45, "axis": [0, 0, 1], "over_s": 1.0},
              {"hold_s": 0.2}, {"release": true}, {"hold_s": 0.3}]})");
  const std::vector<Metric> m = computeMetrics(samples, scenario);
  EXPECT_GE(metricValue(m, "task_progress"), 0.95);
  EXPECT_EQ(metricValue(m, "grasp_count"), 1.0);
  EXPECT_GT(metricValue(m, "peak_torque_Nmm"), 0.0);
}

TEST(MetricsTest, PipelineProbeOnTheSphere) {
  // Down onto the top, then 8 mm into it (the probe's wall starts at a quarter of the 40 mm
  // region, 10 mm), hold and come back out.
  Scenario scenario = retractScenario();
  scenario.task.kind = TaskKind::Probe;
  scenario.task.direction = -Eigen::Vector3d::UnitZ();
  scenario.task.distance_mm = 8.0;
  const std::vector<ServoSample> samples = runOnSphere(R"({"start": {"position_mm": [0, 0, 55]},
    "steps": [{"move_mm": [0, 0, -9.5], "over_s": 0.3},
              {"move_mm": [0, 0, -8.5], "over_s": 1.0},
              {"hold_s": 0.2}, {"move_mm": [0, 0, 18], "over_s": 0.5}, {"hold_s": 0.3}]})");
  const std::vector<Metric> m = computeMetrics(samples, scenario);
  EXPECT_GE(metricValue(m, "task_progress"), 0.95);
  EXPECT_EQ(metricValue(m, "grasp_count"), 1.0);
  EXPECT_GT(metricValue(m, "peak_force_N"), 0.1);
}

TEST(MetricsTest, PipelineInTheAirScoresZero) {
  // The tool waved above the sphere (top at 45 mm), never touching nor grasping it: 25 mm down,
  // 24 mm across and a turn of 30 degrees, as a trainee who never reached the target. No
  // progress for any kind of task, so no points, although it never exceeded the safe force.
  const std::vector<ServoSample> samples = runOnSphere(R"({"start": {"position_mm": [0, 0, 85]},
    "steps": [{"move_mm": [0, 0, -25], "over_s": 1.0}, {"move_mm": [24, 0, 0], "over_s": 1.0},
              {"twist_deg": 30, "axis": [0, 0, 1], "over_s": 0.5}, {"hold_s": 0.2}]})");
  ASSERT_GT(samples.size(), 2500u);
  for (const ServoSample& s : samples) ASSERT_EQ(s.tool, ToolState::Free) << s.tick;
  for (TaskKind kind : {TaskKind::Retract, TaskKind::Twist, TaskKind::Probe}) {
    Scenario scenario = retractScenario();
    scenario.task.kind = kind;
    if (kind == TaskKind::Probe) scenario.task.direction = -Eigen::Vector3d::UnitZ();
    const std::vector<Metric> m = computeMetrics(samples, scenario);
    EXPECT_EQ(metricValue(m, "task_progress"), 0.0);
    EXPECT_EQ(metricValue(m, "grasp_count"), 0.0);
    EXPECT_NEAR(metricValue(m, "path_length_mm"), 49.0, 1e-3);
    EXPECT_EQ(metricValue(m, "time_above_safe_s"), 0.0);
    const Score score = scoreSession(m, scenario);
    EXPECT_EQ(score.total, 0.0);
    for (const ScoreItem& i : score.items) EXPECT_EQ(i.points, 0.0) << i.name;
  }
}

}  // namespace
}  // namespace palpa::data
