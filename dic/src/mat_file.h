#pragma once
// A MATLAB v7.3 MAT-file: an HDF5 file whose first 512 bytes are a user block holding
// MATLAB's 128-byte text header (the text, 8 bytes of subsystem offset, the version 0x0200
// and the endianness mark "IM"), each variable a dataset or group with a `MATLAB_class`
// attribute. MATLAB stores arrays column-major, so a MATLAB array of size d0 x d1 x d2 is
// an HDF5 dataset of dims [d2, d1, d0] holding the column-major values; char arrays are
// uint16 code units with `MATLAB_int_decode` = 2, structs are groups with a
// `MATLAB_fields` list. Layout as MATLAB writes it and as hdf5storage (the Python
// package) documents it.
//
// Threading: HDF5; one thread.

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "grainflow/common/h5.h"

namespace grainflow::dic::mat {

// The size of the user block MATLAB puts before the HDF5 superblock.
constexpr hsize_t kUserBlockBytes = 512;

class MatFile {
 public:
  // Creates (truncates) `path` with the user block; OutputError naming it on failure.
  explicit MatFile(const std::filesystem::path& path);
  enum class Class { double_, uint8 };
  // Values in MATLAB's column-major order for a MATLAB array of size `size` (d0 x d1 ...).
  void write_double(const std::string& name, const std::vector<double>& column_major,
                    const std::vector<hsize_t>& size);
  // An array filled one slice of its last dimension at a time (a stage of a d0 x d1 x N
  // stack), so that no more than one slice is held in memory.
  void create_array(const std::string& name, const std::vector<hsize_t>& size, Class type);
  // Slice `index` of the last dimension, column-major; stored as the array's class.
  void write_slice(const std::string& name, hsize_t index, const std::vector<double>& column_major);
  // A 1 x n char row vector (ASCII text).
  void write_char(const std::string& name, const std::string& text);
  // A scalar struct of char fields, in the given order.
  void write_char_struct(const std::string& name,
                         const std::vector<std::pair<std::string, std::string>>& fields);
  // Closes the HDF5 file and writes MATLAB's header into the user block.
  void close();

 private:
  std::filesystem::path path_;
  h5::Handle file_;
};

}  // namespace grainflow::dic::mat
