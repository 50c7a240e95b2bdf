#include "omnidp/dataset/point_chunk_locator.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <mutex>
#include <vector>

#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/h5.hpp"
#include "omnidp/dataset/zstd_filter.hpp"

namespace omnidp::dataset {

namespace {

// The one raw read the driver records while a chunk is located.
struct Probe {
  int reads = 0;
  haddr_t addr = HADDR_UNDEF;
  size_t size = 0;
};

// A read-only POSIX driver (HDF5's virtual file layer, H5FDpublic.h): metadata read with
// pread; raw data recorded, not read, while `probe` is set.
struct ProbeFile {
  H5FD_t pub;  // first: HDF5 sees a ProbeFile* as an H5FD_t*
  int fd = -1;
  haddr_t eoa = 0, eof = 0;
  Probe* probe = nullptr;
};

ProbeFile* as_probe(const H5FD_t* f) {
  return reinterpret_cast<ProbeFile*>(const_cast<H5FD_t*>(f));
}

H5FD_t* probe_open(const char* name, unsigned flags, hid_t, haddr_t) {
  if (flags != H5F_ACC_RDONLY) return nullptr;  // read-only
  const int fd = ::open(name, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return nullptr;
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    return nullptr;
  }
  auto* f = new ProbeFile;
  std::memset(&f->pub, 0, sizeof(f->pub));
  f->fd = fd;
  f->eof = static_cast<haddr_t>(st.st_size);
  return &f->pub;
}

herr_t probe_close(H5FD_t* file) {
  ProbeFile* f = as_probe(file);
  const int rc = ::close(f->fd);
  delete f;
  return rc == 0 ? 0 : -1;
}

herr_t probe_query(const H5FD_t*, unsigned long* flags) {
  *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA;
  return 0;
}

haddr_t probe_get_eoa(const H5FD_t* file, H5FD_mem_t) { return as_probe(file)->eoa; }
herr_t probe_set_eoa(H5FD_t* file, H5FD_mem_t, haddr_t addr) {
  as_probe(file)->eoa = addr;
  return 0;
}
haddr_t probe_get_eof(const H5FD_t* file, H5FD_mem_t) { return as_probe(file)->eof; }

herr_t probe_read(H5FD_t* file, H5FD_mem_t type, hid_t, haddr_t addr, size_t size, void* buf) {
  ProbeFile* f = as_probe(file);
  if (type == H5FD_MEM_DRAW && f->probe) {
    ++f->probe->reads;
    f->probe->addr = addr;
    f->probe->size = size;
    return 0;
  }
  auto* out = static_cast<char*>(buf);
  while (size > 0) {
    const ssize_t n = ::pread(f->fd, out, size, static_cast<off_t>(addr));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return -1;
    if (n == 0) {  // past the end of the file: zeros, as HDF5's own POSIX driver gives
      std::memset(out, 0, size);
      return 0;
    }
    out += n;
    addr += static_cast<haddr_t>(n);
    size -= static_cast<size_t>(n);
  }
  return 0;
}

// Hands the locator its ProbeFile (H5Fget_vfd_handle).
herr_t probe_get_handle(H5FD_t* file, hid_t, void** handle) {
  *handle = as_probe(file);
  return 0;
}

herr_t probe_write(H5FD_t*, H5FD_mem_t, hid_t, haddr_t, size_t, const void*) {
  return -1;  // read-only
}

H5FD_class_t make_class() {
  H5FD_class_t c;
  std::memset(&c, 0, sizeof(c));
  c.name = "omnidp_chunk_probe";
  c.maxaddr = static_cast<haddr_t>((uint64_t{1} << 63) - 1);
  c.fc_degree = H5F_CLOSE_WEAK;
  c.open = probe_open;
  c.close = probe_close;
  c.query = probe_query;
  c.get_eoa = probe_get_eoa;
  c.set_eoa = probe_set_eoa;
  c.get_eof = probe_get_eof;
  c.get_handle = probe_get_handle;
  c.read = probe_read;
  c.write = probe_write;
  const H5FD_mem_t map[H5FD_MEM_NTYPES] = H5FD_FLMAP_DICHOTOMY;
  std::memcpy(c.fl_map, map, sizeof(map));
  return c;
}

hid_t probe_driver() {
  static const H5FD_class_t cls = make_class();
  static std::once_flag once;
  static hid_t id = H5I_INVALID_HID;
  std::call_once(once, [] { id = H5FDregister(&cls); });
  return id;
}

}  // namespace

struct PointChunkLocator::Impl {
  std::string label;
  h5::Handle file, points;
  ProbeFile* driver_file = nullptr;
  std::vector<uint8_t> scratch;  // H5Dread_chunk's buffer: never written while probing
};

PointChunkLocator::PointChunkLocator(const std::filesystem::path& path)
    : impl_(std::make_unique<Impl>()) {
  impl_->label = path.filename().string();
  register_zstd_filter();
  h5::quiet_errors();
  const hid_t driver = probe_driver();
  if (driver < 0) throw EpisodeError(impl_->label + ": cannot register the chunk probe driver");
  h5::Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (fapl < 0 || H5Pset_driver(fapl, driver, nullptr) < 0)
    throw EpisodeError(impl_->label + ": chunk probe: file access list");
  impl_->file = h5::Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl));
  if (impl_->file < 0) throw EpisodeError(path.string() + ": cannot open (chunk probe)");
  void* handle = nullptr;
  if (H5Fget_vfd_handle(impl_->file, H5P_DEFAULT, &handle) < 0 || !handle)
    throw EpisodeError(impl_->label + ": chunk probe: no file handle");
  impl_->driver_file = static_cast<ProbeFile*>(handle);
  impl_->points = h5::Handle(H5Dopen2(impl_->file, path::kPointCloud, H5P_DEFAULT));
  if (impl_->points < 0)
    throw FormatError(impl_->label + ": " + std::string(path::kPointCloud) + " is missing");
}

PointChunkLocator::~PointChunkLocator() = default;

PointChunkLocation PointChunkLocator::locate(int64_t k) {
  const std::string where =
      impl_->label + ": " + path::kPointCloud + " frame " + std::to_string(k) + ": ";
  const hsize_t offset[3] = {static_cast<hsize_t>(k), 0, 0};
  hsize_t size = 0;
  if (k < 0 || H5Dget_chunk_storage_size(impl_->points, offset, &size) < 0 || size == 0)
    throw FormatError(where + "chunk missing");
  impl_->scratch.resize(size);
  Probe probe;
  unsigned mask = 0;
  impl_->driver_file->probe = &probe;
  const herr_t rc = H5Dread_chunk(impl_->points, H5P_DEFAULT, offset, &mask, impl_->scratch.data());
  impl_->driver_file->probe = nullptr;
  if (rc < 0) throw FormatError(where + "direct chunk read failed");
  if (probe.reads != 1 || probe.addr == HADDR_UNDEF)
    throw FormatError(where + "HDF5 read the chunk in " + std::to_string(probe.reads) +
                      " raw reads, not one");
  if (probe.size != size)
    throw FormatError(where + "HDF5 read " + std::to_string(probe.size) + " bytes of a " +
                      std::to_string(size) + "-byte chunk");
  return {static_cast<uint64_t>(probe.addr), static_cast<uint64_t>(size), mask};
}

}  // namespace omnidp::dataset
