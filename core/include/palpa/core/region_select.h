#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "palpa/core/mesh_bvh.h"
#include "palpa/core/region_grid.h"

namespace palpa::core {

// How the surface of the local model is chosen (paper Fig. 10).
enum class SelectionMode {
  Walk,      // triangles reachable through the mesh inside the region (the method)
  Distance,  // every triangle that overlaps the region, connected or not (the comparison)
};

// Method step 3: from the seed triangle, mark every triangle that lies in or crosses the
// region, continuing through the vertices of marked triangles. Sorted triangle ids.
std::vector<int> walkRegion(const TriangleMesh& mesh, const RegionGrid& grid, int seedTriangle);

// Every triangle that overlaps the region. Sorted triangle ids.
std::vector<int> selectByDistance(const MeshBvh& bvh, const RegionGrid& grid);

enum class CellKind : std::uint8_t {
  Empty,     // not part of the model
  Surface,   // contains a marked triangle
  Interior,  // inside the object beneath the marked surface
  Foreign,   // contains only surface that was not marked (another part of the object)
};

struct CellSelection {
  std::vector<CellKind> kind;  // per region cell id
  int surfaceCells = 0;
  int interiorCells = 0;
  int windingQueries = 0;  // how many inside/outside queries the selection needed
};

// Method step 4: the cells that contain marked triangles, plus the cells inside the object
// beneath them. Interior cells are grown from the surface cells through face neighbours that
// contain no surface and lie inside. Inside means a generalized winding number >= 1/2 at the
// cell centre, which degrades gracefully on open and imperfect meshes. On a closed mesh
// the winding number is constant over a connected set of surface-free cells, so it is
// evaluated once per such set; on an open one, once per cell.
CellSelection selectCells(const MeshBvh& bvh, const RegionGrid& grid,
                          std::span<const int> markedTriangles);

}  // namespace palpa::core
