#include "organ_options.h"

#include <cmath>
#include <filesystem>
#include <map>

#include "palpa/core/load_error.h"

namespace palpa::app {

organs::MeshScaling MeshSourceOptions::scaling() const {
  organs::MeshScaling s;
  if (!units.empty()) s.units = organs::parseLengthUnit(units);
  // CLI11's PositiveNumber lets nan and inf through.
  if (scale != 0.0) {
    if (!(scale > 0.0) || !std::isfinite(scale))
      throw LoadError("--scale", 0, "must be a positive finite number");
    s.scale = scale;
  }
  if (fit_mm != 0.0) {
    if (!(fit_mm > 0.0) || !std::isfinite(fit_mm))
      throw LoadError("--fit-mm", 0, "must be a positive finite number");
    s.fitExtent_mm = fit_mm;
  }
  return s;
}

void addMeshSourceOptions(CLI::App* cmd, MeshSourceOptions& o) {
  CLI::Option* units = cmd->add_option("--units", o.units, "the mesh file's length unit")
                           ->check(CLI::IsMember({"mm", "cm", "m"}));
  CLI::Option* scale = cmd->add_option("--scale", o.scale, "mm per mesh unit, instead of --units")
                           ->check(CLI::PositiveNumber);
  cmd->add_option("--fit-mm", o.fit_mm, "scale the mesh so that its largest extent is this [mm]")
      ->check(CLI::PositiveNumber)
      ->excludes(units)
      ->excludes(scale);
  units->excludes(scale);
}

void addModelOption(CLI::App* cmd, core::GraspModel& model) {
  cmd->add_option("--model", model,
                  "tissue: the corrected model (jaws, graded lattice to the support, log springs, "
                  "tissue's nu); paper: the paper's method as published")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, core::GraspModel>{{"tissue", core::GraspModel::Tissue},
                                                  {"paper", core::GraspModel::Paper}},
          CLI::ignore_case))
      ->default_str("tissue");
}

ResolvedOrgan resolveOrgan(const std::string& nameOrFile, const MeshSourceOptions& source,
                           double builtInResolution) {
  const organs::OrganCatalog catalog = organs::OrganCatalog::standard();
  ResolvedOrgan out;
  if (const organs::OrganEntry* entry = catalog.find(nameOrFile)) {
    out.entry = *entry;
    out.fromCatalog = true;
    const organs::MeshScaling scaling = source.scaling();
    const bool rescaled = scaling.units || scaling.scale || scaling.fitExtent_mm;
    out.mesh = organs::loadEntryMesh(*entry, builtInResolution, rescaled ? &scaling : nullptr);
    return out;
  }
  std::error_code ec;
  if (!std::filesystem::exists(nameOrFile, ec)) {
    std::string names;
    for (const organs::OrganEntry& e : catalog.entries())
      names += (names.empty() ? "" : ", ") + e.name;
    throw LoadError(nameOrFile, 0, "neither an organ in the catalog (" + names + ") nor a file");
  }
  out.entry.name = std::filesystem::path(nameOrFile).stem().string();
  out.entry.mesh = nameOrFile;
  out.entry.source = "Palpa's defaults (liver-like): the file has no catalog entry";
  out.mesh = organs::loadOrganMesh(nameOrFile, source.scaling());
  return out;
}

}  // namespace palpa::app
