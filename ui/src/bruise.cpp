#include "palpa/ui/bruise.h"

#include <algorithm>
#include <limits>

namespace palpa::ui {

Eigen::Vector3d bruiseColour(bool tear) {
  return tear ? Eigen::Vector3d(0.30, 0.0, 0.02) : Eigen::Vector3d(0.36, 0.10, 0.26);
}

double bruiseWeight(const Bruise& bruise, double distance_mm, double radius_mm) {
  if (!(distance_mm < radius_mm)) return 0.0;
  const double strength =
      bruise.tear ? 0.95 : std::clamp(0.6 + 0.3 * (bruise.severity - 1.0), 0.6, 0.9);
  const double u = distance_mm / radius_mm;
  return strength * (1.0 - u * u) * (1.0 - u * u);
}

Eigen::Vector3d bruisedColour(const Eigen::Vector3d& flesh, const Eigen::Vector3d& rest_mm,
                              std::span<const Bruise> bruises, std::span<const double> radii_mm) {
  Eigen::Vector3d c = flesh;
  for (std::size_t k = 0; k < bruises.size(); ++k) {
    const double w = bruiseWeight(bruises[k], (rest_mm - bruises[k].at_mm).norm(), radii_mm[k]);
    if (w > 0.0) c += w * (bruiseColour(bruises[k].tear) - c);
  }
  return c;
}

Eigen::Vector3d restPointOf(const core::SurfaceModel* surface, const Eigen::Vector3d& p) {
  if (surface == nullptr || surface->positions().cols() == 0) return p;
  const Eigen::Matrix3Xd& shown = surface->positions();
  Eigen::Index nearest = 0;
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < shown.cols(); ++i) {
    const double d = (shown.col(i) - p).squaredNorm();
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  return surface->mesh().positions().col(nearest);
}

}  // namespace palpa::ui
