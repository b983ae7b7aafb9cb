#include <mrfluid/io/units.hpp>

namespace mrf::io {

namespace {
bool si(const Case& c) {
  return c.units == Case::Units::si;
}
}  // namespace

double length_unit(const Case& c) {
  return si(c) ? c.length_unit_m : 1.0;
}

double force_unit(const Case& c) {
  return si(c) ? mu0 * c.field_unit_A_per_m * c.field_unit_A_per_m * c.length_unit_m : 1.0;
}

double dipole_unit(const Case& c) {
  return si(c) ? c.field_unit_A_per_m * c.length_unit_m * c.length_unit_m : 1.0;
}

UnitNames unit_names(const Case& c) {
  if (si(c)) return {"si", "m", "N/m", "A m"};
  return {"reduced", "R", "mu0 H0^2 R", "H0 R^2"};
}

}  // namespace mrf::io
