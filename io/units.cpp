#include <cmath>
#include <mrfluid/io/units.hpp>
#include <numbers>

namespace mrf::io {

namespace {
bool si(const Case& c) {
  return c.units == Case::Units::si;
}
}  // namespace

double tau_seconds(double viscosity_Pa_s, double H0_A_per_m, double reynolds) {
  const double drag = 4 * std::numbers::pi * viscosity_Pa_s / std::log(7.4 / reynolds);
  return drag / (mu0 * H0_A_per_m * H0_A_per_m);
}

double length_unit(const Case& c) {
  return si(c) ? c.length_unit_m : 1.0;
}

double time_unit(const Case& c) {
  return si(c) ? c.time_unit_s : 1.0;
}

double force_unit(const Case& c) {
  return si(c) ? mu0 * c.field_unit_A_per_m * c.field_unit_A_per_m * c.length_unit_m : 1.0;
}

double dipole_unit(const Case& c) {
  return si(c) ? c.field_unit_A_per_m * c.length_unit_m * c.length_unit_m : 1.0;
}

double energy_unit(const Case& c) {
  return force_unit(c) * length_unit(c);
}

double kinetic_energy_unit(const Case& c) {
  if (!si(c)) return 1.0;
  const double R = c.length_unit_m, speed = R / c.time_unit_s;
  return c.particle_density_kg_m3 * std::numbers::pi * R * R * speed * speed;
}

UnitNames unit_names(const Case& c) {
  if (si(c)) return {"si", "m", "s", "N/m", "A m", "J/m", "J/m"};
  return {"reduced", "R", "tau", "mu0 H0^2 R", "H0 R^2", "mu0 H0^2 R^2", "R^2/tau^2"};
}

}  // namespace mrf::io
