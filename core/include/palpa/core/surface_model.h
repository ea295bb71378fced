#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "palpa/core/hermite.h"
#include "palpa/core/lattice.h"
#include "palpa/core/lattice_snapshot.h"
#include "palpa/core/node_tangents.h"
#include "palpa/core/parallel_for.h"
#include "palpa/core/triangle_mesh.h"

namespace palpa::core {

struct SurfaceAttach {
  int movedVertices = 0;
  int splitEdges = 0;
  int subdividedTriangles = 0;  // triangles added by the subdivision
};

// The fine geometric model (paper sec. 2.3): the organ surface, whose vertices in the grasp
// region follow the lattice through a per-cell patch. Vertices outside the region, or in no
// lattice cell, do not move. Neighbouring cells share their corners' positions and tangents,
// so a vertex on a shared face lands in the same place from either cell.
//
// It keeps the organ as the grasps' BVH knows it (the rest copy): every attach starts from
// it, because a grasp's marked triangles are ids into that mesh, not into the subdivided
// mesh an earlier grasp left here.
class SurfaceModel {
 public:
  explicit SurfaceModel(TriangleMesh organ);

  const TriangleMesh& organ() const noexcept { return m_organ; }  // the rest copy
  const TriangleMesh& mesh() const noexcept { return m_mesh; }    // topology, rest shape
  const Eigen::Matrix3Xd& positions() const noexcept { return m_positions; }  // 3 x #vertices [mm]
  const Eigen::Matrix3Xd& normals() const noexcept { return m_normals; }      // unit, outward

  // At grasp start (set-up, allocates), from the organ at rest: subdivides the marked
  // triangles (ids into organ()) until no edge is longer than half a cell (when
  // `subdivide`), then gives each vertex of a marked triangle its cell and parameters
  // (r, s, t) = (P - P_000) / L, eq. (3).
  SurfaceAttach attach(const Lattice& lattice, std::span<const int> markedTriangles,
                       Interpolant interpolant, bool subdivide = true);
  void detach() noexcept { m_moved.clear(); }
  // Back to the organ at rest, attached to nothing.
  void rest();
  // Moves the embedded vertices to follow a lattice snapshot, and recomputes the normals
  // around them; on the pool's threads when given.
  void update(const LatticeSnapshot& snapshot, ParallelFor* pool = nullptr);
  // Plastic release: the current shape (and topology) becomes the organ at rest.
  void adoptCurrentShape();

  std::span<const int> movedVertices() const noexcept { return m_moved; }
  // Wall time of the last update's two phases [ns]: the patches, and the normals.
  double lastInterpolationNs() const noexcept { return m_interpolationNs; }
  double lastNormalsNs() const noexcept { return m_normalsNs; }
  // The cell and parameters of moved vertex k.
  int cellOf(int k) const noexcept { return m_cell[k]; }
  Eigen::Vector3d parametersOf(int k) const noexcept { return {m_r[k], m_s[k], m_t[k]}; }
  // Position of a point with parameters rst in a lattice cell, for the current snapshot.
  Eigen::Vector3d evaluate(int cell, const Eigen::Vector3d& rst) const noexcept;

 private:
  // The steps of attach, in order.
  void takeMesh(TriangleMesh mesh);
  void embed(const Lattice& lattice, const std::vector<std::uint8_t>& marked);
  void collectNormalNeighbourhoods();
  void copyLattice(const Lattice& lattice);

  void gather(int cell, CellCorners& out) const noexcept;
  void interpolateRuns(int begin, int end) noexcept;
  void faceNormals(int begin, int end) noexcept;
  void vertexNormals(int begin, int end) noexcept;

  TriangleMesh m_organ;             // at rest, as the grasps' BVH knows it
  Eigen::Matrix3Xd m_organNormals;  // 3 x #organ vertices, unit
  TriangleMesh m_mesh;              // the organ, subdivided for the attached grasp
  Eigen::Matrix3Xd m_positions, m_normals;
  Interpolant m_interpolant = Interpolant::Coons;
  std::vector<std::array<int, 8>> m_cellNodes;  // copied from the lattice at attach
  std::vector<std::uint8_t> m_cellLevel;        // and their levels
  // #nodes: 1 where a finer level meets a coarser one (corners of coarser cells and hanging
  // nodes); level-0 cells take their own edges as tangents there.
  std::vector<std::uint8_t> m_chordNode;
  NodeTangents m_tangents;
  Eigen::Matrix3Xd m_nodes;           // 3 x #nodes positions of the last snapshot [mm]
  std::vector<int> m_moved;           // moved vertices, sorted by cell
  std::vector<int> m_cell;            // per moved vertex: lattice cell
  std::vector<double> m_r, m_s, m_t;  // per moved vertex: parameters in [0, 1]
  std::vector<double> m_x, m_y, m_z;  // per moved vertex: interpolated position [mm]
  std::vector<int> m_runStart;  // moved vertices [m_runStart[i], m_runStart[i+1]) share a cell
  std::vector<int> m_normalVertices;   // moved vertices and their one-ring
  std::vector<int> m_normalTriangles;  // the triangles around them
  Eigen::Matrix3Xd m_faceNormals;      // 3 x #triangles area-weighted normals [mm^2]
  double m_interpolationNs = 0.0;      // wall time of the last update's patches [ns]
  double m_normalsNs = 0.0;            // and of its normals [ns]
};

}  // namespace palpa::core
