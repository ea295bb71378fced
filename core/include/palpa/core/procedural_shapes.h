#pragma once

#include "palpa/core/triangle_mesh.h"

namespace palpa::core {

// The paper's test objects (sec. 5): a sphere of radius 45 mm and a cube of edge 100 mm,
// both centred at the origin. `resolution` is the number of divisions along each edge of a
// cube face, so each shape has 12 * resolution^2 triangles.
TriangleMesh makeSphere(double radius_mm = 45.0, int resolution = 24);
TriangleMesh makeCube(double edge_mm = 100.0, int resolution = 10);

}  // namespace palpa::core
