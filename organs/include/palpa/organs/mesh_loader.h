#pragma once

#include <string>

#include "palpa/core/triangle_mesh.h"

namespace palpa::organs {

// Reads a surface mesh, chosen by extension: .obj (parsed here), and through VTK's readers
// .stl (ASCII or binary), .ply, .vtk (legacy polydata), .vtp. Polygons are triangulated and
// coincident points merged, so that the region walk sees the mesh's connectivity. Coordinates
// are taken as mm, times `scale`. Throws palpa::LoadError naming the file and the problem.
core::TriangleMesh loadMesh(const std::string& path, double scale = 1.0);

}  // namespace palpa::organs
