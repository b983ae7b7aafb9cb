#pragma once
// The XDMF sidecar of an H5MD trajectory (DIR/trajectory.xmf, docs/output.md): a small XML
// file that tells ParaView (and VisIt) how to read the particles of trajectory.h5 as a
// time series, without copying any data: a Temporal collection with one Polyvertex grid
// per frame, its geometry (XY, or XYZ in 3D) and the attributes dipole and chain_id as
// hyperslabs into /particles/all/{position, dipole, chain_id}/value, and each frame's
// time. It is made from the shapes the HDF5 file has, so it describes the file as it is
// (after a continued run too), never what a writer meant to write.
//
//   std::string xml = mrf::io::xdmf_text("out/trajectory.h5", "trajectory.h5");
//   // written beside it as out/trajectory.xmf; then: paraview out/trajectory.xmf
#include <filesystem>
#include <string>

namespace mrf::io {

/// The XML for the trajectory in `h5_file`, which it names as `h5_reference` (a path
/// relative to the .xmf file; its file name when the two lie side by side). Throws
/// std::runtime_error naming the file if it is not an H5MD trajectory of mrfluid's layout.
/// The file may be open for writing in this process (the run's H5mdWriter).
std::string xdmf_text(const std::filesystem::path& h5_file, const std::string& h5_reference);

}  // namespace mrf::io
