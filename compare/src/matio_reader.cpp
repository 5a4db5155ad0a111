#include "matio_reader.h"

#ifdef GRAINFLOW_HAVE_MATIO

#include <mutex>

#include "grainflow/common/error.h"

namespace fs = std::filesystem;

namespace grainflow::compare::detail {
namespace {

// libmatio reports its errors through a log function, by default to stderr; the readers
// turn them into one InputError instead.
void quiet_log(int, char*) {}

}  // namespace

std::size_t element_count(const matvar_t& v) {
  std::size_t n = 1;
  for (int d = 0; d < v.rank; ++d)
    n *= v.dims[d];
  return n;
}

std::vector<double> numbers(const matvar_t& v, const std::string& where) {
  if (v.isComplex || v.class_type == MAT_C_CELL || v.class_type == MAT_C_STRUCT ||
      v.class_type == MAT_C_CHAR || v.class_type == MAT_C_SPARSE || v.data == nullptr) {
    throw InputError(where + ": not a real numeric array");
  }
  const std::size_t n = element_count(v);
  std::vector<double> out(n);
  auto copy = [&](auto* data) {
    for (std::size_t i = 0; i < n; ++i)
      out[i] = static_cast<double>(data[i]);
  };
  switch (v.data_type) {
    case MAT_T_DOUBLE:
      copy(static_cast<const double*>(v.data));
      break;
    case MAT_T_SINGLE:
      copy(static_cast<const float*>(v.data));
      break;
    case MAT_T_INT8:
      copy(static_cast<const mat_int8_t*>(v.data));
      break;
    case MAT_T_UINT8:
      copy(static_cast<const mat_uint8_t*>(v.data));
      break;
    case MAT_T_INT16:
      copy(static_cast<const mat_int16_t*>(v.data));
      break;
    case MAT_T_UINT16:
      copy(static_cast<const mat_uint16_t*>(v.data));
      break;
    case MAT_T_INT32:
      copy(static_cast<const mat_int32_t*>(v.data));
      break;
    case MAT_T_UINT32:
      copy(static_cast<const mat_uint32_t*>(v.data));
      break;
    default:
      throw InputError(where + ": a numeric type grainflow does not read");
  }
  return out;
}

std::string text(const matvar_t& v) {
  if (v.class_type != MAT_C_CHAR || v.data == nullptr)
    return "";
  const std::size_t n = element_count(v);
  std::string out;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned code = v.data_type == MAT_T_UINT16 || v.data_type == MAT_T_UTF16
                              ? static_cast<const mat_uint16_t*>(v.data)[i]
                              : static_cast<const unsigned char*>(v.data)[i];
    out += code < 128 ? static_cast<char>(code) : '?';
  }
  return out;
}

MatReader::MatReader(const fs::path& path) : path_(path) {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("grainflow", quiet_log); });
  mat_.reset(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat_)
    throw InputError(path.string() + ": not a MAT file libmatio can read");
}

VarPtr MatReader::variable(const std::string& name) const {
  Mat_Rewind(mat_.get());
  return VarPtr(Mat_VarRead(mat_.get(), name.c_str()));
}

std::vector<const matvar_t*> MatReader::frames(const matvar_t& v) const {
  std::vector<const matvar_t*> out;
  if (v.class_type != MAT_C_CELL) {
    out.push_back(&v);
    return out;
  }
  const std::size_t n = element_count(v);
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(Mat_VarGetCell(const_cast<matvar_t*>(&v), static_cast<int>(i)));
  return out;
}

}  // namespace grainflow::compare::detail

#endif
