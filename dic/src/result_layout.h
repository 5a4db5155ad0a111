#pragma once
// What the Eulerian (result_file.cpp) and Lagrangian (tracking_file.cpp) result files
// share (docs/formats.md): the root attributes of the calibration and facet geometry,
// the /grid datasets, and the rule that a file whose writer fails half-way is removed.

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "grainflow/common/h5.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"
#include "grainflow/dic/result_file.h"

namespace grainflow::dic::layout {

// images, fps, frame_stride, scale, origin, y_axis, start_time, length_unit, time_unit,
// facet_size, step.
void write_calibration(hid_t root, const FacetGrid& grid, const PhysicalParams& physical,
                       const std::string& images);

// The unit the run writes for a quantity whose SI unit is `si` ("m", "s", "m/s", "1/s"):
// `si` itself, except in a run without a scale or frame rate (length_unit, time_unit);
// any other unit ("px", "-") is returned as it is.
std::string run_unit(const PhysicalParams& physical, const std::string& si);
// `meta` with its units in the run's units.
h5::Meta in_run_units(const PhysicalParams& physical, h5::Meta meta);

// /grid/x, y [px], x_m, y_m [m] and active; `what` names the positions ("facet centre",
// "reference position").
void write_grid(hid_t root, const FacetGrid& grid, const PhysicalParams& physical,
                const std::string& what);
// The same datasets under `group` ("/generations/1") for nx x ny points at (x, y) [px].
void write_grid(hid_t root, const std::string& group, int nx, int ny, const std::vector<double>& x,
                const std::vector<double>& y, const std::vector<std::uint8_t>& active,
                const PhysicalParams& physical, const std::string& what);

// The viewer's copy of a pair of image-axis displacement or physical velocity fields:
// [n, 3] interleaved, z = 0, NaN where `shown` is false. `to_physical` turns image-axis
// pixels into physical metres (scale, y direction); otherwise the values are copied.
std::vector<float> viewer_vectors(const std::vector<double>& x, const std::vector<double>& y,
                                  const std::vector<bool>& shown, const PhysicalParams& physical,
                                  bool to_physical);

// What the sidecar shows of stage k is in the group xdmf::viewer_group(group, k)
// (common/xdmf.h). Removes the viewer groups of entries >= `keep` (resume).
void remove_viewer_groups(hid_t root, const std::string& group, std::size_t keep);

// The XDMF sidecar of a facet-grid result: one 2DSMesh per finished stage (`times`),
// its interleaved node coordinates `geometry` (float64 [ny, nx, 2]) a fixed dataset or,
// with `moving`, a dataset of that name in each stage's viewer group; `arrays` are
// datasets in each stage's viewer group, [ny, nx] for a scalar and [ny, nx, 3] for a
// vector.
struct XdmfArray {
  std::string name;
  bool vector = false;
  std::string number_type = "Float";
  int precision = 4;
};
struct XdmfLayout {
  std::string geometry;
  bool moving = false;
  std::vector<XdmfArray> arrays;
};
void write_xdmf(const std::filesystem::path& xmf, const std::filesystem::path& h5,
                const FacetGrid& grid, const std::vector<double>& times, const XdmfLayout& layout);

// Several meshes of that layout in one sidecar (a tracked run's facet generations): mesh
// m's datasets are those of `layout` under `group` ("" for the root, "/generations/1"),
// its stacks hold the stages first_stage .. first_stage + stages - 1, and each stage
// shows the meshes that hold it.
struct XdmfMesh {
  std::string group;
  int nx = 0, ny = 0;
  std::size_t first_stage = 0, stages = 0;
};
void write_xdmf(const std::filesystem::path& xmf, const std::filesystem::path& h5,
                const std::vector<XdmfMesh>& meshes, const std::vector<double>& times,
                const XdmfLayout& layout);

// The groups /generations/<id> of a tracking result (seeded facet generations), in the
// file's order; empty when there are none.
std::vector<std::string> generation_groups(hid_t root);

// Resuming a result file (DicResultWriter::resume, TrackingResultWriter::resume).
// The file opened read-write after checking it is a DIC result of format `version` with
// the attributes a resume reads (InputError naming it otherwise).
h5::File open_for_resume(const std::filesystem::path& path, int version);
// ConfigError naming the first key where check.config and the stored configuration
// differ (run-only keys aside).
void check_resume_configuration(hid_t root, const std::filesystem::path& path,
                                const ResumeCheck& check);
// InputError when /grid/active is not this grid's.
void check_resume_grid(hid_t root, const std::filesystem::path& path, const FacetGrid& grid);
// An existing stack of the given entry shape (InputError: missing or another shape).
template <class T>
h5::Stack<T> open_resume_stack(hid_t root, const std::filesystem::path& path,
                               const std::string& name, const std::vector<hsize_t>& frame_dims);
// The first run's FFT plans (root attribute fft_wisdom), or a warning that they are lost.
void restore_fft_plans(hid_t root, const std::filesystem::path& path);
// Marks the file as not complete and counts the resume (root attribute `resumed`).
void count_resume(hid_t root);

// "run_pair_0007.csv" next to "run.h5" for what = "pair", index 7.
std::filesystem::path numbered_csv_path(const std::filesystem::path& result, const char* what,
                                        std::size_t index);

// Runs `make`, which creates the file at `path`; when it throws, a regular file left at
// `path` (the first bytes of a header, a truncated older result) is removed before the
// error passes on. Devices and pipes are never removed.
template <typename Make>
auto removing_on_failure(const std::filesystem::path& path, Make&& make) -> decltype(make()) {
  try {
    return make();
  } catch (...) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec))
      std::filesystem::remove(path, ec);
    throw;
  }
}

}  // namespace grainflow::dic::layout
