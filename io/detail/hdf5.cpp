#include <algorithm>
#include <mrfluid/io/detail/hdf5.hpp>
#include <stdexcept>
#include <utility>

namespace mrf::io::detail::h5 {

void check(herr_t status, std::string_view what) {
  if (status < 0) throw std::runtime_error("HDF5 failed to " + std::string(what));
}

Handle::Handle(hid_t id, herr_t (*closer)(hid_t), std::string_view what) : id_(id), close_(closer) {
  if (id < 0) throw std::runtime_error("HDF5 failed to " + std::string(what));
}

Handle::Handle(Handle&& other) noexcept
    : id_(std::exchange(other.id_, -1)), close_(std::exchange(other.close_, nullptr)) {}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    if (id_ >= 0) close_(id_);
    id_ = std::exchange(other.id_, -1);
    close_ = std::exchange(other.close_, nullptr);
  }
  return *this;
}

Handle::~Handle() {
  if (id_ >= 0) close_(id_);
}

void Handle::close(std::string_view what) {
  if (id_ < 0) return;
  const herr_t status = close_(std::exchange(id_, -1));
  check(status, what);
}

QuietErrors::QuietErrors() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

QuietErrors::~QuietErrors() {
  H5Eset_auto2(H5E_DEFAULT, func_, data_);
}

namespace {

Handle dataspace(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return {H5Screate(H5S_SCALAR), H5Sclose, "create a dataspace"};
  return {H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose, "create a dataspace"};
}

Handle string_type(std::size_t size) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "copy the string type");
  check(H5Tset_size(type.get(), std::max<std::size_t>(size, 1)), "size a string type");
  check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), "pad a string type");
  return type;
}

void write_attribute_data(hid_t object, const std::string& name, hid_t file_type, hid_t memory_type,
                          const std::vector<hsize_t>& dims, const void* data) {
  const Handle space = dataspace(dims);
  const Handle attribute(
      H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
      "create attribute " + name);
  check(H5Awrite(attribute.get(), memory_type, data), "write attribute " + name);
}

}  // namespace

Handle create_group(hid_t parent, const std::string& name) {
  return {H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
          "create group " + name};
}

Handle open_group(hid_t parent, const std::string& name) {
  return {H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, "open group " + name};
}

bool exists(hid_t parent, const std::string& path) {
  // H5Lexists fails when an intermediate group is missing, so test each level.
  std::size_t at = 0;
  while (true) {
    const std::size_t slash = path.find('/', at);
    const std::string prefix = path.substr(0, slash);
    if (H5Lexists(parent, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) return true;
    at = slash + 1;
  }
}

void write_attribute(hid_t object, const std::string& name, std::string_view value) {
  const std::string text(value);
  const Handle type = string_type(text.size() + 1);
  write_attribute_data(object, name, type.get(), type.get(), {}, text.c_str());
}

void write_attribute(hid_t object, const std::string& name,
                     std::span<const std::string_view> values) {
  std::size_t size = 1;
  for (std::string_view v : values) size = std::max(size, v.size() + 1);
  std::string packed(size * values.size(), '\0');
  for (std::size_t i = 0; i < values.size(); ++i) values[i].copy(&packed[i * size], size - 1);
  const Handle type = string_type(size);
  write_attribute_data(object, name, type.get(), type.get(), {values.size()}, packed.data());
}

void write_attribute(hid_t object, const std::string& name, std::span<const int> values) {
  write_attribute_data(object, name, H5T_STD_I32LE, H5T_NATIVE_INT, {values.size()}, values.data());
}

void write_attribute(hid_t object, const std::string& name, int value) {
  write_attribute_data(object, name, H5T_STD_I32LE, H5T_NATIVE_INT, {}, &value);
}

std::string read_string_attribute(hid_t object, const std::string& name) {
  const Handle attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose,
                         "open attribute " + name);
  const Handle stored(H5Aget_type(attribute.get()), H5Tclose, "read the type of " + name);
  if (H5Tget_class(stored.get()) != H5T_STRING || H5Tis_variable_str(stored.get()) != 0)
    throw std::runtime_error("attribute " + name + " is not a fixed-length string");
  const std::size_t size = H5Tget_size(stored.get());
  const Handle type = string_type(size);
  std::string text(size, '\0');
  check(H5Aread(attribute.get(), type.get(), text.data()), "read attribute " + name);
  return text.substr(0, text.find('\0'));
}

void write_attribute(hid_t object, const std::string& name, long long value) {
  write_attribute_data(object, name, H5T_STD_I64LE, H5T_NATIVE_LLONG, {}, &value);
}

void write_attribute(hid_t object, const std::string& name, double value) {
  write_attribute_data(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, &value);
}

namespace {

template <class T>
T read_scalar_attribute(hid_t object, const std::string& name, hid_t memory_type) {
  const Handle attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose,
                         "open attribute " + name);
  const Handle space(H5Aget_space(attribute.get()), H5Sclose, "read the shape of " + name);
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    throw std::runtime_error("attribute " + name + " is not a scalar");
  T value{};
  check(H5Aread(attribute.get(), memory_type, &value), "read attribute " + name);
  return value;
}

template <class T>
std::vector<T> read_all(hid_t parent, const std::string& name, hid_t memory_type) {
  std::size_t count = 1;
  for (hsize_t n : dataset_shape(parent, name)) count *= std::size_t(n);
  std::vector<T> values(count);
  const Handle dataset(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "open " + name);
  if (count > 0)
    check(H5Dread(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
          "read " + name);
  return values;
}

}  // namespace

long long read_integer_attribute(hid_t object, const std::string& name) {
  return read_scalar_attribute<long long>(object, name, H5T_NATIVE_LLONG);
}

double read_double_attribute(hid_t object, const std::string& name) {
  return read_scalar_attribute<double>(object, name, H5T_NATIVE_DOUBLE);
}

bool has_attribute(hid_t object, const std::string& name) {
  return H5Aexists(object, name.c_str()) > 0;
}

std::vector<hsize_t> dataset_shape(hid_t parent, const std::string& name) {
  const Handle dataset(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "open " + name);
  const Handle space(H5Dget_space(dataset.get()), H5Sclose, "read the shape of " + name);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  check(rank, "read the rank of " + name);
  std::vector<hsize_t> dims(std::size_t(rank), 0);
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), "read the shape of " + name);
  return dims;
}

std::vector<double> read_doubles(hid_t parent, const std::string& name) {
  return read_all<double>(parent, name, H5T_NATIVE_DOUBLE);
}

std::vector<long long> read_integers(hid_t parent, const std::string& name) {
  return read_all<long long>(parent, name, H5T_NATIVE_LLONG);
}

void write_text(hid_t parent, const std::string& name, std::string_view text) {
  const Handle space = dataspace({text.size()});
  const Handle dataset(H5Dcreate2(parent, name.c_str(), H5T_STD_U8LE, space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT, H5P_DEFAULT),
                       H5Dclose, "create dataset " + name);
  if (!text.empty())
    check(H5Dwrite(dataset.get(), H5T_NATIVE_UCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()),
          "write dataset " + name);
}

std::string read_text(hid_t parent, const std::string& name) {
  const auto bytes = read_all<unsigned char>(parent, name, H5T_NATIVE_UCHAR);
  return std::string(bytes.begin(), bytes.end());
}

void write_dataset(hid_t parent, const std::string& name, std::span<const double> values,
                   const std::vector<hsize_t>& dims) {
  const Handle space = dataspace(dims);
  const Handle dataset(H5Dcreate2(parent, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT, H5P_DEFAULT),
                       H5Dclose, "create dataset " + name);
  check(H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
        "write dataset " + name);
}

Extensible Extensible::create(hid_t parent, const std::string& name, hid_t file_type,
                              hid_t memory_type, std::vector<hsize_t> row, hsize_t chunk_rows) {
  std::vector<hsize_t> dims = {0}, max_dims = {H5S_UNLIMITED}, chunk = {chunk_rows};
  for (hsize_t n : row) dims.push_back(n), max_dims.push_back(n), chunk.push_back(n);
  const Handle space(H5Screate_simple(int(dims.size()), dims.data(), max_dims.data()), H5Sclose,
                     "create the dataspace of " + name);
  const Handle properties(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "create dataset properties");
  check(H5Pset_chunk(properties.get(), int(chunk.size()), chunk.data()), "chunk " + name);
  Extensible e;
  e.dataset_ = Handle(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                 properties.get(), H5P_DEFAULT),
                      H5Dclose, "create dataset " + name);
  e.memory_type_ = memory_type;
  e.row_ = std::move(row);
  e.name_ = name;
  return e;
}

Extensible Extensible::open(hid_t parent, const std::string& name, hid_t memory_type) {
  Extensible e;
  e.dataset_ = Handle(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "open " + name);
  const Handle space(H5Dget_space(e.dataset_.get()), H5Sclose, "read the shape of " + name);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1) throw std::runtime_error(name + " is not an extensible dataset");
  std::vector<hsize_t> dims(std::size_t(rank), 0);
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), "read the shape of " + name);
  e.rows_ = dims[0];
  e.row_.assign(dims.begin() + 1, dims.end());
  e.memory_type_ = memory_type;
  e.name_ = name;
  return e;
}

void Extensible::append(const void* data) {
  std::vector<hsize_t> dims = {rows_ + 1}, start = {rows_}, count = {1};
  for (hsize_t n : row_) dims.push_back(n), start.push_back(0), count.push_back(n);
  check(H5Dset_extent(dataset_.get(), dims.data()), "extend " + name_);
  const Handle file_space(H5Dget_space(dataset_.get()), H5Sclose, "read the shape of " + name_);
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                            nullptr),
        "select a row of " + name_);
  const Handle memory_space = dataspace(count);
  check(H5Dwrite(dataset_.get(), memory_type_, memory_space.get(), file_space.get(), H5P_DEFAULT,
                 data),
        "write a row of " + name_);
  ++rows_;
}

void Extensible::truncate(hsize_t rows) {
  if (rows >= rows_) return;
  std::vector<hsize_t> dims = {rows};
  dims.insert(dims.end(), row_.begin(), row_.end());
  check(H5Dset_extent(dataset_.get(), dims.data()), "shrink " + name_);
  rows_ = rows;
}

}  // namespace mrf::io::detail::h5
