#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "palpa/core/lattice.h"
#include "palpa/core/pose.h"

namespace palpa::core {

// Eq. (2): stiffness [mN/mm] of the coupling spring to a node at distance r [mm] from the
// operation point, h(r) = (alpha V / 2) (cos(pi r / r0) + 1) for r <= r0, else 0, with V the
// cell volume [mm^3] and alpha [kg/(s^2 mm^3)].
double couplingStiffness(double r_mm, double r0_mm, double alpha, double cellVolume_mm3) noexcept;

// The finger's grip on the lattice: zero-length springs from anchors that move rigidly with
// the finger to the nodes within r0 of the operation point (the operation node itself is
// driven directly). Computes anchors and the wrench on the hand.
class FingerCoupling {
 public:
  FingerCoupling() = default;
  FingerCoupling(const Lattice& lattice, const Pose& graspPose, double r0_mm, double alpha);

  std::span<const int> nodes() const noexcept { return m_nodes; }
  std::span<const double> stiffness() const noexcept { return m_stiffness; }

  // a_i = p + R R0^T (X_i - p0): the grasp-start offsets carried by the finger's motion.
  void anchors(const Pose& finger, Eigen::Matrix3Xd& out) const noexcept;

  // Wrench on the hand: force = sum h_i (x_i - a_i) + the lattice's force on the operation
  // node [mN]; torque = sum (a_i - p) x h_i (x_i - a_i) about the fingertip [mN*mm].
  Wrench wrench(const Pose& finger, const Eigen::Matrix3Xd& anchors,
                const Eigen::Matrix3Xd& positions,
                const Eigen::Vector3d& operationNodeForce) const noexcept;

 private:
  Pose m_graspPose;
  std::vector<int> m_nodes;
  std::vector<double> m_stiffness;  // [mN/mm]
  Eigen::Matrix3Xd m_offsets;       // 3 x #coupled, X_i - p0 in the grasp frame [mm]
};

}  // namespace palpa::core
