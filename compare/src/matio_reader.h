#pragma once
// libmatio behind the MAT-file readers (pivlab_mat.h, ncorr_mat.h): a file opened read-only
// whose variables are read by name, and the conversions of numeric and text arrays. MATLAB
// arrays are column-major; numbers() returns them in that order. Internal to
// grainflow_compare; only where GRAINFLOW_HAVE_MATIO is defined.

#ifdef GRAINFLOW_HAVE_MATIO

#include <matio.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace grainflow::compare::detail {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

std::size_t element_count(const matvar_t& v);

// The values of a real numeric (or logical) array, column-major, as doubles; InputError
// naming `where` for anything else.
std::vector<double> numbers(const matvar_t& v, const std::string& where);

// A char array's text (non-ASCII as '?'); empty for anything else.
std::string text(const matvar_t& v);

class MatReader {
 public:
  // InputError naming the file when libmatio cannot open it.
  explicit MatReader(const std::filesystem::path& path);
  // The variable `name`, nullptr where the file has none.
  VarPtr variable(const std::string& name) const;
  // The frames of a variable: the cells of a cell array, or the variable itself.
  std::vector<const matvar_t*> frames(const matvar_t& v) const;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  MatPtr mat_;
};

}  // namespace grainflow::compare::detail

#endif
