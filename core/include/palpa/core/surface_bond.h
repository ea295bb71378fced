#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <span>
#include <vector>

#include "palpa/core/lattice.h"
#include "palpa/core/pose.h"
#include "palpa/core/triangle_mesh.h"

namespace palpa::core {

// Quadrature points of a patch of the organ surface: the centroids and areas of the mesh's
// triangles cut (4-way, recursively) until no edge is longer than `maxEdge_mm`, kept where
// `inside(centroid)` holds.
struct SurfacePatch {
  std::vector<Eigen::Vector3d> points;  // [mm]
  std::vector<double> areas;            // [mm^2]
  double area() const;
};
SurfacePatch surfacePatch(const TriangleMesh& mesh,
                          const std::function<bool(const Eigen::Vector3d&)>& inside,
                          const Eigen::AlignedBox3d& bounds, double maxEdge_mm);

// Points every `spacing` [mm] along the curves where the surface crosses the height z: the
// edge of a support glued below z.
std::vector<Eigen::Vector3d> levelCrossings(const TriangleMesh& mesh, double z, double spacing);

// Drops the points that lie within `reach(point)` [mm] of any of `outside`: the patch eroded
// from its edge, where `outside` samples the surface just beyond it.
void erodePatch(SurfacePatch& patch, const std::vector<Eigen::Vector3d>& outside,
                const std::function<double(const Eigen::Vector3d&)>& reach);

// One cell's share of a bond: for the points p in the cell with trilinear weights w_pa and
// spring constants h_p = stiffness per area x A_p,
//   g_ab = sum h_p w_pa w_pb [mN/mm],  m_a = sum h_p w_pa [mN/mm],
//   d_a = sum h_p w_pa (X_p - p0) [mN].
struct BondCell {
  std::array<int, 8> nodes{};
  Eigen::Matrix<double, 3, 8> rest = Eigen::Matrix<double, 3, 8>::Zero();  // X_a [mm]
  Eigen::Matrix<double, 8, 8> g = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 8, 1> m = Eigen::Matrix<double, 8, 1>::Zero();
  Eigen::Matrix<double, 3, 8> d = Eigen::Matrix<double, 3, 8>::Zero();
};

// Surface points held by a rigid body, the jaw or the organ's support, through the cells
// they lie in: a zero-length spring from each embedded point x_p = sum_a w_pa x_a to its
// place on the body y_p = c + R (X_p - p0), with (c, R) the body's pose relative to its
// pose at rest (c = p0, R = I). The energy is quadratic in the node displacements u = x - X;
// since the embedding reproduces rest positions, sum_b g_ab X_b = m_a p0 + d_a, so with
// dc = c - p0 and dR = R - I (every term vanishing at rest, without cancellation):
//   E = 1/2 sum_p h_p |x_p - y_p|^2,  f_a = -(sum_b g_ab u_b - m_a dc - dR d_a),
// its stiffness the constant g (x) I3, and the wrench on the body
//   F = sum_a m_a u_a - M dc - dR D,
//   T = sum_a (R d_a) x u_a - (R D) x dc + sum_p h_p (R e_p) x e_p  (about c),
// with M = sum m_a, D = sum d_a. Allocation-free after construction.
class SurfaceBond {
 public:
  SurfaceBond() = default;
  // Embeds the patch in the lattice; h_p = stiffnessPerArea(cell) A_p [mN/mm^3 x mm^2].
  SurfaceBond(const Lattice& lattice, const SurfacePatch& patch,
              const std::function<double(int cell)>& stiffnessPerArea,
              const Eigen::Vector3d& referencePoint);

  // Room for `cells` bond cells, so that reembed() allocates nothing while it needs no more.
  void reserveCells(int cells) { m_cells.reserve(static_cast<size_t>(cells)); }
  // Embeds `points` (areas [mm^2]) afresh in place of the bond's own, about `reference`, with
  // h_p = stiffnessTimesCell / L_cell x A_p (gamma E for a bond of gamma E / L_cell per
  // area): a footprint that moved on the organ. Points outside the lattice, and those whose
  // cell finds no room left in the reserved capacity, are left out. When none is left the bond
  // is kept as it was and false is returned. Allocation-free within the reserved capacity.
  bool reembed(const Lattice& lattice, std::span<const Eigen::Vector3d> points,
               std::span<const double> areas, double stiffnessTimesCell,
               const Eigen::Vector3d& reference) noexcept;

  bool empty() const noexcept { return m_cells.empty(); }
  int pointCount() const noexcept { return m_points; }
  int cellCount() const noexcept { return static_cast<int>(m_cells.size()); }
  double area() const noexcept { return m_area; }  // of the embedded points [mm^2]
  // M = sum h_p [mN/mm]: the body's force changes by -M dc when it moves by dc.
  double stiffness() const noexcept { return m_totalM; }
  const Eigen::Vector3d& referencePoint() const noexcept { return m_reference; }
  std::span<const BondCell> cells() const noexcept { return m_cells; }

  // Each with every h_p times `scale` (a bond that is letting go).
  void addForces(const Eigen::Matrix3Xd& x, const Eigen::Vector3d& c, const Eigen::Matrix3d& R,
                 Eigen::Matrix3Xd& f, double scale = 1.0) const noexcept;
  void addProduct(const Eigen::Matrix3Xd& u, Eigen::Matrix3Xd& y,
                  double scale = 1.0) const noexcept;  // y += scale g u
  void addDiagonal(Eigen::Matrix3Xd& diagonal, double scale = 1.0) const noexcept;
  double energy(const Eigen::Matrix3Xd& x, const Eigen::Vector3d& c, const Eigen::Matrix3d& R,
                double scale = 1.0) const noexcept;
  // The force and torque [mN, mN*mm] the bonded surface exerts on the body.
  Wrench wrench(const Eigen::Matrix3Xd& x, const Eigen::Vector3d& c,
                const Eigen::Matrix3d& R) const noexcept;

 private:
  // Adds point p (at `point`, in `cell` at rst, spring constant h) to bond cell b.
  void addPoint(BondCell& b, const Eigen::Vector3d& point, const Eigen::Vector3d& rst, double h,
                double area) noexcept;

  std::vector<BondCell> m_cells;
  Eigen::Vector3d m_reference = Eigen::Vector3d::Zero();
  double m_totalM = 0.0;                               // M [mN/mm]
  Eigen::Vector3d m_totalD = Eigen::Vector3d::Zero();  // D [mN]
  Eigen::Matrix3d m_second = Eigen::Matrix3d::Zero();  // sum h_p e_p e_p^T [mN*mm]
  double m_area = 0.0;
  int m_points = 0;
};

}  // namespace palpa::core
