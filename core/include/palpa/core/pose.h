#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace palpa::core {

// A rigid pose: position [mm] and orientation (unit quaternion, body to world).
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

// Force [mN] and torque [mN*mm]. For the finger wrench, force is what the device applies
// to the hand, so it points against the pull.
struct Wrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
};

}  // namespace palpa::core
