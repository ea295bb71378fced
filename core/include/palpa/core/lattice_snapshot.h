#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace palpa::core {

// What the render side needs of the lattice at one instant. Plain data, sized at grasp start
// and copied into by the servo loop without allocating.
struct LatticeSnapshot {
  Eigen::Matrix3Xd positions;                                          // 3 x #nodes [mm]
  Eigen::Quaterniond fingerRotation = Eigen::Quaterniond::Identity();  // q(t) q0^-1
  bool operationNodeHeld = true;  // false once released: its tangents then follow the nodes
  std::uint64_t tick = 0;
};

}  // namespace palpa::core
