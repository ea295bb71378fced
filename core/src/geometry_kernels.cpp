#include "palpa/core/geometry_kernels.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace palpa::core {
namespace {

// Projections of the three vertices on an axis overlap the box's projection?
bool overlapsOnAxis(const Eigen::Vector3d& axis, const Eigen::Vector3d& v0,
                    const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                    const Eigen::Vector3d& half) {
  const double p0 = axis.dot(v0);
  const double p1 = axis.dot(v1);
  const double p2 = axis.dot(v2);
  const double r = half.dot(axis.cwiseAbs());
  return std::min({p0, p1, p2}) <= r && std::max({p0, p1, p2}) >= -r;
}

}  // namespace

bool triangleBoxOverlap(const Eigen::Vector3d& boxCenter, const Eigen::Vector3d& half,
                        const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c) noexcept {
  const Eigen::Vector3d v0 = a - boxCenter;
  const Eigen::Vector3d v1 = b - boxCenter;
  const Eigen::Vector3d v2 = c - boxCenter;
  // Box normals: the triangle's bounding box against the box.
  for (int k = 0; k < 3; ++k) {
    if (std::min({v0[k], v1[k], v2[k]}) > half[k] || std::max({v0[k], v1[k], v2[k]}) < -half[k]) {
      return false;
    }
  }
  const Eigen::Vector3d e0 = v1 - v0;
  const Eigen::Vector3d e1 = v2 - v1;
  const Eigen::Vector3d e2 = v0 - v2;
  // Triangle normal: the plane against the box.
  const Eigen::Vector3d normal = e0.cross(e1);
  if (!overlapsOnAxis(normal, v0, v1, v2, half)) return false;
  // The nine cross products of box axes and triangle edges.
  for (const Eigen::Vector3d* e : {&e0, &e1, &e2}) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(k).cross(*e);
      if (axis.squaredNorm() == 0.0) continue;
      if (!overlapsOnAxis(axis, v0, v1, v2, half)) return false;
    }
  }
  return true;
}

Eigen::Vector3d closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) noexcept {
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) return a;  // degenerate triangle: any vertex is as good
  return a + (vb / sum) * ab + (vc / sum) * ac;
}

double triangleSolidAngle(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) noexcept {
  const Eigen::Vector3d ra = a - q;
  const Eigen::Vector3d rb = b - q;
  const Eigen::Vector3d rc = c - q;
  const double la = ra.norm();
  const double lb = rb.norm();
  const double lc = rc.norm();
  const double numerator = ra.dot(rb.cross(rc));
  const double denominator = la * lb * lc + ra.dot(rb) * lc + rb.dot(rc) * la + rc.dot(ra) * lb;
  // The triple product is positive when q lies behind the CCW triangle's plane (inside).
  return 2.0 * std::atan2(numerator, denominator);
}

}  // namespace palpa::core
