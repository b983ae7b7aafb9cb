#pragma once
// trajectory.h5 of `mrfluid run`: the H5MD header of a case and one frame of a
// simulation's current state, both in the case's unit system (io/h5md_writer.hpp writes
// the file; docs/output.md describes it), and its XDMF sidecar trajectory.xmf.
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/io/config.hpp>
#include <mrfluid/io/h5md_writer.hpp>
#include <string>

namespace mrf::app {

/// N, dimension (output.dimension), box edges (none in free space), units ("tau"/"s",
/// "R"/"m", "H0 R^2"/"A m"), creator version and `author`.
io::H5mdHeader trajectory_header(const io::Case& c, std::string author);

/// Positions, dipoles and chain ids of the simulation's current state at its step and
/// time. Flushes the file.
void append_frame(io::H5mdWriter& out, const io::Case& c, const dynamics::Simulation& sim);

/// (Re)writes trajectory.xmf beside `trajectory` from the frames the file holds now
/// (io/xdmf.hpp), atomically.
void write_sidecar(const io::H5mdWriter& trajectory);

}  // namespace mrf::app
