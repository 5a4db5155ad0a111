#pragma once
// The CSV time series of a run (formats.md): its header's column names and its rows, read
// by name, so that a test does not depend on the order of the columns.
#include <catch2/catch.hpp>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace grainflow::sph::test {

struct SeriesCsv {
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> rows;

  explicit SeriesCsv(const std::filesystem::path& path) {
    std::ifstream in(path);
    std::string line;
    REQUIRE(std::getline(in, line));
    names = split(line);
    while (std::getline(in, line))
      rows.push_back(split(line));
  }
  // The column of `name`; fails the test where the header has none.
  std::size_t column(const std::string& name) const {
    const auto at = std::find(names.begin(), names.end(), name);
    REQUIRE(at != names.end());
    return static_cast<std::size_t>(at - names.begin());
  }
  double value(std::size_t row, const std::string& name) const {
    return std::stod(rows.at(row).at(column(name)));
  }
  double last(const std::string& name) const { return value(rows.size() - 1, name); }

  static std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> fields;
    std::stringstream in(line);
    for (std::string f; std::getline(in, f, ',');)
      fields.push_back(f);
    return fields;
  }
};

}  // namespace grainflow::sph::test
