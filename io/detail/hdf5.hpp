#pragma once
// The few pieces of the HDF5 C API that the H5MD writer needs, made safe: handles that
// close themselves, errors as exceptions instead of return codes, string and integer
// attributes, and datasets that grow by one row at a time along their first dimension.
// Internal to io: only io's .cpp files (h5md_writer, checkpoint, xdmf) include it, so no
// public header carries HDF5.
#include <hdf5.h>

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mrf::io::detail::h5 {

/// An HDF5 identifier and the function that closes it.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*closer)(hid_t), std::string_view what);  ///< throws if id < 0
  Handle(Handle&& other) noexcept;
  Handle& operator=(Handle&& other) noexcept;
  ~Handle();
  hid_t get() const { return id_; }
  /// Closes now, reporting failure (the destructor cannot).
  void close(std::string_view what);

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

/// Throws std::runtime_error("HDF5 failed to <what>") if status < 0.
void check(herr_t status, std::string_view what);

/// While it lives, HDF5 does not print its error stack on stderr: failures become
/// exceptions with one message. The previous handler comes back afterwards.
class QuietErrors {
 public:
  QuietErrors();
  ~QuietErrors();
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);
bool exists(hid_t parent, const std::string& path);

/// Attributes of `object`. Strings are fixed-length, NUL-terminated ASCII, which every
/// H5MD reader accepts.
void write_attribute(hid_t object, const std::string& name, std::string_view value);
void write_attribute(hid_t object, const std::string& name,
                     std::span<const std::string_view> values);
void write_attribute(hid_t object, const std::string& name, std::span<const int> values);
void write_attribute(hid_t object, const std::string& name, int value);  ///< scalar
std::string read_string_attribute(hid_t object, const std::string& name);
/// Scalar numeric attributes, stored as int64 and float64.
void write_attribute(hid_t object, const std::string& name, long long value);
void write_attribute(hid_t object, const std::string& name, double value);
long long read_integer_attribute(hid_t object, const std::string& name);
double read_double_attribute(hid_t object, const std::string& name);
bool has_attribute(hid_t object, const std::string& name);

/// A small fixed dataset: `values` of shape `dims`, doubles.
void write_dataset(hid_t parent, const std::string& name, std::span<const double> values,
                   const std::vector<hsize_t>& dims);

/// The shape of dataset `name` under `parent`.
std::vector<hsize_t> dataset_shape(hid_t parent, const std::string& name);
/// A whole dataset read as doubles or int64 (any stored numeric type converts), or as
/// the bytes of a text written by write_text.
std::vector<double> read_doubles(hid_t parent, const std::string& name);
std::vector<long long> read_integers(hid_t parent, const std::string& name);
/// Text of any length (a config file) as a dataset of bytes: attributes are limited to
/// 64 KiB.
void write_text(hid_t parent, const std::string& name, std::string_view text);
std::string read_text(hid_t parent, const std::string& name);

/// A dataset of shape [rows, row...] that grows by appending rows; chunked by
/// `chunk_rows` rows so that a frame is one chunk.
class Extensible {
 public:
  /// `file_type` is the type stored (H5T_IEEE_F64LE, ...), `memory_type` the one written
  /// (H5T_NATIVE_DOUBLE, ...); `row` the shape of one row (empty: scalars).
  static Extensible create(hid_t parent, const std::string& name, hid_t file_type,
                           hid_t memory_type, std::vector<hsize_t> row, hsize_t chunk_rows);
  /// One that create() made.
  static Extensible open(hid_t parent, const std::string& name, hid_t memory_type);

  /// Appends one row of memory_type values (row's product of them).
  void append(const void* data);
  /// Keeps the first `rows` rows (fewer than rows()), dropping the rest: a continued run
  /// removes what was written after its checkpoint.
  void truncate(hsize_t rows);
  hsize_t rows() const { return rows_; }
  const std::vector<hsize_t>& row() const { return row_; }
  hid_t id() const { return dataset_.get(); }
  void close(std::string_view what) { dataset_.close(what); }

 private:
  Handle dataset_;
  hid_t memory_type_ = -1;
  std::vector<hsize_t> row_;
  hsize_t rows_ = 0;
  std::string name_;
};

}  // namespace mrf::io::detail::h5
