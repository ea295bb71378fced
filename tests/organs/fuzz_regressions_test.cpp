// Inputs on which fuzzing loadOrganMesh (tests/fuzz, `scripts/run fuzz`) found a crash, a
// sanitizer report or an out-of-memory, minimised, plus two that turned up by hand while looking
// into them. Each must give a palpa::LoadError naming the file, with its own message. Some still
// fail until the loader is fixed; the ones that only show undefined behaviour pass here and fail
// under `scripts/run sanitize`.
//
// The harness's first byte picked the extension; here the extension is given and the bytes
// are the file. Each file is loaded in a death-test child, so that one that still crashes
// (inside VTK, say) fails its own test and not the whole test binary.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "palpa/core/load_error.h"
#include "palpa/organs/mesh_loader.h"

namespace palpa::organs {
namespace {

namespace fs = std::filesystem;
using namespace std::string_view_literals;

// For the lifetime of this object death-test children re-run the test binary instead of being
// forked from this process: a forked child would lack the threads that VTK or earlier tests
// started, and a load that waits on one of them would hang.
class ThreadsafeDeathTests {
 public:
  ThreadsafeDeathTests() : m_previous(GTEST_FLAG_GET(death_test_style)) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
  }
  ~ThreadsafeDeathTests() { GTEST_FLAG_SET(death_test_style, m_previous); }
  ThreadsafeDeathTests(const ThreadsafeDeathTests&) = delete;
  ThreadsafeDeathTests& operator=(const ThreadsafeDeathTests&) = delete;

 private:
  std::string m_previous;
};

// Writes `bytes` to <temp>/palpa_fuzz_regressions/<name><ext>, loads it in a child process and
// expects the child to catch a LoadError that names that file and says `says` (exit code 0):
// each input's own message, so that the test still goes down the path it was found on and a
// check that moved elsewhere shows. The child's stderr, shown on failure, says what happened.
void expectLoadError(const std::string& name, const std::string& ext, std::string_view bytes,
                     const std::string& says) {
  const fs::path dir = fs::path(::testing::TempDir()) / "palpa_fuzz_regressions";
  fs::create_directories(dir);
  const std::string file = (dir / (name + ext)).string();
  {
    std::ofstream out(file, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    ASSERT_TRUE(out) << file;
  }
  const ThreadsafeDeathTests style;
  EXPECT_EXIT(
      {
        try {
          loadOrganMesh(file);
          std::fprintf(stderr, "loaded without an error\n");
          std::_Exit(1);
        } catch (const LoadError& e) {
          std::fprintf(stderr, "LoadError: %s\n", e.what());
          if (e.file() != file) std::_Exit(2);
          std::_Exit(std::string(e.what()).find(says) != std::string::npos ? 0 : 4);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "not a LoadError: %s\n", e.what());
          std::_Exit(3);
        }
      },
      ::testing::ExitedWithCode(0), "LoadError: ")
      << file;
  fs::remove(file);
}

// Fuzzer: heap-buffer-overflow in repairMesh (mesh_repair.cpp, `c = map[c]`) on a binary
// legacy file whose polygon names point 3 of 3: VTK passes cell ids on unchecked. Minimised by
// hand to ASCII; the same read.
TEST(FuzzRegressions, LegacyVtkPolygonNamesAMissingPoint) {
  expectLoadError("missing_point", ".vtk",
                  "# vtk DataFile Version 3.0\n"
                  "x\n"
                  "ASCII\n"
                  "DATASET POLYDATA\n"
                  "POINTS 3 float\n"
                  "0 0 0 1 0 0 0 1 0\n"
                  "POLYGONS 1 4\n"
                  "3 0 1 3\n"sv,
                  "legacy VTK: POLYGONS names point 3 of 3");
}

// Fuzzer: UBSan pointer overflow at the same place, for a negative point id.
TEST(FuzzRegressions, LegacyVtkPolygonNamesANegativePoint) {
  expectLoadError("negative_point", ".vtk",
                  "# vtk DataFile Version 3.0\n"
                  "x\n"
                  "ASCII\n"
                  "DATASET POLYDATA\n"
                  "POINTS 3 float\n"
                  "0 0 0 1 0 0 0 1 0\n"
                  "POLYGONS 1 4\n"
                  "3 0 1 -1000000000\n"sv,
                  "legacy VTK: POLYGONS names point -1000000000 of 3");
}

// By hand, from the two above: VTK's XML reader passes unchecked ids on too.
TEST(FuzzRegressions, VtpPolygonNamesAMissingPoint) {
  expectLoadError("missing_point", ".vtp",
                  "<VTKFile type=\"PolyData\" version=\"0.1\"><PolyData>"
                  "<Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\"><Points>"
                  "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">"
                  "0 0 0 1 0 0 0 1 0</DataArray></Points><Polys>"
                  "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 100000000"
                  "</DataArray>"
                  "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">3</DataArray>"
                  "</Polys></Piece></PolyData></VTKFile>\n"sv,
                  "polygon 0 names point 100000000 of 3");
}

// Fuzzer: heap-buffer-overflow in vtkCellArray::GetCellAtId (VTK's inline code, called from
// appendCells in vtk_reader.cpp) for a version-5 file whose last offset lies past the end of
// its connectivity: VTK does not check that the two arrays agree. With an offset of 2^31 the
// same file asks vtkIdList for 17 GB. Minimised by hand to ASCII.
TEST(FuzzRegressions, LegacyVtkOffsetsPastTheConnectivity) {
  expectLoadError("offsets", ".vtk",
                  "# vtk DataFile Version 5.1\n"
                  "x\n"
                  "ASCII\n"
                  "DATASET POLYDATA\n"
                  "POINTS 3 float\n"
                  "0 0 0 1 0 0 0 1 0\n"
                  "POLYGONS 2 3\n"
                  "OFFSETS vtktypeint64\n"
                  "0 5\n"
                  "CONNECTIVITY vtktypeint64\n"
                  "0 1 2\n"sv,
                  "legacy VTK: POLYGONS offsets do not rise from 0 to the connectivity's size");
}

// Fuzzer, minimised by libFuzzer: SEGV (null stream) in vtkDataReader::ReadString. VTK 9.1's
// legacy reader closes the file when a cell list ends early but goes on reading the next
// keyword from it.
TEST(FuzzRegressions, LegacyVtkCellListEndsEarly) {
  expectLoadError("cells_end_early", ".vtk",
                  "# vtk DataFile Version \n"
                  "\n"
                  "ASCII\n"
                  "DATASET POLYDATA\n"
                  "POLYGONS 4 3\n"sv,
                  "legacy VTK: POLYGONS before POINTS");
}

// Fuzzer, minimised by libFuzzer: SEGV (null pointer) in vtkPolyDataReader::ReadMeshSimple,
// which calls Delete() on the field data that ReadFieldData could not read.
TEST(FuzzRegressions, LegacyVtkUnreadableFieldData) {
  expectLoadError("field", ".vtk",
                  "# vtk DataFile Version 5\n"
                  "kt\n"
                  "BINARY\n"
                  "DATASET POLYDATA\n"
                  "POINTS 26 a\000\000\001\n"
                  "field\n"sv,
                  "legacy VTK: unknown data type 'a");
}

// Fuzzer: out-of-memory, a 17.5 GB malloc in vtkSTLReader::ReadBinarySTL from a 2.5 KB file.
// A binary STL whose 80-byte header starts with "solid" and whose size does not match its
// triangle count is taken for ASCII by the format detection (by the extension), so the
// truncated-binary check is skipped; VTK then sees the binary bytes, reads it as binary and
// trusts the count. Here the count is 1000 for one triangle, so that the unfixed loader loads
// a triangle instead of asking for gigabytes.
TEST(FuzzRegressions, BinaryStlWithASolidHeaderAndTheWrongSize) {
  std::string bytes = "solid x";
  bytes.resize(80, ' ');
  bytes += "\350\003\000\000"sv;  // 1000 triangles
  // One triangle: normal 0, corners (0 0 0) (1 0 0) (0 1 0), attribute 0.
  bytes +=
      "\000\000\000\000\000\000\000\000\000\000\000\000"
      "\000\000\000\000\000\000\000\000\000\000\000\000"
      "\000\000\200?\000\000\000\000\000\000\000\000"
      "\000\000\000\000\000\000\200?\000\000\000\000"
      "\000\000"sv;
  expectLoadError("solid_header", ".stl", bytes,
                  "its header declares 1000 triangles (50084 bytes) but the file has 134 bytes");
}

// By hand: coordinates that span more than the largest double make weld() cast a NaN to
// long long (mesh_repair.cpp, the cell key): undefined behaviour.
TEST(FuzzRegressions, ObjWhoseExtentOverflows) {
  expectLoadError("huge", ".obj",
                  "v 1e308 0 0\n"
                  "v -1e308 0 0\n"
                  "v 0 1e308 0\n"
                  "f 1 2 3\n"sv,
                  "the coordinates span more than a double holds");
}

// By hand: coordinates whose squared diagonal underflows to 0 make weld() use cells of 1e-12 of
// the extent, and its hash multiplies those keys out of the range of long long: undefined
// behaviour.
TEST(FuzzRegressions, ObjWhoseDiagonalUnderflows) {
  expectLoadError("tiny", ".obj",
                  "v 1e-300 0 0\n"
                  "v 0 1e-300 0\n"
                  "v 0 0 0\n"
                  "f 1 2 3\n"sv,
                  "the mesh has no size: all points lie within 1e-9 units");
}

}  // namespace
}  // namespace palpa::organs
