#pragma once
// trajectory.h5 of `mrfluid run`: the H5MD header of a case and one frame of a
// simulation's current state, both in the case's unit system (io/h5md_writer.hpp writes
// the file; docs/output.md describes it), and its XDMF sidecar trajectory.xmf.
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/io/config.hpp>
#include <mrfluid/io/h5md_writer.hpp>
#include <string>
#include <vector>

namespace mrf::app {

/// N, dimension (output.dimension), box edges (none in free space), units ("tau"/"s",
/// "R"/"m", "H0 R^2"/"A m"), creator version and `author`.
io::H5mdHeader trajectory_header(const io::Case& c, std::string author);

/// One frame: positions, dipoles and chain ids of a simulation's state at its step and
/// time, in the case's units. A copy, so that another thread can write it while the
/// simulation goes on.
struct Frame {
  long step = 0;
  double time = 0;
  std::vector<io::H5mdWriter::Vec2> positions, dipoles;
  std::vector<int> chain_ids;
};
Frame frame_of(const io::Case& c, const dynamics::Simulation& sim);

/// Appends `frame`, or the simulation's current state. Flushes the file.
void append_frame(io::H5mdWriter& out, const Frame& frame);
void append_frame(io::H5mdWriter& out, const io::Case& c, const dynamics::Simulation& sim);

/// (Re)writes trajectory.xmf beside `trajectory` from the frames the file holds now
/// (io/xdmf.hpp), atomically.
void write_sidecar(const io::H5mdWriter& trajectory);

}  // namespace mrf::app
