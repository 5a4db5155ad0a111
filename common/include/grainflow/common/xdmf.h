#pragma once
// XDMF 3 sidecar files so that ParaView and VisIt open grainflow's HDF5 files: a temporal
// collection of grids whose arrays are hyperslabs of the stacks in the HDF5 file.
//
// Supported: 2-D structured grids with explicit node coordinates, particle sets
// (Polyvertex), and surfaces of triangles or lines of 2-node segments (walls), whose cells
// list their nodes by index into the geometry. Only what every XDMF reader of ParaView 5.11 (legacy XDMFReader,
// Xdmf3ReaderS/T) reads alike is written, as tests/tools/xdmf_readers_test.py checks: the
// Xdmf3 readers crash on X_Y geometry and skip hyperslabs, the legacy reader misreads a
// vector built as a JOIN or a hyperslab, and reads a 2DSMesh's vectors out of bounds. So
// the geometry is one interleaved dataset [points..., 2] (XY) or [points..., 3] (XYZ), an
// attribute one whole dataset ([points..., 3] for a vector), and a structured grid is
// written as one layer of a 3DSMesh (1 x ny x nx; its attributes declared with a leading
// 1 over the same values). Writers keep such datasets (docs/formats.md, the /xdmf groups).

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
  // scalar: dims = the grid's node dims; vector: the node dims and 3 (interleaved x, y, z).
  DataRef data;
};

struct Grid {
  enum class Topology { structured_2d, polyvertex, triangles, segments };
  Topology topology = Topology::structured_2d;
  double time = 0.0;
  // structured_2d: node counts (ny, nx); polyvertex: point count in nx (ny unused);
  // triangles, segments: the cell count in nx, the node count is the geometry's.
  unsigned long long nx = 0, ny = 0;
  // triangles, segments: the nodes of each cell, [nx, 3] or [nx, 2] (Int).
  DataRef connectivity;
  // Node coordinates, interleaved: dims = the node dims and 2 (XY) or 3 (XYZ).
  DataRef geometry;
  std::vector<Attribute> attributes;
};

// The XDMF readers of ParaView 5.11 do not read hyperslabs alike (the Xdmf3 readers skip
// them, the legacy one misreads those of vectors), so what a sidecar shows of entry k (a
// stage, a snapshot) is whole datasets in the group "<group>/xdmf/NNNNNN" (k from 0),
// written beside the data of record.
std::string viewer_group(const std::string& group, std::size_t entry);

// Writes `xmf_path` (atomically) describing `grids` as a time series; `h5_name` is the
// HDF5 file name as seen from the XDMF file's folder. A reference whose dims do not fit
// its grid is a programming error (assert).
void write_time_series(const std::filesystem::path& xmf_path, const std::string& h5_name,
                       const std::vector<Grid>& grids);
// The same with several grids per time step (a spatial collection at each step, e.g.
// the facet generations of a tracked run); every grid of a step shares the first one's
// time. A step without grids is left out.
void write_time_series(const std::filesystem::path& xmf_path, const std::string& h5_name,
                       const std::vector<std::vector<Grid>>& steps);

}  // namespace grainflow::xdmf
