// XDMF 2 (https://www.xdmf.org/index.php/XDMF_Model_and_Format), the dialect ParaView's
// "XDMF Reader" and VisIt read. One grid per frame f:
//
//   <Grid Name="frame f">
//     <Time Value="t_f"/>
//     <Topology TopologyType="Polyvertex" NumberOfElements="N" NodesPerElement="1"/>
//     <Geometry GeometryType="XY|XYZ">  hyperslab [f, 0, 0] + [1, N, D] of position/value
//     <Attribute dipole (Vector)>        the same of dipole/value
//     <Attribute chain_id (Scalar)>      [f, 0] + [1, N] of chain_id/value
//
// The frame count is that of position/step, which the writer extends last: a frame whose
// writing a crash cut short is not listed.
#include <algorithm>
#include <charconv>
#include <mrfluid/io/detail/hdf5.hpp>
#include <mrfluid/io/xdmf.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace mrf::io {

namespace {

namespace h5 = detail::h5;

struct Layout {
  hsize_t frames = 0, particles = 0, dimension = 0;
  std::vector<double> times;
};

Layout read_layout(const std::filesystem::path& file) {
  h5::QuietErrors quiet;
  try {
    const h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open");
    const auto position = h5::open_group(f.get(), "particles/all/position");
    const auto value = h5::dataset_shape(position.get(), "value");
    if (value.size() != 3 || (value[2] != 2 && value[2] != 3))
      throw std::runtime_error("position/value is not of shape [frames][N][2 or 3]");
    Layout l{.frames = h5::dataset_shape(position.get(), "step").at(0),
             .particles = value[1],
             .dimension = value[2],
             .times = h5::read_doubles(position.get(), "time")};
    for (const char* element : {"dipole", "chain_id"}) {
      const auto shape =
          h5::dataset_shape(f.get(), std::string("particles/all/") + element + "/value");
      l.frames = std::min(l.frames, shape.at(0));
    }
    l.frames = std::min({l.frames, value[0], hsize_t(l.times.size())});
    return l;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(file.string() + ": not an H5MD trajectory: " + e.what());
  }
}

std::string number(double v) {
  char buffer[32];
  return std::string(buffer, std::to_chars(buffer, buffer + sizeof buffer, v).ptr);
}

// A hyperslab of one frame of `dataset` (shape frames x row), as a DataItem.
void hyperslab(std::ostream& out, const std::string& file, const std::string& dataset,
               hsize_t frame, hsize_t frames, const std::vector<hsize_t>& row,
               const char* number_type, int precision) {
  const std::size_t rank = row.size() + 1;
  std::ostringstream count, all, zeros, ones;
  count << 1, all << frames, ones << 1;
  for (hsize_t n : row) count << ' ' << n, all << ' ' << n, zeros << " 0", ones << " 1";
  const std::string in = "          ";
  out << in << "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" << count.str()
      << "\" Type=\"HyperSlab\">\n"
      << in << "  <DataItem Dimensions=\"3 " << rank << "\" Format=\"XML\">" << frame << zeros.str()
      << "  " << ones.str() << "  " << count.str() << "</DataItem>\n"
      << in << "  <DataItem Dimensions=\"" << all.str() << "\" NumberType=\"" << number_type
      << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << file << ":" << dataset
      << "</DataItem>\n"
      << in << "</DataItem>\n";
}

}  // namespace

std::string xdmf_text(const std::filesystem::path& h5_file, const std::string& h5_reference) {
  const Layout l = read_layout(h5_file);
  const std::string N = std::to_string(l.particles);
  const std::vector<hsize_t> vector_row = {l.particles, l.dimension}, scalar_row = {l.particles};
  std::ostringstream out;
  out << "<?xml version=\"1.0\" ?>\n"
      << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      << "<!-- The particles of " << h5_reference
      << " (H5MD) for ParaView and VisIt; written by mrfluid -->\n"
      << "<Xdmf Version=\"2.0\">\n"
      << "  <Domain>\n"
      << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (hsize_t f = 0; f < l.frames; ++f) {
    out << "      <Grid Name=\"frame " << f << "\" GridType=\"Uniform\">\n"
        << "        <Time Value=\"" << number(l.times[f]) << "\"/>\n"
        << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N
        << "\" NodesPerElement=\"1\"/>\n"
        << "        <Geometry GeometryType=\"" << (l.dimension == 3 ? "XYZ" : "XY") << "\">\n";
    hyperslab(out, h5_reference, "/particles/all/position/value", f, l.frames, vector_row, "Float",
              8);
    out << "        </Geometry>\n"
        << "        <Attribute Name=\"dipole\" AttributeType=\"Vector\" Center=\"Node\">\n";
    hyperslab(out, h5_reference, "/particles/all/dipole/value", f, l.frames, vector_row, "Float",
              8);
    out << "        </Attribute>\n"
        << "        <Attribute Name=\"chain_id\" AttributeType=\"Scalar\" Center=\"Node\">\n";
    hyperslab(out, h5_reference, "/particles/all/chain_id/value", f, l.frames, scalar_row, "Int",
              4);
    out << "        </Attribute>\n"
        << "      </Grid>\n";
  }
  out << "    </Grid>\n"
      << "  </Domain>\n"
      << "</Xdmf>\n";
  return out.str();
}

}  // namespace mrf::io
