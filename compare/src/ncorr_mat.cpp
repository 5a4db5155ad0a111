#include "ncorr_mat.h"

#include <cmath>

#include "grainflow/common/error.h"
#include "matio_reader.h"

namespace fs = std::filesystem;

namespace grainflow::compare::detail {

#ifdef GRAINFLOW_HAVE_MATIO
namespace {

// Field `name` of element `index` of a struct (array); nullptr where it has none.
const matvar_t* field(const matvar_t& s, const char* name, std::size_t index = 0) {
  if (s.class_type != MAT_C_STRUCT)
    return nullptr;
  return Mat_VarGetStructFieldByName(const_cast<matvar_t*>(&s), name, index);
}

// A column-major rows x cols MATLAB matrix in row-major order.
std::vector<double> row_major(const std::vector<double>& column_major, int rows, int cols) {
  std::vector<double> out(column_major.size());
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c)
      out[static_cast<std::size_t>(r) * cols + c] =
          column_major[static_cast<std::size_t>(c) * rows + r];
  }
  return out;
}

double scalar(const matvar_t& s, const char* name, const std::string& where) {
  const matvar_t* v = field(s, name);
  if (v == nullptr || element_count(*v) == 0)
    throw InputError(where + "." + name + " is missing");
  return numbers(*v, where + "." + name).front();
}

}  // namespace

bool is_ncorr_mat(const fs::path& path) {
  try {
    const MatReader mat(path);
    const VarPtr v = mat.variable("data_dic_save");
    return v != nullptr;
  } catch (const Error&) {
    return false;
  }
}

NcorrResult read_ncorr_mat(const fs::path& path) {
  const MatReader mat(path);
  const std::string file = path.string();
  const VarPtr data = mat.variable("data_dic_save");
  if (!data || data->class_type != MAT_C_STRUCT)
    throw InputError(file + ": no struct 'data_dic_save' (Ncorr's saved analysis)");
  const std::string where = file + ": data_dic_save";
  const matvar_t* info = field(*data, "dispinfo");
  if (info == nullptr || info->class_type != MAT_C_STRUCT)
    throw InputError(where + ".dispinfo is missing (were the displacements formatted in Ncorr?)");
  NcorrResult out;
  const double spacing = scalar(*info, "spacing", where + ".dispinfo");
  if (!(spacing >= 0) || spacing != std::floor(spacing))
    throw InputError(where + ".dispinfo.spacing is not a whole number of pixels");
  out.spacing = static_cast<int>(spacing);
  out.pixtounits = scalar(*info, "pixtounits", where + ".dispinfo");
  if (!(out.pixtounits > 0) || !std::isfinite(out.pixtounits))
    throw InputError(where + ".dispinfo.pixtounits must be positive");
  if (const matvar_t* r = field(*info, "radius"); r != nullptr && element_count(*r) > 0)
    out.radius = numbers(*r, where + ".dispinfo.radius").front();
  if (const matvar_t* u = field(*info, "units"))
    out.units = text(*u);

  const matvar_t* disp = field(*data, "displacements");
  if (disp == nullptr || disp->class_type != MAT_C_STRUCT || element_count(*disp) == 0)
    throw InputError(where + ".displacements is missing or empty");
  const std::size_t frames = element_count(*disp);
  bool any_roi = false;
  for (std::size_t k = 0; k < frames; ++k) {
    const std::string at = where + ".displacements(" + std::to_string(k + 1) + ")";
    const matvar_t* u = field(*disp, "plot_u_ref_formatted", k);
    const matvar_t* v = field(*disp, "plot_v_ref_formatted", k);
    if (u == nullptr || v == nullptr || element_count(*u) == 0)
      throw InputError(at + ": no plot_u_ref_formatted / plot_v_ref_formatted");
    if (u->rank != 2 || v->rank != 2 || v->dims[0] != u->dims[0] || v->dims[1] != u->dims[1])
      throw InputError(at + ": plot_u_ref_formatted and plot_v_ref_formatted differ in size");
    const int rows = static_cast<int>(u->dims[0]), cols = static_cast<int>(u->dims[1]);
    if (k == 0) {
      out.rows = rows;
      out.cols = cols;
    } else if (rows != out.rows || cols != out.cols) {
      throw InputError(at + ": a " + std::to_string(rows) + " x " + std::to_string(cols) +
                       " plot, the first is " + std::to_string(out.rows) + " x " +
                       std::to_string(out.cols));
    }
    NcorrFrame f;
    f.u = row_major(numbers(*u, at + ".plot_u_ref_formatted"), rows, cols);
    f.v = row_major(numbers(*v, at + ".plot_v_ref_formatted"), rows, cols);
    for (double& x : f.u)
      x /= out.pixtounits;
    for (double& x : f.v)
      x /= out.pixtounits;
    f.inside.assign(f.u.size(), 0);
    const matvar_t* roi = field(*disp, "roi_ref_formatted", k);
    const matvar_t* mask = roi != nullptr ? field(*roi, "mask") : nullptr;
    if (mask != nullptr && element_count(*mask) > 0) {
      if (mask->rank != 2 || static_cast<int>(mask->dims[0]) != rows ||
          static_cast<int>(mask->dims[1]) != cols) {
        throw InputError(at + ".roi_ref_formatted.mask is not of the plot's size " +
                         std::to_string(rows) + " x " + std::to_string(cols));
      }
      const auto m = row_major(numbers(*mask, at + ".roi_ref_formatted.mask"), rows, cols);
      for (std::size_t i = 0; i < m.size(); ++i)
        f.inside[i] = m[i] != 0 && std::isfinite(f.u[i]) && std::isfinite(f.v[i]);
      any_roi = true;
    } else {
      for (std::size_t i = 0; i < f.u.size(); ++i)
        f.inside[i] =
            std::isfinite(f.u[i]) && std::isfinite(f.v[i]) && (f.u[i] != 0 || f.v[i] != 0);
    }
    out.frames.push_back(std::move(f));
  }
  out.roi_read = any_roi;
  return out;
}

#else

bool is_ncorr_mat(const fs::path&) {
  return false;
}

NcorrResult read_ncorr_mat(const fs::path& path) {
  throw ConfigError(path.string() +
                    ": this grainflow was built without libmatio (Debian: libmatio-dev) and "
                    "reads no MAT files");
}

#endif

}  // namespace grainflow::compare::detail
