// Case files, the keys of `mrfluid run`: [dynamics] and [output] are read into
// DynamicsOptions and OutputOptions with the schema's defaults (which are the dynamics'),
// SI times are converted with tau = 4 pi eta_c / (mu0 H0^2 log(7.4/Re)) (SPEC §4.2),
// particles.count places particles at random, and each new class of error is reported
// naming the key.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/io/io.hpp>
#include <string>
#include <vector>

#include "config_helpers.hpp"

using mrf::io::Case;
using mrf::io::parse_case;
using mrf::io::Purpose;
using mrf::io::testing::contains;
using mrf::io::testing::error_of;

namespace {

// A run case in reduced units; the tests change one line at a time. "t_end" is on line 6.
constexpr std::string_view kRun = R"([domain]
size = [20.0, 10.0]
[particles]
positions = [[5.0, 5.0], [8.0, 5.0]]
[dynamics]
t_end = 2.0
)";

// The seed's experiment in SI (SPEC §6), with [dynamics] to be appended.
constexpr std::string_view kSeedSi = R"(units = "si"
[domain]
size = [2.37e-4, 1.0e-4]
[field]
H0 = 1.33e4
[particles]
radius = 1.5e-6
positions = [[1.5e-5, 3.0e-5], [1.95e-5, 3.0e-5]]
)";

std::string with(std::string_view from, std::string_view to) {
  return mrf::io::testing::replaced(kRun, from, to);
}

Case run_case(const std::string& text, const std::vector<std::string>& sets = {}) {
  return parse_case(text, "case.toml", sets, Purpose::run);
}

// kRun with `from` replaced by `to` fails (for run) with a message containing `message`.
void check_errors(std::initializer_list<mrf::io::testing::Broken> cases) {
  mrf::io::testing::check_errors(kRun, cases, Purpose::run);
}

constexpr double kPi = 3.14159265358979323846;

}  // namespace

TEST_CASE("dynamics config: every [dynamics] and [output] key is read (reduced units)") {
  const Case c = run_case(with("t_end = 2.0", R"(t_end = 50.0
gap_min = 0.01
tolerance = 1e-4
dt_max = 0.5
integrator = "bogacki-shampine"
error_norm = "rms"
stage_accuracy = 1e-2
contact_margin = 0.002
repulsion_A = 2.0
repulsion_beta = 20.0
[output]
every = 10)"));
  CHECK(c.dynamics.t_end == 50.0);
  CHECK(c.dynamics.gap_min == 0.01);
  CHECK(c.dynamics.tolerance == 1e-4);
  CHECK(c.dynamics.dt_max == 0.5);
  CHECK(c.dynamics.integrator == mrf::dynamics::Integrator::bogacki_shampine);
  CHECK(c.dynamics.error_norm == mrf::dynamics::ErrorNorm::rms);
  CHECK(c.dynamics.stage_accuracy == 1e-2);
  CHECK(c.dynamics.contact_margin == 0.002);
  CHECK(run_case(with("t_end = 2.0", "t_end = 2.0\nintegrator = \"rkc2\"")).dynamics.integrator ==
        mrf::dynamics::Integrator::rkc2);
  CHECK(c.dynamics.repulsion_A == 2.0);
  CHECK(c.dynamics.repulsion_beta == 20.0);
  CHECK(c.output.every == 10);
  CHECK(c.time_unit_s == 0);  // reduced: no SI scale
  CHECK(mrf::io::time_unit(c) == 1.0);
  CHECK(mrf::io::unit_names(c).time == "tau");
  CHECK(c.warnings.empty());
  CHECK(contains(c.merged_config_json, "\"every\" : 10"));
}

TEST_CASE("dynamics config: absent keys take the schema's defaults, which are the dynamics'") {
  const Case c = run_case(std::string(kRun));
  const mrf::dynamics::DynamicsOptions d;
  CHECK(c.dynamics.gap_min == d.gap_min);
  CHECK(c.dynamics.tolerance == d.tolerance);
  CHECK(c.dynamics.dt_max == d.dt_max);
  CHECK(c.dynamics.integrator == d.integrator);
  CHECK(c.dynamics.error_norm == d.error_norm);
  CHECK(c.dynamics.error_cap == d.error_cap);
  CHECK(c.dynamics.stage_accuracy == d.stage_accuracy);
  CHECK(c.dynamics.contact_margin == d.contact_margin);
  CHECK(c.dynamics.repulsion_A == d.repulsion_A);
  CHECK(c.dynamics.repulsion_beta == d.repulsion_beta);
  CHECK(c.dynamics.max_steps == d.max_steps);
  CHECK(c.output.every == 1);
  CHECK(c.reynolds == 1e-3);
  CHECK(c.viscosity_Pa_s == 0.1);
  CHECK(c.particle_density_kg_m3 == 7000.0);
}

TEST_CASE("dynamics config: t_end is required by run only") {
  const std::string no_t_end = with("t_end = 2.0\n", "");
  const std::string e = error_of(no_t_end, {}, Purpose::run);
  CHECK(
      contains(e, "case.toml:5:1: missing required key dynamics.t_end (required by mrfluid run)"));
  const Case solve = parse_case(no_t_end, "case.toml");  // a solve does without
  CHECK(solve.dynamics.t_end == 0);
  CHECK(run_case(no_t_end, {"dynamics.t_end=3"}).dynamics.t_end == 3.0);
}

TEST_CASE("dynamics config: SI times are converted with tau (SPEC §4.2, the seed's values)") {
  // SPEC §6: eta_c = 0.1 Pa s, H0 = 1.33e4 A/m, R = 1.5 um; Re is the default, 1e-3.
  const double eta = 0.1, H0 = 1.33e4, R = 1.5e-6, Re = 1e-3, mu0 = 4e-7 * kPi;
  const double tau = 4 * kPi * eta / (mu0 * H0 * H0 * std::log(7.4 / Re));
  CHECK(tau == doctest::Approx(6.3453e-4).epsilon(1e-4));  // s, by hand: 0.1 / (17.689 * 8.9092)
  CHECK(mrf::io::tau_seconds(eta, H0, Re) == doctest::Approx(tau).epsilon(1e-14));

  const Case c = run_case(std::string(kSeedSi) + R"([dynamics]
t_end = 0.09
dt_max = 1e-3
gap_min = 6e-8
tolerance = 1.5e-9
contact_margin = 3e-9
repulsion_A = 3.3343e-4
repulsion_beta = 2.0e7
)");
  CHECK(c.time_unit_s == doctest::Approx(tau).epsilon(1e-14));
  CHECK(mrf::io::time_unit(c) == c.time_unit_s);
  CHECK(mrf::io::unit_names(c).time == "s");
  CHECK(c.dynamics.t_end == doctest::Approx(0.09 / tau).epsilon(1e-14));
  CHECK(c.dynamics.t_end == doctest::Approx(141.84).epsilon(1e-4));  // the seed's run, in tau
  CHECK(c.dynamics.dt_max == doctest::Approx(1e-3 / tau).epsilon(1e-14));
  CHECK(c.dynamics.gap_min == doctest::Approx(0.04).epsilon(1e-14));         // 6e-8 m / R
  CHECK(c.dynamics.tolerance == doctest::Approx(1e-3).epsilon(1e-14));       // 1.5e-9 m / R
  CHECK(c.dynamics.contact_margin == doctest::Approx(2e-3).epsilon(1e-14));  // 3e-9 m / R
  CHECK(c.dynamics.repulsion_beta == doctest::Approx(30.0).epsilon(1e-14));  // per R
  CHECK(c.dynamics.repulsion_A ==
        doctest::Approx(3.3343e-4 / (mu0 * H0 * H0 * R)).epsilon(1e-14));  // ~1
  CHECK(c.dynamics.repulsion_A == doctest::Approx(1.0).epsilon(1e-4));
  // Kinetic energy: m (R/tau)^2 with m = rho_p pi R^2 per unit length, in J/m.
  CHECK(mrf::io::kinetic_energy_unit(c) ==
        doctest::Approx(7000 * kPi * R * R * (R / tau) * (R / tau)).epsilon(1e-14));
  CHECK(mrf::io::energy_unit(c) == doctest::Approx(mu0 * H0 * H0 * R * R).epsilon(1e-14));

  // Other carriers change tau as the formula says; defaults stay in reduced units.
  const Case d = run_case(std::string(kSeedSi) + R"([dynamics]
t_end = 0.09
viscosity = 0.05
reynolds = 0.1
)");
  CHECK(d.time_unit_s == doctest::Approx(4 * kPi * 0.05 / (mu0 * H0 * H0 * std::log(74.0))));
  CHECK(d.dynamics.gap_min == 0.04);  // the default 0.04 R, i.e. 6e-8 m here
  CHECK(d.dynamics.dt_max == 1.0);    // 1 tau
}

TEST_CASE("dynamics config: values out of range name the key") {
  check_errors({
      {"t_end = 2.0", "t_end = 0.0", "case.toml:6:9: dynamics.t_end = 0.0: expected a number > 0"},
      {"t_end = 2.0", "t_end = -1.0", "dynamics.t_end = -1.0"},
      {"t_end = 2.0", "t_end = nan", "dynamics.t_end = nan: not finite"},
      {"t_end = 2.0", "t_end = \"2 s\"", "dynamics.t_end = \"2 s\": expected a number > 0"},
      {"t_end = 2.0", "t_end = 2.0\ngap_min = 0.0",
       "dynamics.gap_min = 0.0: expected a number in (0, R)"},
      {"t_end = 2.0", "t_end = 2.0\ngap_min = 1.0",
       "dynamics.gap_min = 1.0: expected a number in (0, R) (R = 1 in reduced units)"},
      {"t_end = 2.0", "t_end = 2.0\ntolerance = 0.0",
       "dynamics.tolerance = 0.0: expected a number > 0"},
      {"t_end = 2.0", "t_end = 2.0\ndt_max = -1.0", "dynamics.dt_max = -1.0"},
      {"t_end = 2.0", "t_end = 2.0\ncontact_margin = 0.0",
       "dynamics.contact_margin = 0.0: expected a number in (0, R)"},
      {"t_end = 2.0", "t_end = 2.0\nintegrator = \"rk4\"",
       "dynamics.integrator = \"rk4\": expected one of \"adaptive\", \"bogacki-shampine\", "
       "\"rkc2\""},
      {"t_end = 2.0", "t_end = 2.0\nerror_norm = \"l2\"",
       "dynamics.error_norm = \"l2\": expected one of \"max\", \"rms\""},
      {"t_end = 2.0", "t_end = 2.0\nerror_cap = 0.5",
       "dynamics.error_cap = 0.5: expected a number >= 1"},
      {"t_end = 2.0", "t_end = 2.0\nstage_accuracy = 1.0",
       "dynamics.stage_accuracy = 1.0: expected a number in (0, 1)"},
      {"t_end = 2.0", "t_end = 2.0\nstage_accuracy = 1e-7",
       "dynamics.stage_accuracy = 1e-07: expected at least solver.accuracy (1e-06)"},
      {"t_end = 2.0", "t_end = 2.0\nreynolds = 7.4",
       "dynamics.reynolds = 7.4: expected a number in (0, 7.4)"},
      {"t_end = 2.0", "t_end = 2.0\nreynolds = 10", "dynamics.reynolds = 10:"},
      {"t_end = 2.0", "t_end = 2.0\nreynolds = 0.0", "dynamics.reynolds = 0.0"},
      {"t_end = 2.0", "t_end = 2.0\nviscosity = 0.0",
       "dynamics.viscosity = 0.0: expected a number > 0"},
      {"t_end = 2.0", "t_end = 2.0\nparticle_density = -1.0", "dynamics.particle_density"},
      {"t_end = 2.0", "t_end = 2.0\nrepulsion_A = -1.0",
       "dynamics.repulsion_A = -1.0: expected a number >= 0"},
      {"t_end = 2.0", "t_end = 2.0\nrepulsion_beta = 0.0", "dynamics.repulsion_beta"},
      {"t_end = 2.0", "t_end = 2.0\n[output]\nevery = 0",
       "output.every = 0: expected an integer >= 1"},
      {"t_end = 2.0", "t_end = 2.0\n[output]\nevery = 2.0", "output.every = 2.0"},
      {"t_end = 2.0", "t_end = 2.0\ndt_maxi = 1.0",
       "unknown key dynamics.dt_maxi (did you mean dynamics.dt_max?)"},
      {"[dynamics]", "[dynamic]", "unknown section [dynamic] (did you mean dynamics?)"},
  });
  // A length below R is judged in the file's units: R is the radius in metres with si.
  const std::string e = error_of(
      std::string(kSeedSi) + "[dynamics]\nt_end = 0.09\ngap_min = 2e-6\n", {}, Purpose::run);
  CHECK(contains(e,
                 "dynamics.gap_min = 2e-06: expected a number in (0, R) (R = particles.radius = "
                 "1.5e-06 m)"));
}

TEST_CASE("dynamics config: SI-only constants are ignored, with a warning, in reduced units") {
  const Case c = run_case(with("t_end = 2.0", "t_end = 2.0\nviscosity = 0.2"));
  REQUIRE(c.warnings.size() == 1);
  CHECK(contains(c.warnings[0],
                 "case.toml:7:13: dynamics.viscosity is ignored: units is not \"si\""));
  CHECK(c.time_unit_s == 0);
}

TEST_CASE("dynamics config: particles.count places particles at random in the box") {
  const std::string counted =
      with("positions = [[5.0, 5.0], [8.0, 5.0]]", "count = 12\nmu_r = 100.0");
  const Case c = run_case(counted);
  REQUIRE(c.problem.particles.size() == 12);
  for (const auto& p : c.problem.particles) {
    CHECK(p.radius == 1.0);
    CHECK(p.mu_r == 100.0);
  }
  // Admissible for the dynamics: every gap at least gap_min, to particles and walls.
  for (double gap : mrf::bem::surface_gaps(c.problem)) CHECK(gap >= c.dynamics.gap_min);
  // The same seed gives the same centres; another seed others.
  const Case again = run_case(counted);
  CHECK(again.problem.particles[7].x == c.problem.particles[7].x);
  const Case other = run_case(counted, {"particles.seed=2"});
  CHECK(other.problem.particles[0].x != c.problem.particles[0].x);
  // In SI the centres come out in reduced units too (the box is 158 x 66.67 R).
  const Case si =
      run_case(mrf::io::testing::replaced(
                   kSeedSi, "positions = [[1.5e-5, 3.0e-5], [1.95e-5, 3.0e-5]]", "count = 170") +
               "[dynamics]\nt_end = 0.09\n");
  REQUIRE(si.problem.particles.size() == 170);
  for (const auto& p : si.problem.particles)
    CHECK((p.x > 1 && p.x < 157 && p.y > 1 && p.y < 65.67));

  // An override of one of positions, file and count replaces the others.
  CHECK(run_case(std::string(kRun), {"particles.count=3"}).problem.particles.size() == 3);
  CHECK(run_case(counted, {"particles.positions=[[3, 3]]"}).problem.particles.size() == 1);
}

TEST_CASE("dynamics config: particles.count errors") {
  check_errors({
      {"positions = [[5.0, 5.0], [8.0, 5.0]]", "positions = [[5.0, 5.0]]\ncount = 3",
       "case.toml:5:9: particles.positions and particles.count are both given"},
      {"positions = [[5.0, 5.0], [8.0, 5.0]]", "count = -1",
       "particles.count = -1: expected an integer >= 0"},
      {"positions = [[5.0, 5.0], [8.0, 5.0]]", "count = 2.5", "particles.count = 2.5"},
      {"positions = [[5.0, 5.0], [8.0, 5.0]]", "count = 99999999999",
       "particles.count = 99999999999"},
      // Beyond any packing of the 20 x 10 R box (Oler's bound: 53), refused before trying;
      // within it but past what random addition reaches (about 33), refused after trying.
      {"positions = [[5.0, 5.0], [8.0, 5.0]]", "count = 1000",
       "case.toml:4:9: particles.count = 1000: cannot place 1000 particles with gaps >= 0.04 "
       "R: no packing holds more than 53 in this box"},
      {"positions = [[5.0, 5.0], [8.0, 5.0]]", "count = 45",
       "case.toml:4:9: particles.count = 45: could not place 45 particles with gaps >= 0.04 R"},
      {"positions = [[5.0, 5.0], [8.0, 5.0]]", "count = 3\nseed = -2", "particles.seed = -2"},
  });
  const std::string free = "[domain]\nkind = \"free\"\n[particles]\ncount = 3\n";
  CHECK(contains(error_of(free), "case.toml:4:9: particles.count needs domain.kind = \"box\""));
}
