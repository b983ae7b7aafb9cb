// The checkpoint file (io/checkpoint.hpp): every field back as written, bitwise; the
// write is atomic (a second checkpoint replaces the first whole, no temporary file is
// left); files that are not checkpoints are refused with the file named.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mrfluid/io/checkpoint.hpp>
#include <mrfluid/io/h5md_writer.hpp>
#include <random>
#include <stdexcept>
#include <string>

#include "temp_dir.hpp"

using mrf::io::Checkpoint;

namespace {

namespace fs = std::filesystem;

// A fresh directory per test case.
struct TempDir : mrf::io::testing::TempDir {
  TempDir() : mrf::io::testing::TempDir("mrfluid_checkpoint_") {}
};

// A checkpoint whose numbers only a bitwise round trip returns: random mantissas,
// subnormals, -0, the extremes.
Checkpoint sample(std::size_t particles, std::size_t densities) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-20, 20);
  Checkpoint c;
  c.step = 123456789012;
  c.rejected = 17;
  c.t = 1.0 / 3.0;
  c.dt = std::nextafter(0.01, 1.0);
  c.complete = true;
  for (std::size_t k = 0; k < particles; ++k) {
    c.positions.push_back({u(rng), u(rng)});
    c.velocities.push_back({u(rng) * 1e-300, u(rng) * 1e300});
  }
  for (std::size_t k = 0; k < densities; ++k) c.densities.push_back(u(rng));
  c.densities[0] = -0.0;
  c.densities[1] = std::numeric_limits<double>::denorm_min();
  c.densities[2] = std::numeric_limits<double>::max();
  c.frames = 42;
  c.wall_seconds = 3600.25;
  // Longer than an HDF5 attribute may be (64 KiB), with UTF-8 and a NUL-free newline mix.
  c.config = "# 粒子 μ_r\n[particles]\npositions = [";
  while (c.config.size() < 100000) c.config += "[1.5, 2.5], ";
  c.config += "]\r\n";
  c.case_file = "/home/someone/cases/seed 5%.toml";
  c.counters = {{"solves", 1234}, {"seconds.gmres", 12.5}, {"seconds.matvec", 1e-9}};
  c.stiffness.stabilized = true;
  c.stiffness.rho = std::nextafter(167.5, 0.0);
  c.stiffness.rho_step = 7500, c.stiffness.stiff_steps = 3, c.stiffness.switched_step = 7498;
  for (std::size_t k = 0; k < particles; ++k) c.stiffness.mode.push_back({u(rng), -u(rng)});
  c.stiffness.h_last = 0.1 / 3, c.stiffness.err_last = std::nextafter(2e-3, 1.0);
  return c;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

TEST_CASE("checkpoint: every field comes back bitwise") {
  TempDir dir;
  const fs::path file = dir.path / "checkpoint.h5";
  const Checkpoint c = sample(5, 320);
  mrf::io::write_checkpoint(file, c);
  const Checkpoint r = mrf::io::read_checkpoint(file);
  CHECK(r.step == c.step);
  CHECK(r.rejected == c.rejected);
  CHECK(same_bits(r.t, c.t));
  CHECK(same_bits(r.dt, c.dt));
  CHECK(r.complete);
  REQUIRE(r.positions.size() == 5);
  REQUIRE(r.velocities.size() == 5);
  REQUIRE(r.densities.size() == 320);
  for (std::size_t k = 0; k < 5; ++k)
    for (int i = 0; i < 2; ++i) {
      CHECK(same_bits(r.positions[k][i], c.positions[k][i]));
      CHECK(same_bits(r.velocities[k][i], c.velocities[k][i]));
    }
  bool densities_same = true;
  for (std::size_t k = 0; k < 320; ++k) densities_same &= same_bits(r.densities[k], c.densities[k]);
  CHECK(densities_same);
  CHECK(std::signbit(r.densities[0]));
  CHECK(r.frames == 42);
  CHECK(same_bits(r.wall_seconds, c.wall_seconds));
  CHECK(r.config == c.config);
  CHECK(r.case_file == c.case_file);
  CHECK(r.counters == c.counters);
  CHECK(r.stiffness.stabilized);
  CHECK(same_bits(r.stiffness.rho, c.stiffness.rho));
  CHECK(r.stiffness.rho_step == 7500);
  CHECK(r.stiffness.stiff_steps == 3);
  CHECK(r.stiffness.switched_step == 7498);
  CHECK(same_bits(r.stiffness.h_last, c.stiffness.h_last));
  CHECK(same_bits(r.stiffness.err_last, c.stiffness.err_last));
  REQUIRE(r.stiffness.mode.size() == 5);
  for (std::size_t k = 0; k < 5; ++k)
    for (int i = 0; i < 2; ++i) CHECK(same_bits(r.stiffness.mode[k][i], c.stiffness.mode[k][i]));
}

TEST_CASE("checkpoint: without a stiffness mode, or before the integrator had one") {
  TempDir dir;
  const fs::path file = dir.path / "checkpoint.h5";
  Checkpoint c = sample(3, 10);
  c.stiffness = {};
  mrf::io::write_checkpoint(file, c);
  const Checkpoint r = mrf::io::read_checkpoint(file);
  CHECK_FALSE(r.stiffness.stabilized);
  CHECK(r.stiffness.rho_step == -1);
  CHECK(r.stiffness.mode.empty());
}

TEST_CASE("checkpoint: a new checkpoint replaces the old one whole") {
  TempDir dir;
  const fs::path file = dir.path / "checkpoint.h5";
  Checkpoint c = sample(3, 10);
  c.complete = false;
  c.counters.clear();
  mrf::io::write_checkpoint(file, c);
  c.step = 5;
  c.positions.resize(2), c.velocities.resize(2), c.stiffness.mode.resize(2);
  mrf::io::write_checkpoint(file, c);
  const Checkpoint r = mrf::io::read_checkpoint(file);
  CHECK(r.step == 5);
  CHECK(r.positions.size() == 2);
  CHECK_FALSE(r.complete);
  CHECK(r.counters.empty());
  CHECK_FALSE(fs::exists(dir.path / "checkpoint.h5.partial"));
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);
}

TEST_CASE("checkpoint: what is not one is refused, naming the file") {
  TempDir dir;
  auto message = [](const fs::path& file) {
    try {
      mrf::io::read_checkpoint(file);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const fs::path missing = dir.path / "missing.h5";
  CHECK(message(missing) == missing.string() + ": no checkpoint (the file does not exist)");

  const fs::path text = dir.path / "text.h5";
  std::ofstream(text) << "not HDF5\n";
  CHECK(message(text).rfind(text.string() + ": not a readable checkpoint", 0) == 0);

  const fs::path trajectory = dir.path / "trajectory.h5";
  mrf::io::H5mdHeader header;
  header.particles = 1;
  mrf::io::H5mdWriter::create(trajectory, header).close();
  CHECK(message(trajectory) ==
        trajectory.string() + ": not a readable checkpoint: not an mrfluid checkpoint");

  CHECK_THROWS_AS(mrf::io::write_checkpoint(dir.path / "no_such_dir" / "c.h5", sample(1, 3)),
                  std::runtime_error);
}
