#pragma once
// The small HDF5 layer every module writes and reads its files with (layouts in
// docs/formats.md). RAII handles over the HDF5 C API; every failure becomes an
// InputError/OutputError naming the file and the object. HDF5's own error printing is
// switched off: the message we throw says what went wrong.
//
// Conventions: every dataset carries `units` and `long_name` string attributes; the root
// group carries `grainflow_kind`, `grainflow_format_version`, `grainflow_version`,
// `created` and `config` (the resolved TOML). Stage-by-stage files append to stacks that
// are extendible along their first dimension and flush after every stage, so a killed
// run leaves a file that opens and holds every finished stage.
//
// Threading: HDF5 (Debian's serial build) is not thread-safe; use one thread for I/O.

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace grainflow::h5 {

// Owns one hid_t and closes it with the right H5*close function.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& other) noexcept : id_(other.id_) { other.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();
  hid_t release() {  // gives up ownership without closing
    const hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

struct Meta {
  std::string units;      // "m/s", "px", "Pa", "-" for dimensionless
  std::string long_name;  // "horizontal velocity"
};

// The element types the layer writes and reads.
template <class T>
hid_t native_type();

class File {
 public:
  enum class Mode { read, read_write, create };
  File(const std::filesystem::path& path, Mode mode);
  File(File&&) noexcept = default;
  File& operator=(File&&) noexcept = default;
  ~File();

  hid_t id() const { return file_.get(); }
  const std::filesystem::path& path() const { return path_; }
  void flush();
  void close();
  // Makes the file `bytes` longer than what it holds now, before a stage of about that
  // size is written. A write that fails half-way (a full disk, a file-size limit) leaves
  // HDF5's metadata pointing past the end of the file, which then does not open at all;
  // a reservation that fails leaves the file as its last flush left it, with every
  // finished stage. OutputError naming the file; nothing to do for a device or pipe.
  // flush() cuts the unused rest off again.
  void reserve(std::uint64_t bytes);

  // Root attributes written by every grainflow file.
  void write_header(const std::string& kind, int format_version, const std::string& config_toml);

 private:
  std::filesystem::path path_;
  Handle file_;
  bool reserved_ = false;  // reserve() made the file longer than HDF5 has used of it
};

// Groups: created with all missing parents.
Handle create_group(hid_t loc, const std::string& path);
Handle open_group(hid_t loc, const std::string& path);
bool exists(hid_t loc, const std::string& path);

// Attributes (scalar or 1-D).
void write_attribute(hid_t obj, const std::string& name, const std::string& value);
void write_attribute(hid_t obj, const std::string& name, double value);
void write_attribute(hid_t obj, const std::string& name, std::int64_t value);
void write_attribute(hid_t obj, const std::string& name, const std::vector<double>& value);
bool has_attribute(hid_t obj, const std::string& name);
std::string read_string_attribute(hid_t obj, const std::string& name);
double read_real_attribute(hid_t obj, const std::string& name);
std::int64_t read_integer_attribute(hid_t obj, const std::string& name);
std::vector<double> read_reals_attribute(hid_t obj, const std::string& name);

// A whole dataset at once. `compress` applies deflate level 4 with shuffle (chunked).
template <class T>
void write_dataset(hid_t loc, const std::string& path, const T* data,
                   const std::vector<hsize_t>& dims, const Meta& meta, bool compress = false);

template <class T>
struct Array {
  std::vector<T> data;
  std::vector<hsize_t> dims;
  std::size_t size() const { return data.size(); }
};

template <class T>
Array<T> read_dataset(hid_t loc, const std::string& path);
// Reads entry `index` along the first dimension of a stack.
template <class T>
Array<T> read_stack_entry(hid_t loc, const std::string& path, hsize_t index);
std::vector<hsize_t> dataset_dims(hid_t loc, const std::string& path);
Meta read_meta(hid_t loc, const std::string& path);

// A dataset extendible along its first dimension: shape [n, frame_dims...], grown by
// one entry per append(). Chunks hold one entry; `compress` as for write_dataset.
template <class T>
class Stack {
 public:
  Stack(hid_t loc, const std::string& path, std::vector<hsize_t> frame_dims, const Meta& meta,
        bool compress = false);
  // Opens an existing stack for appending (resume).
  static Stack open(hid_t loc, const std::string& path);
  void append(const T* frame);
  // Shrinks the stack to n entries (resume after a kill left a partial entry).
  void truncate(hsize_t n);
  hsize_t size() const { return size_; }
  const std::vector<hsize_t>& frame_dims() const { return frame_dims_; }
  std::size_t frame_size() const;

 private:
  Stack() = default;
  Handle dataset_;
  std::vector<hsize_t> frame_dims_;
  hsize_t size_ = 0;
  std::string path_;
};

// One line per object: "path  dtype  [dims]  units  long_name", for `grainflow info`.
struct ObjectInfo {
  std::string path;
  bool is_group = false;
  std::string dtype;
  std::vector<hsize_t> dims;
  std::string units, long_name;
};
std::vector<ObjectInfo> list_objects(hid_t file);

// Opens a grainflow file for reading and checks its kind ("dic", "sph", ...): an
// InputError names the file and what it is instead. Returns the format version.
// With `newest_version` > 0 the file's format version must be 1 to newest_version (the
// layouts the reader knows); a file of a newer grainflow is an InputError naming both.
File open_grainflow_file(const std::filesystem::path& path, const std::string& expected_kind,
                         int* format_version = nullptr, int newest_version = 0);

// HDF5 (1.10 and later) locks a file for as long as it is open, exclusively for a writer,
// so a reader cannot open the file of a run that is still writing it, and a reader that
// holds a file open keeps a writer (--resume) out. With read locking off, files opened
// with Mode::read take no lock: a reader opens a running run's file and sees what its
// last flush left (every finished stage), and never blocks the writer. Process-wide,
// on by default; the Python module turns it off. Without H5Pset_file_locking (HDF5 before
// 1.10.7) turning it off is an InputError at the next open.
void set_read_file_locking(bool enabled);
bool read_file_locking();

// Switches HDF5's automatic error printing off (done once; harmless to repeat).
void silence_library_errors();

}  // namespace grainflow::h5
