#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "palpa/core/lattice.h"

namespace palpa::core {

// The tangents of the Coons patches at each lattice node, per parameter direction (paper
// sec. 2.3): the vector to the connected node in that direction, or the mean of the two
// vectors where there are two. At the operation node they are the grasp-start tangents
// turned by the finger's rotation since then; at fixed nodes they never change.
class NodeTangents {
 public:
  NodeTangents() = default;
  explicit NodeTangents(const Lattice& lattice);

  // From the node positions (3 x #nodes [mm]) and the finger's rotation since grasp start;
  // once the finger has let go (operationNodeHeld false) the operation node is like any other.
  void update(const Eigen::Matrix3Xd& positions, const Eigen::Quaterniond& fingerRotation,
              bool operationNodeHeld = true) noexcept;

  // 3 x #nodes tangents along axis 0 (r), 1 (s) or 2 (t) [mm per unit parameter].
  const Eigen::Matrix3Xd& along(int axis) const noexcept { return m_tangents[axis]; }

 private:
  // The node joined by a cell edge per axis, -1 if none.
  std::array<std::vector<int>, 3> m_plus, m_minus;
  std::vector<std::uint8_t> m_fixed;
  int m_operationNode = -1;
  double m_cellSize = 0.0;
  std::array<Eigen::Matrix3Xd, 3> m_tangents;
};

}  // namespace palpa::core
