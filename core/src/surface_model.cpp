#include "palpa/core/surface_model.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "palpa/core/geometry_kernels.h"
#include "palpa/core/region_subdivision.h"

namespace palpa::core {
namespace {

// Regions with fewer moved vertices are updated on the calling thread alone.
constexpr size_t kParallelFrom = 20000;

Eigen::Matrix3Xd allVertexNormals(const TriangleMesh& mesh, const Eigen::Matrix3Xd& x) {
  Eigen::Matrix3Xd normals = Eigen::Matrix3Xd::Zero(3, mesh.vertexCount());
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3i tri = mesh.triangles().col(t);
    const Eigen::Vector3d n = (x.col(tri[1]) - x.col(tri[0])).cross(x.col(tri[2]) - x.col(tri[0]));
    for (int c = 0; c < 3; ++c) normals.col(tri[c]) += n;
  }
  for (int v = 0; v < mesh.vertexCount(); ++v) {
    const double length = normals.col(v).norm();
    if (length > 0.0) normals.col(v) /= length;
  }
  return normals;
}

// Only level 0's region is refined; a graded lattice also carries marked surface beyond it,
// which keeps its triangles (and stays marked) unless a split crosses into it.
SubdivisionReport subdivideMarked(const Lattice& lattice, RegionMesh& region) {
  std::vector<Eigen::Vector3d>& points = region.points;
  std::vector<Eigen::Vector3i>& tris = region.triangles;
  std::vector<std::uint8_t>& marked = region.marked;
  const Eigen::AlignedBox3d box = lattice.grid.box();
  const Eigen::Vector3d half = 0.5 * box.sizes() + Eigen::Vector3d::Constant(1e-9);
  std::vector<std::uint8_t> refine(marked.size(), 0);
  for (size_t t = 0; t < tris.size(); ++t) {
    refine[t] = marked[t] && triangleBoxOverlap(box.center(), half, points[tris[t][0]],
                                                points[tris[t][1]], points[tris[t][2]]);
  }
  const std::vector<Eigen::Vector3i> before = tris;
  const SubdivisionReport split =
      subdivideRegion(points, tris, refine, 0.5 * lattice.grid.cellSize, box);
  // A split triangle's children stay marked inside the refined box, and beyond it where a
  // cell still holds them (a graded lattice's coarser levels): a child left unmarked there
  // kept its new vertex at rest while its neighbours moved, a ring of 288 creases over 60
  // degrees around a 10 mm pull of the sphere (none now).
  const bool graded = lattice.levels.size() > 1;
  auto carried = [&](size_t t) {
    if (refine[t] || !graded) return refine[t] != 0;
    const Eigen::Vector3d centroid =
        (points[tris[t][0]] + points[tris[t][1]] + points[tris[t][2]]) / 3.0;
    Eigen::Vector3d rst;
    return lattice.locate(centroid, rst) >= 0;
  };
  for (size_t t = 0; t < before.size(); ++t) {
    if (tris[t] != before[t]) marked[t] = carried(t);
  }
  for (size_t t = before.size(); t < tris.size(); ++t) marked.push_back(carried(t));
  return split;
}

}  // namespace

SurfaceModel::SurfaceModel(TriangleMesh organ)
    : m_organ(std::move(organ)), m_organNormals(allVertexNormals(m_organ, m_organ.positions())) {
  rest();
}

void SurfaceModel::rest() {
  m_moved.clear();
  m_mesh = m_organ;
  m_positions = m_organ.positions();
  m_normals = m_organNormals;
}

SurfaceAttach SurfaceModel::attach(const Lattice& lattice, std::span<const int> markedTriangles,
                                   Interpolant interpolant, bool subdivide) {
  SurfaceAttach report;
  m_interpolant = interpolant;
  RegionMesh region = regionMeshOf(m_organ, markedTriangles);
  if (subdivide) {
    const SubdivisionReport split = subdivideMarked(lattice, region);
    report.splitEdges = split.splitEdges;
    report.subdividedTriangles = split.addedTriangles;
  }
  if (report.splitEdges > 0) {
    takeMesh(meshOf(region));
  } else {
    rest();
  }
  embed(lattice, region.marked);
  collectNormalNeighbourhoods();
  copyLattice(lattice);
  report.movedVertices = static_cast<int>(m_moved.size());
  return report;
}

void SurfaceModel::takeMesh(TriangleMesh mesh) {
  m_mesh = std::move(mesh);
  m_positions = m_mesh.positions();
  m_normals = allVertexNormals(m_mesh, m_positions);
}

// Embedding, eq. (3): each vertex of a marked triangle in the finest lattice cell that holds
// it, sorted by cell so that a cell's patch is set up once for all its vertices.
void SurfaceModel::embed(const Lattice& lattice, const std::vector<std::uint8_t>& marked) {
  std::vector<std::uint8_t> inRegion(m_mesh.vertexCount(), 0);
  for (int t = 0; t < m_mesh.triangleCount(); ++t) {
    if (!marked[t]) continue;
    for (int c = 0; c < 3; ++c) inRegion[m_mesh.triangles()(c, t)] = 1;
  }
  std::vector<std::pair<int, int>> byCell;  // (cell, vertex)
  std::vector<Eigen::Vector3d> params;
  for (int v = 0; v < m_mesh.vertexCount(); ++v) {
    if (!inRegion[v]) continue;
    Eigen::Vector3d rst;
    const int found = lattice.locate(m_positions.col(v), rst);
    if (found < 0) continue;
    byCell.emplace_back(found, v);
    params.push_back(rst);
  }
  std::vector<int> order(byCell.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return byCell[a] < byCell[b]; });
  const size_t moved = order.size();
  m_moved.resize(moved);
  m_cell.resize(moved);
  for (std::vector<double>* a : {&m_r, &m_s, &m_t, &m_x, &m_y, &m_z}) a->assign(moved, 0.0);
  m_runStart.clear();
  for (size_t k = 0; k < moved; ++k) {
    m_cell[k] = byCell[order[k]].first;
    m_moved[k] = byCell[order[k]].second;
    m_r[k] = params[order[k]].x();
    m_s[k] = params[order[k]].y();
    m_t[k] = params[order[k]].z();
    if (k == 0 || m_cell[k] != m_cell[k - 1]) m_runStart.push_back(static_cast<int>(k));
  }
  m_runStart.push_back(static_cast<int>(moved));
}

// Normals change on the moved vertices and on their one-ring, through the triangles around
// those.
void SurfaceModel::collectNormalNeighbourhoods() {
  std::vector<std::uint8_t> touched(m_mesh.vertexCount(), 0);
  for (const int v : m_moved) {
    for (const int t : m_mesh.trianglesOfVertex(v)) {
      for (int c = 0; c < 3; ++c) touched[m_mesh.triangles()(c, t)] = 1;
    }
  }
  m_normalVertices.clear();
  std::vector<std::uint8_t> aroundTriangle(m_mesh.triangleCount(), 0);
  for (int v = 0; v < m_mesh.vertexCount(); ++v) {
    if (!touched[v]) continue;
    m_normalVertices.push_back(v);
    for (const int t : m_mesh.trianglesOfVertex(v)) aroundTriangle[t] = 1;
  }
  m_normalTriangles.clear();
  for (int t = 0; t < m_mesh.triangleCount(); ++t) {
    if (aroundTriangle[t]) m_normalTriangles.push_back(t);
  }
  m_faceNormals.setZero(3, m_mesh.triangleCount());
}

// What update needs of the lattice: its cells, their levels, where levels meet, the tangents.
void SurfaceModel::copyLattice(const Lattice& lattice) {
  m_cellNodes = lattice.cellNodes;
  m_cellLevel = lattice.cellLevel;
  m_chordNode.assign(lattice.nodeCount(), 0);
  for (size_t c = 0; c < m_cellLevel.size(); ++c) {
    if (m_cellLevel[c] == 0) continue;
    for (const int node : m_cellNodes[c]) m_chordNode[node] = 1;
  }
  for (const HangingNode& h : lattice.hanging) m_chordNode[h.node] = 1;
  m_tangents = NodeTangents(lattice);
  m_nodes = lattice.restPositions;
}

void SurfaceModel::gather(int cell, CellCorners& out) const noexcept {
  for (int c = 0; c < 8; ++c) out.p[c] = m_nodes.col(m_cellNodes[cell][c]);
  if (!m_cellLevel.empty() && m_cellLevel[cell] > 0) {
    // A coarser level's cell: its own edges (chords) as tangents, which make the patch its
    // trilinear map, so that it meets the finer cells' hanging corners.
    for (int c = 0; c < 8; ++c) {
      out.r[c] = out.p[c | 1] - out.p[c & ~1];
      out.s[c] = out.p[c | 2] - out.p[c & ~2];
      out.t[c] = out.p[c | 4] - out.p[c & ~4];
    }
    return;
  }
  for (int c = 0; c < 8; ++c) {
    const int node = m_cellNodes[cell][c];
    if (!m_chordNode.empty() && m_chordNode[node]) {
      // Where level 0 meets a coarser level the neighbours' spacing changes, and the coarser
      // cells are trilinear: the cell's own edges make its faces there bilinear, as theirs
      // are, so the two sides meet on the same face. Each in-face edge is shared, so the
      // cells either side agree.
      out.r[c] = out.p[c | 1] - out.p[c & ~1];
      out.s[c] = out.p[c | 2] - out.p[c & ~2];
      out.t[c] = out.p[c | 4] - out.p[c & ~4];
      continue;
    }
    out.r[c] = m_tangents.along(0).col(node);
    out.s[c] = m_tangents.along(1).col(node);
    out.t[c] = m_tangents.along(2).col(node);
  }
}

Eigen::Vector3d SurfaceModel::evaluate(int cell, const Eigen::Vector3d& rst) const noexcept {
  CellCorners corners;
  gather(cell, corners);
  return interpolate(m_interpolant, corners, rst);
}

void SurfaceModel::update(const LatticeSnapshot& snapshot, ParallelFor* pool) {
  // Nothing attached, or a snapshot of another lattice: nothing to move.
  if (m_moved.empty() || snapshot.positions.cols() < m_nodes.cols()) return;
  // Waking the pool costs tens of microseconds, more than a few thousand vertices take.
  if (m_moved.size() < kParallelFrom) pool = nullptr;
  // The snapshot may carry spare columns (slots sized once for the largest lattice).
  m_nodes = snapshot.positions.leftCols(m_nodes.cols());
  m_tangents.update(m_nodes, snapshot.fingerRotation, snapshot.operationNodeHeld);
  const int runs = static_cast<int>(m_runStart.size()) - 1;
  const int triangles = static_cast<int>(m_normalTriangles.size());
  const int around = static_cast<int>(m_normalVertices.size());
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  if (pool != nullptr) {
    pool->run(runs, [this](int b, int e) { interpolateRuns(b, e); });
  } else {
    interpolateRuns(0, runs);
  }
  const Clock::time_point t1 = Clock::now();
  if (pool != nullptr) {
    pool->run(triangles, [this](int b, int e) { faceNormals(b, e); });
    pool->run(around, [this](int b, int e) { vertexNormals(b, e); });
  } else {
    faceNormals(0, triangles);
    vertexNormals(0, around);
  }
  m_interpolationNs = std::chrono::duration<double, std::nano>(t1 - t0).count();
  m_normalsNs = std::chrono::duration<double, std::nano>(Clock::now() - t1).count();
}

void SurfaceModel::interpolateRuns(int begin, int end) noexcept {
  CellCorners corners;
  for (int run = begin; run < end; ++run) {
    const int first = m_runStart[run];
    const int count = m_runStart[run + 1] - first;
    gather(m_cell[first], corners);
    interpolateMany(m_interpolant, corners, &m_r[first], &m_s[first], &m_t[first], count,
                    &m_x[first], &m_y[first], &m_z[first]);
    for (int k = first; k < first + count; ++k) {
      m_positions.col(m_moved[k]) = Eigen::Vector3d(m_x[k], m_y[k], m_z[k]);
    }
  }
}

void SurfaceModel::faceNormals(int begin, int end) noexcept {
  for (int k = begin; k < end; ++k) {
    const int t = m_normalTriangles[k];
    const Eigen::Vector3d a = m_positions.col(m_mesh.triangles()(0, t));
    const Eigen::Vector3d b = m_positions.col(m_mesh.triangles()(1, t));
    const Eigen::Vector3d c = m_positions.col(m_mesh.triangles()(2, t));
    m_faceNormals.col(t) = (b - a).cross(c - a);
  }
}

void SurfaceModel::vertexNormals(int begin, int end) noexcept {
  for (int k = begin; k < end; ++k) {
    const int v = m_normalVertices[k];
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (const int t : m_mesh.trianglesOfVertex(v)) n += m_faceNormals.col(t);
    const double length = n.norm();
    m_normals.col(v) = length > 0.0 ? Eigen::Vector3d(n / length) : n;
  }
}

void SurfaceModel::adoptCurrentShape() {
  m_organ = TriangleMesh(m_positions, m_mesh.triangles());
  m_organNormals = allVertexNormals(m_organ, m_organ.positions());
  rest();
}

}  // namespace palpa::core
