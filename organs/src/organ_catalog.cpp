#include "palpa/organs/organ_catalog.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <utility>

#include "palpa/core/load_error.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/organs/mesh_writer.h"
#include "palpa/organs/procedural_organs.h"

namespace palpa::organs {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kBuiltIn = "builtin:";

// The 1-based line of byte offset `byte` in `text`, for JSON syntax errors.
int lineOf(const std::string& text, size_t byte) {
  const size_t end = std::min(byte, text.size());
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(end), '\n'));
}

template <class T>
T field(const json& doc, const char* key, const std::string& file) {
  if (!doc.contains(key)) throw LoadError(file, 0, std::string("missing field '") + key + "'");
  const json& value = doc.at(key);
  if constexpr (std::is_same_v<T, std::string>) {
    if (!value.is_string()) throw LoadError(file, 0, std::string("'") + key + "' must be a string");
  } else if constexpr (std::is_same_v<T, int>) {
    if (!value.is_number_integer() || value.get<long long>() < std::numeric_limits<int>::min() ||
        value.get<long long>() > std::numeric_limits<int>::max()) {
      throw LoadError(file, 0, std::string("'") + key + "' must be an integer");
    }
  } else {
    if (!value.is_number()) throw LoadError(file, 0, std::string("'") + key + "' must be a number");
  }
  return value.get<T>();
}

double positive(const json& doc, const char* key, const std::string& file) {
  const double value = field<double>(doc, key, file);
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw LoadError(file, 0, std::string("'") + key + "' must be a positive number");
  }
  return value;
}

const std::set<std::string> kFields = {
    "name",        "description", "mesh",          "units",
    "mm_per_unit", "E_kPa",       "density_kg_m3", "damping_per_s",
    "r0_mm",       "alpha",       "cell_size_mm",  "region_cells",
    "source",      "nu",          "support",       "far_cell_size_mm",
    "jaws"};
const std::set<std::string> kJawFields = {"mu_smooth", "mu_profiled", "crush_kPa", "tear_strain",
                                          "source"};

bool validName(const std::string& name) {
  return !name.empty() && name.size() <= 64 &&
         std::all_of(name.begin(), name.end(),
                     [](unsigned char c) { return std::isalnum(c) || c == '-' || c == '_'; });
}

}  // namespace

OrganEntry readOrganEntry(const std::string& file, bool builtIn) {
  std::ifstream in(file);
  if (!in) throw LoadError(file, 0, "cannot open the organ entry");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw LoadError(file, lineOf(text, e.byte), "not valid JSON");
  }
  if (!doc.is_object()) throw LoadError(file, 0, "an organ entry must be a JSON object");
  for (const auto& item : doc.items()) {
    if (!kFields.count(item.key())) throw LoadError(file, 0, "unknown field '" + item.key() + "'");
  }
  OrganEntry e;
  e.file = file;
  e.builtIn = builtIn;
  e.name = field<std::string>(doc, "name", file);
  if (!validName(e.name)) {
    throw LoadError(file, 0, "'name' must be 1-64 letters, digits, '-' or '_'");
  }
  e.description = doc.contains("description") ? field<std::string>(doc, "description", file) : "";
  e.mesh = field<std::string>(doc, "mesh", file);
  e.units = field<std::string>(doc, "units", file);
  if (!parseLengthUnit(e.units)) throw LoadError(file, 0, "'units' must be mm, cm or m");
  if (doc.contains("mm_per_unit")) e.mmPerUnit = positive(doc, "mm_per_unit", file);
  e.youngsModulus_kPa = positive(doc, "E_kPa", file);
  e.density_kgpm3 = positive(doc, "density_kg_m3", file);
  e.damping_per_s = field<double>(doc, "damping_per_s", file);
  if (!(e.damping_per_s >= 0.0)) throw LoadError(file, 0, "'damping_per_s' must not be negative");
  e.r0_mm = positive(doc, "r0_mm", file);
  e.alpha = field<double>(doc, "alpha", file);
  if (!(e.alpha >= 0.0)) throw LoadError(file, 0, "'alpha' must not be negative");
  e.cellSize_mm = positive(doc, "cell_size_mm", file);
  if (doc.contains("far_cell_size_mm")) {
    e.farCellSize_mm = positive(doc, "far_cell_size_mm", file);
    if (*e.farCellSize_mm < e.cellSize_mm) {
      throw LoadError(file, 0, "'far_cell_size_mm' must not be below 'cell_size_mm'");
    }
  }
  e.regionCells = field<int>(doc, "region_cells", file);
  if (e.regionCells < 2 || e.regionCells > 64) {
    throw LoadError(file, 0, "'region_cells' must be between 2 and 64");
  }
  if (doc.contains("nu")) {
    e.poissonRatio = field<double>(doc, "nu", file);
    if (!(*e.poissonRatio >= core::kMinPoissonRatio && *e.poissonRatio <= core::kMaxPoissonRatio)) {
      throw LoadError(file, 0, "'nu' must be between 0.2 and 0.495");
    }
  }
  if (doc.contains("support")) {
    const json& support = doc["support"];
    if (!support.is_object() || support.size() != 1 || !support.contains("below_z_mm") ||
        !support["below_z_mm"].is_number() || !std::isfinite(support["below_z_mm"].get<double>())) {
      throw LoadError(file, 0, "'support' must be {\"below_z_mm\": a finite number}");
    }
    e.supportBelow_mm = support["below_z_mm"].get<double>();
  }
  if (doc.contains("jaws")) {
    const json& jaws = doc["jaws"];
    if (!jaws.is_object()) throw LoadError(file, 0, "'jaws' must be an object");
    for (const auto& item : jaws.items()) {
      if (!kJawFields.count(item.key())) {
        throw LoadError(file, 0, "unknown field 'jaws." + item.key() + "'");
      }
    }
    OrganEntry::Jaws j;
    j.muSmooth = positive(jaws, "mu_smooth", file);
    j.muProfiled = positive(jaws, "mu_profiled", file);
    j.crush_kPa = positive(jaws, "crush_kPa", file);
    j.tearStrain = positive(jaws, "tear_strain", file);
    j.source = field<std::string>(jaws, "source", file);
    if (j.muSmooth > 2.0 || j.muProfiled > 2.0) {
      throw LoadError(file, 0, "'jaws.mu_smooth' and 'jaws.mu_profiled' must be at most 2");
    }
    e.jaws = j;
  }
  e.source = field<std::string>(doc, "source", file);
  if (e.mesh.rfind(kBuiltIn, 0) == 0) {
    const std::string shape = e.mesh.substr(std::string(kBuiltIn).size());
    int count = 0;
    const OrganShapeInfo* shapes = organShapes(&count);
    const bool known = shape == "sphere" || shape == "cube" ||
                       std::any_of(shapes, shapes + count,
                                   [&](const OrganShapeInfo& s) { return shape == s.name; });
    if (!known) throw LoadError(file, 0, "unknown built-in mesh '" + e.mesh + "'");
  }
  return e;
}

json organEntryJson(const OrganEntry& e) {
  json doc = {{"name", e.name},
              {"description", e.description},
              {"mesh", e.mesh},
              {"units", e.units},
              {"E_kPa", e.youngsModulus_kPa},
              {"density_kg_m3", e.density_kgpm3},
              {"damping_per_s", e.damping_per_s},
              {"r0_mm", e.r0_mm},
              {"alpha", e.alpha},
              {"cell_size_mm", e.cellSize_mm},
              {"region_cells", e.regionCells},
              {"source", e.source}};
  if (e.mmPerUnit > 0.0) doc["mm_per_unit"] = e.mmPerUnit;
  if (e.poissonRatio) doc["nu"] = *e.poissonRatio;
  if (e.farCellSize_mm) doc["far_cell_size_mm"] = *e.farCellSize_mm;
  if (e.supportBelow_mm) doc["support"] = {{"below_z_mm", *e.supportBelow_mm}};
  if (e.jaws) {
    doc["jaws"] = {{"mu_smooth", e.jaws->muSmooth},
                   {"mu_profiled", e.jaws->muProfiled},
                   {"crush_kPa", e.jaws->crush_kPa},
                   {"tear_strain", e.jaws->tearStrain},
                   {"source", e.jaws->source}};
  }
  return doc;
}

void writeOrganEntry(const OrganEntry& e, const std::string& file) {
  // Text that is not UTF-8 (a file name, say) is replaced, not thrown on; the entry is
  // written beside its place and renamed over it, so a failure leaves the old one intact.
  const std::string text = organEntryJson(e).dump(2, ' ', false, json::error_handler_t::replace);
  const std::string temporary = file + ".writing";
  {
    std::ofstream out(temporary);
    if (!out) throw LoadError(file, 0, "cannot open for writing");
    out << text << '\n';
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(temporary, ec);
      throw LoadError(file, 0, "write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(temporary, file, ec);
  if (ec) {
    fs::remove(temporary, ec);
    throw LoadError(file, 0, "cannot put the entry in place: " + ec.message());
  }
}

OrganCatalog OrganCatalog::load(const std::string& builtInDir, const std::string& userDir) {
  OrganCatalog catalog;
  auto readFolder = [&](const std::string& dir, bool builtIn) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return;
    std::vector<fs::path> files;
    for (const fs::directory_entry& item : fs::directory_iterator(dir, ec)) {
      if (item.path().extension() == ".json") files.push_back(item.path());
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      OrganEntry entry = readOrganEntry(f.string(), builtIn);
      if (const OrganEntry* other = catalog.find(entry.name)) {
        throw LoadError(f.string(), 0,
                        "organ '" + entry.name + "' is already defined in " + other->file);
      }
      catalog.m_entries.push_back(std::move(entry));
    }
  };
  readFolder(builtInDir, true);
  readFolder(userDir, false);
  return catalog;
}

OrganCatalog OrganCatalog::standard() {
  return load(builtInOrganDirectory(), (fs::path(userDataDirectory()) / "organs").string());
}

const OrganEntry* OrganCatalog::find(const std::string& name) const {
  for (const OrganEntry& e : m_entries) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::string builtInOrganDirectory() {
  if (const char* dir = std::getenv("PALPA_DATA_DIR"); dir != nullptr && *dir != '\0') {
    return (fs::path(dir) / "organs").string();
  }
  return (fs::path(PALPA_DATA_DIR) / "organs").string();
}

std::string userDataDirectory() {
  if (const char* xdg = std::getenv("XDG_DATA_HOME"); xdg != nullptr && *xdg == '/') {
    return (fs::path(xdg) / "palpa").string();
  }
  const char* home = std::getenv("HOME");
  return (fs::path(home != nullptr ? home : ".") / ".local" / "share" / "palpa").string();
}

LoadedMesh loadEntryMesh(const OrganEntry& entry, double builtInResolution,
                         const MeshScaling* rescale) {
  if (entry.mesh.rfind(kBuiltIn, 0) == 0) {
    const std::string shape = entry.mesh.substr(std::string(kBuiltIn).size());
    LoadedMesh out;
    out.reader = "built-in " + shape;
    out.scaleSource = "built in, in mm";
    if (shape == "sphere" || shape == "cube") {
      const int divisions = builtInResolution > 0 ? static_cast<int>(builtInResolution) : 24;
      out.mesh =
          shape == "sphere" ? core::makeSphere(45.0, divisions) : core::makeCube(100.0, divisions);
    } else {
      int count = 0;
      const OrganShapeInfo* shapes = organShapes(&count);
      const OrganShapeInfo* info = std::find_if(
          shapes, shapes + count, [&](const OrganShapeInfo& s) { return shape == s.name; });
      if (info == shapes + count) {
        throw LoadError(entry.file, 0, "unknown built-in mesh '" + entry.mesh + "'");
      }
      out.mesh =
          makeOrganShape(shape, builtInResolution > 0 ? builtInResolution : info->defaultVoxel_mm);
    }
    if (rescale != nullptr) {
      double factor = 1.0;
      if (rescale->fitExtent_mm) {
        factor = *rescale->fitExtent_mm / out.mesh.bounds().sizes().maxCoeff();
      } else if (rescale->scale) {
        factor = *rescale->scale;
      } else if (rescale->units) {
        factor = millimetresPer(*rescale->units);
      }
      if (!(factor > 0.0) || !std::isfinite(factor)) {
        throw LoadError(entry.file, 0, "the rescaling must be a positive finite factor");
      }
      Eigen::Matrix3Xd positions = factor * out.mesh.positions();
      if (!positions.allFinite()) throw LoadError(entry.file, 0, "the rescaled mesh overflows");
      Eigen::Matrix3Xi triangles = out.mesh.triangles();
      out.mesh = core::TriangleMesh(std::move(positions), std::move(triangles));
      out.mmPerUnit = factor;
      out.scaleSource = "built in, rescaled";
    }
    out.health = inspectMesh(out.mesh, false);
    return out;
  }
  fs::path path(entry.mesh);
  if (path.is_relative() && !entry.file.empty()) path = fs::path(entry.file).parent_path() / path;
  MeshScaling scaling;
  if (rescale != nullptr) {
    scaling = *rescale;
  } else if (entry.mmPerUnit > 0.0) {
    scaling.scale = entry.mmPerUnit;
  } else {
    scaling.units = parseLengthUnit(entry.units);
  }
  return loadOrganMesh(path.string(), scaling);
}

void applyMaterial(const OrganEntry& entry, core::GraspSettings& settings, core::GraspModel model) {
  settings.youngsModulus_kPa = entry.youngsModulus_kPa;
  settings.lattice.density_kgpmm3 = entry.density_kgpm3 * 1e-9;  // 1 m^3 = 1e9 mm^3
  settings.solver.damping_per_s = entry.damping_per_s;
  settings.r0_mm = entry.r0_mm;
  settings.alpha = entry.alpha;
  settings.lattice.cellSize_mm = entry.cellSize_mm;
  settings.lattice.maxCellSize_mm = entry.farCellSize_mm.value_or(0.0);
  settings.lattice.cells = entry.regionCells;
  core::applyModel(model, entry.poissonRatio.value_or(core::kTissuePoissonRatio), settings);
  if (entry.supportBelow_mm) settings.support = {true, *entry.supportBelow_mm};
  if (entry.jaws) {
    // The jaws' surface stays the caller's choice; the tissue's figures are the entry's.
    settings.jaws.smoothFriction = entry.jaws->muSmooth;
    settings.jaws.profiledFriction = entry.jaws->muProfiled;
    settings.jaws.crush_kPa = entry.jaws->crush_kPa;
    settings.jaws.tearStrain = entry.jaws->tearStrain;
  }
}

namespace {

// A file moved aside to `path`.replaced while a new one takes its place, and moved back unless
// discard() is called: an import that fails half-way leaves the old organ as it was.
class SetAside {
 public:
  explicit SetAside(fs::path path)
      : m_path(std::move(path)), m_aside(m_path.string() + ".replaced") {
    std::error_code ec;
    if (!fs::is_regular_file(m_path, ec)) return;
    fs::rename(m_path, m_aside, ec);
    if (ec) throw LoadError(m_path.string(), 0, "cannot set the old mesh aside: " + ec.message());
    m_held = true;
  }
  ~SetAside() {
    std::error_code ec;
    if (m_held) fs::rename(m_aside, m_path, ec);
  }
  SetAside(const SetAside&) = delete;
  SetAside& operator=(const SetAside&) = delete;

  void discard() noexcept {
    std::error_code ec;
    if (m_held) fs::remove(m_aside, ec);
    m_held = false;
  }

 private:
  fs::path m_path, m_aside;
  bool m_held = false;
};

}  // namespace

ImportResult importOrgan(const ImportRequest& request, const OrganCatalog& catalog,
                         const std::string& userDir) {
  if (!validName(request.name)) {
    throw LoadError(
        request.source, 0,
        "the organ name '" + request.name + "' must be 1-64 letters, digits, '-' or '_'");
  }
  if (const OrganEntry* existing = catalog.find(request.name)) {
    if (existing->builtIn) {
      throw LoadError(request.source, 0,
                      "'" + request.name +
                          "' is a built-in organ, which import never changes: "
                          "choose another name");
    }
    if (!request.replace) {
      throw LoadError(request.source, 0,
                      "a user organ '" + request.name + "' exists (" + existing->file +
                          "): pass --replace to replace it");
    }
  }
  ImportResult result;
  result.mesh = loadOrganMesh(request.source, request.scaling);

  const fs::path meshDir = fs::path(userDir) / "meshes";
  const fs::path organDir = fs::path(userDir) / "organs";
  std::error_code ec;
  fs::create_directories(meshDir, ec);
  if (ec) throw LoadError(meshDir.string(), 0, "cannot create the folder: " + ec.message());
  fs::create_directories(organDir, ec);
  if (ec) throw LoadError(organDir.string(), 0, "cannot create the folder: " + ec.message());

  std::string ext = fs::path(request.source).extension().string();
  fs::path copy = meshDir / (request.name + ext);
  const fs::path temporary = meshDir / (request.name + ".importing" + ext);
  fs::copy_file(request.source, temporary, fs::copy_options::overwrite_existing, ec);
  if (ec) throw LoadError(temporary.string(), 0, "cannot copy the mesh: " + ec.message());
  OrganEntry& entry = result.entry;
  entry = request.material;
  entry.name = request.name;
  entry.builtIn = false;
  entry.units = request.scaling.units ? unitSymbol(*request.scaling.units) : "mm";
  entry.mmPerUnit = request.scaling.units ? 0.0 : result.mesh.mmPerUnit;
  if (entry.mmPerUnit == 1.0) entry.mmPerUnit = 0.0;
  bool loadsAlone = true;
  try {
    // The copy must load on its own: a glTF with external buffers, say, would not.
    MeshScaling scaling;
    scaling.scale = result.mesh.mmPerUnit;
    loadOrganMesh(temporary.string(), scaling);
  } catch (const LoadError&) {
    loadsAlone = false;
    fs::remove(temporary, ec);
    copy = meshDir / (request.name + ".obj");
    entry.units = "mm";
    entry.mmPerUnit = 0.0;
    result.rewritten = true;
  }
  // A replaced organ's mesh is set aside, not overwritten, until the new entry is in place.
  std::optional<SetAside> previous;
  bool placed = false;  // the copy is ours to remove, even a partly written one
  try {
    if (request.replace) previous.emplace(copy);
    if (loadsAlone) {
      fs::rename(temporary, copy, ec);
      if (ec) throw LoadError(copy.string(), 0, "cannot place the mesh copy: " + ec.message());
    } else {
      placed = true;
      writeSurface(copy.string(), result.mesh.mesh, result.mesh.mesh.positions(),
                   Eigen::Matrix3Xd());
    }
    placed = true;
    entry.mesh = (fs::path("..") / "meshes" / copy.filename()).string();
    entry.file = (organDir / (request.name + ".json")).string();
    writeOrganEntry(entry, entry.file);
  } catch (const std::exception&) {
    fs::remove(temporary, ec);
    if (placed) fs::remove(copy, ec);
    throw;  // and `previous` puts the old mesh back
  }
  if (previous) previous->discard();
  return result;
}

}  // namespace palpa::organs
