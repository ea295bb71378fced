#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "palpa/core/grasp.h"
#include "palpa/organs/mesh_loader.h"

namespace palpa::organs {

// One organ: its shape and the material and lattice it is simulated with. Stored as one JSON
// file per organ, with these fields (units in the names).
struct OrganEntry {
  std::string name;
  std::string description;
  std::string mesh;        // "builtin:liver", or a file path, relative to the entry's own file
  std::string units;       // "mm", "cm" or "m": the mesh file's length unit
  double mmPerUnit = 0.0;  // when > 0, the scale instead of `units` (a mesh fitted to a size)
  double youngsModulus_kPa = 5.0;
  double density_kgpm3 = 1060.0;  // kg/m^3 as in the literature; the lattice takes kg/mm^3
  double damping_per_s = 20.0;
  double r0_mm = 15.0;
  double alpha = 1.0;  // [kg/(s^2 mm^3)]
  double cellSize_mm = 10.0;
  // "far_cell_size_mm": the tissue model's coarsest cells, far from the grip; absent:
  // cell_size_mm. Coarser suits a thick organ with a wide support (the far field carries
  // little strain), not a small one, whose support erodes by half a coarse cell.
  std::optional<double> farCellSize_mm;
  int regionCells = 4;
  std::optional<double> poissonRatio;  // "nu"; absent: the lattice's own (springs only)
  // "support": {"below_z_mm": z}, the surface at or below z glued in place; absent: none.
  std::optional<double> supportBelow_mm;
  std::string source;  // where the material figures come from
  // "jaws": {"mu_smooth", "mu_profiled", "crush_kPa", "tear_strain", "source"}: how grasper
  // jaws hold this tissue and when it fails under them; absent: core::JawSettings' (liver's).
  struct Jaws {
    double muSmooth = 0.11, muProfiled = 0.8;
    double crush_kPa = 210.0;
    double tearStrain = 0.76;
    std::string source;
  };
  std::optional<Jaws> jaws;

  std::string file;  // the JSON file it was read from
  bool builtIn = false;
};

// Reads and checks one entry. Throws palpa::LoadError naming the file, and the line for a
// JSON syntax error, or the field that is missing, of the wrong type or out of range.
OrganEntry readOrganEntry(const std::string& file, bool builtIn = false);
// The entry's fields as they are stored (without `file` and `builtIn`).
nlohmann::json organEntryJson(const OrganEntry& entry);
// Writes an entry as JSON; throws palpa::LoadError when the file cannot be written.
void writeOrganEntry(const OrganEntry& entry, const std::string& file);

// The built-in organs (data/organs) and the user's own (<user data>/organs), by name.
class OrganCatalog {
 public:
  // Reads every *.json in both folders; a user entry may not reuse a built-in name. A folder
  // that does not exist holds no entries.
  static OrganCatalog load(const std::string& builtInDir, const std::string& userDir);
  // load() on builtInOrganDirectory() and userDataDirectory() / "organs".
  static OrganCatalog standard();

  const std::vector<OrganEntry>& entries() const { return m_entries; }
  const OrganEntry* find(const std::string& name) const;

 private:
  std::vector<OrganEntry> m_entries;  // built-in first, then the user's, each by name
};

// $PALPA_DATA_DIR/organs if set, else the source tree's data/organs.
std::string builtInOrganDirectory();
// $XDG_DATA_HOME/palpa, else $HOME/.local/share/palpa.
std::string userDataDirectory();

// The entry's mesh in mm: a built-in shape, or its file loaded, repaired and scaled by its
// units. `builtInResolution` > 0 overrides a built-in shape's resolution (divisions per edge
// for sphere and cube, voxel size [mm] for the organs); `rescale`, when given, replaces the
// entry's units (for a built-in shape: a factor on its mm, or a fit to a size).
LoadedMesh loadEntryMesh(const OrganEntry& entry, double builtInResolution = 0.0,
                         const MeshScaling* rescale = nullptr);

// The entry's material and lattice in the grasp's settings, for `model` (the tissue model
// takes the entry's nu, or core::kTissuePoissonRatio).
void applyMaterial(const OrganEntry& entry, core::GraspSettings& settings,
                   core::GraspModel model = core::GraspModel::Tissue);

struct ImportRequest {
  std::string source;  // the mesh file to import
  std::string name;
  MeshScaling scaling;   // its units; a fit or a scale is stored as the equivalent factor
  OrganEntry material;   // material and lattice fields to copy into the new entry
  bool replace = false;  // replace a user entry of the same name
};

struct ImportResult {
  OrganEntry entry;
  LoadedMesh mesh;
  bool rewritten = false;  // the copy did not load on its own (e.g. external glTF buffers),
                           // so the repaired mesh was written as OBJ in mm instead
};

// Checks that the mesh loads, copies it to <userDir>/meshes and writes <userDir>/organs/
// <name>.json. Built-in entries are never touched: their names are refused. Throws
// palpa::LoadError on any problem, leaving no half-made entry behind.
ImportResult importOrgan(const ImportRequest& request, const OrganCatalog& catalog,
                         const std::string& userDir);

}  // namespace palpa::organs
