#include "grainflow/common/h5.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <exception>
#include <limits>
#include <mutex>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/version.h"

namespace fs = std::filesystem;

namespace grainflow::h5 {
namespace {

// The most specific message on HDF5's error stack ("unable to open file", ...).
std::string library_message() {
  std::string message;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned, const H5E_error2_t* error, void* data) -> herr_t {
        // The most specific entry, unless a later one carries the system's reason (a
        // failed write while the library cleans up after the first failure).
        auto* out = static_cast<std::string*>(data);
        const bool reason = error->desc && std::strstr(error->desc, "error message = '");
        if (error->desc && (out->empty() || (reason && out->find("error message = '") ==
                                                           std::string::npos)))
          *out = error->desc;
        return 0;
      },
      &message);
  H5Eclear2(H5E_DEFAULT);
  // The file driver's entries carry the system's reason among call details spanning
  // several lines ("file write failed: time = ..., error message = 'No space left on
  // device', buf = ..."): keep the reason, on one line.
  const std::string marker = "error message = '";
  if (const auto at = message.find(marker); at != std::string::npos) {
    const auto begin = at + marker.size();
    const auto end = message.find('\'', begin);
    message = message.substr(0, message.find(':')) + ": " + message.substr(begin, end - begin);
  }
  for (char& c : message) {
    if (c == '\n' || c == '\r')
      c = ' ';
  }
  return message.empty() ? "HDF5 error" : message;
}

[[noreturn]] void fail_write(const std::string& what) {
  throw OutputError(what + " (" + library_message() + ")");
}
[[noreturn]] void fail_read(const std::string& what) {
  throw InputError(what + " (" + library_message() + ")");
}

std::string file_name_of(hid_t obj) {
  const ssize_t n = H5Fget_name(obj, nullptr, 0);
  if (n <= 0)
    return "?";
  std::string name(static_cast<std::size_t>(n), '\0');
  H5Fget_name(obj, name.data(), name.size() + 1);
  return name;
}

std::string where(hid_t loc, const std::string& path) {
  return file_name_of(loc) + ":" + path;
}

// A corrupt dataspace can claim any extent, and a reader sizes its buffer from it. The
// values must come from the file, so a dataset holds at most its storage (never more
// than the file) expanded by deflate's best ratio, 1032:1; a claim beyond that is refused
// before anything is allocated. Small datasets are always allowed (unwritten ones read
// as fill values).
constexpr hsize_t kMaxInflation = 1032;
constexpr hsize_t kAlwaysAllowedBytes = 64 * 1024;

hsize_t file_size_of(hid_t obj) {
  Handle file(H5Iget_file_id(obj));
  hsize_t size = 0;
  if (!file.valid() || H5Fget_filesize(file.get(), &size) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return 0;
  }
  return size;
}

// The number of values of a dataspace of `dims`; an InputError when it overflows.
hsize_t element_count(const std::vector<hsize_t>& dims, const std::string& what) {
  hsize_t total = 1;
  for (const hsize_t d : dims) {
    if (d != 0 && total > std::numeric_limits<hsize_t>::max() / d)
      throw InputError(what + ": dataset dimensions overflow");
    total *= d;
  }
  return total;
}

void check_dataset_size(hid_t dataset, hsize_t count, const std::string& what) {
  Handle type(H5Dget_type(dataset));
  const hsize_t value_bytes = std::max<hsize_t>(1, H5Tget_size(type.get()));
  const hsize_t stored = std::min(H5Dget_storage_size(dataset), file_size_of(dataset));
  H5Eclear2(H5E_DEFAULT);
  const hsize_t most = std::numeric_limits<hsize_t>::max();
  const hsize_t limit = stored > (most - kAlwaysAllowedBytes) / kMaxInflation
                            ? most
                            : stored * kMaxInflation + kAlwaysAllowedBytes;
  if (count > limit / value_bytes) {
    throw InputError(what + ": the dataset claims " + std::to_string(count) +
                     " values, more than the file can hold (corrupt file)");
  }
}

void write_meta(hid_t dataset, const Meta& meta) {
  write_attribute(dataset, "units", meta.units.empty() ? std::string("-") : meta.units);
  if (!meta.long_name.empty())
    write_attribute(dataset, "long_name", meta.long_name);
}

// Creates missing parent groups of `path` so that datasets can be written by full path.
Handle link_creation_properties() {
  Handle plist(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(plist.get(), 1);
  return plist;
}

Handle dataset_creation_properties(const std::vector<hsize_t>& chunk, bool compress) {
  Handle plist(H5Pcreate(H5P_DATASET_CREATE));
  if (!chunk.empty()) {
    H5Pset_chunk(plist.get(), static_cast<int>(chunk.size()), chunk.data());
    if (compress) {
      H5Pset_shuffle(plist.get());
      H5Pset_deflate(plist.get(), 4);
    }
  }
  return plist;
}

std::string iso_time_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

std::string dtype_name(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  switch (cls) {
    case H5T_FLOAT:
      return size == 4 ? "float32" : "float64";
    case H5T_INTEGER: {
      const bool is_signed = H5Tget_sign(type) == H5T_SGN_2;
      return std::string(is_signed ? "int" : "uint") + std::to_string(size * 8);
    }
    case H5T_STRING:
      return "string";
    default:
      return "other";
  }
}

}  // namespace

void silence_library_errors() {
  static std::once_flag once;
  std::call_once(once, [] {
    // No clean-up at exit: HDF5's would try again to close a file whose close failed (a
    // full disk) and crash in H5F__close_cb. Every file is closed by its Handle.
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    reset();
    id_ = other.id_;
    other.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::reset() {
  if (id_ < 0)
    return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE:
      H5Fclose(id_);
      break;
    case H5I_GROUP:
      H5Gclose(id_);
      break;
    case H5I_DATASET:
      H5Dclose(id_);
      break;
    case H5I_DATASPACE:
      H5Sclose(id_);
      break;
    case H5I_DATATYPE:
      H5Tclose(id_);
      break;
    case H5I_ATTR:
      H5Aclose(id_);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id_);
      break;
    default:
      break;
  }
  id_ = H5I_INVALID_HID;
}

template <>
hid_t native_type<float>() {
  return H5T_NATIVE_FLOAT;
}
template <>
hid_t native_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
hid_t native_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
hid_t native_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
hid_t native_type<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}
template <>
hid_t native_type<std::uint16_t>() {
  return H5T_NATIVE_UINT16;
}

namespace {

// What keeps a file that is killed between two flushes as the earlier flush left it.
// HDF5 writes metadata at two moments of its own: when its cache evicts a dirty entry to
// make room, and when space it freed (a group's name heap or an object header that grew
// and moved) is handed out again, to raw data written at once over metadata the last
// flushed state still points to. A SIGKILL in a stage's write then left a file whose
// groups do not list (one kill in 60 in a column collapse with a snapshot every 20
// steps). So: every allocation at the end of the file and freed space never reused (a
// few hundred bytes per moved heap), and no evictions: what changed in objects that
// existed before the stage (the stacks, the groups that gain a member) waits in memory
// for flush(). An object closed is written and dropped from the cache at once
// (evict-on-close), which keeps the cache small over thousands of stages and is safe:
// nothing on disk points to a new object before the flush writes its parent.
Handle crash_safe_access() {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5AC_cache_config_t c{};
  c.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  if (H5Pget_mdc_config(fapl.get(), &c) < 0)
    throw OutputError("cannot read the HDF5 metadata cache configuration");
  c.evictions_enabled = false;
  c.incr_mode = H5C_incr__off;  // HDF5 requires the automatic resizing off without evictions
  c.flash_incr_mode = H5C_flash_incr__off;
  c.decr_mode = H5C_decr__off;
  if (H5Pset_mdc_config(fapl.get(), &c) < 0 || H5Pset_evict_on_close(fapl.get(), 1) < 0)
    throw OutputError("cannot configure the HDF5 metadata cache");
  return fapl;
}

Handle crash_safe_creation() {
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE));
  if (H5Pset_file_space_strategy(fcpl.get(), H5F_FSPACE_STRATEGY_NONE, 0, 1) < 0)
    throw OutputError("cannot configure the HDF5 file space strategy");
  return fcpl;
}

bool read_locking = true;

// The access properties of a file opened for reading: the default ones, or without the
// file lock (set_read_file_locking).
Handle read_access(const fs::path& path) {
  if (read_locking)
    return Handle();
#if H5_VERSION_GE(1, 10, 7)
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (!fapl.valid() || H5Pset_file_locking(fapl.get(), false, true) < 0)
    throw InputError(path.string() + ": cannot switch HDF5 file locking off");
  return fapl;
#else
  throw InputError(path.string() + ": this HDF5 (" H5_VERS_INFO
                                   ") cannot open a file without locking it (needs 1.10.7)");
#endif
}

}  // namespace

void set_read_file_locking(bool enabled) {
  read_locking = enabled;
}
bool read_file_locking() {
  return read_locking;
}

File::File(const fs::path& path, Mode mode) : path_(path) {
  silence_library_errors();
  hid_t id = H5I_INVALID_HID;
  if (mode == Mode::create) {
    check_output_folder(path);  // makes a missing folder, names an unwritable one
    // Named, not temporaries: closing a property list clears the error stack that
    // fail_write reads.
    const Handle fcpl = crash_safe_creation(), fapl = crash_safe_access();
    id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get());
    if (id < 0)
      fail_write("cannot create HDF5 file '" + path.string() + "'");
  } else {
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (status.type() == fs::file_type::not_found)
      throw InputError(path.string() + ": file not found");
    if (ec)
      throw InputError(path.string() + ": " + ec.message());
    // HDF5 would block on a FIFO, waiting for a writer, before it could say "not HDF5".
    if (!fs::is_regular_file(status) && !fs::is_directory(status))
      throw InputError(path.string() + ": not a regular file, not an HDF5 file");
    if (H5Fis_hdf5(path.c_str()) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      throw InputError(path.string() + ": not an HDF5 file");
    }
    const Handle fapl = mode == Mode::read ? read_access(path) : crash_safe_access();
    id = H5Fopen(path.c_str(), mode == Mode::read ? H5F_ACC_RDONLY : H5F_ACC_RDWR,
                 fapl.valid() ? fapl.get() : H5P_DEFAULT);
    if (id < 0)
      fail_read("cannot open HDF5 file '" + path.string() + "'");
  }
  file_ = Handle(id);
}

File::~File() {
  if (file_.valid())
    H5Fflush(file_.get(), H5F_SCOPE_GLOBAL);
}

namespace {

// The descriptor of a file opened with HDF5's default (sec2) driver, and what it holds;
// false for another driver or anything but a regular file.
bool regular_descriptor(hid_t file, int& fd, struct stat& st, haddr_t& end) {
  void* handle = nullptr;
  if (H5Fget_vfd_handle(file, H5P_DEFAULT, &handle) < 0 || handle == nullptr) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  fd = *static_cast<int*>(handle);
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))
    return false;
  end = HADDR_UNDEF;
  if (H5Fget_eoa(file, &end) < 0 || end == HADDR_UNDEF) {
    H5Eclear2(H5E_DEFAULT);
    end = static_cast<haddr_t>(st.st_size);
  }
  return true;
}

}  // namespace

void File::flush() {
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) {
    fail_write("cannot write to '" + path_.string() + "'");
  }
  if (!reserved_)
    return;
  // What reserve() added and the stage did not use: HDF5 cuts a file back to its end only
  // where it wrote past it, so the rest would stay as zeros after the last stage.
  reserved_ = false;
  int fd = -1;
  struct stat st {};
  haddr_t end = HADDR_UNDEF;
  if (regular_descriptor(file_.get(), fd, st, end) && static_cast<off_t>(end) < st.st_size &&
      ::ftruncate(fd, static_cast<off_t>(end)) != 0) {
    fail_write("cannot write to '" + path_.string() + "'");
  }
}

void File::reserve(std::uint64_t bytes) {
  int fd = -1;
  struct stat st {};
  haddr_t end = HADDR_UNDEF;
  if (!regular_descriptor(file_.get(), fd, st, end))
    return;  // a device, a pipe, another driver: nothing to reserve
  const auto wanted = static_cast<off_t>(end + bytes);
  if (wanted <= st.st_size)
    return;
  reserved_ = true;
  const int error = ::posix_fallocate(fd, st.st_size, wanted - st.st_size);
  if (error != 0) {
    // Back to the length HDF5 knows, so that the file opens as the last flush left it.
    if (::ftruncate(fd, st.st_size) != 0) {
      // Nothing more to do: the size was not changed if the reservation failed outright.
    }
    throw OutputError("cannot write to '" + path_.string() + "' (" + std::strerror(error) +
                      " when making room for " + std::to_string(bytes) +
                      " bytes); it keeps what was written before");
  }
}

void File::close() {
  if (!file_.valid())
    return;
  flush();
  if (H5Fclose(file_.release()) < 0)
    fail_write("cannot close '" + path_.string() + "'");
}

void File::write_header(const std::string& kind, int format_version,
                        const std::string& config_toml) {
  write_attribute(id(), "grainflow_kind", kind);
  write_attribute(id(), "grainflow_format_version", static_cast<std::int64_t>(format_version));
  write_attribute(id(), "grainflow_version", std::string(version_string));
  write_attribute(id(), "created", iso_time_now());
  write_attribute(id(), "config", config_toml);
}

Handle create_group(hid_t loc, const std::string& path) {
  if (exists(loc, path))
    return open_group(loc, path);
  Handle lcpl = link_creation_properties();
  hid_t id = H5Gcreate2(loc, path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0)
    fail_write("cannot create group " + where(loc, path));
  return Handle(id);
}

Handle open_group(hid_t loc, const std::string& path) {
  hid_t id = H5Gopen2(loc, path.c_str(), H5P_DEFAULT);
  if (id < 0)
    fail_read("no group " + where(loc, path));
  return Handle(id);
}

bool exists(hid_t loc, const std::string& path) {
  // Check each component, since H5Lexists fails on a missing intermediate.
  std::size_t start = path.front() == '/' ? 1 : 0;
  while (start <= path.size()) {
    const auto slash = path.find('/', start);
    const std::string prefix = path.substr(0, slash);
    if (!prefix.empty() && prefix != "/" && H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    if (slash == std::string::npos)
      break;
    start = slash + 1;
  }
  return true;
}

namespace {
Handle replace_attribute(hid_t obj, const std::string& name, hid_t type, hid_t space) {
  if (H5Aexists(obj, name.c_str()) > 0)
    H5Adelete(obj, name.c_str());
  hid_t id = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0)
    fail_write("cannot write attribute '" + name + "' in " + file_name_of(obj));
  return Handle(id);
}
}  // namespace

void write_attribute(hid_t obj, const std::string& name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), std::max<std::size_t>(1, value.size()));
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR));
  Handle attr = replace_attribute(obj, name, type.get(), space.get());
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  if (H5Awrite(attr.get(), type.get(), padded.data()) < 0)
    fail_write("cannot write attribute '" + name + "' in " + file_name_of(obj));
}

void write_attribute(hid_t obj, const std::string& name, double value) {
  Handle space(H5Screate(H5S_SCALAR));
  Handle attr = replace_attribute(obj, name, H5T_NATIVE_DOUBLE, space.get());
  if (H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, &value) < 0)
    fail_write("cannot write attribute '" + name + "' in " + file_name_of(obj));
}

void write_attribute(hid_t obj, const std::string& name, std::int64_t value) {
  Handle space(H5Screate(H5S_SCALAR));
  Handle attr = replace_attribute(obj, name, H5T_NATIVE_INT64, space.get());
  if (H5Awrite(attr.get(), H5T_NATIVE_INT64, &value) < 0)
    fail_write("cannot write attribute '" + name + "' in " + file_name_of(obj));
}

void write_attribute(hid_t obj, const std::string& name, const std::vector<double>& value) {
  const hsize_t n = value.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  Handle attr = replace_attribute(obj, name, H5T_NATIVE_DOUBLE, space.get());
  if (H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, value.data()) < 0) {
    fail_write("cannot write attribute '" + name + "' in " + file_name_of(obj));
  }
}

bool has_attribute(hid_t obj, const std::string& name) {
  const htri_t r = H5Aexists(obj, name.c_str());
  H5Eclear2(H5E_DEFAULT);
  return r > 0;
}

namespace {
Handle open_attribute(hid_t obj, const std::string& name) {
  hid_t id = H5Aopen(obj, name.c_str(), H5P_DEFAULT);
  if (id < 0)
    fail_read(file_name_of(obj) + ": missing attribute '" + name + "'");
  return Handle(id);
}

// An attribute read into one value: any other number of values would overrun it.
Handle open_single_attribute(hid_t obj, const std::string& name) {
  Handle attr = open_attribute(obj, name);
  Handle space(H5Aget_space(attr.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n != 1) {
    H5Eclear2(H5E_DEFAULT);
    throw InputError(file_name_of(obj) + ": attribute '" + name + "' holds " + std::to_string(n) +
                     " values, expected one");
  }
  return attr;
}
}  // namespace

std::string read_string_attribute(hid_t obj, const std::string& name) {
  Handle attr = open_single_attribute(obj, name);
  Handle type(H5Aget_type(attr.get()));
  if (H5Tget_class(type.get()) != H5T_STRING) {
    throw InputError(file_name_of(obj) + ": attribute '" + name + "' is not a string");
  }
  if (H5Tis_variable_str(type.get()) > 0) {
    char* text = nullptr;
    Handle memtype(H5Tcopy(H5T_C_S1));
    H5Tset_size(memtype.get(), H5T_VARIABLE);
    if (H5Aread(attr.get(), memtype.get(), &text) < 0)
      fail_read(file_name_of(obj) + ": cannot read attribute '" + name + "'");
    std::string out = text ? text : "";
    H5free_memory(text);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::string out(size, '\0');
  if (H5Aread(attr.get(), type.get(), out.data()) < 0)
    fail_read(file_name_of(obj) + ": cannot read attribute '" + name + "'");
  out.resize(std::strlen(out.c_str()));
  return out;
}

double read_real_attribute(hid_t obj, const std::string& name) {
  Handle attr = open_single_attribute(obj, name);
  double value = 0;
  if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &value) < 0)
    fail_read(file_name_of(obj) + ": cannot read attribute '" + name + "'");
  return value;
}

std::int64_t read_integer_attribute(hid_t obj, const std::string& name) {
  Handle attr = open_single_attribute(obj, name);
  std::int64_t value = 0;
  if (H5Aread(attr.get(), H5T_NATIVE_INT64, &value) < 0)
    fail_read(file_name_of(obj) + ": cannot read attribute '" + name + "'");
  return value;
}

std::vector<double> read_reals_attribute(hid_t obj, const std::string& name) {
  Handle attr = open_attribute(obj, name);
  Handle space(H5Aget_space(attr.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<double> out(static_cast<std::size_t>(std::max<hssize_t>(0, n)));
  if (!out.empty() && H5Aread(attr.get(), H5T_NATIVE_DOUBLE, out.data()) < 0) {
    fail_read(file_name_of(obj) + ": cannot read attribute '" + name + "'");
  }
  return out;
}

template <class T>
void write_dataset(hid_t loc, const std::string& path, const T* data,
                   const std::vector<hsize_t>& dims, const Meta& meta, bool compress) {
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  std::vector<hsize_t> chunk;
  hsize_t total = 1;
  for (const hsize_t d : dims)
    total *= d;
  if (compress && total > 0) {
    // Chunks of whole trailing rows, about 256 KiB, so that reading a frame is one chunk.
    chunk = dims;
    std::size_t bytes = sizeof(T);
    for (std::size_t i = 1; i < chunk.size(); ++i)
      bytes *= chunk[i];
    chunk[0] = std::max<hsize_t>(
        1, std::min<hsize_t>(dims[0], (256 * 1024) / std::max<std::size_t>(1, bytes)));
  }
  Handle dcpl = dataset_creation_properties(chunk, compress);
  Handle lcpl = link_creation_properties();
  if (exists(loc, path))
    H5Ldelete(loc, path.c_str(), H5P_DEFAULT);
  Handle dataset(H5Dcreate2(loc, path.c_str(), native_type<T>(), space.get(), lcpl.get(),
                            dcpl.get(), H5P_DEFAULT));
  if (!dataset.valid())
    fail_write("cannot create dataset " + where(loc, path));
  if (total > 0 &&
      H5Dwrite(dataset.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    fail_write("cannot write dataset " + where(loc, path));
  }
  write_meta(dataset.get(), meta);
}

std::vector<hsize_t> dataset_dims(hid_t loc, const std::string& path) {
  if (!exists(loc, path))
    throw InputError(where(loc, path) + ": no such dataset");
  Handle dataset(H5Dopen2(loc, path.c_str(), H5P_DEFAULT));
  if (!dataset.valid())
    fail_read("cannot open dataset " + where(loc, path));
  Handle space(H5Dget_space(dataset.get()));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(0, rank)));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

template <class T>
Array<T> read_dataset(hid_t loc, const std::string& path) {
  Array<T> out;
  out.dims = dataset_dims(loc, path);
  Handle dataset(H5Dopen2(loc, path.c_str(), H5P_DEFAULT));
  if (!dataset.valid())
    fail_read("cannot open dataset " + where(loc, path));
  const hsize_t total = element_count(out.dims, where(loc, path));
  check_dataset_size(dataset.get(), total, where(loc, path));
  out.data.resize(total);
  if (total > 0 && H5Dread(dataset.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                           out.data.data()) < 0) {
    fail_read("cannot read dataset " + where(loc, path));
  }
  return out;
}

template <class T>
Array<T> read_stack_entry(hid_t loc, const std::string& path, hsize_t index) {
  const std::vector<hsize_t> dims = dataset_dims(loc, path);
  if (dims.empty() || index >= dims[0]) {
    throw InputError(where(loc, path) + ": entry " + std::to_string(index) + " out of range (" +
                     std::to_string(dims.empty() ? 0 : dims[0]) + " entries)");
  }
  Handle dataset(H5Dopen2(loc, path.c_str(), H5P_DEFAULT));
  Handle file_space(H5Dget_space(dataset.get()));
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = index;
  count[0] = 1;
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                      nullptr);
  Array<T> out;
  out.dims.assign(dims.begin() + 1, dims.end());
  const hsize_t total = element_count(out.dims, where(loc, path));
  check_dataset_size(dataset.get(), total, where(loc, path));
  out.data.resize(total);
  Handle mem_space(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
  if (H5Dread(dataset.get(), native_type<T>(), mem_space.get(), file_space.get(), H5P_DEFAULT,
              out.data.data()) < 0) {
    fail_read("cannot read " + where(loc, path) + " entry " + std::to_string(index));
  }
  return out;
}

Meta read_meta(hid_t loc, const std::string& path) {
  Handle dataset(H5Dopen2(loc, path.c_str(), H5P_DEFAULT));
  if (!dataset.valid())
    fail_read("cannot open dataset " + where(loc, path));
  Meta meta;
  if (has_attribute(dataset.get(), "units"))
    meta.units = read_string_attribute(dataset.get(), "units");
  if (has_attribute(dataset.get(), "long_name")) {
    meta.long_name = read_string_attribute(dataset.get(), "long_name");
  }
  return meta;
}

template <class T>
Stack<T>::Stack(hid_t loc, const std::string& path, std::vector<hsize_t> frame_dims,
                const Meta& meta, bool compress)
    : frame_dims_(std::move(frame_dims)), path_(path) {
  std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk{1};
  for (const hsize_t d : frame_dims_) {
    dims.push_back(d);
    max_dims.push_back(d);
    chunk.push_back(std::max<hsize_t>(1, d));
  }
  // Small entries (a time value, a few numbers) would make one chunk per entry wasteful.
  if (frame_size() * sizeof(T) < 4096)
    chunk[0] = std::max<hsize_t>(1, 4096 / (frame_size() * sizeof(T)));
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()));
  Handle dcpl = dataset_creation_properties(chunk, compress);
  Handle lcpl = link_creation_properties();
  dataset_ = Handle(H5Dcreate2(loc, path.c_str(), native_type<T>(), space.get(), lcpl.get(),
                               dcpl.get(), H5P_DEFAULT));
  if (!dataset_.valid())
    fail_write("cannot create dataset " + where(loc, path));
  write_meta(dataset_.get(), meta);
}

template <class T>
Stack<T> Stack<T>::open(hid_t loc, const std::string& path) {
  Stack stack;
  stack.path_ = path;
  const std::vector<hsize_t> dims = dataset_dims(loc, path);
  if (dims.empty())
    throw InputError(where(loc, path) + ": not a stack");
  stack.size_ = dims[0];
  stack.frame_dims_.assign(dims.begin() + 1, dims.end());
  stack.dataset_ = Handle(H5Dopen2(loc, path.c_str(), H5P_DEFAULT));
  if (!stack.dataset_.valid())
    fail_read("cannot open dataset " + where(loc, path));
  return stack;
}

template <class T>
std::size_t Stack<T>::frame_size() const {
  std::size_t n = 1;
  for (const hsize_t d : frame_dims_)
    n *= d;
  return n;
}

template <class T>
void Stack<T>::append(const T* frame) {
  std::vector<hsize_t> dims{size_ + 1};
  dims.insert(dims.end(), frame_dims_.begin(), frame_dims_.end());
  if (H5Dset_extent(dataset_.get(), dims.data()) < 0)
    fail_write("cannot extend dataset " + path_);
  Handle file_space(H5Dget_space(dataset_.get()));
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = size_;
  count[0] = 1;
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                      nullptr);
  Handle mem_space(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
  if (H5Dwrite(dataset_.get(), native_type<T>(), mem_space.get(), file_space.get(), H5P_DEFAULT,
               frame) < 0) {
    fail_write("cannot write dataset " + path_);
  }
  ++size_;
}

template <class T>
void Stack<T>::truncate(hsize_t n) {
  if (n >= size_)
    return;
  std::vector<hsize_t> dims{n};
  dims.insert(dims.end(), frame_dims_.begin(), frame_dims_.end());
  if (H5Dset_extent(dataset_.get(), dims.data()) < 0)
    fail_write("cannot shrink dataset " + path_);
  size_ = n;
}

std::vector<ObjectInfo> list_objects(hid_t file) {
  // The visitor runs inside HDF5's C code: an exception must not unwind through it (that
  // would skip HDF5's own clean-up and leave its state broken), so it is kept and
  // rethrown once the visit has returned.
  struct Visit {
    std::vector<ObjectInfo> list;
    std::exception_ptr error;
  } visit;
  const herr_t status = H5Ovisit2(
      file, H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t obj, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        auto* state = static_cast<Visit*>(data);
        try {
          if (std::strcmp(name, ".") == 0)
            return 0;
          ObjectInfo item;
          item.path = std::string("/") + name;
          if (info->type == H5O_TYPE_GROUP) {
            item.is_group = true;
          } else if (info->type == H5O_TYPE_DATASET) {
            Handle dataset(H5Dopen2(obj, name, H5P_DEFAULT));
            Handle type(H5Dget_type(dataset.get()));
            item.dtype = dtype_name(type.get());
            Handle space(H5Dget_space(dataset.get()));
            const int rank = H5Sget_simple_extent_ndims(space.get());
            item.dims.resize(static_cast<std::size_t>(std::max(0, rank)));
            H5Sget_simple_extent_dims(space.get(), item.dims.data(), nullptr);
            if (has_attribute(dataset.get(), "units")) {
              item.units = read_string_attribute(dataset.get(), "units");
            }
            if (has_attribute(dataset.get(), "long_name")) {
              item.long_name = read_string_attribute(dataset.get(), "long_name");
            }
          } else {
            return 0;
          }
          state->list.push_back(std::move(item));
        } catch (...) {
          state->error = std::current_exception();
          return -1;
        }
        return 0;
      },
      &visit, H5O_INFO_BASIC);
  if (visit.error) {
    H5Eclear2(H5E_DEFAULT);
    std::rethrow_exception(visit.error);
  }
  if (status < 0)
    fail_read("cannot list the objects of " + file_name_of(file));
  return std::move(visit.list);
}

File open_grainflow_file(const fs::path& path, const std::string& expected_kind,
                         int* format_version, int newest_version) {
  File file(path, File::Mode::read);
  if (!has_attribute(file.id(), "grainflow_kind")) {
    throw InputError(path.string() + ": not a grainflow file (no grainflow_kind attribute)");
  }
  const std::string kind = read_string_attribute(file.id(), "grainflow_kind");
  if (!expected_kind.empty() && kind != expected_kind) {
    throw InputError(path.string() + ": is a '" + kind + "' file, expected a '" + expected_kind +
                     "' file");
  }
  if (format_version || newest_version > 0) {
    const std::int64_t version = read_integer_attribute(file.id(), "grainflow_format_version");
    if (newest_version > 0 && (version < 1 || version > newest_version)) {
      throw InputError(path.string() + ": format version " + std::to_string(version) + " of a '" +
                       kind + "' file; this grainflow (" + version_string +
                       ") reads versions 1 to " + std::to_string(newest_version));
    }
    if (format_version)
      *format_version = static_cast<int>(version);
  }
  return file;
}

#define GRAINFLOW_H5_INSTANTIATE(T)                                                                \
  template void write_dataset<T>(hid_t, const std::string&, const T*, const std::vector<hsize_t>&, \
                                 const Meta&, bool);                                               \
  template Array<T> read_dataset<T>(hid_t, const std::string&);                                    \
  template Array<T> read_stack_entry<T>(hid_t, const std::string&, hsize_t);                       \
  template class Stack<T>;

GRAINFLOW_H5_INSTANTIATE(float)
GRAINFLOW_H5_INSTANTIATE(double)
GRAINFLOW_H5_INSTANTIATE(std::int32_t)
GRAINFLOW_H5_INSTANTIATE(std::int64_t)
GRAINFLOW_H5_INSTANTIATE(std::uint8_t)
GRAINFLOW_H5_INSTANTIATE(std::uint16_t)
#undef GRAINFLOW_H5_INSTANTIATE

}  // namespace grainflow::h5
