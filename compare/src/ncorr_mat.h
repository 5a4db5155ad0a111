#pragma once
// Ncorr's saved analysis (Blaber, Adair & Antoniou 2015, Exp. Mech. 55:1105; the "save
// data" MAT file of ncorr_2D_matlab) read through libmatio. Ncorr saves the variable
// data_dic_save, a struct whose field `displacements` is a struct array with one element
// per current image, each holding plot_u_ref_formatted and plot_v_ref_formatted: the
// displacement from the reference image of the material point at every spacing+1-th
// pixel of the reference image (row r, column c at pixel (c, r)(spacing + 1), image axes,
// y down), in `units` (pixtounits units per pixel), and roi_ref_formatted, the region of
// interest on that reduced grid (a class object whose `mask` libmatio reads where MATLAB
// saved it as a struct). Its field `dispinfo` holds spacing, radius (of the subsets),
// pixtounits and units. The "cur" variants (the same motion on the current image's grid)
// are not read. Internal to grainflow_compare.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace grainflow::compare::detail {

struct NcorrFrame {
  std::vector<double> u, v;          // [px] since the reference image, row-major rows x cols
  std::vector<std::uint8_t> inside;  // 1 where the point is in the region of interest
};

struct NcorrResult {
  int rows = 0, cols = 0;
  int spacing = 0;    // the points are spacing + 1 px apart
  double radius = 0;  // subset radius [px]; 0 where the file has none
  double pixtounits = 1;
  std::string units;  // as Ncorr writes it ("pixels", "mm", ...)
  // False where no frame's roi_ref_formatted could be read as a mask (a MATLAB class
  // object): `inside` then marks the points whose displacement is not exactly 0, Ncorr's
  // value outside the region.
  bool roi_read = true;
  std::vector<NcorrFrame> frames;  // one per current image
};

// Whether the MAT file `path` holds Ncorr's data_dic_save (false without libmatio).
bool is_ncorr_mat(const std::filesystem::path& path);

// InputError naming the file and the field for a file that is not an Ncorr result, a field
// that is missing or of another size than the first frame's plot_u_ref_formatted.
NcorrResult read_ncorr_mat(const std::filesystem::path& path);

}  // namespace grainflow::compare::detail
