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

Frame frame_of(const io::Case& c, const dynamics::Simulation& sim) {
  const double length = io::length_unit(c), dipole = io::dipole_unit(c);
  Frame f;
  f.step = sim.observables().step;
  f.time = sim.observables().t * io::time_unit(c);
  for (const bem::Particle& p : sim.problem().particles)
    f.positions.push_back({p.x * length, p.y * length});
  for (const auto& [mx, my] : sim.dipoles()) f.dipoles.push_back({mx * dipole, my * dipole});
  f.chain_ids.assign(sim.cluster_id().begin(), sim.cluster_id().end());
  return f;
}

void append_frame(io::H5mdWriter& out, const Frame& f) {
  out.append_frame(f.step, f.time, f.positions, f.dipoles, f.chain_ids);
}

void append_frame(io::H5mdWriter& out, const io::Case& c, const dynamics::Simulation& sim) {
  append_frame(out, frame_of(c, sim));
}

void write_sidecar(const io::H5mdWriter& trajectory) {
  const auto& h5 = trajectory.path();
  std::filesystem::path xmf = h5;
  xmf.replace_extension(".xmf");
  write_file_atomically(xmf, io::xdmf_text(h5, h5.filename().string()));
}

}  // namespace mrf::app
