#pragma once

#include <istream>
#include <limits>
#include <string>
#include <vector>

#include "palpa/core/pose.h"

namespace palpa::haptics {

struct TrajectorySample {
  double t = 0.0;  // [s]
  core::Pose pose;
  bool button = false;  // grasp held
  // The jaws' pinch force the script asks for [N] (keyframe scripts' grip_N); NaN: the tool's.
  double grip_N = std::numeric_limits<double>::quiet_NaN();
};

// A scripted stylus path from CSV, header `t,x,y,z,qw,qx,qy,qz,button`: seconds, mm, a unit
// quaternion, and 1 while the grasp is held. Times must increase strictly.
class Trajectory {
 public:
  // Throw palpa::LoadError naming the file and line.
  static Trajectory load(const std::string& path);
  static Trajectory parse(std::istream& in, const std::string& name);
  // Rows made elsewhere (the keyframe script); times must increase strictly.
  static Trajectory fromRows(std::vector<TrajectorySample> rows, const std::string& name);

  double startTime() const { return m_rows.front().t; }
  double endTime() const { return m_rows.back().t; }
  const std::vector<TrajectorySample>& rows() const { return m_rows; }

  // The pose at time t: position interpolated linearly and orientation by slerp between the
  // rows around t; the button and the grip as in the last row at or before t. Clamped at both
  // ends.
  TrajectorySample sample(double t) const noexcept;

 private:
  std::vector<TrajectorySample> m_rows;
};

}  // namespace palpa::haptics
