#include "palpa/core/surface_bond.h"

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <unordered_map>

namespace palpa::core {
namespace {

void cutTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                 double maxEdge, const std::function<bool(const Eigen::Vector3d&)>& inside,
                 SurfacePatch& out, int depth) {
  const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  if (longest <= maxEdge || depth >= 12) {
    const Eigen::Vector3d centroid = (a + b + c) / 3.0;
    if (!inside(centroid)) return;
    out.points.push_back(centroid);
    out.areas.push_back(0.5 * (b - a).cross(c - a).norm());
    return;
  }
  const Eigen::Vector3d ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
  cutTriangle(a, ab, ca, maxEdge, inside, out, depth + 1);
  cutTriangle(ab, b, bc, maxEdge, inside, out, depth + 1);
  cutTriangle(ca, bc, c, maxEdge, inside, out, depth + 1);
  cutTriangle(ab, bc, ca, maxEdge, inside, out, depth + 1);
}

}  // namespace

double SurfacePatch::area() const {
  double total = 0.0;
  for (const double a : areas) total += a;
  return total;
}

SurfacePatch surfacePatch(const TriangleMesh& mesh,
                          const std::function<bool(const Eigen::Vector3d&)>& inside,
                          const Eigen::AlignedBox3d& bounds, double maxEdge) {
  SurfacePatch patch;
  const Eigen::Matrix3Xd& x = mesh.positions();
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3i v = mesh.triangles().col(t);
    Eigen::AlignedBox3d box(x.col(v[0]));
    box.extend(x.col(v[1]));
    box.extend(x.col(v[2]));
    if (!box.intersects(bounds)) continue;
    cutTriangle(x.col(v[0]), x.col(v[1]), x.col(v[2]), maxEdge, inside, patch, 0);
  }
  return patch;
}

std::vector<Eigen::Vector3d> levelCrossings(const TriangleMesh& mesh, double z, double spacing) {
  std::vector<Eigen::Vector3d> out;
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    Eigen::Vector3d ends[2];
    int found = 0;
    for (int c = 0; c < 3 && found < 2; ++c) {
      const Eigen::Vector3d a = mesh.corner(t, c), b = mesh.corner(t, (c + 1) % 3);
      if ((a.z() <= z) == (b.z() <= z)) continue;
      ends[found++] = a + (z - a.z()) / (b.z() - a.z()) * (b - a);
    }
    if (found < 2) continue;
    const int steps =
        std::max(1, static_cast<int>(std::ceil((ends[1] - ends[0]).norm() / spacing)));
    for (int k = 0; k <= steps; ++k)
      out.push_back(ends[0] + (ends[1] - ends[0]) * (double(k) / steps));
  }
  return out;
}

void erodePatch(SurfacePatch& patch, const std::vector<Eigen::Vector3d>& outside,
                const std::function<double(const Eigen::Vector3d&)>& reach) {
  if (outside.empty() || patch.points.empty()) return;
  double largest = 0.0;
  for (const Eigen::Vector3d& p : patch.points) largest = std::max(largest, reach(p));
  if (!(largest > 0.0)) return;
  // A hash of the outside points on cells of the largest reach: each query looks at 27.
  auto keyOf = [largest](const Eigen::Vector3d& p) {
    const Eigen::Vector3i c = (p / largest).array().floor().cast<int>();
    return (static_cast<std::int64_t>(c.x() & 0x1fffff) << 42) |
           (static_cast<std::int64_t>(c.y() & 0x1fffff) << 21) |
           static_cast<std::int64_t>(c.z() & 0x1fffff);
  };
  std::unordered_map<std::int64_t, std::vector<int>> buckets;
  for (size_t k = 0; k < outside.size(); ++k)
    buckets[keyOf(outside[k])].push_back(static_cast<int>(k));
  SurfacePatch kept;
  for (size_t p = 0; p < patch.points.size(); ++p) {
    const Eigen::Vector3d& x = patch.points[p];
    const double r = reach(x);
    bool near = false;
    for (int dz = -1; dz <= 1 && !near; ++dz) {
      for (int dy = -1; dy <= 1 && !near; ++dy) {
        for (int dx = -1; dx <= 1 && !near; ++dx) {
          const auto found = buckets.find(keyOf(x + largest * Eigen::Vector3d(dx, dy, dz)));
          if (found == buckets.end()) continue;
          for (const int k : found->second) {
            if ((outside[k] - x).squaredNorm() < r * r) {
              near = true;
              break;
            }
          }
        }
      }
    }
    if (near) continue;
    kept.points.push_back(x);
    kept.areas.push_back(patch.areas[p]);
  }
  patch = std::move(kept);
}

SurfaceBond::SurfaceBond(const Lattice& lattice, const SurfacePatch& patch,
                         const std::function<double(int cell)>& stiffnessPerArea,
                         const Eigen::Vector3d& referencePoint)
    : m_reference(referencePoint) {
  std::map<int, int> bondOfCell;
  for (size_t p = 0; p < patch.points.size(); ++p) {
    Eigen::Vector3d rst;
    const int cell = lattice.locate(patch.points[p], rst);
    if (cell < 0) continue;
    auto [it, added] = bondOfCell.emplace(cell, static_cast<int>(m_cells.size()));
    if (added) {
      BondCell b;
      b.nodes = lattice.cellNodes[cell];
      for (int c = 0; c < 8; ++c) b.rest.col(c) = lattice.restPositions.col(b.nodes[c]);
      m_cells.push_back(b);
    }
    addPoint(m_cells[it->second], patch.points[p], rst, stiffnessPerArea(cell) * patch.areas[p],
             patch.areas[p]);
  }
}

void SurfaceBond::addPoint(BondCell& b, const Eigen::Vector3d& point, const Eigen::Vector3d& rst,
                           double h, double area) noexcept {
  // Trilinear weights of the 8 corners, corner c at offset bits (x, y, z).
  Eigen::Matrix<double, 8, 1> w;
  for (int c = 0; c < 8; ++c) w[c] = trilinearWeight(c, rst);
  const Eigen::Vector3d e = point - m_reference;
  b.g += h * w * w.transpose();
  b.m += h * w;
  b.d += h * e * w.transpose();
  m_totalM += h;
  m_totalD += h * e;
  m_second += h * e * e.transpose();
  m_area += area;
  ++m_points;
}

bool SurfaceBond::reembed(const Lattice& lattice, std::span<const Eigen::Vector3d> points,
                          std::span<const double> areas, double stiffnessTimesCell,
                          const Eigen::Vector3d& reference) noexcept {
  Eigen::Vector3d rst;
  bool any = false;
  for (size_t p = 0; p < points.size() && !any; ++p) any = lattice.locate(points[p], rst) >= 0;
  if (!any) return false;
  m_cells.clear();  // keeps the capacity
  m_reference = reference;
  m_totalM = 0.0;
  m_totalD.setZero();
  m_second.setZero();
  m_area = 0.0;
  m_points = 0;
  // A footprint lies in a few cells (a 5 mm jaw in 2.5 mm cells: ~10): a linear search.
  for (size_t p = 0; p < points.size(); ++p) {
    const int cell = lattice.locate(points[p], rst);
    if (cell < 0) continue;
    const std::array<int, 8>& nodes = lattice.cellNodes[cell];
    BondCell* b = nullptr;
    for (BondCell& c : m_cells) {
      if (c.nodes == nodes) b = &c;
    }
    if (b == nullptr) {
      if (m_cells.size() == m_cells.capacity()) continue;
      b = &m_cells.emplace_back();
      b->nodes = nodes;
      for (int c = 0; c < 8; ++c) b->rest.col(c) = lattice.restPositions.col(nodes[c]);
    }
    addPoint(*b, points[p], rst, stiffnessTimesCell / lattice.cellSize(cell) * areas[p], areas[p]);
  }
  return true;
}

namespace {

Eigen::Matrix<double, 3, 8> displacements(const BondCell& b, const Eigen::Matrix3Xd& x) noexcept {
  Eigen::Matrix<double, 3, 8> u;
  for (int a = 0; a < 8; ++a) u.col(a) = x.col(b.nodes[a]) - b.rest.col(a);
  return u;
}

}  // namespace

void SurfaceBond::addForces(const Eigen::Matrix3Xd& x, const Eigen::Vector3d& c,
                            const Eigen::Matrix3d& R, Eigen::Matrix3Xd& f,
                            double scale) const noexcept {
  const Eigen::Vector3d dc = c - m_reference;
  const Eigen::Matrix3d dR = R - Eigen::Matrix3d::Identity();
  for (const BondCell& b : m_cells) {
    const Eigen::Matrix<double, 3, 8> pull =
        displacements(b, x) * b.g - dc * b.m.transpose() - dR * b.d;
    for (int a = 0; a < 8; ++a) f.col(b.nodes[a]) -= scale * pull.col(a);
  }
}

void SurfaceBond::addProduct(const Eigen::Matrix3Xd& u, Eigen::Matrix3Xd& y,
                             double scale) const noexcept {
  for (const BondCell& b : m_cells) {
    Eigen::Matrix<double, 3, 8> us;
    for (int a = 0; a < 8; ++a) us.col(a) = u.col(b.nodes[a]);
    const Eigen::Matrix<double, 3, 8> gu = us * b.g;
    for (int a = 0; a < 8; ++a) y.col(b.nodes[a]) += scale * gu.col(a);
  }
}

void SurfaceBond::addDiagonal(Eigen::Matrix3Xd& diagonal, double scale) const noexcept {
  for (const BondCell& b : m_cells) {
    for (int a = 0; a < 8; ++a) diagonal.col(b.nodes[a]).array() += scale * b.g(a, a);
  }
}

double SurfaceBond::energy(const Eigen::Matrix3Xd& x, const Eigen::Vector3d& c,
                           const Eigen::Matrix3d& R, double scale) const noexcept {
  // 1/2 u^T g u - sum u_a . (m_a dc + dR d_a) + 1/2 sum h |dc + dR e_p|^2
  const Eigen::Vector3d dc = c - m_reference;
  const Eigen::Matrix3d dR = R - Eigen::Matrix3d::Identity();
  double e = 0.5 * (m_totalM * dc.squaredNorm() + 2.0 * dc.dot(dR * m_totalD) +
                    (dR.transpose() * dR * m_second).trace());
  for (const BondCell& b : m_cells) {
    const Eigen::Matrix<double, 3, 8> u = displacements(b, x);
    const Eigen::Matrix<double, 3, 8> gu = u * b.g;
    const Eigen::Matrix<double, 3, 8> anchor = dc * b.m.transpose() + dR * b.d;
    e += 0.5 * (u.array() * gu.array()).sum() - (u.array() * anchor.array()).sum();
  }
  return scale * e;
}

Wrench SurfaceBond::wrench(const Eigen::Matrix3Xd& x, const Eigen::Vector3d& c,
                           const Eigen::Matrix3d& R) const noexcept {
  const Eigen::Vector3d dc = c - m_reference;
  const Eigen::Matrix3d dR = R - Eigen::Matrix3d::Identity();
  Wrench w;
  w.force = -m_totalM * dc - dR * m_totalD;
  // sum h (R e_p) x e_p, from M = R sum h e e^T: T_i = eps_ijk M_jk.
  const Eigen::Matrix3d turn = R * m_second;
  w.torque =
      Eigen::Vector3d(turn(1, 2) - turn(2, 1), turn(2, 0) - turn(0, 2), turn(0, 1) - turn(1, 0)) -
      (R * m_totalD).cross(dc);
  for (const BondCell& b : m_cells) {
    const Eigen::Matrix<double, 3, 8> u = displacements(b, x);
    for (int a = 0; a < 8; ++a) {
      w.force += b.m[a] * u.col(a);
      w.torque += (R * b.d.col(a)).cross(u.col(a));
    }
  }
  return w;
}

}  // namespace palpa::core
