#include "palpa/organs/mesh_loader.h"

#include <vtkCellArray.h>
#include <vtkCleanPolyData.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkOutputWindow.h>
#include <vtkPLYReader.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>
#include <vtkSTLReader.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>
#include <vtkXMLPolyDataReader.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "palpa/core/load_error.h"

namespace palpa::organs {
namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

template <class Reader>
vtkSmartPointer<vtkPolyData> readWith(const std::string& path) {
  vtkNew<Reader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  return reader->GetOutput();
}

// OBJ is read here rather than by vtkOBJReader, which turns an unreadable or NaN coordinate
// into 0 without a word and rejects the whole file for a 'usemtl' without a name (Blender
// writes one for faces without a material). Only 'v' and 'f' matter; the rest is skipped.
vtkSmartPointer<vtkPolyData> readObj(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw LoadError(path, 0, "cannot open the file");
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  vtkNew<vtkCellArray> polys;
  std::vector<std::pair<std::vector<long long>, int>> faces;  // 1-based or negative, line
  std::string line;
  std::string token;
  int lineNumber = 0;
  while (std::getline(in, line)) {
    ++lineNumber;
    std::istringstream fields(line);
    if (!(fields >> token)) continue;
    if (token == "v") {
      double x[3];
      for (double& value : x) {
        const bool read = static_cast<bool>(fields >> token);
        const char* first = token.data() + (read && token[0] == '+');  // from_chars takes no '+'
        const char* end = token.data() + token.size();
        if (!read || std::from_chars(first, end, value).ptr != end) {
          throw LoadError(path, lineNumber, "a vertex needs three numbers");
        }
        if (!std::isfinite(value)) throw LoadError(path, lineNumber, "a vertex is not finite");
      }
      points->InsertNextPoint(x);
    } else if (token == "f") {
      std::vector<long long> face;
      while (fields >> token) {
        long long index = 0;
        const char* end = token.data() + token.size();
        const auto [ptr, error] = std::from_chars(token.data(), end, index);
        if (error != std::errc() || (ptr != end && *ptr != '/') || index == 0) {
          throw LoadError(path, lineNumber, "bad vertex reference '" + token + "'");
        }
        // A negative reference counts back from the last vertex so far.
        face.push_back(index < 0 ? points->GetNumberOfPoints() + index + 1 : index);
      }
      if (face.size() < 3) throw LoadError(path, lineNumber, "a face needs three vertices");
      faces.emplace_back(std::move(face), lineNumber);
    }
  }
  for (const auto& [face, faceLine] : faces) {
    polys->InsertNextCell(static_cast<vtkIdType>(face.size()));
    for (const long long index : face) {
      if (index < 1 || index > points->GetNumberOfPoints()) {
        throw LoadError(path, faceLine,
                        "a face names vertex " + std::to_string(index) + " of " +
                            std::to_string(points->GetNumberOfPoints()));
      }
      polys->InsertCellPoint(static_cast<vtkIdType>(index - 1));
    }
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(polys);
  return poly;
}

}  // namespace

core::TriangleMesh loadMesh(const std::string& path, double scale) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw LoadError(path, 0, "no such file");
  if (std::filesystem::file_size(path, ec) == 0) throw LoadError(path, 0, "the file is empty");
  // VTK reports reader problems on its output window; the checks below turn them into errors.
  vtkOutputWindow::SetGlobalWarningDisplay(0);
  const std::string ext = lowerExtension(path);
  vtkSmartPointer<vtkPolyData> raw;
  if (ext == ".obj") {
    raw = readObj(path);
  } else if (ext == ".stl") {
    raw = readWith<vtkSTLReader>(path);
  } else if (ext == ".ply") {
    raw = readWith<vtkPLYReader>(path);
  } else if (ext == ".vtk") {
    raw = readWith<vtkPolyDataReader>(path);
  } else if (ext == ".vtp") {
    raw = readWith<vtkXMLPolyDataReader>(path);
  } else {
    throw LoadError(path, 0,
                    "unknown mesh format '" + ext + "' (expected .obj .stl .ply .vtk .vtp)");
  }
  if (raw == nullptr || raw->GetNumberOfPoints() == 0) {
    throw LoadError(path, 0, "unreadable or empty mesh: no points");
  }
  // Before merging points: vtkCleanPolyData drops a NaN point with its triangles silently.
  for (vtkIdType p = 0; p < raw->GetNumberOfPoints(); ++p) {
    double x[3];
    raw->GetPoint(p, x);
    if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2])) {
      throw LoadError(path, 0, "vertex " + std::to_string(p) + " has a non-finite coordinate");
    }
  }
  vtkNew<vtkTriangleFilter> triangulate;
  triangulate->SetInputData(raw);
  triangulate->PassVertsOff();
  triangulate->PassLinesOff();
  vtkNew<vtkCleanPolyData> merge;
  merge->SetInputConnection(triangulate->GetOutputPort());
  merge->PointMergingOn();
  merge->SetTolerance(0.0);
  merge->Update();
  vtkPolyData* poly = merge->GetOutput();
  vtkCellArray* polys = poly->GetPolys();
  if (polys == nullptr || polys->GetNumberOfCells() == 0) {
    throw LoadError(path, 0, "the mesh has no triangles");
  }
  Eigen::Matrix3Xd positions(3, poly->GetNumberOfPoints());
  for (vtkIdType p = 0; p < poly->GetNumberOfPoints(); ++p) {
    double x[3];
    poly->GetPoint(p, x);
    for (int k = 0; k < 3; ++k) positions(k, p) = scale * x[k];
  }
  Eigen::Matrix3Xi triangles(3, polys->GetNumberOfCells());
  vtkNew<vtkIdList> ids;
  Eigen::Index count = 0;
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    if (ids->GetNumberOfIds() != 3) continue;
    for (int k = 0; k < 3; ++k) triangles(k, count) = static_cast<int>(ids->GetId(k));
    ++count;
  }
  triangles.conservativeResize(3, count);
  if (count == 0) throw LoadError(path, 0, "the mesh has no triangles");
  return core::TriangleMesh(std::move(positions), std::move(triangles));
}

}  // namespace palpa::organs
