#include "text_table.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "grainflow/common/error.h"
#include "grainflow/dic/file_series.h"

namespace fs = std::filesystem;

namespace grainflow::compare::detail {
namespace {

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a])))
    ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1])))
    --b;
  return std::string(s.substr(a, b - a));
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError("cannot open '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// "x [mm]", "\"Vx (m/s)\"", "u" -> name and unit.
void split_name(std::string field, std::string& name, std::string& unit) {
  field = trim(field);
  if (field.size() >= 2 && (field.front() == '"' || field.front() == '\'') &&
      field.back() == field.front())
    field = trim(field.substr(1, field.size() - 2));
  unit.clear();
  const std::size_t open = field.find_first_of("[(");
  if (open != std::string::npos) {
    const char close = field[open] == '[' ? ']' : ')';
    const std::size_t end = field.find(close, open);
    unit = lower(trim(field.substr(open + 1, end == std::string::npos ? end : end - open - 1)));
    field = trim(field.substr(0, open));
  }
  name = lower(field);
}

// A number, "nan" or "NaN"; false for anything else (an empty field included).
bool parse_number(std::string_view text, double& value) {
  const std::string s = trim(text);
  if (s.empty())
    return false;
  char* end = nullptr;
  value = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

std::vector<std::string> split_fields(const std::string& line, char separator) {
  std::vector<std::string> fields;
  if (separator == ' ') {
    std::istringstream in(line);
    for (std::string f; in >> f;)
      fields.push_back(f);
    return fields;
  }
  std::string field;
  bool quoted = false;
  for (const char c : line) {
    if (c == '"')
      quoted = !quoted;
    if (c == separator && !quoted) {
      fields.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(field);
  return fields;
}

bool skipped_line(const std::string& line) {
  const std::string t = trim(line);
  return t.empty() || t[0] == '#' || t[0] == '%' || t[0] == '*';  // '*': DICe's header
}

}  // namespace

std::string lower(std::string text) {
  for (char& c : text)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

int Table::find(std::initializer_list<std::string_view> candidates) const {
  for (const std::string_view c : candidates) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == c)
        return static_cast<int>(i);
    }
  }
  return -1;
}

Table read_delimited_table(const fs::path& path) {
  std::istringstream in(read_text(path));
  Table table;
  table.path = path;
  std::string line, last_comment, first_data;
  int line_number = 0, first_data_line = 0;
  char separator = ' ';
  double probe = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    if (skipped_line(line)) {
      const std::string t = trim(line);
      if (!t.empty())
        last_comment = trim(t.substr(1));
      continue;
    }
    // OpenPIV (numpy's savetxt) writes its header as a comment, "# x y u v flags mask":
    // a first row of numbers takes the comment above it as its header.
    std::string header = line;
    const std::string first_field = trim(line).substr(0, trim(line).find_first_of(",;\t "));
    if (!last_comment.empty() && parse_number(first_field, probe)) {
      header = last_comment;
      first_data = line;
      first_data_line = line_number;
    }
    for (const char s : {',', ';', '\t'}) {
      if (header.find(s) != std::string::npos) {
        separator = s;
        break;
      }
    }
    for (const std::string& field : split_fields(header, separator)) {
      std::string name, unit;
      split_name(field, name, unit);
      table.names.push_back(name);
      table.units.push_back(unit);
    }
    break;
  }
  if (table.names.empty())
    throw InputError(path.string() + ": empty, no header row naming the columns");
  if (parse_number(table.names[0], probe)) {
    throw InputError(path.string() + ":" + std::to_string(line_number) +
                     ": the first row holds numbers; a header row must name the columns "
                     "(e.g. x [mm], y [mm], vx [m/s], vy [m/s])");
  }
  table.columns.assign(table.names.size(), {});
  for (bool first = !first_data.empty(); first || std::getline(in, line); first = false) {
    if (first) {
      line = first_data;
      line_number = first_data_line;
    } else {
      ++line_number;
    }
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    if (skipped_line(line))
      continue;
    const auto fields = split_fields(line, separator);
    if (fields.size() != table.names.size()) {
      throw InputError(path.string() + ":" + std::to_string(line_number) + ": " +
                       std::to_string(fields.size()) + " fields, the header names " +
                       std::to_string(table.names.size()));
    }
    for (std::size_t c = 0; c < fields.size(); ++c) {
      double v = 0;
      if (!parse_number(fields[c], v)) {
        throw InputError(path.string() + ":" + std::to_string(line_number) + ": column '" +
                         table.names[c] + "' holds '" + trim(fields[c]) + "', not a number");
      }
      table.columns[c].push_back(v);
    }
  }
  return table;
}

namespace {

// One zone of a Tecplot file: its header text (the file's header before the first zone,
// then the zone's own records) and its data lines; `label` names it in messages.
Table parse_tecplot_zone(const std::string& label, const std::string& header,
                         const std::string& data) {
  Table table;
  table.path = label;
  // The header as records, each from its keyword (outside quotes) to the next: a
  // VARIABLES list may run over several lines, and DaVis puts DATASETAUXDATA lines
  // between it and the ZONE.
  std::map<std::string, std::string> records;
  {
    static const std::set<std::string> keywords{"TITLE",      "FILETYPE",       "VARIABLES",
                                                "ZONE",       "DATASETAUXDATA", "AUXDATA",
                                                "VARAUXDATA", "TEXT",           "GEOMETRY"};
    std::string current;
    bool quoted = false;
    for (std::size_t i = 0; i < header.size(); ++i) {
      const char c = header[i];
      if (c == '"')
        quoted = !quoted;
      const bool word_start = !quoted && std::isalpha(static_cast<unsigned char>(c)) &&
                              (i == 0 || std::isspace(static_cast<unsigned char>(header[i - 1])) ||
                               header[i - 1] == ',');
      if (word_start) {
        std::size_t e = i;
        while (e < header.size() &&
               (std::isalpha(static_cast<unsigned char>(header[e])) || header[e] == '_'))
          ++e;
        std::string word = header.substr(i, e - i);
        for (char& ch : word)
          ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
        if (keywords.count(word)) {
          current = word;
          records[current];
          i = e - 1;
          continue;
        }
      }
      if (!current.empty())
        records[current] += c;
    }
  }
  if (!records.count("VARIABLES"))
    throw InputError(label + ": a Tecplot file without a VARIABLES line");
  std::string list = records["VARIABLES"];
  if (const std::size_t eq = list.find('='); eq != std::string::npos)
    list = list.substr(eq + 1);
  const std::string upper_zone = [&] {
    std::string u = records.count("ZONE") ? records["ZONE"] : std::string();
    for (char& c : u)
      c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return u;
  }();
  if (list.find('"') != std::string::npos) {
    for (std::size_t q = list.find('"'); q != std::string::npos; q = list.find('"', q)) {
      const std::size_t end = list.find('"', q + 1);
      if (end == std::string::npos)
        throw InputError(label + ": unmatched quote in VARIABLES");
      std::string name, unit;
      split_name(list.substr(q + 1, end - q - 1), name, unit);
      table.names.push_back(name);
      table.units.push_back(unit);
      q = end + 1;
    }
  } else {
    std::string names = list;
    std::replace(names.begin(), names.end(), ',', ' ');
    for (const std::string& f : split_fields(names, ' ')) {
      std::string name, unit;
      split_name(f, name, unit);
      table.names.push_back(name);
      table.units.push_back(unit);
    }
  }
  if (table.names.empty())
    throw InputError(label + ": VARIABLES names no variable");
  // Zone size and packing.
  std::size_t points = 0;
  if (!upper_zone.empty()) {
    // Keys are I, J, K (the zone's size) and F or DATAPACKING; T="title" may hold anything.
    static const std::regex key_value(
        R"re((?:^|[\s,])(I|J|K|F|DATAPACKING)\s*=\s*"?([A-Z0-9]+))re");
    const std::string z =
        std::regex_replace(" " + upper_zone, std::regex(R"re("[^"]*")re"), "\"\"");
    std::size_t count = 1;
    bool sized = false;
    for (auto it = std::sregex_iterator(z.begin(), z.end(), key_value);
         it != std::sregex_iterator(); ++it) {
      const std::string key = (*it)[1], value = (*it)[2];
      if (key == "I" || key == "J" || key == "K") {
        double v = 0;
        if (!parse_number(value, v) || v < 1)
          throw InputError(label + ": ZONE " + key + " = '" + value + "' is not a size");
        count *= static_cast<std::size_t>(v);
        sized = true;
      } else if (value == "BLOCK") {
        throw InputError(label +
                         ": BLOCK data packing; only POINT (one row per point) "
                         "is read");
      }
    }
    if (sized)
      points = count;
    // SOLUTIONTIME: the zone's time, which a series of zones (one per stage) carries; read
    // like the keys above, outside the quoted title.
    static const std::regex solution_time(R"re((?:^|[\s,])SOLUTIONTIME\s*=\s*([-+0-9.EeDd]+))re");
    std::smatch match;
    double t = 0;
    if (std::regex_search(z, match, solution_time) && parse_number(match[1].str(), t))
      table.time = t;
  }
  table.columns.assign(table.names.size(), {});
  std::istringstream din(data);
  std::size_t values = 0;
  for (std::string word; din >> word;) {
    std::replace(word.begin(), word.end(), ',', ' ');
    std::istringstream win(word);
    for (std::string w; win >> w;) {
      double v = 0;
      if (!parse_number(w, v))
        throw InputError(label + ": '" + w + "' in the data is not a number");
      table.columns[values % table.names.size()].push_back(v);
      ++values;
    }
  }
  if (values % table.names.size() != 0) {
    throw InputError(label + ": " + std::to_string(values) +
                     " values are not a whole number of rows of " +
                     std::to_string(table.names.size()) + " variables");
  }
  if (points != 0 && table.rows() != points) {
    throw InputError(label + ": the zone declares " + std::to_string(points) +
                     " points, the data hold " + std::to_string(table.rows()));
  }
  return table;
}

}  // namespace

std::vector<Table> read_tecplot_zones(const fs::path& path) {
  const std::string text = read_text(path);
  // The file's header runs up to the first ZONE; each zone's header from its ZONE line to
  // its first line of numbers, its data from there to the next ZONE. A VARIABLES list or a
  // ZONE record may run over several lines.
  struct Zone {
    std::string header, data;
  };
  std::string file_header;
  std::vector<Zone> zones;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#')
      continue;
    const bool numeric = std::isdigit(static_cast<unsigned char>(t[0])) || t[0] == '-' ||
                         t[0] == '+' || t[0] == '.' || lower(t.substr(0, 3)) == "nan";
    if (numeric) {
      if (zones.empty())
        zones.emplace_back();  // data without a ZONE line: one zone of the file's header
      zones.back().data += t + "\n";
    } else if (lower(t.substr(0, 4)) == "zone") {
      zones.push_back({t + "\n", ""});
    } else if (!zones.empty() && !zones.back().data.empty()) {
      throw InputError(path.string() + ": text after a zone's data ('" + t.substr(0, 40) +
                       "'); a new zone starts with ZONE");
    } else {
      (zones.empty() ? file_header : zones.back().header) += t + "\n";
    }
  }
  if (zones.empty())
    zones.emplace_back();
  std::vector<Table> tables;
  for (std::size_t k = 0; k < zones.size(); ++k) {
    const std::string label =
        zones.size() > 1 ? path.string() + " zone " + std::to_string(k + 1) : path.string();
    tables.push_back(parse_tecplot_zone(label, file_header + zones[k].header, zones[k].data));
  }
  return tables;
}

Table read_tecplot(const fs::path& path) {
  std::vector<Table> zones = read_tecplot_zones(path);
  if (zones.size() > 1)
    throw InputError(path.string() + ": " + std::to_string(zones.size()) +
                     " zones where one is read");
  return std::move(zones.front());
}

namespace {

// Whether the first line that is not blank or a comment starts with TITLE, VARIABLES or
// ZONE.
bool is_tecplot(const fs::path& path) {
  std::ifstream in(path);
  if (!in)
    throw InputError("cannot open '" + path.string() + "'");
  std::string line;
  while (std::getline(in, line)) {
    const std::string t = lower(trim(line));
    if (t.empty() || t[0] == '#')
      continue;
    for (const char* keyword : {"title", "variables", "zone"}) {
      if (t.rfind(keyword, 0) == 0)
        return true;
    }
    break;
  }
  return false;
}

}  // namespace

Table read_table(const fs::path& path) {
  return is_tecplot(path) ? read_tecplot(path) : read_delimited_table(path);
}

std::vector<Table> read_tables(const fs::path& path) {
  if (is_tecplot(path))
    return read_tecplot_zones(path);
  return {read_delimited_table(path)};
}

std::vector<fs::path> expand_file_series(const std::string& pattern) {
  if (pattern.find('%') != std::string::npos) {
    // The pattern is the user's: one integer conversion, the rest literal ("%%" is '%'),
    // checked before it reaches printf (format_frame_name checks the field width).
    const std::regex one_number(R"re(([^%]|%%)*%[0-9]*[diu]([^%]|%%)*)re");
    if (!std::regex_match(pattern, one_number)) {
      throw ConfigError("file pattern '" + pattern +
                        "': needs exactly one integer conversion like %04d (a literal % as %%)");
    }
  }
  if (dic::is_file_pattern(pattern) || dic::is_file_glob(pattern)) {
    dic::FileSeriesParams listing;
    listing.source = pattern;
    listing.noun = "file";
    listing.entry = "file";
    listing.kind = "a regular file";
    listing.gaps_key.clear();
    const std::vector<std::string> listed = dic::list_file_series(listing);
    return {listed.begin(), listed.end()};
  }
  if (!dic::regular_file_present(pattern, "file", "a regular file"))
    throw InputError("no file matches '" + pattern + "'");
  return {fs::path(pattern)};
}

}  // namespace grainflow::compare::detail
