#include "palpa/core/mesh_bvh.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "palpa/core/geometry_kernels.h"

namespace palpa::core {
namespace {

constexpr int kLeafSize = 4;
// A node is far when the query is beyond kFarFactor times its radius (Barill et al. 2018
// use 2). There its dipole alone, without their higher-order terms, is off by up to ~1e-2
// of a full turn, falling as (radius / distance)^3; summed over the far nodes the winding
// number is good to a few 1e-2.
constexpr double kFarFactor = 2.0;
constexpr double kInvFourPi = 0.25 / M_PI;

double squaredDistanceToBox(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& q) {
  return box.squaredExteriorDistance(q);
}

}  // namespace

MeshBvh::MeshBvh(const TriangleMesh& mesh) : m_mesh(&mesh) {
  const int nt = mesh.triangleCount();
  m_order.resize(nt);
  std::iota(m_order.begin(), m_order.end(), 0);
  std::vector<Eigen::Vector3d> centroids(nt);
  for (int t = 0; t < nt; ++t) {
    centroids[t] = (mesh.corner(t, 0) + mesh.corner(t, 1) + mesh.corner(t, 2)) / 3.0;
  }
  m_nodes.reserve(2 * static_cast<size_t>(nt / kLeafSize + 1));
  if (nt > 0) build(0, nt, centroids);
}

int MeshBvh::build(int begin, int end, std::vector<Eigen::Vector3d>& centroids) {
  const int index = static_cast<int>(m_nodes.size());
  m_nodes.emplace_back();
  Node node;
  node.begin = begin;
  node.end = end;
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  double area = 0.0;
  Eigen::AlignedBox3d centroidBox;
  for (int k = begin; k < end; ++k) {
    const int t = m_order[k];
    const Eigen::Vector3d a = m_mesh->corner(t, 0);
    const Eigen::Vector3d b = m_mesh->corner(t, 1);
    const Eigen::Vector3d c = m_mesh->corner(t, 2);
    node.box.extend(a);
    node.box.extend(b);
    node.box.extend(c);
    centroidBox.extend(centroids[t]);
    const Eigen::Vector3d areaNormal = 0.5 * (b - a).cross(c - a);
    const double triangleArea = areaNormal.norm();
    node.dipole += areaNormal;
    weighted += triangleArea * centroids[t];
    area += triangleArea;
  }
  node.dipoleCenter = area > 0.0 ? Eigen::Vector3d(weighted / area) : node.box.center();
  for (int corner = 0; corner < 8; ++corner) {
    const auto which = static_cast<Eigen::AlignedBox3d::CornerType>(corner);
    node.radius = std::max(node.radius, (node.box.corner(which) - node.dipoleCenter).norm());
  }
  if (end - begin <= kLeafSize) {
    node.first = begin;
    node.count = end - begin;
    m_nodes[index] = node;
    return index;
  }
  // Median split on the longest axis of the centroids' box.
  int axis = 0;
  centroidBox.sizes().maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(m_order.begin() + begin, m_order.begin() + mid, m_order.begin() + end,
                   [&](int x, int y) { return centroids[x][axis] < centroids[y][axis]; });
  node.count = 0;
  m_nodes[index] = node;
  build(begin, mid, centroids);
  m_nodes[index].first = build(mid, end, centroids);
  return index;
}

ClosestPoint MeshBvh::closestPoint(const Eigen::Vector3d& q) const {
  ClosestPoint best;
  if (m_nodes.empty()) return best;
  double bestSq = std::numeric_limits<double>::infinity();
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = m_nodes[stack[--top]];
    if (squaredDistanceToBox(node.box, q) >= bestSq) continue;
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const int t = m_order[k];
        const Eigen::Vector3d p = closestPointOnTriangle(
            q, m_mesh->corner(t, 0), m_mesh->corner(t, 1), m_mesh->corner(t, 2));
        const double d = (p - q).squaredNorm();
        if (d < bestSq) {
          bestSq = d;
          best.point = p;
          best.triangle = t;
        }
      }
      continue;
    }
    // Visit the nearer child first so that the far one is more often pruned.
    const int left = static_cast<int>(&node - m_nodes.data()) + 1;
    const int right = node.first;
    const double dl = squaredDistanceToBox(m_nodes[left].box, q);
    const double dr = squaredDistanceToBox(m_nodes[right].box, q);
    stack[top++] = dl < dr ? right : left;
    stack[top++] = dl < dr ? left : right;
  }
  best.distance = std::sqrt(bestSq);
  return best;
}

int MeshBvh::nearestVertex(const Eigen::Vector3d& q) const {
  int bestVertex = -1;
  double bestSq = std::numeric_limits<double>::infinity();
  if (m_nodes.empty()) return bestVertex;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = m_nodes[stack[--top]];
    if (squaredDistanceToBox(node.box, q) >= bestSq) continue;
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        for (int c = 0; c < 3; ++c) {
          const int v = m_mesh->triangles()(c, m_order[k]);
          const double d = (m_mesh->vertex(v) - q).squaredNorm();
          if (d < bestSq || (d == bestSq && v < bestVertex)) {
            bestSq = d;
            bestVertex = v;
          }
        }
      }
      continue;
    }
    stack[top++] = node.first;
    stack[top++] = static_cast<int>(&node - m_nodes.data()) + 1;
  }
  return bestVertex;
}

void MeshBvh::trianglesInBox(const Eigen::AlignedBox3d& box, std::vector<int>& out) const {
  if (m_nodes.empty()) return;
  const Eigen::Vector3d center = box.center();
  const Eigen::Vector3d half = 0.5 * box.sizes();
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = m_nodes[stack[--top]];
    if (!node.box.intersects(box)) continue;
    if (box.contains(node.box)) {
      // Every triangle of the subtree lies in the box: no exact test needed.
      out.insert(out.end(), m_order.begin() + node.begin, m_order.begin() + node.end);
      continue;
    }
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const int t = m_order[k];
        if (triangleBoxOverlap(center, half, m_mesh->corner(t, 0), m_mesh->corner(t, 1),
                               m_mesh->corner(t, 2))) {
          out.push_back(t);
        }
      }
      continue;
    }
    stack[top++] = node.first;
    stack[top++] = static_cast<int>(&node - m_nodes.data()) + 1;
  }
}

double MeshBvh::windingOfNode(int index, const Eigen::Vector3d& q) const {
  const Node& node = m_nodes[index];
  const Eigen::Vector3d r = node.dipoleCenter - q;
  const double distance = r.norm();
  if (distance > kFarFactor * node.radius) {
    return kInvFourPi * node.dipole.dot(r) / (distance * distance * distance);
  }
  if (node.count > 0) {
    double sum = 0.0;
    for (int k = node.first; k < node.first + node.count; ++k) {
      const int t = m_order[k];
      sum +=
          triangleSolidAngle(q, m_mesh->corner(t, 0), m_mesh->corner(t, 1), m_mesh->corner(t, 2));
    }
    return kInvFourPi * sum;
  }
  return windingOfNode(index + 1, q) + windingOfNode(node.first, q);
}

double MeshBvh::windingNumber(const Eigen::Vector3d& q) const {
  return m_nodes.empty() ? 0.0 : windingOfNode(0, q);
}

double MeshBvh::windingNumberExact(const Eigen::Vector3d& q) const {
  double sum = 0.0;
  for (int t = 0; t < m_mesh->triangleCount(); ++t) {
    sum += triangleSolidAngle(q, m_mesh->corner(t, 0), m_mesh->corner(t, 1), m_mesh->corner(t, 2));
  }
  return kInvFourPi * sum;
}

}  // namespace palpa::core
