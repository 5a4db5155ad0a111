#include "pivlab_mat.h"

#ifdef GRAINFLOW_HAVE_MATIO
#include <matio.h>
#endif

#include <cmath>
#include <memory>
#include <mutex>

#include "grainflow/common/error.h"

namespace fs = std::filesystem;

namespace grainflow::compare::detail {

bool is_mat_file(const fs::path& path) {
  return lower(path.extension().string()) == ".mat";
}

namespace {

void check_fields(const std::string& fields) {
  if (fields != "original" && fields != "filtered" && fields != "smoothed")
    throw ConfigError("dic.mat_fields = '" + fields + "': use original, filtered or smoothed");
}

}  // namespace

#ifdef GRAINFLOW_HAVE_MATIO
namespace {

// libmatio reports its errors through a log function, by default to stderr; the reader
// turns them into one InputError instead.
void quiet_log(int, char*) {}

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

std::size_t element_count(const matvar_t& v) {
  std::size_t n = 1;
  for (int d = 0; d < v.rank; ++d)
    n *= v.dims[d];
  return n;
}

// The values of a real numeric array, column-major, as doubles.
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

class MatReader {
 public:
  explicit MatReader(const fs::path& path) : path_(path) {
    static std::once_flag once;
    std::call_once(once, [] { Mat_LogInitFunc("grainflow", quiet_log); });
    mat_.reset(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
    if (!mat_)
      throw InputError(path.string() + ": not a MAT file libmatio can read");
  }
  // The variable `name`, nullptr where the file has none.
  VarPtr variable(const std::string& name) const {
    Mat_Rewind(mat_.get());
    return VarPtr(Mat_VarRead(mat_.get(), name.c_str()));
  }
  VarPtr required(const std::string& name) const {
    VarPtr v = variable(name);
    if (!v)
      throw InputError(path_.string() + ": no variable '" + name +
                       "' (a PIVlab MAT export holds x, y, u_filtered, v_filtered, ...)");
    return v;
  }
  // The frames of a variable: the cells of a cell array, or the variable itself.
  std::vector<const matvar_t*> frames(const matvar_t& v) const {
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

 private:
  fs::path path_;
  MatPtr mat_;
};

}  // namespace

std::vector<Table> read_pivlab_mat(const fs::path& path, const std::string& fields) {
  check_fields(fields);
  const MatReader mat(path);
  const std::string file = path.string();
  // "[px] respectively [px/frame]", "[m] respectively [m/s]" or "[m] respectively [m/frame]".
  std::string coordinate_unit, vector_unit;
  if (const VarPtr units = mat.variable("units")) {
    const std::string u = text(*units);
    const auto first = u.find('['), first_end = u.find(']');
    const auto second = u.find('[', first_end), second_end = u.find(']', second);
    if (first != std::string::npos && first_end != std::string::npos &&
        second != std::string::npos && second_end != std::string::npos) {
      coordinate_unit = lower(u.substr(first + 1, first_end - first - 1));
      vector_unit = lower(u.substr(second + 1, second_end - second - 1));
    }
  }
  const std::string u_name = "u_" + fields, v_name = "v_" + fields;
  const std::string type_name =
      fields == "original" ? "typevector_original" : "typevector_filtered";
  const VarPtr x = mat.required("x"), y = mat.required("y");
  const VarPtr u = mat.required(u_name), v = mat.required(v_name);
  const VarPtr type = mat.variable(type_name);
  const auto xs = mat.frames(*x), ys = mat.frames(*y), us = mat.frames(*u), vs = mat.frames(*v);
  const auto types = type ? mat.frames(*type) : std::vector<const matvar_t*>{};
  if (ys.size() != xs.size() || us.size() != xs.size() || vs.size() != xs.size() ||
      (!types.empty() && types.size() != xs.size())) {
    throw InputError(file + ": x holds " + std::to_string(xs.size()) + " frames, " + u_name + " " +
                     std::to_string(us.size()));
  }
  std::vector<Table> tables;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    const std::string frame = xs.size() > 1 ? " frame " + std::to_string(k + 1) : "";
    auto read = [&](const matvar_t* var, const std::string& name) {
      if (var == nullptr || element_count(*var) == 0) {
        throw InputError(file + frame + ": " + name + " is empty (not computed in PIVlab" +
                         (fields == "original"
                              ? ""
                              : "; --dic.mat_fields original reads the correlation's own") +
                         ")");
      }
      return numbers(*var, file + frame + ": " + name);
    };
    Table t;
    t.path = file + frame;
    t.names = {"x", "y", "u", "v", "valid"};
    t.units = {coordinate_unit, coordinate_unit, vector_unit, vector_unit, ""};
    t.columns = {read(xs[k], "x"), read(ys[k], "y"), read(us[k], u_name), read(vs[k], v_name)};
    const std::size_t n = t.columns[0].size();
    for (std::size_t c = 1; c < 4; ++c) {
      if (t.columns[c].size() != n) {
        throw InputError(file + frame + ": " + t.names[c] + " holds " +
                         std::to_string(t.columns[c].size()) + " values, x " + std::to_string(n));
      }
    }
    std::vector<double> kind =
        types.empty() ? std::vector<double>(n, 1.0) : read(types[k], type_name);
    if (kind.size() != n)
      throw InputError(file + frame + ": " + type_name + " holds " + std::to_string(kind.size()) +
                       " values, x " + std::to_string(n));
    std::vector<double> valid(n);
    for (std::size_t i = 0; i < n; ++i) {
      valid[i] = (kind[i] == 1 || kind[i] == 2) && std::isfinite(t.columns[2][i]) &&
                         std::isfinite(t.columns[3][i])
                     ? 1.0
                     : 0.0;
    }
    t.columns.push_back(std::move(valid));
    tables.push_back(std::move(t));
  }
  return tables;
}

#else

std::vector<Table> read_pivlab_mat(const fs::path& path, const std::string& fields) {
  check_fields(fields);
  throw ConfigError(path.string() +
                    ": this grainflow was built without libmatio (Debian: libmatio-dev) and "
                    "reads no MAT files; export the vectors as text instead");
}

#endif

}  // namespace grainflow::compare::detail
