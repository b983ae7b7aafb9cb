// The H5MD writer (io/h5md_writer.hpp): the layout of H5MD 1.1 (groups, attributes,
// shapes, units, shared step/time), frames and observables read back as written through
// the HDF5 C API, appending to an existing file, cutting it back to a checkpoint's step,
// the 3D padding, its errors, and the XDMF sidecar made from it (io/xdmf.hpp).
#include <doctest/doctest.h>
#include <hdf5.h>

#include <filesystem>
#include <mrfluid/io/h5md_writer.hpp>
#include <mrfluid/io/xdmf.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "temp_dir.hpp"

using mrf::io::H5mdHeader;
using mrf::io::H5mdWriter;
using Vec2 = H5mdWriter::Vec2;

namespace {

namespace fs = std::filesystem;

// A fresh directory per test case.
struct TempDir : mrf::io::testing::TempDir {
  TempDir() : mrf::io::testing::TempDir("mrfluid_h5md_") {}
};

// Read-only access to what the writer wrote.
struct Reader {
  hid_t file;
  explicit Reader(const fs::path& p) : file(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {
    REQUIRE(file >= 0);
  }
  ~Reader() { H5Fclose(file); }

  bool has(const std::string& path) const { return H5Lexists(file, path.c_str(), H5P_DEFAULT) > 0; }

  std::vector<hsize_t> shape(const std::string& path) const {
    const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    REQUIRE(d >= 0);
    const hid_t s = H5Dget_space(d);
    std::vector<hsize_t> dims(std::size_t(H5Sget_simple_extent_ndims(s)));
    H5Sget_simple_extent_dims(s, dims.data(), nullptr);
    H5Sclose(s);
    H5Dclose(d);
    return dims;
  }

  template <class T>
  std::vector<T> values(const std::string& path, hid_t type) const {
    std::size_t n = 1;
    for (hsize_t d : shape(path)) n *= d;
    std::vector<T> out(n);
    const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    REQUIRE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) >= 0);
    H5Dclose(d);
    return out;
  }
  std::vector<double> doubles(const std::string& path) const {
    return values<double>(path, H5T_NATIVE_DOUBLE);
  }

  std::string text(const std::string& object, const std::string& name) const {
    const hid_t a = H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(a >= 0);
    const hid_t t = H5Aget_type(a);
    std::string out(H5Tget_size(t), '\0');
    H5Aread(a, t, out.data());
    H5Tclose(t);
    H5Aclose(a);
    return out.substr(0, out.find('\0'));
  }

  std::vector<int> ints(const std::string& object, const std::string& name) const {
    const hid_t a = H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(a >= 0);
    const hid_t s = H5Aget_space(a);
    std::vector<int> out(std::size_t(std::max<hssize_t>(1, H5Sget_simple_extent_npoints(s))));
    H5Aread(a, H5T_NATIVE_INT, out.data());
    H5Sclose(s);
    H5Aclose(a);
    return out;
  }

  // Whether two paths are hard links to one object (its address, or token from 1.12 on).
  bool same_object(const std::string& a, const std::string& b) const {
#if H5_VERSION_GE(1, 12, 0)
    H5O_info2_t x, y;
    H5Oget_info_by_name3(file, a.c_str(), &x, H5O_INFO_BASIC, H5P_DEFAULT);
    H5Oget_info_by_name3(file, b.c_str(), &y, H5O_INFO_BASIC, H5P_DEFAULT);
    int cmp = 1;
    H5Otoken_cmp(file, &x.token, &y.token, &cmp);
    return cmp == 0;
#else
    H5O_info_t x, y;
    H5Oget_info_by_name(file, a.c_str(), &x, H5P_DEFAULT);
    H5Oget_info_by_name(file, b.c_str(), &y, H5P_DEFAULT);
    return x.addr == y.addr;
#endif
  }
};

const std::vector<Vec2> kPositions = {{1, 2}, {3, 4}, {5, 6}};
const std::vector<Vec2> kDipoles = {{0.1, -1}, {0.2, -2}, {0.3, -3}};
const std::vector<int> kChains = {0, 0, 1};

H5mdHeader box_header() {
  return {.particles = 3,
          .box_edges = {{12.0, 10.0}},
          .author = "tester",
          .creator_version = "9.9.9",
          .time_unit = "s",
          .length_unit = "m",
          .dipole_unit = "A m"};
}

}  // namespace

TEST_CASE("h5md: the H5MD 1.1 layout, frames and observables as written") {
  TempDir dir;
  const fs::path file = dir.path / "t.h5";
  {
    H5mdWriter out = H5mdWriter::create(file, box_header());
    CHECK(out.frames() == 0);
    CHECK(out.particles() == 3);
    out.append_frame(0, 0.0, kPositions, kDipoles, kChains);
    out.append_observable("mu_eff", 1, 0.5, 1.25);
    out.append_observable("mu_eff", 2, 1.0, 1.5);
    std::vector<Vec2> moved = kPositions;
    moved[2] = {7, 8};
    const std::vector<int> one_chain = {1, 1, 1};
    out.append_frame(2, 1.0, moved, kDipoles, one_chain);
    CHECK(out.frames() == 2);
  }  // the destructor closes

  const Reader r(file);
  CHECK(r.ints("/h5md", "version") == std::vector<int>{1, 1});
  CHECK(r.text("/h5md/author", "name") == "tester");
  CHECK(r.text("/h5md/creator", "name") == "mrfluid");
  CHECK(r.text("/h5md/creator", "version") == "9.9.9");
  CHECK(r.ints("/particles/all/box", "dimension") == std::vector<int>{2});
  CHECK(r.text("/particles/all/box", "boundary") == "none");  // the first of ["none", "none"]
  CHECK(r.doubles("/particles/all/box/edges") == std::vector<double>{12.0, 10.0});
  CHECK(r.text("/particles/all/box/edges", "unit") == "m");

  CHECK(r.shape("/particles/all/position/value") == std::vector<hsize_t>{2, 3, 2});
  CHECK(r.shape("/particles/all/dipole/value") == std::vector<hsize_t>{2, 3, 2});
  CHECK(r.shape("/particles/all/chain_id/value") == std::vector<hsize_t>{2, 3});
  CHECK(r.values<long long>("/particles/all/position/step", H5T_NATIVE_LLONG) ==
        std::vector<long long>{0, 2});
  CHECK(r.doubles("/particles/all/position/time") == std::vector<double>{0.0, 1.0});
  CHECK(r.text("/particles/all/position/time", "unit") == "s");
  CHECK(r.text("/particles/all/position/value", "unit") == "m");
  CHECK(r.text("/particles/all/dipole/value", "unit") == "A m");
  const auto p = r.doubles("/particles/all/position/value");
  CHECK(p[1] == 2.0);
  CHECK(p[4] == 5.0);
  CHECK(p[6 + 4] == 7.0);  // frame 1, particle 2, x
  CHECK(r.doubles("/particles/all/dipole/value")[1] == -1.0);
  CHECK(r.values<int>("/particles/all/chain_id/value", H5T_NATIVE_INT) ==
        std::vector<int>{0, 0, 1, 1, 1, 1});
  // dipole and chain_id share position's step and time (H5MD allows hard links).
  for (const std::string element : {"dipole", "chain_id"}) {
    CHECK(r.same_object("/particles/all/" + element + "/step", "/particles/all/position/step"));
    CHECK(r.same_object("/particles/all/" + element + "/time", "/particles/all/position/time"));
  }
  CHECK_FALSE(r.same_object("/particles/all/position/step", "/particles/all/position/time"));

  CHECK(r.doubles("/observables/mu_eff/value") == std::vector<double>{1.25, 1.5});
  CHECK(r.doubles("/observables/mu_eff/time") == std::vector<double>{0.5, 1.0});
  CHECK(r.text("/observables/mu_eff/time", "unit") == "s");
}

TEST_CASE("h5md: a file can be opened again and appended to") {
  TempDir dir;
  const fs::path file = dir.path / "t.h5";
  {
    H5mdWriter out = H5mdWriter::create(file, box_header());
    out.append_frame(0, 0.0, kPositions, kDipoles, kChains);
    out.append_observable("mu_eff", 0, 0.0, 1.0);
  }
  {
    H5mdWriter out = H5mdWriter::open(file);
    CHECK(out.frames() == 1);
    CHECK(out.particles() == 3);
    out.append_frame(5, 2.5, kPositions, kDipoles, kChains);
    out.append_observable("mu_eff", 5, 2.5, 2.0);
    out.close();
    CHECK_THROWS_AS(out.append_frame(6, 3.0, kPositions, kDipoles, kChains), std::logic_error);
  }
  const Reader r(file);
  CHECK(r.values<long long>("/particles/all/position/step", H5T_NATIVE_LLONG) ==
        std::vector<long long>{0, 5});
  CHECK(r.doubles("/observables/mu_eff/value") == std::vector<double>{1.0, 2.0});
}

TEST_CASE("h5md: free space has a box without edges") {
  TempDir dir;
  const fs::path file = dir.path / "free.h5";
  H5mdHeader h = box_header();
  h.box_edges.reset();
  H5mdWriter::create(file, h).close();
  const Reader r(file);
  CHECK(r.has("/particles/all/box"));
  CHECK_FALSE(r.has("/particles/all/box/edges"));
  CHECK(r.shape("/particles/all/position/value") == std::vector<hsize_t>{0, 3, 2});
}

TEST_CASE("h5md: errors name the file") {
  TempDir dir;
  H5mdWriter out = H5mdWriter::create(dir.path / "t.h5", box_header());
  CHECK_THROWS_AS(out.append_frame(0, 0.0, {kPositions.data(), 2}, kDipoles, kChains),
                  std::invalid_argument);
  H5mdHeader none = box_header();
  none.particles = 0;
  CHECK_THROWS_AS(H5mdWriter::create(dir.path / "none.h5", none), std::invalid_argument);
  try {
    H5mdWriter::create(dir.path / "no_such_dir" / "t.h5", box_header());
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("no_such_dir/t.h5: HDF5 failed to create") !=
          std::string::npos);
  }
  CHECK_THROWS_AS(H5mdWriter::open(dir.path / "missing.h5"), std::runtime_error);
}

TEST_CASE("h5md: truncate_after drops the frames and rows after a step, appending goes on") {
  TempDir dir;
  const fs::path file = dir.path / "t.h5";
  {
    H5mdWriter out = H5mdWriter::create(file, box_header());
    for (long step = 0; step <= 6; ++step) {
      if (step > 0) out.append_observable("mu_eff", step, 0.5 * double(step), double(step));
      if (step % 2 == 0) out.append_frame(step, 0.5 * double(step), kPositions, kDipoles, kChains);
    }
    CHECK(out.last_frame_step() == 6);
  }
  {
    H5mdWriter out = H5mdWriter::open(file);
    CHECK(out.frames() == 4);
    CHECK(out.observable_rows("mu_eff") == 6);
    CHECK(out.observable_rows("nothing") == 0);
    out.truncate_after(3);
    CHECK(out.frames() == 2);
    CHECK(out.last_frame_step() == 2);
    CHECK(out.observable_rows("mu_eff") == 3);
    out.append_observable("mu_eff", 4, 2.0, 40.0);
    out.append_frame(4, 2.0, kPositions, kDipoles, kChains);
  }
  const Reader r(file);
  CHECK(r.values<long long>("/particles/all/position/step", H5T_NATIVE_LLONG) ==
        std::vector<long long>{0, 2, 4});
  CHECK(r.doubles("/particles/all/position/time") == std::vector<double>{0.0, 1.0, 2.0});
  CHECK(r.shape("/particles/all/position/value") == std::vector<hsize_t>{3, 3, 2});
  CHECK(r.shape("/particles/all/dipole/value") == std::vector<hsize_t>{3, 3, 2});
  CHECK(r.shape("/particles/all/chain_id/value") == std::vector<hsize_t>{3, 3});
  CHECK(r.doubles("/observables/mu_eff/value") == std::vector<double>{1.0, 2.0, 3.0, 40.0});
  CHECK(r.values<long long>("/observables/mu_eff/step", H5T_NATIVE_LLONG) ==
        std::vector<long long>{1, 2, 3, 4});
}

TEST_CASE("h5md: dimension 3 pads positions, dipoles and box edges with z = 0") {
  TempDir dir;
  const fs::path file = dir.path / "t3.h5";
  H5mdHeader h = box_header();
  h.dimension = 3;
  {
    H5mdWriter out = H5mdWriter::create(file, h);
    out.append_frame(0, 0.0, kPositions, kDipoles, kChains);
  }
  CHECK(H5mdWriter::open(file).dimension() == 3);
  {
    const Reader r(file);
    CHECK(r.ints("/particles/all/box", "dimension") == std::vector<int>{3});
    CHECK(r.doubles("/particles/all/box/edges") == std::vector<double>{12.0, 10.0, 0.0});
    CHECK(r.shape("/particles/all/position/value") == std::vector<hsize_t>{1, 3, 3});
    CHECK(r.doubles("/particles/all/position/value") ==
          std::vector<double>{1, 2, 0, 3, 4, 0, 5, 6, 0});
    CHECK(r.doubles("/particles/all/dipole/value") ==
          std::vector<double>{0.1, -1, 0, 0.2, -2, 0, 0.3, -3, 0});
  }
  const std::string xml = mrf::io::xdmf_text(file, "t3.h5");
  CHECK(xml.find("GeometryType=\"XYZ\"") != std::string::npos);
  CHECK(xml.find("Dimensions=\"1 3 3\"") != std::string::npos);
  h.dimension = 4;
  CHECK_THROWS_AS(H5mdWriter::create(dir.path / "t4.h5", h), std::invalid_argument);
}

TEST_CASE("xdmf: one Polyvertex grid per frame, hyperslabs into the H5MD datasets") {
  TempDir dir;
  const fs::path file = dir.path / "t.h5";
  H5mdWriter out = H5mdWriter::create(file, box_header());
  out.append_frame(0, 0.0, kPositions, kDipoles, kChains);
  out.append_frame(3, 0.25, kPositions, kDipoles, kChains);
  // Read while the writer holds the file open, as `mrfluid run` does at a checkpoint.
  const std::string xml = mrf::io::xdmf_text(file, "t.h5");
  auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (auto at = xml.find(what); at != std::string::npos; at = xml.find(what, at + 1)) ++n;
    return n;
  };
  CHECK(count("TopologyType=\"Polyvertex\" NumberOfElements=\"3\"") == 2);
  CHECK(count("GeometryType=\"XY\"") == 2);
  CHECK(count("<Time Value=\"0\"/>") == 1);
  CHECK(count("<Time Value=\"0.25\"/>") == 1);
  CHECK(count(">1 0 0  1 1 1  1 3 2<") == 2);  // frame 1 of position and of dipole
  CHECK(count(">1 0  1 1  1 3<") == 1);        // frame 1 of chain_id
  CHECK(count("Dimensions=\"2 3 2\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
              "t.h5:/particles/all/position/value<") == 2);
  CHECK(count("t.h5:/particles/all/chain_id/value") == 2);
  CHECK_THROWS_AS(mrf::io::xdmf_text(dir.path / "missing.h5", "missing.h5"), std::runtime_error);
}
