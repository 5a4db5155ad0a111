#pragma once
// The points and point data of VTK XML PolyData (.vtp) and UnstructuredGrid (.vtu)
// files, and the time series a ParaView collection (.pvd) lists — what DualSPHysics,
// SPHinXsys and ParaView write for particles. Internal to grainflow_compare.
//
// A small reader of the documented format (VTK file formats, "XML File Formats") rather
// than VTK itself: Debian 12's libvtk9-dev depends on a JDK, MPI, GDAL, the MySQL client
// and libhdf5-mpi-dev (beside the serial HDF5 grainflow links), and its python3-vtk9
// conflicts with python3-paraview, which the XDMF reader tests use; all for a few tags and
// three encodings here. Read: DataArray in format ascii, binary (base64,
// header and data encoded together or apart) and appended (raw or base64), UInt32 or
// UInt64 headers, either byte order, uncompressed or zlib-compressed
// (vtkZLibDataCompressor); every Piece, concatenated. Cells and cell data are skipped.
// Not read: LZ4/LZMA compression, the legacy .vtk format.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace grainflow::compare::detail {

struct VtkArray {
  int components = 1;
  std::vector<double> values;  // point-major: values[i * components + c]
};

struct VtkPoints {
  std::vector<double> points;              // x, y, z per point
  std::map<std::string, VtkArray> arrays;  // point data by Name
  std::size_t size() const { return points.size() / 3; }
};

// InputError naming the file and the array for anything unreadable.
VtkPoints read_vtk_points(const std::filesystem::path& path);

struct PvdEntry {
  double time = 0;
  std::filesystem::path file;  // resolved against the .pvd's folder
};

// The DataSet entries (timestep, file) of a .pvd, in time order; entries with a `part`
// other than 0 are kept (one time may name several files, read together).
std::vector<PvdEntry> read_pvd(const std::filesystem::path& path);

}  // namespace grainflow::compare::detail
