#pragma once

namespace palpa::core {

// How the spring constant k of one laid spring follows from Young's modulus E.
enum class Calibration {
  // k = E L / c with c the lattice's own uniaxial modulus per k / L, measured numerically
  // (a cell compressed between frictionless plates). c = 144/19 ~ 7.58 (method.md).
  Lattice,
  // The paper's eq. (1), E ~ 4.64 k / L. About 1.6 times too stiff on this lattice.
  Paper,
};

// The paper's constant in eq. (1).
constexpr double kPaperModulusFactor = 4.64;

// Effective Young's modulus of the lattice per unit k / L: the uniaxial stress over strain of
// a cell between frictionless plates, found by a static solve (computed once, cached).
double latticeModulusFactor();
// Effective Poisson's ratio of the lattice, from the same compression (5/19 ~ 0.26).
double latticePoissonRatio();

// k [mN/mm] of one laid spring for E [kPa] and cell edge L [mm].
double springConstantFor(double youngsModulus_kPa, double cellSize_mm, Calibration calibration);
// The E [kPa] that springs of constant k actually give on this lattice.
double effectiveModulus(double springConstant_mNpmm, double cellSize_mm);

// Compresses a block of n x n x n cells between frictionless plates by `strain` and returns
// the apparent modulus F H / (A d) [kPa] from the plate reaction.
double measureBlockModulus(int cells, double cellSize_mm, double springConstant_mNpmm,
                           double strain);

}  // namespace palpa::core
