#include "palpa/core/node_tangents.h"

namespace palpa::core {

NodeTangents::NodeTangents(const Lattice& lattice)
    : m_fixed(lattice.fixed),
      m_operationNode(lattice.operationNode),
      m_cellSize(lattice.grid.cellSize) {
  const int nodes = lattice.nodeCount();
  for (int axis = 0; axis < 3; ++axis) {
    m_plus[axis].assign(nodes, -1);
    m_minus[axis].assign(nodes, -1);
    m_tangents[axis].resize(3, nodes);
  }
  // Connected along an axis: joined by a level-0 cell edge, a spring one grid step long. A
  // node one step away with no spring to it belongs to another cell across an empty one.
  for (const Spring& spring : lattice.springs) {
    const Eigen::Vector3i step = lattice.nodeGrid[spring.j] - lattice.nodeGrid[spring.i];
    if (step.cwiseAbs().sum() != 1) continue;
    int axis = 0;
    while (step[axis] == 0) ++axis;
    const int low = step[axis] > 0 ? spring.i : spring.j;
    const int high = step[axis] > 0 ? spring.j : spring.i;
    m_plus[axis][low] = high;
    m_minus[axis][high] = low;
  }
  update(lattice.restPositions, Eigen::Quaterniond::Identity());
}

void NodeTangents::update(const Eigen::Matrix3Xd& x, const Eigen::Quaterniond& fingerRotation,
                          bool operationNodeHeld) noexcept {
  const Eigen::Matrix3d rotation = fingerRotation.toRotationMatrix();
  const int nodes = static_cast<int>(m_fixed.size());
  for (int axis = 0; axis < 3; ++axis) {
    // Rest tangent: the cell edge along this axis.
    const Eigen::Vector3d rest = m_cellSize * Eigen::Vector3d::Unit(axis);
    Eigen::Matrix3Xd& out = m_tangents[axis];
    for (int node = 0; node < nodes; ++node) {
      if (m_fixed[node]) {
        out.col(node) = rest;
        continue;
      }
      if (node == m_operationNode && operationNodeHeld) {
        out.col(node) = rotation * rest;
        continue;
      }
      const int plus = m_plus[axis][node];
      const int minus = m_minus[axis][node];
      if (plus >= 0 && minus >= 0) {
        out.col(node) = 0.5 * (x.col(plus) - x.col(minus));
      } else if (plus >= 0) {
        out.col(node) = x.col(plus) - x.col(node);
      } else if (minus >= 0) {
        out.col(node) = x.col(node) - x.col(minus);
      } else {
        // A node of coarser cells only: those cells take their own edges as tangents.
        out.col(node) = rest;
      }
    }
  }
}

}  // namespace palpa::core
