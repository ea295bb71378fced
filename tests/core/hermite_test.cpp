#include "palpa/core/hermite.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace palpa::core {
namespace {

constexpr double kL = 10.0;

Eigen::Vector3d bits(int c) {
  return Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1);
}

CellCorners restCell(const Eigen::Vector3d& origin) {
  CellCorners cell;
  for (int c = 0; c < 8; ++c) {
    cell.p[c] = origin + kL * bits(c);
    cell.r[c] = kL * Eigen::Vector3d::UnitX();
    cell.s[c] = kL * Eigen::Vector3d::UnitY();
    cell.t[c] = kL * Eigen::Vector3d::UnitZ();
  }
  return cell;
}

// A cell with every corner and tangent moved at random by up to `amount` mm.
CellCorners randomCell(std::mt19937& random, double amount) {
  std::uniform_real_distribution<double> u(-amount, amount);
  CellCorners cell = restCell(Eigen::Vector3d(3, -2, 5));
  for (int c = 0; c < 8; ++c) {
    for (std::array<Eigen::Vector3d, 8>* v : {&cell.p, &cell.r, &cell.s, &cell.t}) {
      (*v)[c] += Eigen::Vector3d(u(random), u(random), u(random));
    }
  }
  return cell;
}

Eigen::Vector3d randomParameters(std::mt19937& random) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return {u(random), u(random), u(random)};
}

TEST(Hermite, BasisInterpolatesEndpointsAndSlopes) {
  // The erratum: the blend weights are (1, 0) at u = 0 and (0, 1) at u = 1, and G0, G1 carry
  // unit slope at their own end only.
  const HermiteBasis at0 = hermiteBasis(0.0), at1 = hermiteBasis(1.0);
  EXPECT_EQ(at0.h0, 1.0);
  EXPECT_EQ(at0.h1, 0.0);
  EXPECT_EQ(at1.h0, 0.0);
  EXPECT_EQ(at1.h1, 1.0);
  const double e = 1e-6;
  EXPECT_NEAR((hermiteBasis(e).g0 - at0.g0) / e, 1.0, 1e-5);
  EXPECT_NEAR((at1.g1 - hermiteBasis(1.0 - e).g1) / e, 1.0, 1e-5);
  EXPECT_NEAR((hermiteBasis(e).g1 - at0.g1) / e, 0.0, 1e-5);
  for (double u = 0.0; u <= 1.0; u += 0.125) {
    EXPECT_NEAR(hermiteBasis(u).h0 + hermiteBasis(u).h1, 1.0, 1e-15);
  }
}

TEST(Hermite, EveryInterpolantIsTheIdentityAtRest) {
  std::mt19937 random(1);
  const Eigen::Vector3d origin(-20, 15, 40);
  const CellCorners cell = restCell(origin);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d rst = randomParameters(random);
    const Eigen::Vector3d expected = origin + kL * rst;
    for (const Interpolant kind :
         {Interpolant::Coons, Interpolant::CoonsPaper, Interpolant::Trilinear}) {
      EXPECT_LT((interpolate(kind, cell, rst) - expected).norm(), 1e-12);
    }
  }
}

// Tangents equal to the cell's edge vectors: at both ends of each edge, the chord.
void setChordTangents(CellCorners& cell) {
  for (int c = 0; c < 8; ++c) {
    cell.r[c] = cell.p[c | 1] - cell.p[c & ~1];
    cell.s[c] = cell.p[c | 2] - cell.p[c & ~2];
    cell.t[c] = cell.p[c | 4] - cell.p[c & ~4];
  }
}

TEST(Hermite, CoonsReducesToTrilinearWithChordTangents) {
  // On a cell moved by any affine map (a parallelepiped), exactly; that is the deformation
  // a lattice under uniform strain produces.
  std::mt19937 random(2);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  for (int k = 0; k < 9; ++k) A.data()[k] += u(random);
  const Eigen::Vector3d shift(4, -1, 2);
  CellCorners cell = restCell(Eigen::Vector3d(3, -2, 5));
  for (int c = 0; c < 8; ++c) cell.p[c] = A * cell.p[c] + shift;
  setChordTangents(cell);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d rst = randomParameters(random);
    EXPECT_LT((tricubicHermite(cell, rst) - trilinear(cell, rst)).norm(), 1e-12);
  }
}

TEST(Hermite, ThePapersSequenceReducesToTrilinearWithChordTangentsOnAnyCell) {
  // With the secondary tangents blended linearly, chord tangents give trilinear on any cell.
  // The Hermite blend does not: on a cell whose opposite edges differ (a twisted cell) it
  // departs by (G0 + G1)(s) (H1(r) - r) times that difference, so method.md's "reduces
  // exactly" holds for parallelepiped cells only.
  std::mt19937 random(12);
  CellCorners cell = randomCell(random, 3.0);
  setChordTangents(cell);
  double largestCoonsDeparture = 0.0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d rst = randomParameters(random);
    EXPECT_LT((coonsSequence(cell, rst, false) - trilinear(cell, rst)).norm(), 1e-12);
    largestCoonsDeparture =
        std::max(largestCoonsDeparture, (tricubicHermite(cell, rst) - trilinear(cell, rst)).norm());
  }
  EXPECT_GT(largestCoonsDeparture, 1e-3);
  EXPECT_LT(largestCoonsDeparture, 0.5);  // small beside the 3 mm twist
}

TEST(Hermite, SequenceWithTheCorrectedBlendIsTheSymmetricTricubic) {
  std::mt19937 random(3);
  for (int trial = 0; trial < 20; ++trial) {
    const CellCorners cell = randomCell(random, 4.0);
    const Eigen::Vector3d rst = randomParameters(random);
    EXPECT_LT((coonsSequence(cell, rst, true) - tricubicHermite(cell, rst)).norm(), 1e-12);
  }
}

TEST(Hermite, PatchesPassThroughTheirCorners) {
  std::mt19937 random(4);
  const CellCorners cell = randomCell(random, 4.0);
  for (int c = 0; c < 8; ++c) {
    for (const Interpolant kind :
         {Interpolant::Coons, Interpolant::CoonsPaper, Interpolant::Trilinear}) {
      EXPECT_LT((interpolate(kind, cell, bits(c)) - cell.p[c]).norm(), 1e-12);
    }
  }
}

TEST(Hermite, RigidMotionOfTheCornersMovesThePatchRigidly) {
  std::mt19937 random(5);
  const CellCorners cell = randomCell(random, 2.0);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, -1).normalized()));
  const Eigen::Vector3d shift(12, -4, 7);
  CellCorners moved = cell;
  for (int c = 0; c < 8; ++c) {
    moved.p[c] = q * cell.p[c] + shift;
    moved.r[c] = q * cell.r[c];
    moved.s[c] = q * cell.s[c];
    moved.t[c] = q * cell.t[c];
  }
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d rst = randomParameters(random);
    for (const Interpolant kind :
         {Interpolant::Coons, Interpolant::CoonsPaper, Interpolant::Trilinear}) {
      const Eigen::Vector3d expected = q * interpolate(kind, cell, rst) + shift;
      EXPECT_LT((interpolate(kind, moved, rst) - expected).norm(), 1e-11);
    }
  }
}

// The same cell with its r and s axes exchanged: corner bits (x, y) swapped, R and S swapped.
CellCorners swapRS(const CellCorners& cell) {
  CellCorners out;
  for (int c = 0; c < 8; ++c) {
    const int swapped = ((c & 1) << 1) | ((c >> 1) & 1) | (c & 4);
    out.p[swapped] = cell.p[c];
    out.r[swapped] = cell.s[c];
    out.s[swapped] = cell.r[c];
    out.t[swapped] = cell.t[c];
  }
  return out;
}

TEST(Hermite, CoonsIgnoresTheAxisOrderAndThePapersBlendDoesNot) {
  std::mt19937 random(6);
  double largestPaperDifference = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const CellCorners cell = randomCell(random, 4.0);
    const CellCorners swapped = swapRS(cell);
    const Eigen::Vector3d rst = randomParameters(random);
    const Eigen::Vector3d srt(rst.y(), rst.x(), rst.z());
    EXPECT_LT((tricubicHermite(cell, rst) - tricubicHermite(swapped, srt)).norm(), 1e-12);
    EXPECT_LT((trilinear(cell, rst) - trilinear(swapped, srt)).norm(), 1e-12);
    largestPaperDifference =
        std::max(largestPaperDifference,
                 (coonsSequence(cell, rst, false) - coonsSequence(swapped, srt, false)).norm());
  }
  EXPECT_GT(largestPaperDifference, 0.1);  // mm: the anisotropy the paper reports
}

}  // namespace
}  // namespace palpa::core
