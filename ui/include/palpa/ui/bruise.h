#pragma once

#include <Eigen/Core>
#include <span>

#include "palpa/core/surface_model.h"

namespace palpa::ui {

// Where the jaws crushed or tore the tissue, as the organ's surface shows it for the rest of
// the session: a vertex colour around a point of the organ at rest, so that it moves with the
// tissue as the surface deforms and stays when the grasp lets go.
struct Bruise {
  Eigen::Vector3d at_mm = Eigen::Vector3d::Zero();  // on the organ at rest
  double severity = 1.0;   // the damage over its threshold (ServoSample::damage, 1 at it)
  bool tear = false;       // a tear, else a crush
  double radius_mm = 5.0;  // how far it spreads: the jaws' (core::GraspSettings::jawRadius_mm)
  bool operator==(const Bruise&) const = default;
};

// The colour a bruise tends to (RGB in [0, 1]): a crush's purple, a tear's darker red.
Eigen::Vector3d bruiseColour(bool tear);
// How much of bruiseColour a point `distance_mm` from the bruise takes, 0..1: the bruise's
// strength (a crush 0.6 at its threshold, rising by 0.3 a unit of severity to 0.9; a tear
// 0.95) times a smooth bump (1 - (d / radius)^2)^2, 0 from `radius_mm` on.
double bruiseWeight(const Bruise& bruise, double distance_mm, double radius_mm);
// `flesh` at rest point `rest_mm` under the bruises, in order, bruise k spreading radii_mm[k]
// (its own radius, or more where the mesh is coarser: OrganView::setBruises).
Eigen::Vector3d bruisedColour(const Eigen::Vector3d& flesh, const Eigen::Vector3d& rest_mm,
                              std::span<const Bruise> bruises, std::span<const double> radii_mm);
// Where a point `p` of the shown surface lies on the organ at rest: the rest position of the
// surface's vertex nearest p (null surface, the organ at rest: p itself). A damage recorded
// where the jaws held, on the deformed surface, is bruised there.
Eigen::Vector3d restPointOf(const core::SurfaceModel* surface, const Eigen::Vector3d& p);

}  // namespace palpa::ui
