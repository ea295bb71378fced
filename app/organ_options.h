#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "palpa/core/grasp.h"
#include "palpa/organs/organ_catalog.h"

namespace palpa::app {

// --units, --scale and --fit-mm: how a mesh file's coordinates become mm.
struct MeshSourceOptions {
  std::string units;
  double scale = 0.0;
  double fit_mm = 0.0;
  organs::MeshScaling scaling() const;
};
void addMeshSourceOptions(CLI::App* cmd, MeshSourceOptions& options);

// --model tissue|paper: the corrected model (the default) or the paper's as published.
void addModelOption(CLI::App* cmd, core::GraspModel& model);

// An organ by catalog name, or a mesh file with the default material.
struct ResolvedOrgan {
  organs::OrganEntry entry;
  organs::LoadedMesh mesh;
  bool fromCatalog = false;
};
ResolvedOrgan resolveOrgan(const std::string& nameOrFile, const MeshSourceOptions& source,
                           double builtInResolution);

}  // namespace palpa::app
