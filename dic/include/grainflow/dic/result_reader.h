#pragma once
// Reading a DIC result file (kind "dic", docs/formats.md) back: the grid, the physical
// calibration and any field of any finished pair. The number of finished pairs is the
// length of /stages/time, so a file of an interrupted run reads like a shorter one.
//
// Threading: HDF5 is not thread-safe; use a reader from one thread.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "grainflow/common/h5.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/field.h"
#include "grainflow/dic/image_series.h"

namespace grainflow::dic {

class DicResultReader {
 public:
  // InputError naming the file when it is missing, not HDF5, or not a DIC result.
  explicit DicResultReader(const std::filesystem::path& path);

  const std::filesystem::path& path() const { return path_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  std::size_t size() const { return static_cast<std::size_t>(nx_) * ny_; }
  // Facet centres [px], row-major ny x nx.
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  int facet_width() const { return facet_width_; }
  int facet_height() const { return facet_height_; }
  int integration_k() const { return integration_k_; }
  const PhysicalParams& physical() const { return physical_; }
  const std::string& images() const { return images_; }
  // The clock the times and velocities came from, the root attribute `clock`: "time
  // stamps" (the camera file's per-frame stamps) or "frame rate" (also for files written
  // before the attribute).
  const std::string& clock() const { return clock_; }
  // The image series the run read (source, start, end, stride), to find a pair's images:
  // frame_a()/frame_b() are positions in it.
  const ImageSeriesParams& series() const { return series_; }
  const std::string& config_toml() const { return config_; }
  bool complete() const { return complete_; }
  // A Lagrangian run (tracking_file.h): the grid holds the reference positions, each
  // stage the current ones; u, v are accumulated since stage 0 and frame_b() is the stage.
  bool lagrangian() const { return lagrangian_; }

  std::size_t pairs() const { return time_.size(); }
  const std::vector<double>& time() const { return time_; }  // pair midpoints [s]
  const std::vector<double>& dt() const { return dt_; }      // [s]
  const std::vector<std::int64_t>& frame_a() const { return frame_a_; }
  const std::vector<std::int64_t>& frame_b() const { return frame_b_; }
  // The noise level per image each pair's uncertainties were computed with [grey levels]
  // (uncertainty.h); NaN for every pair of a file written before it was stored.
  const std::vector<double>& noise_level() const { return noise_level_; }

  // One field ("u", "v", "vx", "vy", "exx", "zncc", ...) of one pair, row-major; an
  // InputError names the field or the pair when it is not there.
  std::vector<double> field(const std::string& name, std::size_t pair) const;
  // The same at the precision the file stores it: field() rounds to float32, which loses
  // the float64 positions and displacements of a Lagrangian run.
  std::vector<double> field_as_stored(const std::string& name, std::size_t pair) const;
  std::vector<FacetStatus> status(std::size_t pair) const;
  h5::Meta meta(const std::string& name) const;
  // Whether the file holds the field /fields/<name> (files before format 3 hold no
  // sigma_*).
  bool has_field(const std::string& name) const;

  // The seeded facet generations of a Lagrangian run (/generations/<id>), by id: the
  // sites (ix0, iy0, nx x ny) of the grid they cover, their reference positions and the
  // stages (pair indices) first_stage .. first_stage + stages - 1 they were tracked at.
  struct Generation {
    int id = 0;
    int seeded = 0;  // series position of its first stage
    int ix0 = 0, iy0 = 0, nx = 0, ny = 0;
    std::size_t first_stage = 0, stages = 0;
    std::vector<double> x0, y0;  // [px]
    bool holds(std::size_t pair) const { return pair >= first_stage && pair < first_stage + stages; }
  };
  const std::vector<Generation>& generations() const { return generations_; }
  // A field of a generation at a pair it holds (InputError otherwise).
  std::vector<double> field(const std::string& name, std::size_t pair, const Generation& g) const;
  std::vector<FacetStatus> status(std::size_t pair, const Generation& g) const;

 private:
  std::filesystem::path path_;
  h5::File file_;
  int nx_ = 0, ny_ = 0, facet_width_ = 0, facet_height_ = 0, integration_k_ = 1;
  std::vector<double> x_, y_, time_, dt_, noise_level_;
  std::vector<std::int64_t> frame_a_, frame_b_;
  PhysicalParams physical_;
  ImageSeriesParams series_;
  std::string images_, config_, clock_ = "frame rate";
  bool complete_ = false;
  bool lagrangian_ = false;
  std::vector<Generation> generations_;

  void read_generations();
  // Entry `index` of the stack `dataset` (of `points` values per entry) as T.
  template <typename T>
  std::vector<T> entry(const std::string& dataset, std::size_t index, std::size_t points) const;
};

}  // namespace grainflow::dic
