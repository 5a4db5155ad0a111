#pragma once
// Structural check of an XDMF sidecar against its HDF5 file: every geometry interleaved
// (XY or XYZ), no JOIN, every HDF DataItem naming a dataset of the HDF5 file whose shape
// holds as many values as the item declares, with the same trailing dimensions (a 3DSMesh
// layer's items carry a leading 1), and every attribute one value (scalar) or three
// (vector) per node of its grid's topology (for cells of triangles or segments, per point
// of its geometry).

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "grainflow/common/h5.h"

namespace grainflow::test {

inline std::vector<unsigned long long> parse_dims(const std::string& text) {
  std::istringstream in(text);
  std::vector<unsigned long long> dims;
  unsigned long long d = 0;
  while (in >> d)
    dims.push_back(d);
  return dims;
}

inline unsigned long long product_of(const std::vector<unsigned long long>& dims) {
  unsigned long long n = 1;
  for (auto d : dims)
    n *= d;
  return n;
}

// Returns the number of HDF items checked.
inline std::size_t check_xdmf_file(const std::filesystem::path& xmf) {
  std::ifstream in(xmf);
  REQUIRE(in);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  INFO(xmf.string());
  CHECK(text.find("X_Y") == std::string::npos);
  CHECK(text.find("JOIN") == std::string::npos);
  CHECK(text.find("HyperSlab") == std::string::npos);
  std::size_t checked = 0;
  const std::regex grid_re("<Grid Name=\"[^\"]*\" GridType=\"Uniform\">([\\s\\S]*?)</Grid>");
  const std::regex topo_re("TopologyType=\"(\\w+)\" (?:Dimensions|NumberOfElements)=\"([0-9 ]+)\"");
  const std::regex geom_re("GeometryType=\"(\\w+)\"");
  const std::regex item_re(
      "<DataItem Dimensions=\"([0-9 ]+)\" NumberType=\"\\w+\" Precision=\"\\d\" "
      "Format=\"HDF\">([^:<]+):([^<]+)</DataItem>");
  const std::regex attr_re("AttributeType=\"(\\w+)\" Center=\"Node\">\\s*<DataItem Dimensions=\"([0-9 ]+)\"");
  for (auto g = std::sregex_iterator(text.begin(), text.end(), grid_re); g != std::sregex_iterator();
       ++g) {
    const std::string grid = (*g)[1];
    std::smatch topo, geom;
    REQUIRE(std::regex_search(grid, topo, topo_re));
    unsigned long long points = product_of(parse_dims(topo[2]));
    REQUIRE(std::regex_search(grid, geom, geom_re));
    const std::string type = geom[1];
    CHECK((type == "XY" || type == "XYZ"));
    if (topo[1] == "Triangle" || topo[1] == "Polyline") {
      // Cells with their nodes by index: the nodes are the geometry's points.
      std::smatch item;
      const std::string after = grid.substr(static_cast<std::size_t>(geom.position(0)));
      REQUIRE(std::regex_search(after, item, item_re));
      const auto geometry = parse_dims(item[1]);
      REQUIRE(geometry.size() == 2);
      points = geometry[0];
    }
    for (auto a = std::sregex_iterator(grid.begin(), grid.end(), attr_re);
         a != std::sregex_iterator(); ++a) {
      const unsigned long long per_node = (*a)[1] == "Vector" ? 3 : 1;
      CHECK(product_of(parse_dims((*a)[2])) == points * per_node);
    }
    for (auto it = std::sregex_iterator(grid.begin(), grid.end(), item_re);
         it != std::sregex_iterator(); ++it) {
      const auto declared = parse_dims((*it)[1]);
      const std::filesystem::path h5_path = xmf.parent_path() / std::string((*it)[2]);
      const std::string dataset = (*it)[3];
      INFO(dataset);
      h5::File file(h5_path, h5::File::Mode::read);
      REQUIRE(h5::exists(file.id(), dataset));
      const auto stored = h5::dataset_dims(file.id(), dataset);
      const std::vector<unsigned long long> shape(stored.begin(), stored.end());
      CHECK(product_of(shape) == product_of(declared));
      // Trailing dimensions agree; the declaration may carry a leading 1.
      std::vector<unsigned long long> tail = declared;
      if (tail.size() == shape.size() + 1 && tail.front() == 1)
        tail.erase(tail.begin());
      CHECK(tail == shape);
      ++checked;
    }
  }
  return checked;
}

}  // namespace grainflow::test
