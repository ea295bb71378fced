#include "palpa/data/key_frames.h"

#include <Eigen/Geometry>
#include <cmath>
#include <utility>

namespace palpa::data {
namespace {

Eigen::Vector3d positionOf(const core::ServoSample& s) {
  return {s.position_mm[0], s.position_mm[1], s.position_mm[2]};
}

Eigen::Quaterniond orientationOf(const core::ServoSample& s) {
  return Eigen::Quaterniond(s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3])
      .normalized();
}

// The first index whose value comes within 1% of the largest, if that exceeds `least`.
std::int64_t firstNearPeak(const std::vector<double>& value, double least) {
  double peak = 0.0;
  for (double v : value) peak = std::max(peak, v);
  if (!(peak > least)) return -1;
  for (std::size_t k = 0; k < value.size(); ++k) {
    if (value[k] >= 0.99 * peak) return static_cast<std::int64_t>(k);
  }
  return -1;
}

}  // namespace

std::vector<KeyFrame> chooseKeyFrames(std::span<const core::ServoSample> samples) {
  std::vector<KeyFrame> frames;
  if (samples.empty()) return frames;
  frames.push_back({"rest", 0});
  const double pi = 3.14159265358979323846;
  std::vector<double> distance(samples.size(), 0.0), angle(samples.size(), 0.0);
  Eigen::Vector3d startPosition = Eigen::Vector3d::Zero();
  Eigen::Quaterniond startOrientation = Eigen::Quaterniond::Identity();
  bool probe = false;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const core::ServoSample& s = samples[k];
    if (!core::inContact(s)) continue;
    if (core::startsContact(k == 0 ? nullptr : &samples[k - 1], s)) {
      startPosition = positionOf(s);
      startOrientation = orientationOf(s);
    }
    probe = probe || s.tool == core::ToolState::Probing;
    distance[k] = (positionOf(s) - startPosition).norm();
    angle[k] = orientationOf(s).angularDistance(startOrientation);
  }
  const std::int64_t pulled = firstNearPeak(distance, 2.0);
  if (pulled >= 0)
    frames.push_back({probe ? "pressed" : "pulled", static_cast<std::uint64_t>(pulled)});
  const std::int64_t twisted = firstNearPeak(angle, 5.0 * pi / 180.0);
  if (twisted >= 0) frames.push_back({"twisted", static_cast<std::uint64_t>(twisted)});
  std::size_t peak = 0;
  double peakForce = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double f = Eigen::Vector3d(samples[k].simForce_mN[0], samples[k].simForce_mN[1],
                                     samples[k].simForce_mN[2])
                         .norm();
    if (f > peakForce) {
      peakForce = f;
      peak = k;
    }
  }
  if (peakForce > 0.0) frames.push_back({"peak_force", peak});
  // The trainee's mistakes, where they first happen.
  for (const auto& [name, bits] : {std::pair<const char*, std::uint32_t>{"slip", core::kSlipped},
                                   {"bruise", core::kCrushed | core::kTorn}}) {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if ((samples[k].toolEvents & bits) == 0) continue;
      frames.push_back({name, k});
      break;
    }
  }
  frames.push_back({"end", samples.size() - 1});
  return frames;
}

}  // namespace palpa::data
