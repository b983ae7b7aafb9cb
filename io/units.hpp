#pragma once
// Converting results of a case back to its unit system. The solver works in the reduced
// units of SPEC §4.2: lengths in R, field in H0, mu0 = 1; so a force per unit length is in
// mu0 H0^2 R (N/m) and a 2D dipole moment in H0 R^2 (A m). In reduced units the factors
// are 1.
//
//   const double f = result.forces[k][0] * mrf::io::force_unit(c);   // N/m when si
#include <mrfluid/io/config.hpp>
#include <string_view>

namespace mrf::io {

/// mu0 in N/A^2 (SPEC §1).
inline constexpr double mu0 = 4e-7 * 3.14159265358979323846;

/// R in metres (si), 1 (reduced).
double length_unit(const Case& c);
/// mu0 H0^2 R in N/m (si), 1 (reduced).
double force_unit(const Case& c);
/// H0 R^2 in A m (si), 1 (reduced).
double dipole_unit(const Case& c);

/// Names of the units results are reported in: {"reduced", "R", "mu0 H0^2 R", "H0 R^2"}
/// or {"si", "m", "N/m", "A m"}.
struct UnitNames {
  std::string_view system, length, force, dipole;
};
UnitNames unit_names(const Case& c);

}  // namespace mrf::io
