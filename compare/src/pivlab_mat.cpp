#include "pivlab_mat.h"

#include <cmath>

#include "grainflow/common/error.h"
#include "matio_reader.h"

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

VarPtr required(const MatReader& mat, const std::string& name) {
  VarPtr v = mat.variable(name);
  if (!v)
    throw InputError(mat.path().string() + ": no variable '" + name +
                     "' (a PIVlab MAT export holds x, y, u_filtered, v_filtered, ...)");
  return v;
}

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
  const VarPtr x = required(mat, "x"), y = required(mat, "y");
  const VarPtr u = required(mat, u_name), v = required(mat, v_name);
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
