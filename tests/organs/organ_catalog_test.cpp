// The organ catalog: the built-in entries, their checks, and import into a user folder.
#include "palpa/organs/organ_catalog.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "palpa/core/grasp.h"
#include "palpa/core/load_error.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/organs/mesh_writer.h"

namespace palpa::organs {
namespace {

namespace fs = std::filesystem;

const std::string kBuiltIn = std::string(PALPA_SOURCE_DIR) + "/data/organs";

class OrganCatalogFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::path(::testing::TempDir()) /
            ("palpa_catalog_" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = m_dir / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }

  // A valid entry with one field replaced (or removed, for an empty value).
  static std::string entryWith(const std::string& key, const std::string& value) {
    std::vector<std::pair<std::string, std::string>> fields = {{"name", "\"test_organ\""},
                                                               {"mesh", "\"builtin:sphere\""},
                                                               {"units", "\"mm\""},
                                                               {"E_kPa", "6"},
                                                               {"density_kg_m3", "1060"},
                                                               {"damping_per_s", "20"},
                                                               {"r0_mm", "15"},
                                                               {"alpha", "1"},
                                                               {"cell_size_mm", "10"},
                                                               {"region_cells", "4"},
                                                               {"source", "\"a test\""}};
    std::string text = "{\n";
    bool first = true;
    for (auto& [k, v] : fields) {
      if (k == key) v = value;
      if (v.empty()) continue;
      text += std::string(first ? "" : ",\n") + "  \"" + k + "\": " + v;
      first = false;
    }
    if (std::none_of(fields.begin(), fields.end(), [&](auto& f) { return f.first == key; })) {
      text += ",\n  \"" + key + "\": " + value;
    }
    return text + "\n}\n";
  }

  void expectEntryError(const std::string& text, const std::string& mentions, int line = 0) {
    const std::string file = write("entry.json", text);
    try {
      readOrganEntry(file);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const LoadError& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(mentions), std::string::npos) << e.what();
    }
  }

  fs::path m_dir;
};

TEST(OrganCatalog, BuiltInEntriesHaveLiteratureValuesAndSources) {
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, "/nonexistent");
  for (const char* name : {"sphere", "cube", "liver", "kidney", "gallbladder", "stomach"}) {
    const OrganEntry* e = catalog.find(name);
    ASSERT_NE(e, nullptr) << name;
    EXPECT_TRUE(e->builtIn);
    EXPECT_GT(e->source.size(), 20u) << name << " names no source";
    EXPECT_EQ(e->units, "mm");
    EXPECT_EQ(e->mesh, std::string("builtin:") + name);
  }
  // references.md: liver 5-10 kPa, kidney cortex ~5 kPa, gallbladder wall in the hundreds
  // of kPa; the stomach in compression in vivo (Dargar et al. 2019: G ~5.7 kPa) as soft as
  // the liver, not its wall's tensile hundreds of kPa; soft tissue is about as dense as water.
  EXPECT_GE(catalog.find("liver")->youngsModulus_kPa, 5.0);
  EXPECT_LE(catalog.find("liver")->youngsModulus_kPa, 10.0);
  EXPECT_NEAR(catalog.find("kidney")->youngsModulus_kPa, 5.4, 1.0);
  EXPECT_GT(catalog.find("gallbladder")->youngsModulus_kPa, 100.0);
  EXPECT_NEAR(catalog.find("stomach")->youngsModulus_kPa, 2.0 * 5.69 * 1.45, 0.1);
  for (const OrganEntry& e : catalog.entries()) {
    EXPECT_NEAR(e.density_kgpm3, 1055.0, 15.0) << e.name;
  }
}

TEST(OrganCatalog, MaterialGoesIntoTheGraspInLatticeUnits) {
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, "");
  core::GraspSettings g;
  applyMaterial(*catalog.find("kidney"), g);
  EXPECT_DOUBLE_EQ(g.youngsModulus_kPa, 5.4);
  EXPECT_DOUBLE_EQ(g.lattice.density_kgpmm3, 1050e-9);  // kg/m^3 -> kg/mm^3
  EXPECT_DOUBLE_EQ(g.lattice.cellSize_mm, 8.0);
  EXPECT_EQ(g.lattice.cells, 4);
  EXPECT_DOUBLE_EQ(g.r0_mm, 12.0);
}

TEST(OrganCatalog, BuiltInMeshesAreClosedAndInMillimetres) {
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, "");
  const LoadedMesh sphere = loadEntryMesh(*catalog.find("sphere"));
  EXPECT_NEAR(sphere.mesh.bounds().sizes().x(), 90.0, 1e-9);
  EXPECT_TRUE(sphere.health.closed());
  const LoadedMesh liver = loadEntryMesh(*catalog.find("liver"));
  EXPECT_TRUE(liver.health.closed());
  EXPECT_EQ(liver.health.components, 1);
  EXPECT_GT(liver.mesh.bounds().sizes().maxCoeff(), 150.0);  // an adult liver, not in cm
  EXPECT_LT(liver.mesh.bounds().sizes().maxCoeff(), 260.0);
}

TEST(OrganCatalog, ABuiltInShapeCanBeRescaled) {
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, "");
  MeshScaling fit;
  fit.fitExtent_mm = 150.0;  // a smaller liver than the built-in 207 mm
  const LoadedMesh liver = loadEntryMesh(*catalog.find("liver"), 0.0, &fit);
  EXPECT_NEAR(liver.mesh.bounds().sizes().maxCoeff(), 150.0, 1e-9);
  MeshScaling twice;
  twice.scale = 2.0;
  EXPECT_NEAR(loadEntryMesh(*catalog.find("sphere"), 0.0, &twice).mesh.bounds().sizes().x(), 180.0,
              1e-9);
}

TEST_F(OrganCatalogFiles, EntryErrorsNameTheFieldOrLine) {
  expectEntryError("{\n  \"name\": \"x\",\n  \"mesh\": oops\n}\n", "not valid JSON", 3);
  expectEntryError(entryWith("E_kPa", ""), "missing field 'E_kPa'");
  expectEntryError(entryWith("E_kPa", "\"soft\""), "'E_kPa' must be a number");
  expectEntryError(entryWith("E_kPa", "-3"), "'E_kPa' must be a positive number");
  expectEntryError(entryWith("units", "\"inch\""), "'units' must be mm, cm or m");
  expectEntryError(entryWith("region_cells", "2.5"), "'region_cells' must be an integer");
  expectEntryError(entryWith("region_cells", "1"), "between 2 and 64");
  expectEntryError(entryWith("name", "\"my liver\""), "'name' must be");
  expectEntryError(entryWith("mesh", "\"builtin:spleen\""), "unknown built-in mesh");
  expectEntryError(entryWith("E_kpa", "5"), "unknown field 'E_kpa'");
  expectEntryError("[1, 2]", "must be a JSON object");
  // And the valid one reads back what it says.
  const OrganEntry e = readOrganEntry(write("ok.json", entryWith("E_kPa", "7.5")));
  EXPECT_EQ(e.name, "test_organ");
  EXPECT_DOUBLE_EQ(e.youngsModulus_kPa, 7.5);
  EXPECT_FALSE(e.builtIn);
}

TEST_F(OrganCatalogFiles, PoissonRatioAndSupportAreReadAndChecked) {
  expectEntryError(entryWith("nu", "0.5"), "'nu' must be between 0.2 and 0.495");
  expectEntryError(entryWith("nu", "\"soft\""), "'nu' must be a number");
  expectEntryError(entryWith("support", "{\"below\": -40}"), "'support' must be");
  expectEntryError(entryWith("support", "{\"below_z_mm\": \"low\"}"), "'support' must be");
  const OrganEntry e = readOrganEntry(write("ok.json", entryWith("nu", "0.45")
                                                           .insert(2,
                                                                   "  \"support\": "
                                                                   "{\"below_z_mm\": -40},\n")));
  ASSERT_TRUE(e.poissonRatio && e.supportBelow_mm);
  EXPECT_DOUBLE_EQ(*e.poissonRatio, 0.45);
  EXPECT_DOUBLE_EQ(*e.supportBelow_mm, -40.0);
  core::GraspSettings g;
  applyMaterial(e, g);
  EXPECT_DOUBLE_EQ(g.poissonRatio, 0.45);
  EXPECT_TRUE(g.support.below);
  EXPECT_DOUBLE_EQ(g.support.z_mm, -40.0);
  // Written back as it was read.
  EXPECT_EQ(organEntryJson(e)["support"]["below_z_mm"].get<double>(), -40.0);
  EXPECT_EQ(organEntryJson(e)["nu"].get<double>(), 0.45);
  // The paper's sphere is glued below z = -40 and the cube on its bottom face.
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, "");
  EXPECT_DOUBLE_EQ(*catalog.find("sphere")->supportBelow_mm, -40.0);
  EXPECT_DOUBLE_EQ(*catalog.find("cube")->supportBelow_mm, -50.0);
}

TEST_F(OrganCatalogFiles, FarCellSizeIsReadCheckedAndSetsTheCoarsestCells) {
  expectEntryError(entryWith("far_cell_size_mm", "-20"), "'far_cell_size_mm' must be a positive");
  expectEntryError(entryWith("far_cell_size_mm", "5"), "must not be below 'cell_size_mm'");
  const OrganEntry e = readOrganEntry(write("ok.json", entryWith("far_cell_size_mm", "20")));
  ASSERT_TRUE(e.farCellSize_mm);
  EXPECT_EQ(organEntryJson(e)["far_cell_size_mm"].get<double>(), 20.0);
  core::GraspSettings g;
  applyMaterial(e, g);
  EXPECT_DOUBLE_EQ(g.lattice.maxCellSize_mm, 20.0);
  // Absent: the catalog's cell size (0 asks the grasp for it).
  applyMaterial(readOrganEntry(write("plain.json", entryWith("E_kPa", "6"))), g);
  EXPECT_DOUBLE_EQ(g.lattice.maxCellSize_mm, 0.0);
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, "");
  EXPECT_DOUBLE_EQ(catalog.find("liver")->farCellSize_mm.value_or(0.0), 20.0);
  EXPECT_FALSE(catalog.find("sphere")->farCellSize_mm);
}

TEST_F(OrganCatalogFiles, JawsAreReadCheckedAndSetTheGraspsFrictionCrushAndTear) {
  const std::string jaws =
      R"({"mu_smooth": 0.1, "mu_profiled": 0.7, "crush_kPa": 300, "tear_strain": 0.4, )"
      R"("source": "test"})";
  const OrganEntry e = readOrganEntry(write("ok.json", entryWith("jaws", jaws)));
  ASSERT_TRUE(e.jaws);
  EXPECT_EQ(organEntryJson(e)["jaws"]["crush_kPa"].get<double>(), 300.0);
  EXPECT_EQ(organEntryJson(e)["jaws"]["source"], "test");
  core::GraspSettings g;
  applyMaterial(e, g);
  EXPECT_DOUBLE_EQ(g.jaws.friction(), 0.7);  // profiled unless the caller picks smooth
  g.jaws.surface = core::JawSurface::Smooth;
  EXPECT_DOUBLE_EQ(g.jaws.friction(), 0.1);
  EXPECT_DOUBLE_EQ(g.jaws.crush_kPa, 300.0);
  EXPECT_DOUBLE_EQ(g.jaws.tearStrain, 0.4);
  expectEntryError(entryWith("jaws", "3"), "'jaws' must be an object");
  expectEntryError(entryWith("jaws", R"({"mu": 0.3})"), "unknown field 'jaws.mu'");
  expectEntryError(entryWith("jaws", R"({"mu_smooth": 0.1, "mu_profiled": 0.7, "crush_kPa": -1,)"
                                     R"( "tear_strain": 0.4, "source": "x"})"),
                   "'crush_kPa' must be a positive number");
  expectEntryError(entryWith("jaws", R"({"mu_smooth": 0.1, "mu_profiled": 0.7, "crush_kPa": 1})"),
                   "missing field 'tear_strain'");
  // Every built-in organ says how jaws hold it, with the sources.
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, "");
  for (const OrganEntry& b : catalog.entries()) {
    ASSERT_TRUE(b.jaws) << b.name;
    EXPECT_NE(b.jaws->source.find("Heijnsdijk"), std::string::npos) << b.name;
    EXPECT_NE(b.jaws->source.find("Cartmill"), std::string::npos) << b.name;
    EXPECT_NE(b.jaws->source.find("Brunon"), std::string::npos) << b.name;
  }
  EXPECT_DOUBLE_EQ(catalog.find("liver")->jaws->tearStrain, 0.76);
}

TEST(OrganCatalog, TheLiversCoarseFarFieldKeepsItsForce) {
  // The liver's far_cell_size_mm 20 halves its lattice; a 5 mm static pull by the 5 mm jaw
  // must feel the same as with the far field at the catalog's 10 mm cells.
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, "");
  const OrganEntry& liver = *catalog.find("liver");
  const LoadedMesh mesh = loadEntryMesh(liver);
  const core::MeshBvh bvh(mesh.mesh);
  const Eigen::Vector3d top(-21.3, -2.0, 51.4);  // the liver retract scenario's grasp point
  auto pull = [&](double farCell_mm, int& nodes) {
    core::GraspSettings g;
    applyMaterial(liver, g);
    g.lattice.maxCellSize_mm = farCell_mm;
    core::Grasp grasp(bvh, g);
    core::Pose tip;
    tip.position = top;
    EXPECT_EQ(grasp.begin(tip).status, core::GraspStatus::Started);
    nodes = grasp.lattice().nodeCount();
    tip.position.z() += 5.0;
    return grasp.settle(tip).force.z();
  };
  int fineNodes = 0, coarseNodes = 0;
  const double fine = pull(10.0, fineNodes), coarse = pull(20.0, coarseNodes);
  std::printf("far cells 10 mm: %d nodes, %.1f mN; 20 mm: %d nodes, %.1f mN\n", fineNodes, fine,
              coarseNodes, coarse);
  EXPECT_LT(fine, -100.0);  // a real pull, resisted
  EXPECT_NEAR(coarse / fine, 1.0, 0.01);
  EXPECT_LT(coarseNodes, 0.6 * fineNodes);
}

TEST_F(OrganCatalogFiles, UserEntryMayNotShadowABuiltInOne) {
  write("user/organs/liver.json", entryWith("name", "\"liver\""));
  EXPECT_THROW(OrganCatalog::load(kBuiltIn, (m_dir / "user" / "organs").string()), LoadError);
}

TEST_F(OrganCatalogFiles, ImportCopiesTheMeshAndAddsAUserEntry) {
  // A 9 cm box in cm, as a segmentation tool might write it.
  const core::TriangleMesh cube = core::makeCube(9.0, 2);
  const std::string source = (m_dir / "box.stl").string();
  writeSurface(source, cube, cube.positions(), Eigen::Matrix3Xd());
  const std::string user = (m_dir / "user").string();
  const OrganCatalog before = OrganCatalog::load(kBuiltIn, user + "/organs");
  ImportRequest request;
  request.source = source;
  request.name = "box";
  request.scaling.units = LengthUnit::Centimetre;
  request.material = *before.find("kidney");
  const ImportResult result = importOrgan(request, before, user);
  EXPECT_FALSE(result.rewritten);
  EXPECT_TRUE(fs::exists(user + "/meshes/box.stl"));
  EXPECT_TRUE(fs::exists(user + "/organs/box.json"));

  const OrganCatalog after = OrganCatalog::load(kBuiltIn, user + "/organs");
  const OrganEntry* box = after.find("box");
  ASSERT_NE(box, nullptr);
  EXPECT_FALSE(box->builtIn);
  EXPECT_EQ(box->units, "cm");
  EXPECT_DOUBLE_EQ(box->youngsModulus_kPa, 5.4);
  // The copy loads on its own, in mm: 90 mm wide.
  const LoadedMesh loaded = loadEntryMesh(*box);
  EXPECT_NEAR(loaded.mesh.bounds().sizes().x(), 90.0, 1e-4);
  EXPECT_TRUE(loaded.health.closed());
  // Importing under a taken name needs --replace; a built-in name is never replaced.
  EXPECT_THROW(importOrgan(request, after, user), LoadError);
  request.replace = true;
  EXPECT_NO_THROW(importOrgan(request, after, user));
  request.name = "liver";
  try {
    importOrgan(request, after, user);
    ADD_FAILURE() << "replaced the built-in liver";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("built-in"), std::string::npos) << e.what();
  }
  EXPECT_EQ(OrganCatalog::load(kBuiltIn, "").find("liver")->mesh, "builtin:liver");
}

TEST_F(OrganCatalogFiles, ImportFitToASizeStoresTheFactor) {
  const core::TriangleMesh sphere = core::makeSphere(1.0, 6);  // unknown units, 2 across
  const std::string source = (m_dir / "blob.obj").string();
  writeSurface(source, sphere, sphere.positions(), Eigen::Matrix3Xd());
  const std::string user = (m_dir / "user").string();
  const OrganCatalog catalog = OrganCatalog::load(kBuiltIn, user + "/organs");
  ImportRequest request;
  request.source = source;
  request.name = "blob";
  request.scaling.fitExtent_mm = 180.0;
  request.material = *catalog.find("liver");
  const ImportResult result = importOrgan(request, catalog, user);
  EXPECT_NEAR(result.entry.mmPerUnit, 90.0, 1e-9);
  const OrganEntry stored = readOrganEntry(result.entry.file);
  EXPECT_NEAR(loadEntryMesh(stored).mesh.bounds().sizes().maxCoeff(), 180.0, 1e-9);
}

TEST_F(OrganCatalogFiles, ImportOfABrokenMeshLeavesNothingBehind) {
  const std::string source = write("broken.obj", "v 0 0 0\nv 1 0 0\n");
  const std::string user = (m_dir / "user").string();
  ImportRequest request;
  request.source = source;
  request.name = "broken";
  EXPECT_THROW(importOrgan(request, OrganCatalog::load(kBuiltIn, ""), user), LoadError);
  EXPECT_FALSE(fs::exists(user + "/organs/broken.json"));
  EXPECT_FALSE(fs::exists(user + "/meshes/broken.obj"));
}

// The import's rollback paths, each with a real file in the way of one step (the tests run as
// root, so a read-only folder would not stop a write): whatever fails, the error names the file
// that failed and the catalog is left as it was.
class OrganImportRollback : public OrganCatalogFiles {
 protected:
  // A cube `cm` centimetres wide, written in cm as an STL, to import as `box`.
  ImportRequest boxRequest(double cm) {
    const core::TriangleMesh cube = core::makeCube(cm, 2);
    const std::string source = (m_dir / ("box_" + std::to_string(cm) + ".stl")).string();
    writeSurface(source, cube, cube.positions(), Eigen::Matrix3Xd());
    ImportRequest request;
    request.source = source;
    request.name = "box";
    request.scaling.units = LengthUnit::Centimetre;
    request.material = *catalog().find("kidney");
    return request;
  }
  OrganCatalog catalog() const { return OrganCatalog::load(kBuiltIn, organs()); }
  std::string user() const { return (m_dir / "user").string(); }
  std::string organs() const { return user() + "/organs"; }
  std::string meshes() const { return user() + "/meshes"; }
  // A folder with a file in it where the import wants a file: no rename or open gets past it.
  void block(const std::string& path) const {
    fs::create_directories(path);
    std::ofstream(path + "/keep") << "x";
  }
  // Expects importOrgan to fail with a LoadError naming `file` and saying `why`.
  void expectImportFails(const ImportRequest& request, const OrganCatalog& before,
                         const std::string& file, const std::string& why) {
    try {
      importOrgan(request, before, user());
      ADD_FAILURE() << "imported despite " << file;
    } catch (const LoadError& e) {
      EXPECT_EQ(e.file(), file) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  }
  // The files in a folder, but for `except`.
  std::vector<std::string> filesIn(const std::string& dir, const std::string& except) const {
    std::vector<std::string> names;
    for (const fs::directory_entry& item : fs::directory_iterator(dir)) {
      const std::string name = item.path().filename().string();
      if (name != except) names.push_back(name);
    }
    std::sort(names.begin(), names.end());
    return names;
  }
  static std::string bytes(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
};

TEST_F(OrganImportRollback, AnEntryThatCannotBeWrittenLeavesNoMeshBehind) {
  block(organs() + "/box.json.writing");
  expectImportFails(boxRequest(9.0), catalog(), organs() + "/box.json", "cannot open for writing");
  EXPECT_EQ(filesIn(meshes(), ""), std::vector<std::string>{});
  EXPECT_EQ(filesIn(organs(), "box.json.writing"), std::vector<std::string>{});
}

TEST_F(OrganImportRollback, AnEntryThatCannotBePutInPlaceLeavesNoMeshBehind) {
  const ImportRequest request = boxRequest(9.0);
  const OrganCatalog before = catalog();
  block(organs() + "/box.json");  // which the catalog would read as an entry
  expectImportFails(request, before, organs() + "/box.json", "cannot put the entry in place");
  EXPECT_EQ(filesIn(meshes(), ""), std::vector<std::string>{});
  EXPECT_EQ(filesIn(organs(), "box.json"), std::vector<std::string>{});  // no .writing left
}

TEST_F(OrganImportRollback, AMeshCopyThatCannotBePutInPlaceFailsAndWritesNoEntry) {
  block(meshes() + "/box.stl");
  expectImportFails(boxRequest(9.0), catalog(), meshes() + "/box.stl",
                    "cannot place the mesh copy");
  EXPECT_EQ(filesIn(meshes(), "box.stl"), std::vector<std::string>{});  // no .importing left
  EXPECT_EQ(filesIn(organs(), ""), std::vector<std::string>{});
  EXPECT_EQ(catalog().find("box"), nullptr);
}

TEST_F(OrganImportRollback, AFailedReplaceKeepsTheOldOrganAndItsMesh) {
  importOrgan(boxRequest(9.0), catalog(), user());
  const std::string oldMesh = bytes(meshes() + "/box.stl");
  const std::string oldEntry = bytes(organs() + "/box.json");
  ImportRequest replacement = boxRequest(5.0);
  replacement.replace = true;
  block(organs() + "/box.json.writing");
  expectImportFails(replacement, catalog(), organs() + "/box.json", "cannot open for writing");
  EXPECT_EQ(bytes(meshes() + "/box.stl"), oldMesh);
  EXPECT_EQ(bytes(organs() + "/box.json"), oldEntry);
  EXPECT_EQ(filesIn(meshes(), ""), std::vector<std::string>{"box.stl"});
  const OrganCatalog after = catalog();
  const OrganEntry* box = after.find("box");
  ASSERT_NE(box, nullptr);
  EXPECT_NEAR(loadEntryMesh(*box).mesh.bounds().sizes().x(), 90.0, 1e-4);
  // Once the way is clear the replacement goes through, and leaves nothing aside.
  fs::remove_all(organs() + "/box.json.writing");
  importOrgan(replacement, catalog(), user());
  EXPECT_NEAR(loadEntryMesh(*catalog().find("box")).mesh.bounds().sizes().x(), 50.0, 1e-4);
  EXPECT_EQ(filesIn(meshes(), ""), std::vector<std::string>{"box.stl"});
}

}  // namespace
}  // namespace palpa::organs
