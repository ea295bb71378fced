// palpa bench sections 3 and 4 at their quick sizes: the structure others build the report
// from, and the invariants of the numbers. No timing thresholds: the machine is shared.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "bench/bench_sections.h"

namespace palpa::app::bench {
namespace {

bool finiteNonNegative(const nlohmann::json& value) {
  return value.is_number() && std::isfinite(value.get<double>()) && value.get<double>() >= 0.0;
}

TEST(SpeedVsError, QuickPointsCoverEveryCellSizeAndInterpolant) {
  const nlohmann::json result = speedVsError({.quick = true});
  ASSERT_TRUE(result["points"].is_array());
  ASSERT_TRUE(result["scene"].is_string());
  const double referenceCell = result["reference"]["cell_mm"].get<double>();
  const double referenceForce = result["reference"]["force_mN"].get<double>();
  EXPECT_GT(referenceForce, 0.0);

  std::map<double, std::set<std::string>> interpolants;
  std::map<double, double> coonsRms;
  for (const nlohmann::json& point : result["points"]) {
    const double cell = point["cell_mm"].get<double>();
    interpolants[cell].insert(point["interpolant"].get<std::string>());
    for (const char* key : {"step_us", "surface_us", "force_mN", "force_error_rel",
                            "surface_rms_mm", "surface_max_mm"}) {
      EXPECT_TRUE(finiteNonNegative(point[key])) << key << " at " << cell << " mm: " << point;
    }
    // The reference is much finer than every point.
    EXPECT_GE(cell, 2.0 * referenceCell);
    // The relative error is what its fields say it is (|F| differences bound the vector one).
    const double force = point["force_mN"].get<double>();
    EXPECT_GE(point["force_error_rel"].get<double>() + 1e-12,
              std::abs(force - referenceForce) / referenceForce);
    // The lattice's force converges slowly and not monotonically (boundary cells sticking out
    // of the sphere, and which nodes fall within r0, change with L): 4-11% in quick runs,
    // 1-7% in full ones. A quarter would mean the scene is broken.
    EXPECT_LT(point["force_error_rel"].get<double>(), 0.25) << point;
    EXPECT_LE(point["surface_rms_mm"].get<double>(), point["surface_max_mm"].get<double>());
    // Every surface moved with the 10 mm pull, yet stays within a few mm of the reference.
    EXPECT_GT(point["surface_max_mm"].get<double>(), 0.0);
    EXPECT_LT(point["surface_max_mm"].get<double>(), 5.0) << point;
    if (point["interpolant"] == "coons") coonsRms[cell] = point["surface_rms_mm"].get<double>();
  }
  ASSERT_GE(interpolants.size(), 2u);
  for (const auto& [cell, kinds] : interpolants) {
    EXPECT_EQ(kinds, (std::set<std::string>{"coons", "coons-paper", "trilinear"})) << cell;
  }
  // The surface converges: at the finest cell it is nearer the reference than at the coarsest
  // (0.48 mm against 0.85 mm RMS in the quick run). It holds for each interpolant; checked
  // for coons, the default.
  EXPECT_LT(coonsRms.begin()->second, coonsRms.rbegin()->second);
}

TEST(SpeedVsError, AnalyticCasesMatchTheirFormulas) {
  const nlohmann::json result = speedVsError({.quick = true});
  std::set<std::string> cases;
  for (const nlohmann::json& entry : result["analytic"]) {
    const std::string name = entry["case"].get<std::string>();
    cases.insert(name);
    const double E = entry["E_kPa"].get<double>();
    const double d = entry["d_mm"].get<double>();
    const double nu = entry["nu"].get<double>();
    const double expected = entry["expected_mN"].get<double>();
    const double measured = entry["measured_mN"].get<double>();
    EXPECT_TRUE(entry["note"].is_string());
    EXPECT_TRUE(entry["formula"].is_string());
    EXPECT_TRUE(finiteNonNegative(entry["cell_mm"]));
    // The lattice's own Poisson ratio, 5/19 (method.md).
    EXPECT_NEAR(nu, 5.0 / 19.0, 1e-6);
    EXPECT_NEAR(entry["rel_error"].get<double>(), std::abs(measured - expected) / expected, 1e-12);
    if (name == "plate_compression") {
      const double recomputed =
          E * entry["area_mm2"].get<double>() * d / entry["h_mm"].get<double>();
      EXPECT_NEAR(expected, recomputed, 1e-9 * recomputed);
      // Homogeneous uniaxial stress, the very state k is calibrated on: the calibration
      // tests hold it to 2%; here only the 0.2% strain's nonlinearity is left.
      EXPECT_NEAR(measured / expected, 1.0, 0.02) << entry;
    } else if (name == "flat_punch") {
      const double recomputed = 2.0 * entry["a_mm"].get<double>() * E * d / (1.0 - nu * nu);
      EXPECT_NEAR(expected, recomputed, 1e-9 * recomputed);
      // The block is a layer ~12 a deep on a fixed base: stiffer than the half-space of the
      // formula by ~6% (measured by deepening it), less a few % for the punch edge resolved
      // to whole cells. 15% leaves room for both and still catches a wrong nu or E (a
      // Poisson ratio of 0.45 instead of 5/19 alone moves the formula by 19%).
      EXPECT_NEAR(measured / expected, 1.0, 0.15) << entry;
    } else {
      ADD_FAILURE() << "unknown case " << name;
    }
  }
  EXPECT_EQ(cases, (std::set<std::string>{"plate_compression", "flat_punch"}));
}

TEST(MeshSizeIndependence, QuickCoarseAndFineShapesAgree) {
  const nlohmann::json result = meshSizeIndependence({.quick = true});
  EXPECT_EQ(result["coarse_cell_mm"].get<double>(), 25.0);
  EXPECT_NEAR(result["fine_cell_mm"].get<double>(), 100.0 / 12.0, 1e-9);
  EXPECT_EQ(result["pull_mm"].get<double>(), 20.0);
  EXPECT_EQ(result["r0_mm"].get<double>(), 30.0);
  for (const char* key :
       {"force_coarse_mN", "force_fine_mN", "force_rel_diff", "shape_rms_mm", "shape_max_mm"}) {
    EXPECT_TRUE(finiteNonNegative(result[key])) << key;
  }
  const double coarse = result["force_coarse_mN"].get<double>();
  const double fine = result["force_fine_mN"].get<double>();
  EXPECT_GT(fine, 0.0);
  EXPECT_NEAR(result["force_rel_diff"].get<double>(), std::abs(coarse - fine) / fine, 1e-12);
  // README: 1.6 mm RMS and 4.4 mm at most for this comparison; the 20 mm pull itself is the
  // scale (SurfaceModel.ShapeHardlyDependsOnTheCellSize allows 3 mm RMS, 10 mm max).
  EXPECT_GT(result["shape_rms_mm"].get<double>(), 0.0);
  EXPECT_LT(result["shape_rms_mm"].get<double>(), 3.0);
  EXPECT_LT(result["shape_max_mm"].get<double>(), 10.0);
  EXPECT_LE(result["shape_rms_mm"].get<double>(), result["shape_max_mm"].get<double>());
}

}  // namespace
}  // namespace palpa::app::bench
