#pragma once
// Thin RAII and checking layer over the HDF5 C API: the project's one HDF5 wrapper, a library
// of its own (omnidp::h5) shared by the episode format (dataset), the exporters (converters) and
// the policy weights (inference). Not part of the episode API: include it only where HDF5 is
// read or written directly. Failures throw dataset::EpisodeError("<context>: <HDF5's words>").

#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace omnidp::dataset::h5 {

/// Owns one HDF5 identifier of any kind.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }  // NOLINT: used directly in C calls
  bool valid() const { return id_ >= 0; }
  void reset();
  /// Closes now and reports a failure (files flush on close).
  bool close();
  /// Forgets the identifier without closing it: for objects of a file whose writes failed,
  /// which HDF5 cannot close cleanly (their cached data cannot be flushed).
  void abandon() { id_ = H5I_INVALID_HID; }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

/// Silences HDF5's own stderr printing; errors reach the user through our exceptions.
void quiet_errors();

/// The HDF5 error stack as one short sentence, then clears it.
std::string take_error_text();

/// Throws EpisodeError("<context>: <HDF5 error>").
[[noreturn]] void fail(const std::string& context);

/// Returns `id` or throws with `context` when it is negative.
hid_t check(hid_t id, const std::string& context);
void check_status(herr_t status, const std::string& context);

bool exists(hid_t loc, const std::string& path);

// Attributes (scalar) on any object.
void write_attr(hid_t obj, const char* name, const std::string& value);
void write_attr(hid_t obj, const char* name, int64_t value);
void write_attr(hid_t obj, const char* name, double value);
void write_attr(hid_t obj, const char* name, const std::vector<double>& value);
std::optional<std::string> read_attr_string(hid_t obj, const char* name);
std::optional<int64_t> read_attr_int(hid_t obj, const char* name);
std::optional<double> read_attr_double(hid_t obj, const char* name);
std::optional<std::vector<double>> read_attr_doubles(hid_t obj, const char* name);

/// Compression of an extendible dataset.
enum class Filter { kNone, kShuffleZstd, kShuffleDeflate, kScaleOffsetMm };

/// Creates a dataset of shape [0, row_dims...] growing along its first axis, chunked
/// `chunk_rows` rows at a time. `fill` (one element of `type`) marks rows never written.
hid_t create_rows(hid_t loc, const char* name, hid_t type, const std::vector<hsize_t>& row_dims,
                  hsize_t chunk_rows, Filter filter, int level, const void* fill);

/// Dimensions of a dataset.
std::vector<hsize_t> dims(hid_t dset);

/// Grows a row dataset by `nrows` rows and writes them from `data` (row-major).
void append_rows(hid_t dset, hid_t mem_type, hsize_t rows_before, hsize_t nrows, const void* data);

/// Creates the groups of `path` that are missing (like `mkdir -p`); returns the last one.
hid_t create_groups(hid_t loc, const std::string& path);

/// Creates a fixed-shape dataset `name` (missing groups created), chunked by `chunk_dims` when
/// given (same rank; needed for a dataset written row by row), contiguous otherwise.
hid_t create_fixed(hid_t loc, const std::string& name, hid_t type, const std::vector<hsize_t>& dims,
                   const std::vector<hsize_t>& chunk_dims = {});

/// A fixed-shape dataset `name` of `dims`, written whole from `data` (row-major).
void write_array(hid_t loc, const std::string& name, hid_t mem_type, const void* data,
                 const std::vector<hsize_t>& dims);

/// Writes rows [row0, row0 + nrows) of an existing dataset from `data` (row-major).
void write_rows(hid_t dset, hid_t mem_type, hsize_t row0, hsize_t nrows, const void* data);

/// A scalar numpy bool as h5py stores it (an int8 enum FALSE = 0, TRUE = 1).
void write_bool_attr(hid_t obj, const char* name, bool value);

/// Reads rows [row0, row0 + nrows) into `out` (row-major).
void read_rows(hid_t dset, hid_t mem_type, hsize_t row0, hsize_t nrows, void* out);

/// Writes a 1-D array of variable-length UTF-8 strings.
void write_strings(hid_t loc, const char* name, const std::vector<std::string>& values);
std::vector<std::string> read_strings(hid_t dset);

/// Name of the file an object lives in, without its directory (for messages).
std::string file_label(hid_t obj);

/// Copies every object and root attribute of the closed file `src` into a new file `dst`.
/// Chunks are copied as stored (no decompression), and the copy has none of the unused
/// space that SWMR appends leave behind. Throws EpisodeError; `dst` is then incomplete.
void write_compact_copy(const std::string& src, const std::string& dst);

}  // namespace omnidp::dataset::h5
