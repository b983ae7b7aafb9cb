// Case files (io/): a good case parses to the expected Problem and options, SI values are
// converted to reduced units, --set overrides apply, positions files are read, and every
// class of error gives a ConfigError that names the file, the key and, where the TOML has
// one, the line:column. The key table and docs/config.md agree.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <mrfluid/io/io.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "config_helpers.hpp"

using mrf::io::Case;
using mrf::io::parse_case;
using mrf::io::testing::contains;
using mrf::io::testing::error_from;
using mrf::io::testing::error_of;

namespace {

// A valid box case; the tests below break one line of it at a time. Line numbers matter:
// "mu_r" is on line 9, its value at column 8.
constexpr std::string_view kBox = R"(units = "reduced"
[domain]
kind = "box"
size = [20.0, 10.0]
[field]
H0 = 1.0
[particles]
radius = 1.0
mu_r = 2000.0
positions = [[5.0, 5.0], [8.0, 5.0]]
[solver]
accuracy = 1e-6
)";

// kBox with `from` (which must occur) replaced by `to`.
std::string with(std::string_view from, std::string_view to) {
  return mrf::io::testing::replaced(kBox, from, to);
}

std::string data(std::string_view name) {
  return std::string(MRFLUID_IO_TEST_DATA) + "/" + std::string(name);
}

// ... and loading `file` (in tests/io/data).
std::string load_error_of(std::string_view file, const std::vector<std::string>& sets = {}) {
  return error_from([&] { mrf::io::load_case(data(file), sets); });
}

// kBox with `from` replaced by `to` fails with a message that contains `message`.
void check_errors(std::initializer_list<mrf::io::testing::Broken> cases) {
  mrf::io::testing::check_errors(kBox, cases);
}

}  // namespace

TEST_CASE("config: a good box case parses to the expected problem and options") {
  const Case c = parse_case(kBox, "case.toml");
  CHECK(c.units == Case::Units::reduced);
  CHECK(c.source == "case.toml");
  CHECK(c.problem.domain == mrf::bem::Domain::box);
  CHECK(c.problem.Lx == 20.0);
  CHECK(c.problem.Ly == 10.0);
  CHECK(c.problem.H0 == 1.0);
  REQUIRE(c.problem.particles.size() == 2);
  CHECK(c.problem.particles[1].x == 8.0);
  CHECK(c.problem.particles[1].y == 5.0);
  CHECK(c.problem.particles[1].radius == 1.0);
  CHECK(c.problem.particles[1].mu_r == 2000.0);
  CHECK(c.solver.accuracy == 1e-6);
  CHECK(c.solver.discretization == mrf::bem::Discretization::fourier);
  CHECK(c.warnings.empty());
  CHECK(mrf::io::length_unit(c) == 1.0);
  CHECK(mrf::io::force_unit(c) == 1.0);
  CHECK(mrf::io::dipole_unit(c) == 1.0);
  CHECK(mrf::io::unit_names(c).force == "mu0 H0^2 R");
}

TEST_CASE("config: every solver key is read") {
  const Case c = parse_case(with("accuracy = 1e-6", R"(discretization = "panel"
nodes_per_particle = 128
resolution = 2.5
accuracy = 1e-4
tolerance = 1e-9
max_iterations = 50
restart = 20)"),
                            "case.toml");
  CHECK(c.solver.discretization == mrf::bem::Discretization::panel);
  CHECK(c.solver.nodes_per_particle == 128);
  CHECK(c.solver.resolution == 2.5);
  CHECK(c.solver.accuracy == 1e-4);
  CHECK(c.solver.tolerance == 1e-9);
  CHECK(c.solver.max_iterations == 50);
  CHECK(c.solver.restart == 20);
}

TEST_CASE("config: absent keys take the schema's defaults, which are bem's") {
  const Case c =
      parse_case("[domain]\nkind = \"free\"\n[particles]\npositions = [[0, 0]]\n", "minimal.toml");
  const mrf::bem::SolverOptions bem_options;
  const mrf::bem::Particle bem_particle;
  const mrf::bem::Problem bem_problem;
  CHECK(c.solver.discretization == bem_options.discretization);
  CHECK(c.solver.nodes_per_particle == bem_options.nodes_per_particle);
  CHECK(c.solver.resolution == bem_options.resolution);
  CHECK(c.solver.accuracy == bem_options.accuracy);
  CHECK(c.solver.tolerance == bem_options.tolerance);
  CHECK(c.solver.max_iterations == bem_options.max_iterations);
  CHECK(c.solver.restart == bem_options.restart);
  CHECK(c.problem.particles.at(0).mu_r == bem_particle.mu_r);
  CHECK(c.problem.particles.at(0).radius == bem_particle.radius);
  CHECK(c.problem.H0 == bem_problem.H0);
  CHECK(c.problem.domain == mrf::bem::Domain::free_space);
  // The default domain kind is bem's too: a box (which then needs a size).
  CHECK(contains(error_of("[particles]\npositions = [[0, 0]]\n"), "domain.size"));
}

TEST_CASE("config: every discretization the schema allows is one bem knows") {
  const mrf::io::KeySpec* key = mrf::io::find_key("solver.discretization");
  REQUIRE(key);
  REQUIRE(!key->choices.empty());
  for (std::string_view name : key->choices) {
    CAPTURE(name);
    CHECK(mrf::bem::to_string(mrf::bem::parse_discretization(std::string(name))) == name);
  }
}

TEST_CASE("config: SI values are converted to reduced units (SPEC §4.2)") {
  // The seed's experiment (SPEC §6): R = 1.5 um, H0 = 1.33e4 A/m, a 0.237 x 0.1 mm box.
  const double R = 1.5e-6, H0 = 1.33e4;
  const Case c = parse_case(R"(units = "si"
[domain]
size = [2.37e-4, 1.0e-4]
[field]
H0 = 1.33e4
[particles]
radius = 1.5e-6
mu_r = 2000
positions = [[1.5e-5, 3.0e-5], [1.95e-5, 3.0e-5]]
)",
                            "si.toml");
  CHECK(c.units == Case::Units::si);
  CHECK(c.length_unit_m == R);
  CHECK(c.field_unit_A_per_m == H0);
  CHECK(c.problem.Lx == doctest::Approx(158.0).epsilon(1e-14));
  CHECK(c.problem.Ly == doctest::Approx(66.6666666666667).epsilon(1e-14));
  CHECK(c.problem.H0 == 1.0);
  REQUIRE(c.problem.particles.size() == 2);
  CHECK(c.problem.particles[0].radius == 1.0);
  CHECK(c.problem.particles[0].x == doctest::Approx(10.0).epsilon(1e-14));
  CHECK(c.problem.particles[1].x == doctest::Approx(13.0).epsilon(1e-14));
  CHECK(c.problem.particles[1].y == doctest::Approx(20.0).epsilon(1e-14));
  CHECK(c.problem.particles[0].mu_r == 2000.0);  // dimensionless: unchanged
  const double mu0 = 4e-7 * M_PI;
  CHECK(mrf::io::length_unit(c) == R);
  CHECK(mrf::io::force_unit(c) == doctest::Approx(mu0 * H0 * H0 * R).epsilon(1e-14));
  CHECK(mrf::io::force_unit(c) == doctest::Approx(3.3343e-4).epsilon(1e-4));  // N/m, by hand
  CHECK(mrf::io::dipole_unit(c) == doctest::Approx(H0 * R * R).epsilon(1e-14));
  const auto names = mrf::io::unit_names(c);
  CHECK(names.system == "si");
  CHECK(names.length == "m");
  CHECK(names.force == "N/m");
  CHECK(names.dipole == "A m");
}

TEST_CASE("config: a TOML syntax error names the file and the line") {
  const std::string e = error_of(with("mu_r = 2000.0", "mu_r = "));
  CHECK(contains(e, "case.toml:9:"));
  CHECK(contains(e, "TOML syntax error"));
}

TEST_CASE("config: a wrong type names the key, the value found, what was expected, line:col") {
  check_errors({
      {"mu_r = 2000.0", R"(mu_r = "2000")",
       R"(case.toml:9:8: particles.mu_r = "2000": expected a number > 0)"},
      {"kind = \"box\"", "kind = 3",
       R"(case.toml:3:8: domain.kind = 3: expected one of "box", "free")"},
      {"accuracy = 1e-6", "nodes_per_particle = 64.5",
       "solver.nodes_per_particle = 64.5: expected an integer >= 0"},
      {"accuracy = 1e-6", "max_iterations = 1e3", "solver.max_iterations = 1000.0"},
      {"accuracy = 1e-6", "restart = 99999999999", "solver.restart = 99999999999"},
      {"accuracy = 1e-6", R"(discretization = "fft")",
       R"(solver.discretization = "fft": expected one of "fourier", "panel")"},
      {"H0 = 1.0", "H0 = nan", "case.toml:6:6: field.H0 = nan: not finite"},
  });
  const std::string e = error_of("field = 1.0\n" + with("[field]\nH0 = 1.0\n", ""));
  CHECK(contains(e, "case.toml:1:9: field = 1.0: expected a section [field]"));
}

TEST_CASE("config: a missing required key is named") {
  std::string e = error_of(with("size = [20.0, 10.0]\n", ""));
  CHECK(contains(e, "case.toml:2:1"));  // the [domain] header
  CHECK(contains(e, "missing required key domain.size"));

  e = error_of(with("radius = 1.0\n", "").replace(0, 17, "units = \"si\""));
  CHECK(contains(e, "missing required key particles.radius"));
  CHECK(contains(e, "units = \"si\""));

  e = error_of(with("positions = [[5.0, 5.0], [8.0, 5.0]]\n", ""));
  CHECK(contains(
      e, "missing required key particles.positions (or particles.file or particles.count)"));
}

TEST_CASE("config: an unknown key or section is an error, with a suggestion") {
  check_errors({
      {"mu_r = 2000.0", "mu = 2000.0",
       "case.toml:9:1: unknown key particles.mu (did you mean particles.mu_r?)"},
      {"accuracy = 1e-6", "acuracy = 1e-6",
       "unknown key solver.acuracy (did you mean solver.accuracy?)"},
      {"[solver]", "[solvr]", "unknown section [solvr] (did you mean solver?)"},
      // The right name in the wrong section.
      {"H0 = 1.0", "mu_r = 3.0", "unknown key field.mu_r (did you mean particles.mu_r?)"},
      {"units = \"reduced\"", "unit = \"reduced\"", "unknown key unit (did you mean units?)"},
  });
  const std::string e = error_of(with("accuracy = 1e-6", "colour = \"blue\""));
  CHECK(contains(e, "unknown key solver.colour"));
  CHECK_FALSE(contains(e, "did you mean"));  // nothing close
}

TEST_CASE("config: non-physical values are rejected, naming the key") {
  check_errors({
      {"radius = 1.0", "radius = 0.0", "particles.radius = 0.0: expected a number > 0"},
      {"radius = 1.0", "radius = -1.0", "particles.radius"},
      {"mu_r = 2000.0", "mu_r = 0.0", "particles.mu_r"},
      {"mu_r = 2000.0", "mu_r = -3.0", "case.toml:9:8: particles.mu_r = -3.0"},
      {"H0 = 1.0", "H0 = 0.0", "field.H0"},
      {"H0 = 1.0", "H0 = inf", "field.H0 = inf: not finite"},
      {"mu_r = 2000.0", "mu_r = -inf", "particles.mu_r = -inf: not finite"},
      {"accuracy = 1e-6", "accuracy = 0.0", "solver.accuracy = 0.0: expected a number in (0, 1)"},
      {"accuracy = 1e-6", "resolution = 0", "solver.resolution = 0: expected a number > 0"},
      {"accuracy = 1e-6", "accuracy = 1.0", "solver.accuracy"},
      {"accuracy = 1e-6", "tolerance = 1.5", "solver.tolerance"},
      {"accuracy = 1e-6", "tolerance = -1e-9", "solver.tolerance"},
      {"accuracy = 1e-6", "max_iterations = 0", "solver.max_iterations"},
      {"accuracy = 1e-6", "nodes_per_particle = -4", "solver.nodes_per_particle"},
      {"size = [20.0, 10.0]", "size = [20.0, 0.0]", "case.toml:4:15: domain.size = 0.0"},
      {"size = [20.0, 10.0]", "size = [-20.0, 10.0]", "domain.size"},
      {"size = [20.0, 10.0]", "size = [20.0, nan]", "domain.size = nan: not finite"},
      {"size = [20.0, 10.0]", "size = [20.0]", "domain.size = [ 20.0 ]: expected a pair"},
  });
}

TEST_CASE("config: positions must be pairs of numbers") {
  check_errors({
      {"[8.0, 5.0]]", "[8.0, 5.0, 1.0]]",
       "case.toml:10:26: particles.positions[1] = [ 8.0, 5.0, 1.0 ]: expected a pair [x, y]"},
      {"[8.0, 5.0]]", "[8.0, \"5\"]]", "particles.positions[1] = [ 8.0, "},
      {"[8.0, 5.0]", "[8.0, nan]", "particles.positions[1] = nan: not finite"},
      {"[[5.0, 5.0], [8.0, 5.0]]", "[5.0, 5.0]", "particles.positions[0] = 5.0"},
      {"[[5.0, 5.0], [8.0, 5.0]]", "\"here\"",
       "particles.positions = \"here\": expected a list of pairs"},
  });
}

TEST_CASE("config: overlapping particles fail bem::validate, reported for the file") {
  const std::string e = error_of(with("[8.0, 5.0]", "[6.0, 5.0]"));
  CHECK(contains(e, "case.toml: invalid geometry:"));
  CHECK(contains(error_of(with("[8.0, 5.0]", "[19.5, 5.0]")), "case.toml: invalid geometry:"));
}

TEST_CASE("config: keys that do not apply give a warning") {
  const Case c = parse_case(with("kind = \"box\"", "kind = \"free\""), "case.toml");
  REQUIRE(c.warnings.size() == 1);
  CHECK(contains(c.warnings[0], "case.toml:4:8: domain.size is ignored"));
  CHECK(c.problem.domain == mrf::bem::Domain::free_space);
}

TEST_CASE("config: --set overrides replace or add keys before the checks") {
  const std::vector<std::string> sets = {"solver.accuracy=1e-4", "domain.size = [30, 12]",
                                         "solver.discretization=panel", "field.H0=2",
                                         "particles.mu_r=1000"};
  const Case c = parse_case(kBox, "case.toml", sets);
  CHECK(c.solver.accuracy == 1e-4);
  CHECK(c.problem.Lx == 30.0);
  CHECK(c.problem.Ly == 12.0);
  CHECK(c.solver.discretization == mrf::bem::Discretization::panel);
  CHECK(c.problem.H0 == 2.0);
  CHECK(c.problem.particles[0].mu_r == 1000.0);
  CHECK(contains(c.merged_config, "accuracy = 0.0001"));
  CHECK(contains(c.merged_config, "panel"));

  // A whole new section, a quoted TOML string, and the switch to SI.
  const Case d = parse_case(kBox, "case.toml",
                            std::vector<std::string>{"solver.tolerance=1e-12", "units=\"si\"",
                                                     "particles.radius=2e-6", "field.H0=1e4"});
  CHECK(d.solver.tolerance == 1e-12);
  CHECK(d.units == Case::Units::si);
  CHECK(d.problem.particles[1].x == doctest::Approx(4e6));
  CHECK(d.problem.Lx == doctest::Approx(1e7));
}

TEST_CASE("config: bad overrides are errors that quote the override") {
  const std::pair<std::string, std::string_view> cases[] = {
      {"solver.acuracy=1e-4",
       "case.toml (--set solver.acuracy=1e-4): unknown key solver.acuracy (did you mean "
       "solver.accuracy?)"},
      {"dynamics.dt=1", "unknown key dynamics.dt"},
      {"dynamics.t_end=-1", "case.toml (--set dynamics.t_end=-1): dynamics.t_end = -1"},
      {"solver=1", "solver is a section"},
      {"solver.accuracy", "expected key=value"},
      {"solver.accuracy=", "no value"},
      {"domain.size=[1,", "domain.size = [1,: not a TOML value"},
      // An override's value meets the same checks as the file's, and says where it came from.
      {"particles.mu_r=-5",
       "case.toml (--set particles.mu_r=-5): particles.mu_r = -5: expected a number > 0"},
      {"units=metric", R"(units = "metric": expected one of "reduced", "si")"},
  };
  for (const auto& [set, message] : cases) {
    CAPTURE(set);
    CHECK(contains(error_of(kBox, {set}), message));
  }
}

TEST_CASE("config: positions from a file beside the case file") {
  const Case c = mrf::io::load_case(data("positions/case.toml"));
  REQUIRE(c.problem.particles.size() == 3);
  CHECK(c.problem.particles[0].x == 5.0);
  CHECK(c.problem.particles[1].x == 10.0);
  CHECK(c.problem.particles[2].x == 15.0);
  CHECK(c.problem.particles[2].y == 5.0);

  // A malformed line is reported with the positions file's name and line.
  const std::string e = load_error_of("positions/case.toml", {"particles.file=\"bad_line.csv\""});
  CHECK(contains(e, "positions/bad_line.csv:4: expected two numbers x,y, found '10.0,abc'"));
  CHECK(contains(e, "particles.file"));
  CHECK(contains(load_error_of("positions/case.toml", {"particles.file=\"missing.csv\""}),
                 "missing.csv: cannot open"));

  // An override of one of the two replaces the other.
  const Case listed = mrf::io::load_case(data("positions/case.toml"),
                                         std::vector<std::string>{"particles.positions=[[2, 3]]"});
  REQUIRE(listed.problem.particles.size() == 1);
  CHECK(listed.problem.particles[0].x == 2.0);
  CHECK_FALSE(contains(listed.merged_config, "centres.csv"));
  CHECK(contains(error_of(with("mu_r = 2000.0", "file = \"centres.csv\"")),
                 "case.toml:9:8: particles.positions and particles.file are both given"));
}

TEST_CASE("positions file: separators, header, comments, malformed lines") {
  auto read = [](const std::string& text) {
    std::istringstream in(text);
    return mrf::io::read_positions(in, "p.csv");
  };
  auto error = [&](const std::string& text) { return error_from([&] { read(text); }); };
  const auto p = read("\"x\",\"y\"\r\n1,2\r\n# c\n\n 3 , -4 \n5\t6e-1\n+7,8 # c\n");
  REQUIRE(p.size() == 4);
  CHECK(p[1] == std::array<double, 2>{3, -4});
  CHECK(p[2] == std::array<double, 2>{5, 0.6});
  CHECK(p[3] == std::array<double, 2>{7, 8});
  CHECK(read("# only comments\n").empty());
  CHECK(error("1,2\nx,y\n") == "p.csv:2: expected two numbers x,y, found 'x,y'");  // late header
  CHECK(error("1,2\n3,4,5\n") == "p.csv:2: expected two numbers x,y, found '3,4,5'");
  CHECK(error("1,,2\n") == "p.csv:1: expected two numbers x,y, found '1,,2'");
  CHECK(error("1\n") == "p.csv:1: expected two numbers x,y, found '1'");
  CHECK(error("1,2,\n") == "p.csv:1: expected two numbers x,y, found '1,2,'");
  CHECK(error("1,2\n3,nan\n") == "p.csv:2: position is not finite: '3,nan'");
  CHECK(error("1.5x,2\n") == "p.csv:1: expected two numbers x,y, found '1.5x,2'");
}

TEST_CASE("config: an unreadable case file") {
  CHECK(
      contains(load_error_of("no_such_case.toml"), "no_such_case.toml: cannot read the case file"));
}

TEST_CASE("config: docs/config.md carries the key table of the schema") {
  std::ifstream in(std::string(MRFLUID_DOCS_DIR) + "/config.md");
  REQUIRE(in);
  std::stringstream docs;
  docs << in.rdbuf();
  const std::string table = mrf::io::schema_markdown();
  INFO("docs/config.md must contain this table verbatim (regenerate it from here):\n" << table);
  CHECK(contains(docs.str(), table));
  for (const auto& key : mrf::io::schema()) {
    CAPTURE(key.path);
    // append(), not "`" + std::string(...): GCC 12 reports a false -Wrestrict on the latter.
    CHECK(contains(docs.str(), std::string("`").append(key.path).append("`")));
  }
}
