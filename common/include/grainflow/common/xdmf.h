#pragma once
// XDMF 3 sidecar files so that ParaView and VisIt open grainflow's HDF5 files: a temporal
// collection of grids whose arrays are hyperslabs of the stacks in the HDF5 file.
// Supported: 2-D structured grids with explicit node coordinates (2DSMesh, X_Y geometry)
// and particle sets (Polyvertex, XY geometry). Vectors are written as 3 components
// (a zero z), as ParaView expects.

#include <filesystem>
#include <string>
#include <vector>

namespace grainflow::xdmf {

// A reference to data in the HDF5 file. `entry` >= 0 selects one entry along the first
// dimension of a stack [n, dims...]; `dims` are the dimensions of that entry (or of the
// whole dataset when entry < 0).
struct DataRef {
  std::string dataset;  // "/fields/u"
  std::vector<unsigned long long> dims;
  std::string number_type = "Float";  // Float, Int, UChar
  int precision = 4;                  // bytes
  long long entry = -1;
  unsigned long long stack_size = 0;  // entries in the stack (needed for the hyperslab)
};

struct Attribute {
  std::string name;
  enum class Type { scalar, vector } type = Type::scalar;
  enum class Center { node, cell } center = Center::node;
  // scalar: one ref; vector: three refs (x, y, z), joined into one 3-component array.
  // In 2-D pass a dataset of zeros for z (writers keep one, e.g. "/xdmf/zeros").
  std::vector<DataRef> components;
};

struct Grid {
  enum class Topology { structured_2d, polyvertex } topology = Topology::structured_2d;
  double time = 0.0;
  // structured_2d: node counts (ny, nx) and refs for x and y coordinates of shape [ny, nx].
  // polyvertex: point count in nx (ny unused) and refs for x and y of shape [n].
  unsigned long long nx = 0, ny = 0;
  DataRef x, y;
  std::vector<Attribute> attributes;
};

// Writes `xmf_path` (atomically) describing `grids` as a time series; `h5_name` is the
// HDF5 file name as seen from the XDMF file's folder.
void write_time_series(const std::filesystem::path& xmf_path, const std::string& h5_name,
                       const std::vector<Grid>& grids);
// The same with several grids per time step (a spatial collection at each step, e.g.
// the facet generations of a tracked run); every grid of a step shares the first one's
// time.
void write_time_series(const std::filesystem::path& xmf_path, const std::string& h5_name,
                       const std::vector<std::vector<Grid>>& steps);

}  // namespace grainflow::xdmf
