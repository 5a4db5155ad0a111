#pragma once
// The DIC result file (kind "dic", layout in docs/formats.md): the facet grid once, then
// one entry per frame pair appended to extendible stacks and flushed, so a killed or
// failed run keeps every finished pair; an XDMF sidecar (name.xmf) rewritten after each
// pair so ParaView opens whatever is finished; and per-pair CSV files on request.
// A run that was killed or interrupted continues in the same file (resume): the writer
// reopens it, drops whatever lies beyond the last finished pair and appends from there,
// so the file ends up as an uninterrupted run would have written it.
//
// Threading: HDF5 is not thread-safe; use a writer from one thread.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "grainflow/common/config.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/facet_grid.h"

namespace grainflow::dic {

struct ResultFileInfo {
  std::string config_toml;  // the resolved configuration, stored in the file
  std::string images;       // the image series as given
  PhysicalParams physical;
  bool compress = false;
  bool pair_csv = false;   // also write every pair as CSV (pair_csv_path, write_pair_csv)
  std::string fft_wisdom;  // the FFT plans of the run (export_fft_wisdom), kept for resume
};

// What a resumed file is checked against.
struct ResumeCheck {
  const config::Config* config = nullptr;  // this run's resolved configuration
  // Keys that may differ from the stored configuration: those that do not change what is
  // computed (thread count, the resume switch, the output path).
  std::vector<std::string> run_only_keys;
  std::vector<FramePair> pairs;  // the pairs this run correlates, in order
};

class DicResultWriter {
 public:
  // Creates `path` (and its folder) and writes the grid. OutputError naming the file.
  DicResultWriter(const std::filesystem::path& path, const FacetGrid& grid,
                  const ResultFileInfo& info);
  ~DicResultWriter();
  DicResultWriter(DicResultWriter&&) noexcept;
  DicResultWriter& operator=(DicResultWriter&&) noexcept;
  DicResultWriter(const DicResultWriter&) = delete;
  DicResultWriter& operator=(const DicResultWriter&) = delete;

  // Reopens `path`, written by an earlier run of the same configuration that did not
  // finish, to append the pairs after its last finished one. Checks, in this order:
  //  - it is a DIC result file of this format (InputError naming it: not HDF5, another
  //    kind, corrupt, stacks of unequal length);
  //  - it was written with check.config, up to check.run_only_keys (ConfigError naming
  //    the first key that differs and both values);
  //  - its grid and its finished pairs are those of this run (InputError: the images or
  //    the mask changed).
  // A complete file is left untouched (complete() is true). Otherwise the stacks are cut
  // to the last finished pair (the length of /stages/time; with pair_csv, the last pair
  // whose CSV exists), the XDMF sidecar is rewritten to match, and the FFT plans stored
  // in the file are imported (import_fft_wisdom) so that correlators made afterwards
  // repeat the first run's results bit for bit; a warning says so if they cannot be.
  static DicResultWriter resume(const std::filesystem::path& path, const FacetGrid& grid,
                                const ResultFileInfo& info, const ResumeCheck& check);

  // Appends one pair, flushes, rewrites the XDMF sidecar, then writes the pair's CSV.
  void append(const PairResult& result);
  // Marks the file complete (root attribute `complete` = 1) and closes it.
  void finish();
  // Pairs in the file (after resume: those kept from the first run, then the new ones).
  std::size_t pairs_written() const;
  // The file was complete when resume() opened it: there is nothing to add.
  bool complete() const;
  const std::filesystem::path& xdmf_path() const;

 private:
  struct Impl;
  explicit DicResultWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Writes one pair as CSV (atomically) with the header
// "x [px], y [px], u [px], v [px], vx [m/s], vy [m/s], zncc [-], status [-], sigma_u [px],
// sigma_v [px], sigma_vx [m/s], sigma_vy [m/s]" (the velocities in `velocity_units`,
// velocity_unit() of the run; the uncertainties last, so the columns before them are
// where they always were); status is the numeric code of field.h, "nan" an uncertainty
// that is not known.
void write_pair_csv(const std::filesystem::path& path, const FacetGrid& grid,
                    const PairResult& result, const std::string& velocity_units = "m/s");

// "run_pair_0007.csv" next to "run.h5" for pair 7.
std::filesystem::path pair_csv_path(const std::filesystem::path& result_path, std::size_t pair);

}  // namespace grainflow::dic
