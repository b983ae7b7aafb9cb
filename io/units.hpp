#pragma once
// Converting results of a case back to its unit system. The solver and the dynamics work
// in the reduced units of SPEC §4.2: lengths in R, field in H0, mu0 = 1, time in
// tau = 4 pi eta_c / (mu0 H0^2 log(7.4/Re)); so a force per unit length is in mu0 H0^2 R
// (N/m), a 2D dipole moment in H0 R^2 (A m), an energy per unit length in mu0 H0^2 R^2
// (J/m). In reduced units the factors are 1.
//
//   const double f = result.forces[k][0] * mrf::io::force_unit(c);   // N/m when si
//   const double t = observables.t * mrf::io::time_unit(c);          // s when si
#include <mrfluid/io/config.hpp>
#include <string_view>

namespace mrf::io {

/// mu0 in N/A^2 (SPEC §1).
inline constexpr double mu0 = 4e-7 * 3.14159265358979323846;

/// The time unit tau = D R / (mu0 H0^2 R) = 4 pi eta_c / (mu0 H0^2 log(7.4/Re)) in
/// seconds (SPEC §4.2), from the carrier's viscosity eta_c in Pa s, H0 in A/m and the
/// Reynolds number of Lamb's drag (0 < Re < 7.4). It does not depend on R.
double tau_seconds(double viscosity_Pa_s, double H0_A_per_m, double reynolds);

/// R in metres (si), 1 (reduced).
double length_unit(const Case& c);
/// tau in seconds (si), 1 (reduced).
double time_unit(const Case& c);
/// mu0 H0^2 R in N/m (si), 1 (reduced).
double force_unit(const Case& c);
/// H0 R^2 in A m (si), 1 (reduced).
double dipole_unit(const Case& c);
/// mu0 H0^2 R^2 in J/m (si), 1 (reduced): magnetic energy and the Lyapunov function.
double energy_unit(const Case& c);
/// The kinetic energy per unit length 1/2 m Vbar^2 (SPEC §5) is reported in reduced units
/// as 1/2 Vbar^2 in (R/tau)^2, without the mass; this is m (R/tau)^2 with
/// m = rho_p pi R^2, in J/m (si), or 1 (reduced).
double kinetic_energy_unit(const Case& c);

/// Names of the units results are reported in: {"reduced", "R", "tau", "mu0 H0^2 R",
/// "H0 R^2", "mu0 H0^2 R^2", "R^2/tau^2"} or {"si", "m", "s", "N/m", "A m", "J/m", "J/m"}.
struct UnitNames {
  std::string_view system, length, time, force, dipole, energy, kinetic_energy;
};
UnitNames unit_names(const Case& c);

}  // namespace mrf::io
