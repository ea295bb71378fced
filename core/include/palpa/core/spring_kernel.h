#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace palpa::core {

// How a lattice spring's force follows its length l (rest l0, constant k [mN/mm]).
enum class SpringLaw {
  // The paper's: f = k (l - l0), E = k (l - l0)^2 / 2. Stiffens in large tension as the
  // lattice turns.
  Hooke,
  // f = k l0 ln(l / l0), E = k l0 (l ln(l / l0) - l + l0): the same small-strain stiffness,
  // softer in tension and stiffer in compression (it grows without bound as l -> 0), as
  // hyperelastic tissue models are.
  Logarithmic,
};

// Tension [mN] (positive when stretched).
// ln(x) for the stretch ratios springs see: near 1 by the series
//   ln x = 2 (y + y^3/3 + ... + y^11/11),  y = (x - 1) / (x + 1),
// whose remainder is below 2 |y|^13 / 13 < 2e-13 for |y| <= 0.12 (x in [0.79, 1.27]); libm's
// log elsewhere. It keeps the logarithmic springs' force pass as cheap as Hooke's.
constexpr double kStretchSeriesBound = 0.12;  // |y| within which the series holds
// The series in y = (x - 1) / (x + 1), for |y| <= kStretchSeriesBound: no branch, no call.
inline double stretchLogSeries(double y) noexcept {
  const double y2 = y * y;
  return 2.0 * y *
         (1.0 +
          y2 * (1.0 / 3 + y2 * (1.0 / 5 + y2 * (1.0 / 7 + y2 * (1.0 / 9 + y2 * (1.0 / 11))))));
}
inline double stretchLog(double x) noexcept {
  const double y = (x - 1.0) / (x + 1.0);
  if (!(std::abs(y) <= kStretchSeriesBound)) return std::log(x);
  return stretchLogSeries(y);
}

inline double springTension(SpringLaw law, double k, double l0, double l) noexcept {
  if (law == SpringLaw::Hooke) return k * (l - l0);
  return k * l0 * stretchLog(std::max(l, 1e-6 * l0) / l0);
}

// Tension [mN] and d tension / d l [mN/mm] at length l, given 1 / l0 and 1 / l (the force
// pass has both), without a division: the hot loop's form of the two functions here.
struct SpringResponse {
  double tension = 0.0;
  double axial = 0.0;
};
inline SpringResponse springResponse(SpringLaw law, double k, double l0, double inverseRest,
                                     double l, double inverseLength) noexcept {
  if (law == SpringLaw::Hooke) return {k * (l - l0), k};
  const double x = l * inverseRest;
  if (!(x > 1e-6)) return springResponse(law, k, l0, inverseRest, 1e-6 * l0, 1e6 * inverseRest);
  return {k * l0 * stretchLog(x), k * l0 * inverseLength};
}

// d tension / d l [mN/mm].
inline double springAxialStiffness(SpringLaw law, double k, double l0, double l) noexcept {
  if (law == SpringLaw::Hooke) return k;
  return k * l0 / std::max(l, 1e-6 * l0);
}

// Stored energy [mN*mm].
inline double springEnergy(SpringLaw law, double k, double l0, double l) noexcept {
  if (law == SpringLaw::Hooke) return 0.5 * k * (l - l0) * (l - l0);
  const double x = std::max(l, 1e-6 * l0);
  return k * l0 * (x * std::log(x / l0) - x + l0);
}

// Force the spring exerts on its first end i [mN], from d = x_j - x_i [mm]:
//   f_i = f(l) d / l,  l = |d|,  and f_j = -f_i; zero for a spring of no length.
inline Eigen::Vector3d springForce(SpringLaw law, double k, double l0,
                                   const Eigen::Vector3d& d) noexcept {
  const double l = d.norm();
  if (!(l > 0.0)) return Eigen::Vector3d::Zero();
  return (springTension(law, k, l0, l) / l) * d;
}

// The elongation |l - l0| [mm]: the strain |l - l0| / l0 times the rest length, so that a sum
// of them over a sum of rest lengths is the rest-length-weighted mean strain.
inline double springElongation(double l0, double l) noexcept {
  return std::abs(l - l0);
}

// 1 / l [1/mm], with l below 1e-12 mm taken as 1e-12 mm: a spring of no length has no
// direction, and d / l is then 0, not NaN.
inline double springInverseLength(double l) noexcept {
  return 1.0 / (l > 1e-12 ? l : 1e-12);
}

// One spring linearised at d = x_j - x_i [mm], the solver's per-spring state: the unit
// direction n = d / l, the tension f [mN], and the stiffness block it contributes to the
// relative motion u = u_i - u_j,
//   K_s = kt I + (ka - kt) n n^T  [mN/mm],  kt = max(0, f) / l,  ka = df/dl,
// whose geometric part kt is clamped at 0 under compression so that K_s stays positive
// semidefinite. Written without a branch or a call, so that the loops over springs vectorise.
struct SpringLinearisation {
  double nx = 0.0, ny = 0.0, nz = 0.0;
  double tension = 0.0;      // f [mN]
  double transverse = 0.0;   // kt [mN/mm]
  double axialExcess = 0.0;  // ka - kt [mN/mm]
};
// From d, 1 / l, the tension f and ka = df/dl.
inline SpringLinearisation springLinearisation(double dx, double dy, double dz,
                                               double inverseLength, double tension,
                                               double axial) noexcept {
  const double transverse = (tension > 0.0 ? tension : 0.0) * inverseLength;
  return {dx * inverseLength, dy * inverseLength, dz * inverseLength, tension,
          transverse,         axial - transverse};
}
// Hooke: f = k (l - l0), ka = k.
inline SpringLinearisation hookeLinearisation(double dx, double dy, double dz, double k,
                                              double l0) noexcept {
  const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
  return springLinearisation(dx, dy, dz, springInverseLength(l), k * (l - l0), k);
}
// Logarithmic by stretchLog's series whatever the stretch: f = k l0 ln(l / l0), ka = k l0 / l,
// with y = (l / l0 - 1) / (l / l0 + 1), so that a caller can redo the springs beyond
// kStretchSeriesBound (lawLinearisation).
struct SeriesLinearisation {
  SpringLinearisation spring;
  double stretchY = 0.0;
};
inline SeriesLinearisation logSeriesLinearisation(double dx, double dy, double dz, double k,
                                                  double l0, double inverseRest) noexcept {
  const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double inverse = springInverseLength(l);
  const double ratio = l * inverseRest;
  const double y = (ratio - 1.0) / (ratio + 1.0);
  const double kl0 = k * l0;
  return {springLinearisation(dx, dy, dz, inverse, kl0 * stretchLogSeries(y), kl0 * inverse), y};
}
// Any law at any stretch (stretchLog beyond the series, the length clamped at 1e-6 l0).
inline SpringLinearisation lawLinearisation(SpringLaw law, double dx, double dy, double dz,
                                            double k, double l0, double inverseRest) noexcept {
  const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double inverse = springInverseLength(l);
  const SpringResponse response = springResponse(law, k, l0, inverseRest, l, inverse);
  return springLinearisation(dx, dy, dz, inverse, response.tension, response.axial);
}

// The Hessian-vector product of one spring: K_s u = kt u + (ka - kt) (n . u) n [mN] for the
// relative displacement u = u_i - u_j [mm]; it adds to node i and subtracts from node j.
inline void springStiffnessProduct(double transverse, double axialExcess, double nx, double ny,
                                   double nz, double ux, double uy, double uz, double& yx,
                                   double& yy, double& yz) noexcept {
  const double c = axialExcess * (nx * ux + ny * uy + nz * uz);
  yx = transverse * ux + c * nx;
  yy = transverse * uy + c * ny;
  yz = transverse * uz + c * nz;
}

// The diagonal of K_s, kt + (ka - kt) n_a^2 per axis a [mN/mm]: what the spring adds to the
// Jacobi preconditioner at each of its two nodes.
inline Eigen::Vector3d springStiffnessDiagonal(const SpringLinearisation& s) noexcept {
  return Eigen::Vector3d(s.transverse + s.axialExcess * s.nx * s.nx,
                         s.transverse + s.axialExcess * s.ny * s.ny,
                         s.transverse + s.axialExcess * s.nz * s.nz);
}

}  // namespace palpa::core
