#pragma once
// Column tables from other tools' text files, as the external readers need them: a
// delimited table with a header row (CSV/TXT, PIVlab style `x [mm], y [mm], u [m/s]`) or
// a Tecplot ASCII file of one POINT-packed zone (DaVis and PIVlab exports); and the file
// series a printf pattern or a glob names. Internal to grainflow_compare.

#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grainflow::compare::detail {

struct Table {
  std::filesystem::path path;
  std::vector<std::string> names;  // lower case, without quotes and unit
  std::vector<std::string>
      units;  // lower case, from "[unit]" or "(unit)" after the name; "" if none
  std::vector<std::vector<double>> columns;
  std::optional<double> time;  // a Tecplot zone's SOLUTIONTIME [s]
  std::size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  // Index of the first column called any of `candidates` (lower case), or -1.
  int find(std::initializer_list<std::string_view> candidates) const;
};

// A header row names the columns; separators are commas, semicolons, tabs or blanks (the
// header's decides); blank lines and lines starting with '#' or '%' are skipped; "nan"
// reads as NaN. InputError naming the file and line for a row of the wrong length or a
// field that is not a number.
Table read_delimited_table(const std::filesystem::path& path);

// TITLE/VARIABLES/ZONE header (keywords in any case), the variables quoted or not, zones
// with POINT data (F=POINT or DATAPACKING=POINT, the default), each zone a table (its
// SOLUTIONTIME its time; grainflow's export writes one zone per stage). InputError for
// BLOCK data or a value count that does not fill a zone's I x J x K; read_tecplot also
// for a second zone.
std::vector<Table> read_tecplot_zones(const std::filesystem::path& path);
Table read_tecplot(const std::filesystem::path& path);

// Every table of a file: a Tecplot file's zones, or the one delimited table.
std::vector<Table> read_tables(const std::filesystem::path& path);

// A Tecplot file (its first line starts with TITLE, VARIABLES or ZONE) or a delimited one.
Table read_table(const std::filesystem::path& path);

// The files `pattern` names: a printf pattern (`piv_%04d.csv`) or a glob (`*`, `?` in the
// file name), listed as an image series is (dic/file_series.h: from the lowest number, a
// hole or an unreadable match an InputError naming it), or one file. InputError naming the
// pattern when no file matches.
std::vector<std::filesystem::path> expand_file_series(const std::string& pattern);

// ASCII lower case.
std::string lower(std::string text);

}  // namespace grainflow::compare::detail
