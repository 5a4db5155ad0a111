#include "grainflow/compare/series_plot.h"

#include <algorithm>
#include <fstream>

#include "grainflow/common/error.h"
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

}  // namespace grainflow::compare
