#include "trajectory.hpp"

#include <mrfluid/io/units.hpp>
#include <mrfluid/io/xdmf.hpp>
#include <vector>

#include "output_dir.hpp"

namespace mrf::app {

io::H5mdHeader trajectory_header(const io::Case& c, std::string author) {
  const auto names = io::unit_names(c);
  io::H5mdHeader h;
  h.particles = c.problem.particles.size();
  h.dimension = c.output.dimension;
  if (c.problem.domain == bem::Domain::box) {
    const double length = io::length_unit(c);
    h.box_edges = {{c.problem.Lx * length, c.problem.Ly * length}};
  }
  h.author = std::move(author);
  h.creator_version = MRFLUID_VERSION;
  h.time_unit = names.time;
  h.length_unit = names.length;
  h.dipole_unit = names.dipole;
  return h;
}

void append_frame(io::H5mdWriter& out, const io::Case& c, const dynamics::Simulation& sim) {
  const double length = io::length_unit(c), dipole = io::dipole_unit(c);
  std::vector<io::H5mdWriter::Vec2> positions, dipoles;
  for (const bem::Particle& p : sim.problem().particles)
    positions.push_back({p.x * length, p.y * length});
  for (const auto& [mx, my] : sim.dipoles()) dipoles.push_back({mx * dipole, my * dipole});
  const dynamics::Observables& o = sim.observables();
  out.append_frame(o.step, o.t * io::time_unit(c), positions, dipoles, sim.cluster_id());
}

void write_sidecar(const io::H5mdWriter& trajectory) {
  const auto& h5 = trajectory.path();
  std::filesystem::path xmf = h5;
  xmf.replace_extension(".xmf");
  write_file_atomically(xmf, io::xdmf_text(h5, h5.filename().string()));
}

}  // namespace mrf::app
