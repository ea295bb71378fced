#pragma once

#include <nlohmann/json.hpp>

#include "palpa/core/grasp.h"

namespace palpa::app::bench {

// What `palpa bench` measures. quick: small sizes and few repetitions, for CI (seconds, not
// minutes). Each section returns its figures as JSON in the units its keys name.
struct BenchOptions {
  bool quick = false;
};

// 1. The paper's Tables 1 and 2 remeasured: spring cycle, surface interpolation, method total
//    and lattice build for 2^3 .. 16^3 cells (and 32^3 unless quick), beside the paper's.
nlohmann::json paperTables(const BenchOptions& options);
// 2. The conventional model (an N^3 lattice carrying the surface) against 4^3 cells + Coons.
nlohmann::json conventionalVsMethod(const BenchOptions& options);
// 3. Speed against error over cell sizes and interpolants, against a fine reference and the
//    analytic plate compression and flat punch; and (its "fem" part) the force error against
//    the finite-element reference against the step's time, for the paper's configuration and
//    the corrected one at several cell sizes, each point marked Pareto-optimal or not.
nlohmann::json speedVsError(const BenchOptions& options);
// Section 3's points against the finite-element reference (speedVsError()["fem"]).
nlohmann::json femSpeedVsError(const BenchOptions& options);
// 4. The paper's Fig. 12: force and shape with 25 mm and 8.3 mm cells on the sphere.
nlohmann::json meshSizeIndependence(const BenchOptions& options);
// 5. Stability on hard cases: pass or fail, max energy, max force, NaN count.
nlohmann::json stability(const BenchOptions& options);
// 6. The haptic loop's period percentiles with rendering and recording running.
nlohmann::json servoPeriod(const BenchOptions& options);
// 7. The local lattice and region-only interpolation against the whole organ: the time, and
//    the force of the same pull in both.
nlohmann::json localVsWhole(const BenchOptions& options);
// 8. The force against the finite-element reference (data/reference/fem_reference.json), for
//    the paper's configuration and the corrected one at the catalog's cell size and half of it.
nlohmann::json femAccuracy(const BenchOptions& options);
// 9. The jaws' thresholds (the catalog liver's "jaws"), each reproduced by a scripted ramp
//    through the servo loop: slip (the pull along the jaw plane against 2 mu F_grip), crush
//    (the jaw pressure) and tear (the strain at the grip), with the error against the set value.
nlohmann::json jawThresholds(const BenchOptions& options);
// The corrected configuration on top of an organ's catalog settings.
core::GraspSettings correctedSettings(const core::GraspSettings& catalog, double jawRadius_mm,
                                      double poissonRatio, double supportBelow_mm);

}  // namespace palpa::app::bench
