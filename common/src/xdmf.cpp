#include "grainflow/common/xdmf.h"

#include <cstdio>

#include <cassert>
#include <sstream>

#include "grainflow/common/atomic_file.h"

namespace grainflow::xdmf {
namespace {

std::string join_dims(const std::vector<unsigned long long>& dims) {
  std::string s;
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (i > 0)
      s += ' ';
    s += std::to_string(dims[i]);
  }
  return s;
}

// A DataItem for `ref`: the whole dataset, or a hyperslab selecting one stack entry.
// `layer`: a structured grid's attribute, declared with a leading 1 (one layer of a
// 3DSMesh) over the same values.
void write_item(std::ostream& out, const std::string& h5_name, const DataRef& ref,
                const std::string& indent, bool layer = false) {
  const std::string leaf_attrs = " NumberType=\"" + ref.number_type + "\" Precision=\"" +
                                 std::to_string(ref.precision) + "\" Format=\"HDF\"";
  if (ref.entry < 0) {
    out << indent << "<DataItem Dimensions=\"" << (layer ? "1 " : "") << join_dims(ref.dims) << "\""
        << leaf_attrs << ">" << h5_name << ":" << ref.dataset << "</DataItem>\n";
    return;
  }
  const std::size_t rank = ref.dims.size() + 1;
  std::vector<unsigned long long> full{ref.stack_size};
  full.insert(full.end(), ref.dims.begin(), ref.dims.end());
  std::vector<unsigned long long> start(rank, 0), stride(rank, 1), count{1};
  start[0] = static_cast<unsigned long long>(ref.entry);
  count.insert(count.end(), ref.dims.begin(), ref.dims.end());
  out << indent << "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" << join_dims(ref.dims)
      << "\" Type=\"HyperSlab\">\n";
  out << indent << "  <DataItem Dimensions=\"3 " << rank << "\" Format=\"XML\">" << join_dims(start)
      << " " << join_dims(stride) << " " << join_dims(count) << "</DataItem>\n";
  out << indent << "  <DataItem Dimensions=\"" << join_dims(full) << "\"" << leaf_attrs << ">"
      << h5_name << ":" << ref.dataset << "</DataItem>\n";
  out << indent << "</DataItem>\n";
}

unsigned long long product(const std::vector<unsigned long long>& dims, std::size_t count) {
  unsigned long long n = 1;
  for (std::size_t i = 0; i < count && i < dims.size(); ++i)
    n *= dims[i];
  return n;
}

// One Uniform grid, its <Time> included when `with_time`.
void write_grid(std::ostream& out, const std::string& h5_name, const Grid& grid,
                const std::string& name, bool with_time, const std::string& outer) {
  const std::string in = outer + "  ";
  out << outer << "<Grid Name=\"" << name << "\" GridType=\"Uniform\">\n";
  if (with_time)
    out << in << "<Time Value=\"" << grid.time << "\"/>\n";
  std::vector<unsigned long long> node_dims;
  const std::vector<unsigned long long>& g = grid.geometry.dims;
  if (grid.topology == Grid::Topology::structured_2d) {
    node_dims = {grid.ny, grid.nx};
    // One layer of a 3DSMesh: the legacy reader reads a 2DSMesh's vectors out of bounds.
    out << in << "<Topology TopologyType=\"3DSMesh\" Dimensions=\"1 " << grid.ny << " " << grid.nx
        << "\"/>\n";
  } else if (grid.topology == Grid::Topology::polyvertex) {
    node_dims = {grid.nx};
    out << in << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << grid.nx
        << "\" NodesPerElement=\"1\"/>\n";
  } else {
    const bool triangles = grid.topology == Grid::Topology::triangles;
    assert(grid.connectivity.dims.size() == 2 && grid.connectivity.dims[0] == grid.nx &&
           grid.connectivity.dims[1] == (triangles ? 3u : 2u));
    node_dims = {product(g, g.size() - 1)};
    out << in << "<Topology TopologyType=\"" << (triangles ? "Triangle" : "Polyline")
        << "\" NumberOfElements=\"" << grid.nx << "\" NodesPerElement=\""
        << (triangles ? 3 : 2) << "\">\n";
    write_item(out, h5_name, grid.connectivity, in + "  ");
    out << in << "</Topology>\n";
  }
  const unsigned long long points = product(node_dims, node_dims.size());
  assert(!g.empty() && (g.back() == 2 || g.back() == 3));
  assert(product(g, g.size() - 1) == points);
  (void)points;
  out << in << "<Geometry GeometryType=\"" << (g.back() == 3 ? "XYZ" : "XY") << "\">\n";
  write_item(out, h5_name, grid.geometry, in + "  ");
  out << in << "</Geometry>\n";
  for (const Attribute& attribute : grid.attributes) {
    const bool vector = attribute.type == Attribute::Type::vector;
    const std::vector<unsigned long long>& d = attribute.data.dims;
    assert(!vector || (!d.empty() && d.back() == 3 && product(d, d.size() - 1) == points));
    assert(vector || product(d, d.size()) == points);
    (void)d;
    out << in << "<Attribute Name=\"" << attribute.name << "\" AttributeType=\""
        << (vector ? "Vector" : "Scalar") << "\" Center=\""
        << (attribute.center == Attribute::Center::node ? "Node" : "Cell") << "\">\n";
    write_item(out, h5_name, attribute.data, in + "  ",
               grid.topology == Grid::Topology::structured_2d);
    out << in << "</Attribute>\n";
  }
  out << outer << "</Grid>\n";
}

}  // namespace

std::string viewer_group(const std::string& group, std::size_t entry) {
  char name[32];
  std::snprintf(name, sizeof name, "/xdmf/%06zu", entry);
  return group + name;
}

void write_time_series(const std::filesystem::path& xmf_path, const std::string& h5_name,
                       const std::vector<std::vector<Grid>>& steps) {
  std::ostringstream out;
  out.precision(12);  // times of fast cameras: 1/3000 s apart and more
  out << "<?xml version=\"1.0\" ?>\n"
      << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      << "<Xdmf Version=\"3.0\">\n  <Domain>\n"
      << "    <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  const std::string outer(6, ' ');
  // A step of several grids reads as a multi-block data set; the readers want every step
  // to be one (the legacy reader shows 0 points at the steps that differ from the first).
  bool collections = false;
  for (const std::vector<Grid>& grids : steps)
    collections = collections || grids.size() > 1;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const std::vector<Grid>& grids = steps[k];
    std::string name = std::to_string(k);
    name.insert(name.begin(), 't');
    if (grids.empty())
      continue;
    if (grids.size() == 1 && !collections) {
      write_grid(out, h5_name, grids.front(), name, true, outer);
      continue;
    }
    out << outer << "<Grid Name=\"" << name
        << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n";
    out << outer << "  <Time Value=\"" << grids.front().time << "\"/>\n";
    for (std::size_t g = 0; g < grids.size(); ++g)
      write_grid(out, h5_name, grids[g], name + "_" + std::to_string(g), false, outer + "  ");
    out << outer << "</Grid>\n";
  }
  out << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  write_text_file_atomic(xmf_path, out.str());
}

void write_time_series(const std::filesystem::path& xmf_path, const std::string& h5_name,
                       const std::vector<Grid>& grids) {
  std::vector<std::vector<Grid>> steps;
  steps.reserve(grids.size());
  for (const Grid& g : grids)
    steps.push_back({g});
  write_time_series(xmf_path, h5_name, steps);
}

}  // namespace grainflow::xdmf
