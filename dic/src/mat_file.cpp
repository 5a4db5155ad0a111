#include "mat_file.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "grainflow/common/error.h"

namespace grainflow::dic::mat {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw OutputError("cannot write '" + path.string() + "': " + what);
}

// MATLAB's own attributes are fixed-length ASCII strings of their exact length.
void write_ascii_attribute(const std::filesystem::path& path, hid_t obj, const char* name,
                           const std::string& value) {
  h5::Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), value.size());
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  H5Tset_cset(type.get(), H5T_CSET_ASCII);
  h5::Handle space(H5Screate(H5S_SCALAR));
  h5::Handle attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || H5Awrite(attr.get(), type.get(), value.data()) < 0)
    fail(path, std::string("attribute ") + name);
}

void write_int32_attribute(const std::filesystem::path& path, hid_t obj, const char* name,
                           std::int32_t value) {
  h5::Handle space(H5Screate(H5S_SCALAR));
  h5::Handle attr(H5Acreate2(obj, name, H5T_STD_I32LE, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || H5Awrite(attr.get(), H5T_NATIVE_INT32, &value) < 0)
    fail(path, std::string("attribute ") + name);
}

// HDF5 dims are MATLAB's size reversed (see the header).
std::vector<hsize_t> hdf5_dims(std::vector<hsize_t> size) {
  return {size.rbegin(), size.rend()};
}

void write_array(const std::filesystem::path& path, hid_t loc, const std::string& name,
                 const void* data, std::size_t count, const std::vector<hsize_t>& size,
                 hid_t file_type, hid_t memory_type, const char* matlab_class) {
  std::size_t expected = 1;
  for (const hsize_t d : size)
    expected *= d;
  if (expected != count || count == 0)
    throw std::logic_error("mat: " + name + " holds " + std::to_string(count) + " values for " +
                           std::to_string(expected));
  const std::vector<hsize_t> dims = hdf5_dims(size);
  h5::Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  h5::Handle dataset(
      H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!dataset.valid() ||
      H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    fail(path, "variable " + name);
  }
  write_ascii_attribute(path, dataset.get(), "MATLAB_class", matlab_class);
}

void write_char_dataset(const std::filesystem::path& path, hid_t loc, const std::string& name,
                        const std::string& text) {
  // One code unit per byte: exact for ASCII; other bytes of a UTF-8 path read as Latin-1.
  std::vector<std::uint16_t> units;
  for (const char c : text)
    units.push_back(static_cast<unsigned char>(c));
  const std::vector<hsize_t> size{1, units.size()};
  write_array(path, loc, name, units.data(), units.size(), size, H5T_STD_U16LE, H5T_NATIVE_UINT16,
              "char");
  h5::Handle dataset(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  write_int32_attribute(path, dataset.get(), "MATLAB_int_decode", 2);
}

}  // namespace

MatFile::MatFile(const std::filesystem::path& path) : path_(path) {
  h5::silence_library_errors();
  const h5::Handle fcpl(H5Pcreate(H5P_FILE_CREATE));
  if (H5Pset_userblock(fcpl.get(), kUserBlockBytes) < 0)
    fail(path, "cannot reserve the MATLAB header");
  file_ = h5::Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT));
  if (!file_.valid())
    fail(path, "cannot create the HDF5 file");
}

void MatFile::write_double(const std::string& name, const std::vector<double>& column_major,
                           const std::vector<hsize_t>& size) {
  write_array(path_, file_.get(), name, column_major.data(), column_major.size(), size,
              H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, "double");
}

void MatFile::create_array(const std::string& name, const std::vector<hsize_t>& size, Class type) {
  const std::vector<hsize_t> dims = hdf5_dims(size);
  h5::Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  h5::Handle dataset(H5Dcreate2(file_.get(), name.c_str(),
                                type == Class::uint8 ? H5T_STD_U8LE : H5T_IEEE_F64LE, space.get(),
                                H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!dataset.valid())
    fail(path_, "variable " + name);
  write_ascii_attribute(path_, dataset.get(), "MATLAB_class",
                        type == Class::uint8 ? "uint8" : "double");
}

void MatFile::write_slice(const std::string& name, hsize_t index,
                          const std::vector<double>& column_major) {
  h5::Handle dataset(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT));
  if (!dataset.valid())
    throw std::logic_error("mat: no variable " + name);
  h5::Handle space(H5Dget_space(dataset.get()));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 1)));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  // The last MATLAB dimension is HDF5's first.
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = index;
  count[0] = 1;
  std::size_t slice = 1;
  for (std::size_t k = 1; k < dims.size(); ++k)
    slice *= dims[k];
  if (index >= dims[0] || column_major.size() != slice)
    throw std::logic_error("mat: slice " + std::to_string(index) + " of " + name + " does not fit");
  H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  h5::Handle memory(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
  // HDF5 converts the doubles to the dataset's type (the status codes to uint8).
  if (H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, memory.get(), space.get(), H5P_DEFAULT,
               column_major.data()) < 0) {
    fail(path_, "variable " + name);
  }
}

void MatFile::write_char(const std::string& name, const std::string& text) {
  write_char_dataset(path_, file_.get(), name, text);
}

void MatFile::write_char_struct(const std::string& name,
                                const std::vector<std::pair<std::string, std::string>>& fields) {
  h5::Handle group(H5Gcreate2(file_.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!group.valid())
    fail(path_, "variable " + name);
  write_ascii_attribute(path_, group.get(), "MATLAB_class", "struct");
  // MATLAB_fields: the field names in order, each a variable-length array of 1-byte chars.
  h5::Handle letter(H5Tcopy(H5T_C_S1));
  H5Tset_size(letter.get(), 1);
  H5Tset_strpad(letter.get(), H5T_STR_NULLTERM);
  H5Tset_cset(letter.get(), H5T_CSET_ASCII);
  h5::Handle vlen(H5Tvlen_create(letter.get()));
  std::vector<hvl_t> names(fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    names[i].len = fields[i].first.size();
    names[i].p = const_cast<char*>(fields[i].first.data());
  }
  const hsize_t count = names.size();
  h5::Handle space(H5Screate_simple(1, &count, nullptr));
  h5::Handle attr(
      H5Acreate2(group.get(), "MATLAB_fields", vlen.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || H5Awrite(attr.get(), vlen.get(), names.data()) < 0)
    fail(path_, "the field names of " + name);
  for (const auto& [field, text] : fields)
    write_char_dataset(path_, group.get(), field, text);
}

void MatFile::close() {
  if (!file_.valid())
    return;
  if (H5Fclose(file_.release()) < 0)
    fail(path_, "cannot close the HDF5 file");
  // The 116 bytes of text, 8 bytes of subsystem data offset (none), version 0x0200 and
  // "IM", which a little-endian reader sees in that order.
  char created[64];
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::strftime(created, sizeof created, "%a %b %d %H:%M:%S %Y", &utc);
  std::string text = std::string("MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: ") + created +
                     " HDF5 schema 1.00 .";
  text.resize(116, ' ');
  char header[128];
  std::memcpy(header, text.data(), 116);
  std::memset(header + 116, 0, 8);
  header[124] = 0x00;
  header[125] = 0x02;
  header[126] = 'I';
  header[127] = 'M';
  errno = 0;
  std::FILE* f = std::fopen(path_.c_str(), "r+b");
  if (!f)
    fail(path_, std::strerror(errno));
  const bool written = std::fwrite(header, 1, sizeof header, f) == sizeof header;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed)
    fail(path_, "cannot write the MATLAB header");
}

}  // namespace grainflow::dic::mat
