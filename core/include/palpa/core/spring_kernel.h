#pragma once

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

}  // namespace palpa::core
