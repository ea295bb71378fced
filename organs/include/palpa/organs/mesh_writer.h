#pragma once

#include <Eigen/Core>
#include <string>

#include "palpa/core/triangle_mesh.h"

namespace palpa::organs {

// Writes a triangle surface through VTK's writers, chosen by extension: .vtp (XML polydata,
// with the vertex normals), .obj, .stl (binary). `positions` (3 x #vertices [mm]) replace the
// mesh's own, so a deformed surface is written with the mesh's topology; `normals` may be
// empty. Throws palpa::LoadError naming the file when it cannot be written.
void writeSurface(const std::string& path, const core::TriangleMesh& mesh,
                  const Eigen::Matrix3Xd& positions, const Eigen::Matrix3Xd& normals);

}  // namespace palpa::organs
