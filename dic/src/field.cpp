#include "grainflow/dic/field.h"

#include <algorithm>
#include <limits>

namespace grainflow::dic {

std::string status_name(FacetStatus status) {
  switch (status) {
    case FacetStatus::valid:
      return "valid";
    case FacetStatus::masked:
      return "masked";
    case FacetStatus::no_texture:
      return "no_texture";
    case FacetStatus::low_correlation:
      return "low_correlation";
    case FacetStatus::outlier:
      return "outlier";
    case FacetStatus::replaced:
      return "replaced";
    case FacetStatus::lost:
      return "lost";
    case FacetStatus::recovered:
      return "recovered";
    case FacetStatus::discontinuity:
      return "discontinuity";
  }
  return "unknown";
}

std::string status_legend() {
  std::string out;
  for (int s = 0; s <= static_cast<int>(FacetStatus::discontinuity); ++s) {
    // Appended piece by piece: GCC 12 misreports a -Wrestrict overlap for a + b + c here.
    if (!out.empty())
      out += ", ";
    out += std::to_string(s);
    out += ' ';
    out += status_name(static_cast<FacetStatus>(s));
  }
  return out;
}

Field::Field(int nx_, int ny_) : nx(nx_), ny(ny_) {
  const auto n = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  u.assign(n, 0.0);
  v.assign(n, 0.0);
  dudx.assign(n, 0.0);
  dudy.assign(n, 0.0);
  dvdx.assign(n, 0.0);
  dvdy.assign(n, 0.0);
  zncc.assign(n, 0.0f);
  peak_ratio.assign(n, 0.0f);
  iterations.assign(n, 0);
  shape_order.assign(n, 0);
  status.assign(n, FacetStatus::masked);
  sigma_u.assign(n, std::numeric_limits<double>::quiet_NaN());
  sigma_v.assign(n, std::numeric_limits<double>::quiet_NaN());
  noise_level = std::numeric_limits<double>::quiet_NaN();
}

std::size_t Field::count(FacetStatus s) const {
  return static_cast<std::size_t>(std::count(status.begin(), status.end(), s));
}

}  // namespace grainflow::dic
