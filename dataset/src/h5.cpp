#include "omnidp/dataset/h5.hpp"

#include <algorithm>
#include <filesystem>
#include <string>

#include "omnidp/dataset/errors.hpp"

namespace omnidp::dataset::h5 {

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::reset() {
  if (id_ >= 0) H5Idec_ref(id_);
  id_ = H5I_INVALID_HID;
}

bool Handle::close() {
  if (id_ < 0) return true;
  const bool ok = H5Idec_ref(id_) >= 0;
  id_ = H5I_INVALID_HID;
  return ok;
}

void quiet_errors() {
  // HDF5's error stacks are per thread: each thread that calls HDF5 silences its own once.
  thread_local bool quiet = false;
  if (!quiet) H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  quiet = true;
}

namespace {
// HDF5 closes whatever is still open when the process exits; after a failed write (full disk)
// an unflushable dataset makes that crash inside the library. Files are closed explicitly, so
// the exit handler is not needed: the kernel releases the rest.
const bool kNoExitHandler = (H5dont_atexit(), true);

herr_t collect(unsigned n, const H5E_error2_t* err, void* data) {
  auto* texts = static_cast<std::vector<std::string>*>(data);
  if (err->desc && *err->desc) texts->push_back(err->desc);
  (void)n;
  return 0;
}
}  // namespace

std::string take_error_text() {
  std::vector<std::string> texts;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &texts);
  H5Eclear2(H5E_DEFAULT);
  if (texts.empty()) return "HDF5 call failed";
  // A failed system call: the operating system's words say it best ("No space left on device").
  for (const std::string& t : texts) {
    constexpr std::string_view kKey = "error message = '";
    const size_t at = t.find(kKey);
    if (at == std::string::npos) continue;
    const size_t from = at + kKey.size(), to = t.find('\'', from);
    if (to == std::string::npos) continue;
    const std::string what = t.substr(0, std::min(t.find(':'), t.size()));
    return what + ": " + t.substr(from, to - from);
  }
  // Innermost cause first, then the outermost call that reported it.
  std::string out = texts.front();
  if (texts.size() > 1 && texts.back() != texts.front()) out = texts.back() + " (" + out + ")";
  return out;
}

void fail(const std::string& context) { throw EpisodeError(context + ": " + take_error_text()); }

hid_t check(hid_t id, const std::string& context) {
  if (id < 0) fail(context);
  return id;
}

void check_status(herr_t status, const std::string& context) {
  if (status < 0) fail(context);
}

bool exists(hid_t loc, const std::string& path) {
  // Walk the path so that a missing parent group is "absent", not an error.
  std::string partial;
  size_t pos = 0;
  while (pos != std::string::npos) {
    const size_t next = path.find('/', pos + 1);
    partial = path.substr(0, next);
    if (!partial.empty() && partial != "/") {
      const htri_t e = H5Lexists(loc, partial.c_str(), H5P_DEFAULT);
      if (e <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
    }
    pos = next;
  }
  return H5Oexists_by_name(loc, path.c_str(), H5P_DEFAULT) > 0;
}

namespace {
void write_attr_raw(hid_t obj, const char* name, hid_t type, hid_t space, const void* data) {
  // Overwrite in place when it exists: creating or deleting attributes is not allowed under SWMR.
  if (H5Aexists(obj, name) > 0) {
    Handle existing(H5Aopen(obj, name, H5P_DEFAULT));
    if (existing.valid() && H5Awrite(existing, type, data) >= 0) return;
    H5Eclear2(H5E_DEFAULT);
    existing.reset();
    H5Adelete(obj, name);
  }
  Handle attr(check(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT),
                    std::string("create attribute ") + name));
  check_status(H5Awrite(attr, type, data), std::string("write attribute ") + name);
}

std::optional<Handle> open_attr(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return std::nullopt;
  }
  return Handle(check(H5Aopen(obj, name, H5P_DEFAULT), std::string("open attribute ") + name));
}

hssize_t attr_elements(hid_t attr) {
  Handle space(H5Aget_space(attr));
  return H5Sget_simple_extent_npoints(space);
}
}  // namespace

void write_attr(hid_t obj, const char* name, const std::string& value) {
  // Variable-length UTF-8, so that h5py and others read a str, not bytes.
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR));
  const char* ptr = value.c_str();
  write_attr_raw(obj, name, type, space, &ptr);
}

void write_attr(hid_t obj, const char* name, int64_t value) {
  Handle space(H5Screate(H5S_SCALAR));
  write_attr_raw(obj, name, H5T_NATIVE_INT64, space, &value);
}

void write_attr(hid_t obj, const char* name, double value) {
  Handle space(H5Screate(H5S_SCALAR));
  write_attr_raw(obj, name, H5T_NATIVE_DOUBLE, space, &value);
}

void write_attr(hid_t obj, const char* name, const std::vector<double>& value) {
  const hsize_t n = value.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  write_attr_raw(obj, name, H5T_NATIVE_DOUBLE, space, value.data());
}

std::optional<std::string> read_attr_string(hid_t obj, const char* name) {
  auto attr = open_attr(obj, name);
  if (!attr) return std::nullopt;
  Handle type(H5Aget_type(*attr));
  if (H5Tget_class(type) != H5T_STRING || attr_elements(*attr) != 1) return std::nullopt;
  if (H5Tis_variable_str(type) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem, H5T_VARIABLE);
    H5Tset_cset(mem, H5Tget_cset(type));
    char* s = nullptr;
    check_status(H5Aread(*attr, mem, &s), std::string("read attribute ") + name);
    std::string out = s ? s : "";
    Handle space(H5Aget_space(*attr));
    H5Dvlen_reclaim(mem, space, H5P_DEFAULT, &s);
    return out;
  }
  const size_t size = H5Tget_size(type);
  std::string out(size, '\0');
  check_status(H5Aread(*attr, type, out.data()), std::string("read attribute ") + name);
  out.resize(out.find('\0') == std::string::npos ? size : out.find('\0'));
  return out;
}

std::optional<int64_t> read_attr_int(hid_t obj, const char* name) {
  auto attr = open_attr(obj, name);
  if (!attr) return std::nullopt;
  Handle type(H5Aget_type(*attr));
  if (H5Tget_class(type) != H5T_INTEGER || attr_elements(*attr) != 1) return std::nullopt;
  int64_t v = 0;
  check_status(H5Aread(*attr, H5T_NATIVE_INT64, &v), std::string("read attribute ") + name);
  return v;
}

std::optional<double> read_attr_double(hid_t obj, const char* name) {
  auto attr = open_attr(obj, name);
  if (!attr) return std::nullopt;
  Handle type(H5Aget_type(*attr));
  const auto cls = H5Tget_class(type);
  if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || attr_elements(*attr) != 1) return std::nullopt;
  double v = 0;
  check_status(H5Aread(*attr, H5T_NATIVE_DOUBLE, &v), std::string("read attribute ") + name);
  return v;
}

std::optional<std::vector<double>> read_attr_doubles(hid_t obj, const char* name) {
  auto attr = open_attr(obj, name);
  if (!attr) return std::nullopt;
  Handle type(H5Aget_type(*attr));
  if (H5Tget_class(type) != H5T_FLOAT) return std::nullopt;
  std::vector<double> v(static_cast<size_t>(attr_elements(*attr)));
  check_status(H5Aread(*attr, H5T_NATIVE_DOUBLE, v.data()), std::string("read attribute ") + name);
  return v;
}

hid_t create_rows(hid_t loc, const char* name, hid_t type, const std::vector<hsize_t>& row_dims,
                  hsize_t chunk_rows, Filter filter, int level, const void* fill) {
  std::vector<hsize_t> cur{0}, max{H5S_UNLIMITED}, chunk{chunk_rows};
  for (hsize_t d : row_dims) {
    cur.push_back(d);
    max.push_back(d);
    chunk.push_back(d);
  }
  const int rank = static_cast<int>(cur.size());
  Handle space(H5Screate_simple(rank, cur.data(), max.data()));
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_chunk(dcpl, rank, chunk.data());
  if (fill) H5Pset_fill_value(dcpl, type, fill);
  const std::string what = std::string("create dataset ") + name;
  switch (filter) {
    case Filter::kNone:
      break;
    case Filter::kShuffleZstd: {
      check_status(H5Pset_shuffle(dcpl), what);
      const unsigned cd[1] = {static_cast<unsigned>(level)};
      check_status(H5Pset_filter(dcpl, 32015, H5Z_FLAG_MANDATORY, 1, cd), what);
      break;
    }
    case Filter::kShuffleDeflate:
      check_status(H5Pset_shuffle(dcpl), what);
      check_status(H5Pset_deflate(dcpl, static_cast<unsigned>(level)), what);
      break;
    case Filter::kScaleOffsetMm:
      check_status(H5Pset_scaleoffset(dcpl, H5Z_SO_FLOAT_DSCALE, 3), what);
      break;
  }
  return check(H5Dcreate2(loc, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), what);
}

std::vector<hsize_t> dims(hid_t dset) {
  Handle space(check(H5Dget_space(dset), "get dataspace"));
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return d;
}

namespace {
Handle select_rows(hid_t dset, hsize_t row0, hsize_t nrows, Handle& mem_space) {
  Handle file_space(check(H5Dget_space(dset), "get dataspace"));
  const int rank = H5Sget_simple_extent_ndims(file_space);
  std::vector<hsize_t> d(rank);
  H5Sget_simple_extent_dims(file_space, d.data(), nullptr);
  std::vector<hsize_t> start(rank, 0), count = d;
  start[0] = row0;
  count[0] = nrows;
  check_status(
      H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
      "select rows");
  mem_space = Handle(H5Screate_simple(rank, count.data(), nullptr));
  return file_space;
}
}  // namespace

void append_rows(hid_t dset, hid_t mem_type, hsize_t rows_before, hsize_t nrows, const void* data) {
  if (nrows == 0) return;
  std::vector<hsize_t> d = dims(dset);
  d[0] = rows_before + nrows;
  check_status(H5Dset_extent(dset, d.data()), "extend dataset");
  Handle mem_space;
  Handle file_space = select_rows(dset, rows_before, nrows, mem_space);
  check_status(H5Dwrite(dset, mem_type, mem_space, file_space, H5P_DEFAULT, data), "write rows");
}

void read_rows(hid_t dset, hid_t mem_type, hsize_t row0, hsize_t nrows, void* out) {
  if (nrows == 0) return;
  Handle mem_space;
  Handle file_space = select_rows(dset, row0, nrows, mem_space);
  check_status(H5Dread(dset, mem_type, mem_space, file_space, H5P_DEFAULT, out), "read rows");
}

namespace {
Handle intermediate_groups_plist() {
  Handle lcpl(check(H5Pcreate(H5P_LINK_CREATE), "link creation property list"));
  check_status(H5Pset_create_intermediate_group(lcpl, 1), "intermediate groups");
  return lcpl;
}
}  // namespace

hid_t create_groups(hid_t loc, const std::string& path) {
  if (exists(loc, path)) return check(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), "open " + path);
  Handle lcpl = intermediate_groups_plist();
  return check(H5Gcreate2(loc, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), "create " + path);
}

hid_t create_fixed(hid_t loc, const std::string& name, hid_t type, const std::vector<hsize_t>& dims,
                   const std::vector<hsize_t>& chunk_dims) {
  Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                     "dataspace of " + name));
  Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "dataset creation property list"));
  const bool empty = std::find(dims.begin(), dims.end(), hsize_t{0}) != dims.end();
  if (!chunk_dims.empty() && !empty)
    check_status(H5Pset_chunk(dcpl, static_cast<int>(chunk_dims.size()), chunk_dims.data()),
                 "chunks of " + name);
  Handle lcpl = intermediate_groups_plist();
  return check(H5Dcreate2(loc, name.c_str(), type, space, lcpl, dcpl, H5P_DEFAULT),
               "create " + name);
}

void write_array(hid_t loc, const std::string& name, hid_t mem_type, const void* data,
                 const std::vector<hsize_t>& dims) {
  Handle d(create_fixed(loc, name, mem_type, dims));
  const bool empty = std::find(dims.begin(), dims.end(), hsize_t{0}) != dims.end();
  if (!empty)
    check_status(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

void write_rows(hid_t dset, hid_t mem_type, hsize_t row0, hsize_t nrows, const void* data) {
  if (nrows == 0) return;
  Handle mem_space;
  Handle file_space = select_rows(dset, row0, nrows, mem_space);
  check_status(H5Dwrite(dset, mem_type, mem_space, file_space, H5P_DEFAULT, data), "write rows");
}

void write_bool_attr(hid_t obj, const char* name, bool value) {
  Handle type(check(H5Tenum_create(H5T_NATIVE_INT8), "bool type"));
  const int8_t no = 0, yes = 1;
  check_status(H5Tenum_insert(type, "FALSE", &no), "bool type");
  check_status(H5Tenum_insert(type, "TRUE", &yes), "bool type");
  Handle space(H5Screate(H5S_SCALAR));
  const int8_t v = value ? 1 : 0;
  write_attr_raw(obj, name, type, space, &v);
}

void write_strings(hid_t loc, const char* name, const std::vector<std::string>& values) {
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hsize_t n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  Handle dset(check(H5Dcreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                    std::string("create dataset ") + name));
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  check_status(H5Dwrite(dset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()),
               std::string("write dataset ") + name);
}

std::vector<std::string> read_strings(hid_t dset) {
  Handle ftype(H5Dget_type(dset));
  if (H5Tget_class(ftype) != H5T_STRING) throw EpisodeError("not a string dataset");
  const auto d = dims(dset);
  if (d.size() != 1) throw EpisodeError("not a 1-D string dataset");
  std::vector<std::string> out(d[0]);
  if (d[0] == 0) return out;
  if (H5Tis_variable_str(ftype) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem, H5T_VARIABLE);
    H5Tset_cset(mem, H5Tget_cset(ftype));
    std::vector<char*> ptrs(d[0], nullptr);
    check_status(H5Dread(dset, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "read strings");
    for (size_t i = 0; i < ptrs.size(); ++i) out[i] = ptrs[i] ? ptrs[i] : "";
    Handle space(H5Dget_space(dset));
    H5Dvlen_reclaim(mem, space, H5P_DEFAULT, ptrs.data());
  } else {
    const size_t size = H5Tget_size(ftype);
    std::string buf(size * d[0], '\0');
    check_status(H5Dread(dset, ftype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "read strings");
    for (size_t i = 0; i < d[0]; ++i) {
      std::string s = buf.substr(i * size, size);
      out[i] = s.substr(0, s.find('\0'));
    }
  }
  return out;
}

std::string file_label(hid_t obj) {
  const ssize_t n = H5Fget_name(obj, nullptr, 0);
  if (n <= 0) return "<episode>";
  std::string name(static_cast<size_t>(n) + 1, '\0');
  H5Fget_name(obj, name.data(), name.size());
  name.resize(static_cast<size_t>(n));
  return std::filesystem::path(name).filename().string();
}

namespace {
struct CopyContext {
  hid_t dst;
  std::string error;
};

herr_t copy_attribute(hid_t src_obj, const char* name, const H5A_info_t*, void* data) noexcept {
  auto* ctx = static_cast<CopyContext*>(data);
  try {  // no C++ exception may unwind through HDF5's C frames
    Handle attr(H5Aopen(src_obj, name, H5P_DEFAULT));
    Handle type(attr.valid() ? H5Aget_type(attr) : H5I_INVALID_HID);
    Handle space(attr.valid() ? H5Aget_space(attr) : H5I_INVALID_HID);
    if (!type.valid() || !space.valid()) {
      ctx->error = std::string("read attribute ") + name;
      return -1;
    }
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    const size_t size = H5Tget_size(type);
    std::vector<unsigned char> buf(static_cast<size_t>(std::max<hssize_t>(n, 1)) * size);
    // Read and written in the file's own type: an exact copy, strings included.
    if (H5Aread(attr, type, buf.data()) < 0) {
      ctx->error = std::string("read attribute ") + name;
      return -1;
    }
    Handle out(H5Acreate2(ctx->dst, name, type, space, H5P_DEFAULT, H5P_DEFAULT));
    const bool ok = out.valid() && H5Awrite(out, type, buf.data()) >= 0;
    H5Dvlen_reclaim(type, space, H5P_DEFAULT, buf.data());  // frees variable-length parts, if any
    if (!ok) {
      ctx->error = std::string("write attribute ") + name;
      return -1;
    }
    return 0;
  } catch (const std::exception& e) {
    ctx->error = std::string("copy attribute ") + name + ": " + e.what();
    return -1;
  }
}

herr_t copy_link(hid_t src_root, const char* name, const H5L_info_t*, void* data) noexcept {
  auto* ctx = static_cast<CopyContext*>(data);
  if (H5Ocopy(src_root, name, ctx->dst, name, H5P_DEFAULT, H5P_DEFAULT) < 0) {
    try {
      ctx->error = std::string("copy /") + name;
    } catch (...) {
    }
    return -1;
  }
  return 0;
}
}  // namespace

void write_compact_copy(const std::string& src, const std::string& dst) {
  const std::string where = std::filesystem::path(dst).filename().string();
  Handle in(H5Fopen(src.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!in.valid()) fail(where + ": open " + src);
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  // The file format the writer uses (the newest this HDF5 knows), so readers open both alike.
  check_status(H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST),
               where + ": file format");
  // TRUNC: only a crashed finalize leaves this name behind (the writer lock keeps others out).
  Handle out(H5Fcreate(dst.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl));
  if (!out.valid()) fail(where + ": create");
  CopyContext ctx{out, {}};
  if (H5Aiterate2(in, H5_INDEX_NAME, H5_ITER_INC, nullptr, copy_attribute, &ctx) < 0)
    fail(where + ": " + (ctx.error.empty() ? "copy attributes" : ctx.error));
  if (H5Literate(in, H5_INDEX_NAME, H5_ITER_INC, nullptr, copy_link, &ctx) < 0)
    fail(where + ": " + (ctx.error.empty() ? "copy objects" : ctx.error));
  in.reset();
  if (!out.close()) fail(where + ": close");
}

}  // namespace omnidp::dataset::h5

namespace omnidp::dataset {
std::string take_hdf5_error_text() { return h5::take_error_text(); }
}  // namespace omnidp::dataset
