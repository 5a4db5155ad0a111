#include "grainflow/compare/series_plot.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "text_table.h"

namespace grainflow::compare {

namespace {

// The header's units as written ("J/m", not the table's lower case "j/m").
std::vector<std::string> header_units(const std::filesystem::path& path, std::size_t count) {
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  std::vector<std::string> units;
  std::size_t start = 0;
  while (units.size() < count) {
    const std::size_t end = std::min(header.find(',', start), header.size());
    const std::string field = header.substr(start, end - start);
    const std::size_t open = field.find('['), close = field.rfind(']');
    units.push_back(open != std::string::npos && close != std::string::npos && close > open
                        ? field.substr(open + 1, close - open - 1)
                        : std::string());
    if (end >= header.size())
      break;
    start = end + 1;
  }
  units.resize(count);
  return units;
}

}  // namespace

SeriesColumns read_series_columns(const std::filesystem::path& path, const std::string& x,
                                  const std::vector<std::string>& columns) {
  const detail::Table table = detail::read_delimited_table(path);
  const auto column = [&](const std::string& name) {
    const std::string wanted = detail::lower(name);
    for (std::size_t k = 0; k < table.names.size(); ++k) {
      if (table.names[k] == wanted)
        return k;
    }
    std::string known;
    for (const auto& n : table.names)
      known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("plot.series: '" + name + "' is no column of " + path.string() +
                      " (columns: " + known + ")");
  };
  // A comma-separated header (what simulate writes) keeps the case of its units.
  std::vector<std::string> units = table.units;
  const std::vector<std::string> written = header_units(path, units.size());
  for (std::size_t k = 0; k < units.size(); ++k) {
    if (detail::lower(written[k]) == units[k])
      units[k] = written[k];
  }
  SeriesColumns out;
  const std::size_t kx = column(x);
  out.x_name = table.names[kx];
  out.x_unit = units[kx];
  std::string first;
  for (const std::string& name : columns) {
    const std::size_t k = column(name);
    if (first.empty()) {
      first = table.names[k];
      out.y_unit = units[k];
    } else if (units[k] != out.y_unit) {
      throw ConfigError("plot.series: '" + first + "' [" + out.y_unit + "] and '" + table.names[k] +
                        "' [" + units[k] + "] of " + path.string() +
                        " have different units; one plot shares one y axis");
    }
    out.series.push_back({table.names[k], table.columns[kx], table.columns[k]});
  }
  return out;
}

ProfileColumns read_profile_series(const std::filesystem::path& compare_file,
                                   const std::string& line, std::size_t stage) {
  const h5::File file = h5::open_grainflow_file(compare_file, "compare");
  const hid_t root = file.id();
  const std::string base = "/profiles/" + line;
  if (!h5::exists(root, base)) {
    std::string names;
    if (h5::exists(root, "/profiles")) {
      const hid_t group = H5Gopen2(root, "/profiles", H5P_DEFAULT);
      H5G_info_t info{};
      H5Gget_info(group, &info);
      for (hsize_t k = 0; k < info.nlinks; ++k) {
        char name[256] = {};
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name,
                           H5P_DEFAULT);
        names += (names.empty() ? "" : ", ") + std::string(name);
      }
      H5Gclose(group);
    }
    throw ConfigError("plot.profile: " + compare_file.string() + " has no profile line '" +
                      line + "' (" + (names.empty() ? "none: compare --profiles.lines draws them"
                                                    : "its lines: " + names) +
                      ")");
  }
  ProfileColumns out;
  out.stages = static_cast<std::size_t>(h5::dataset_dims(root, base + "/dic_speed").at(0));
  if (stage >= out.stages) {
    throw ConfigError("plot.stage: " + std::to_string(stage) + " is beyond the " +
                      std::to_string(out.stages) + " stages of " + compare_file.string());
  }
  const h5::Array<double> xy = h5::read_dataset<double>(root, base + "/xy");
  const auto st = static_cast<hsize_t>(stage);
  const std::vector<double> dic = h5::read_stack_entry<double>(root, base + "/dic_speed", st).data;
  const std::vector<double> sph = h5::read_stack_entry<double>(root, base + "/sph_speed", st).data;
  out.time = h5::read_stack_entry<double>(root, "/stages/time", st).data.at(0);
  const bool scaled = h5::has_attribute(root, "metres_per_px");
  const double unit = scaled ? h5::read_real_attribute(root, "metres_per_px") * 1e3 : 1.0;
  const std::size_t samples = xy.size() / 2;
  std::vector<double> distance(samples);
  for (std::size_t k = 0; k < samples; ++k) {
    distance[k] =
        unit * std::hypot(xy.data[2 * k] - xy.data[0], xy.data[2 * k + 1] - xy.data[1]);
  }
  out.columns.x_name = "distance along " + line;
  out.columns.x_unit = scaled ? "mm" : "px";
  out.columns.y_unit = "m/s";
  out.columns.series = {{"DIC speed", distance, dic}, {"SPH speed", distance, sph}};
  return out;
}

}  // namespace grainflow::compare
