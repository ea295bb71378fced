#pragma once

#include <Eigen/Core>
#include <array>

namespace palpa::core {

// Cubic Hermite basis on [0, 1] (method.md, erratum to eq. 7):
//   H0 = 1 - 3u^2 + 2u^3, H1 = 3u^2 - 2u^3, G0 = u - 2u^2 + u^3, G1 = u^3 - u^2,
//   f(P0, R0, P1, R1)(u) = H0 P0 + H1 P1 + G0 R0 + G1 R1.
struct HermiteBasis {
  double h0, h1, g0, g1;
};

inline HermiteBasis hermiteBasis(double u) noexcept {
  const double u2 = u * u;
  const double u3 = u2 * u;
  return {1.0 - 3.0 * u2 + 2.0 * u3, 3.0 * u2 - 2.0 * u3, u - 2.0 * u2 + u3, u3 - u2};
}

// One cell's corner data for the patch: positions and the tangents along r, s, t, corner c
// at the offset bits (x, y, z) = (c & 1, c >> 1 & 1, c >> 2 & 1), all in mm. Tangents are
// derivatives per unit parameter, so a rest cell of edge L has tangents L e_x, L e_y, L e_z.
struct CellCorners {
  std::array<Eigen::Vector3d, 8> p, r, s, t;
};

// The three interpolants the surface can follow the lattice by.
enum class Interpolant {
  Coons,       // the paper's r-s-t sequence with the Hermite blend of eq. 7 corrected, which
               // is the symmetric tricubic Hermite patch with zero twists
  CoonsPaper,  // the sequence with the secondary tangents blended linearly: anisotropic
  Trilinear,   // free-form deformation by the corner positions alone
};

// x(r, s, t) = sum over corners abc of Ha(r)Hb(s)Hc(t) P + Ga(r)Hb(s)Hc(t) R
//                                      + Ha(r)Gb(s)Hc(t) S + Ha(r)Hb(s)Gc(t) T.
Eigen::Vector3d tricubicHermite(const CellCorners& cell, const Eigen::Vector3d& rst) noexcept;

// The paper's sequence (eqs. 4-10): Hermite along r on the four r-edges, then along s, then
// along t, with the secondary tangents carried along by `hermiteBlend` ? H0/H1 : linear.
Eigen::Vector3d coonsSequence(const CellCorners& cell, const Eigen::Vector3d& rst,
                              bool hermiteBlend) noexcept;

Eigen::Vector3d trilinear(const CellCorners& cell, const Eigen::Vector3d& rst) noexcept;

inline Eigen::Vector3d interpolate(Interpolant kind, const CellCorners& cell,
                                   const Eigen::Vector3d& rst) noexcept {
  switch (kind) {
    case Interpolant::Coons:
      return tricubicHermite(cell, rst);
    case Interpolant::CoonsPaper:
      return coonsSequence(cell, rst, false);
    case Interpolant::Trilinear:
      break;
  }
  return trilinear(cell, rst);
}

}  // namespace palpa::core

namespace palpa::core {

// The same patches evaluated at n points of one cell at once, parameters and results as
// separate arrays: the form the surface update uses, which the compiler vectorises across
// points (and builds for AVX2 as well, chosen at run time where the processor has it).
void interpolateMany(Interpolant kind, const CellCorners& cell, const double* r, const double* s,
                     const double* t, int n, double* x, double* y, double* z) noexcept;

}  // namespace palpa::core
