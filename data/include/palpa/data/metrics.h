#pragma once

#include <span>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"
#include "palpa/data/scenario.h"
#include "palpa/data/session_store.h"

namespace palpa::data {

// The session's metrics from its 1 kHz samples, in report units (s, mm, N, N*s, N*mm):
//   completion_time_s     from the first sample to the end of the last grasp or contact
//   path_length_mm        sum of |dp| of the tip
//   economy_of_motion     the task's ideal path (start -> target -> task distance) over the
//                         path length: 1 is a straight, purposeful motion
//   peak_force_N, mean_force_N, rms_force_N   of the force between tool and tissue (the
//                         simulation's, before the device's safety clamps what the hand
//                         feels), over the samples in contact (grasping or probing)
//   time_above_safe_s     time with that |F| above the scenario's safe force
//   force_time_above_safe_Ns   integral of (|F| - safe) over that time
//   peak_torque_Nmm       of the tissue's torque
//   max_strain            the lattice's largest spring strain (tissue damage proxy)
//   grasp_count           grasps and probe contacts started
//   slip_count            the times the tissue slid out of the jaws (kSlipped)
//   crush_count, tear_count   the jaws' crushes (kCrushed) and tears (kTorn)
//   crush_severity        the sum of the crushes' severities (the sample's damage: the pressure
//                         over the crush threshold, >= 1)
//   max_damage            the largest severity of a crush or tear (0 without any)
//   rms_jerk_mmps3        RMS of the tip's third derivative (smoothness; lower is smoother)
//   task_progress         0..1: how much of the task was achieved (pulled distance,
//                         twist angle or press depth over the scenario's), 0 without a grasp
//                         (or contact, for a probe task) within the target's tolerance
//
// A two-handed session (samples of hand 1 too) has each hand's metrics under its prefix
// ("left_peak_force_N", "right_path_length_mm", ...), from that hand's samples alone, and the
// names above for both hands together, which the rubric scores: summed where the amounts add
// up (path_length_mm, time_above_safe_s, force_time_above_safe_Ns, grasp_count), the worse
// hand's otherwise (the larger peak, mean and RMS force, torque, strain, jerk and completion
// time; the smaller economy), and the larger task_progress (the hand that did the task).
// A one-handed session has the names above only, exactly as before.
std::vector<Metric> computeMetrics(std::span<const core::ServoSample> samples,
                                   const Scenario& scenario);
// "left_" (hand 0) or "right_" (hand 1).
const char* handPrefix(int hand) noexcept;
// One hand's metrics of a two-handed session, without the prefix: scoreSession of them is
// that hand's score. Empty for a one-handed session.
std::vector<Metric> handMetrics(std::span<const Metric> metrics, int hand);

struct ScoreItem {
  std::string name;        // "completion", "force", "time", "economy", "smoothness", "tissue",
                           // "damage"
  double weight = 0.0;     // normalised
  double subscore = 0.0;   // 0..1, as the criterion grades its metric
  double rawPoints = 0.0;  // weight * subscore * 100: what a completed task would earn
  double factor = 1.0;     // the task's completion applied: 1 for "completion" itself
  double points = 0.0;     // rawPoints * factor
  std::string reason;      // e.g. "1.2 s above 2 N (x 0.5: 50% of the task done)"
};

struct Score {
  double total = 0.0;       // 0..100, the sum of the points
  double completion = 0.0;  // 0..1, the task's completion (task_progress) scaling the others
  std::vector<ScoreItem> items;
};

// The scenario's rubric applied to the metrics. Only work done counts: the task criterion
// ("completion") grades task_progress itself, and every other criterion's points are scaled by
// the completion fraction clamp(task_progress, 0, 1), 0 when it is missing. A session that never
// grasped (or, for a probe, touched) within the target's tolerance scores 0; a completed task
// (task_progress 1) scores each criterion in full.
Score scoreSession(std::span<const Metric> metrics, const Scenario& scenario);
// A two-handed session's: appends "left_score" and "right_score" [points], each hand scored by
// the same rubric on its own metrics (handMetrics). Nothing for a one-handed session.
void addHandScores(std::vector<Metric>& metrics, const Scenario& scenario);
// {"total", "completion", "items": [{"name", "weight", "subscore", "raw_points",
//  "completion_factor", "points", "reason"}]}
std::string scoreJson(const Score& score);
double metricValue(std::span<const Metric> metrics, const std::string& name);  // NaN if absent
// task_progress of samples[0..k] for every k, in one pass (0..1, non-decreasing): what a
// replay shows as the trainee goes.
std::vector<double> taskProgressSoFar(std::span<const core::ServoSample> samples,
                                      const ScenarioTask& task);
// When the rubric's time item reaches 0 [s from the session's start]: the trainer's time out.
double timeOut_s(const Scenario& scenario);

}  // namespace palpa::data
