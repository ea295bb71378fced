#pragma once

#include <Eigen/Core>

namespace palpa::ui {

// A scenario's task as the view draws it: the target on the organ with its tolerance as a
// ring, and the motion asked for, whose progress fills as the trainee goes.
enum class TaskShape {
  Arrow,  // a pull or a press: `distance_mm` along `direction` from the target
  Arc,    // a twist: `angle_rad` about `direction` through the target
};

struct TaskMarker {
  TaskShape shape = TaskShape::Arrow;
  Eigen::Vector3d target_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();     // the surface's at the target, unit
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit
  double tolerance_mm = 10.0;                            // the ring's radius
  double distance_mm = 20.0;
  double angle_rad = 0.0;
};

}  // namespace palpa::ui
