#include "grainflow/dic/result_file.h"

#include <algorithm>
#include <limits>
#include <cstdio>
#include <cstring>
#include <optional>
#include <sstream>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/log.h"
#include "grainflow/common/xdmf.h"
#include "grainflow/dic/fft_correlator.h"
#include "result_layout.h"

namespace grainflow::dic {

namespace fs = std::filesystem;

namespace {

// 2: the /xdmf group (interleaved geometry, 3-component vectors, NaN where not valid).
// 3: the standard uncertainties /fields/sigma_u, sigma_v, sigma_vx, sigma_vy and
//    /stages/noise_level (readers of files 1 and 2 find no such fields).
constexpr int kFormatVersion = 3;

// The viewer's copies in /xdmf/NNNNNN (docs/formats.md): the scalars with NaN where a
// facet is not valid.
const char* const kViewerScalars[] = {"exx", "eyy", "exy", "vorticity"};
// ... and the uncertainties, in their own units.
const char* const kViewerUncertainties[] = {"sigma_u", "sigma_v", "sigma_vx", "sigma_vy"};

struct FieldStack {
  std::string name;
  h5::Stack<float> stack;
};

const std::pair<const char*, h5::Meta> kFieldSpecs[] = {
    {"u", {"px", "horizontal displacement"}},
    {"v", {"px", "vertical displacement (down)"}},
    {"vx", {"m/s", "velocity, physical x"}},
    {"vy", {"m/s", "velocity, physical y"}},
    {"dudx", {"-", "displacement gradient du/dx (IC-GN, image axes)"}},
    {"dudy", {"-", "displacement gradient du/dy (IC-GN, image axes)"}},
    {"dvdx", {"-", "displacement gradient dv/dx (IC-GN, image axes)"}},
    {"dvdy", {"-", "displacement gradient dv/dy (IC-GN, image axes)"}},
    {"exx", {"1/s", "strain rate xx"}},
    {"eyy", {"1/s", "strain rate yy"}},
    {"exy", {"1/s", "strain rate xy (tensor component)"}},
    {"vorticity", {"1/s", "vorticity dvy/dx - dvx/dy"}},
    {"zncc", {"-", "zero-normalised cross-correlation"}},
    {"peak_ratio", {"-", "highest / second correlation peak"}},
    {"sigma_u", {"px", "standard uncertainty of u (IC-GN Hessian and image noise; NaN: none)"}},
    {"sigma_v", {"px", "standard uncertainty of v (IC-GN Hessian and image noise; NaN: none)"}},
    {"sigma_vx", {"m/s", "standard uncertainty of vx (NaN: none)"}},
    {"sigma_vy", {"m/s", "standard uncertainty of vy (NaN: none)"}},
};

const h5::Meta kShapeOrderMeta{
    "-", "IC-GN shape function of the facet: 1 first order, 2 second order (0: no iteration)"};

}  // namespace

struct DicResultWriter::Impl {
  fs::path path, xmf;
  h5::File file;
  const FacetGrid& grid;
  std::vector<hsize_t> dims;
  bool pair_csv = false;
  bool complete = false;  // resumed a file that was already complete
  std::vector<FieldStack> fields;
  std::optional<h5::Stack<std::uint8_t>> status;
  std::optional<h5::Stack<std::int32_t>> iterations;
  std::optional<h5::Stack<std::uint8_t>> shape_order;
  std::optional<h5::Stack<std::int64_t>> frame_a, frame_b;
  std::optional<h5::Stack<double>> noise_level;
  std::optional<h5::Stack<double>> dt, time;  // time last: its length counts finished pairs
  std::vector<double> times;
  PhysicalParams physical;

  // A new file.
  Impl(const fs::path& p, const FacetGrid& g, const ResultFileInfo& info)
      : path(p),
        xmf(sidecar_path(p, ".xmf")),
        file(p, h5::File::Mode::create),
        grid(g),
        dims{static_cast<hsize_t>(g.ny()), static_cast<hsize_t>(g.nx())},
        pair_csv(info.pair_csv),
        physical(info.physical) {
    file.write_header("dic", kFormatVersion, info.config_toml);
    const hid_t root = file.id();
    h5::write_attribute(root, "complete", std::int64_t{0});
    h5::write_attribute(root, "resumed", std::int64_t{0});
    h5::write_attribute(root, "fft_wisdom", info.fft_wisdom);
    layout::write_calibration(root, g, info.physical, info.images);
    layout::write_grid(root, g, info.physical, "facet centre");

    for (const auto& [name, meta] : kFieldSpecs) {
      fields.push_back({name, h5::Stack<float>(root, std::string("/fields/") + name, dims,
                                               layout::in_run_units(physical, meta),
                                               info.compress)});
    }
    status.emplace(root, "/fields/status", dims, h5::Meta{"-", "facet status: " + status_legend()},
                   info.compress);
    iterations.emplace(root, "/fields/iterations", dims, h5::Meta{"-", "IC-GN iterations"},
                       info.compress);
    shape_order.emplace(root, "/fields/shape_order", dims, kShapeOrderMeta, info.compress);
    frame_a.emplace(root, "/stages/frame_a", std::vector<hsize_t>{},
                    h5::Meta{"-", "first frame of the pair (series position)"});
    frame_b.emplace(root, "/stages/frame_b", std::vector<hsize_t>{},
                    h5::Meta{"-", "second frame of the pair (series position)"});
    noise_level.emplace(root, "/stages/noise_level", std::vector<hsize_t>{},
                        h5::Meta{"grey levels",
                                 "noise standard deviation per image the uncertainties were "
                                 "computed with (estimated or given; NaN: none)"});
    dt.emplace(root, "/stages/dt", std::vector<hsize_t>{},
               layout::in_run_units(physical, {"s", "time between the frames of the pair"}));
    time.emplace(root, "/stages/time", std::vector<hsize_t>{},
                 layout::in_run_units(physical, {"s", "time of the pair (midpoint)"}));
    write_viewer_geometry(root);
    file.flush();
  }

  // An existing file, to continue (DicResultWriter::resume).
  Impl(const fs::path& p, const FacetGrid& g, const ResultFileInfo& info, const ResumeCheck& check)
      : path(p),
        xmf(sidecar_path(p, ".xmf")),
        file(layout::open_for_resume(p, kFormatVersion)),
        grid(g),
        dims{static_cast<hsize_t>(g.ny()), static_cast<hsize_t>(g.nx())},
        pair_csv(info.pair_csv),
        physical(info.physical) {
    const hid_t root = file.id();
    layout::check_resume_configuration(root, path, check);
    layout::check_resume_grid(root, path, grid);
    for (const auto& [name, meta] : kFieldSpecs)
      fields.push_back({name, layout::open_resume_stack<float>(root, path, std::string("/fields/") + name, dims)});
    status.emplace(layout::open_resume_stack<std::uint8_t>(root, path, "/fields/status", dims));
    iterations.emplace(layout::open_resume_stack<std::int32_t>(root, path, "/fields/iterations", dims));
    if (h5::exists(root, "/fields/shape_order")) {
      shape_order.emplace(
          layout::open_resume_stack<std::uint8_t>(root, path, "/fields/shape_order", dims));
    } else {
      // A file from before the order was recorded: every refined facet in it was first order.
      shape_order.emplace(root, "/fields/shape_order", dims, kShapeOrderMeta, info.compress);
      const auto done = h5::read_dataset<std::int32_t>(root, "/fields/iterations").data;
      const std::size_t frame = static_cast<std::size_t>(g.nx()) * g.ny();
      std::vector<std::uint8_t> order(frame);
      for (hsize_t k = 0; k < iterations->size(); ++k) {
        for (std::size_t i = 0; i < frame; ++i)
          order[i] = done[k * frame + i] > 0 ? 1 : 0;
        shape_order->append(order.data());
      }
    }
    frame_a.emplace(layout::open_resume_stack<std::int64_t>(root, path, "/stages/frame_a", {}));
    frame_b.emplace(layout::open_resume_stack<std::int64_t>(root, path, "/stages/frame_b", {}));
    noise_level.emplace(layout::open_resume_stack<double>(root, path, "/stages/noise_level", {}));
    dt.emplace(layout::open_resume_stack<double>(root, path, "/stages/dt", {}));
    time.emplace(layout::open_resume_stack<double>(root, path, "/stages/time", {}));

    // /stages/time is appended last: every other stack holds at least its entries, and
    // any entry beyond them is a pair the kill interrupted.
    hsize_t finished = time->size();
    auto check_length = [&](hsize_t size, const std::string& name) {
      if (size < finished) {
        throw InputError(path.string() + ": " + name + " holds " + std::to_string(size) +
                         " entries, /stages/time " + std::to_string(finished) +
                         ": the file is corrupt and cannot be resumed");
      }
    };
    for (const auto& f : fields)
      check_length(f.stack.size(), "/fields/" + f.name);
    check_length(status->size(), "/fields/status");
    check_length(iterations->size(), "/fields/iterations");
    check_length(shape_order->size(), "/fields/shape_order");
    check_length(frame_a->size(), "/stages/frame_a");
    check_length(frame_b->size(), "/stages/frame_b");
    check_length(noise_level->size(), "/stages/noise_level");
    check_length(dt->size(), "/stages/dt");
    if (finished > check.pairs.size()) {
      throw InputError(path.string() + " holds " + std::to_string(finished) +
                       " pairs, this run has " + std::to_string(check.pairs.size()) +
                       ": the image series changed");
    }
    const auto a = h5::read_dataset<std::int64_t>(root, "/stages/frame_a").data;
    const auto b = h5::read_dataset<std::int64_t>(root, "/stages/frame_b").data;
    for (hsize_t k = 0; k < finished; ++k) {
      if (a[k] != check.pairs[k].first || b[k] != check.pairs[k].second) {
        throw InputError(path.string() + ": pair " + std::to_string(k) + " is frames " +
                         std::to_string(a[k]) + "+" + std::to_string(b[k]) + " there, " +
                         std::to_string(check.pairs[k].first) + "+" +
                         std::to_string(check.pairs[k].second) + " here: the image series changed");
      }
    }
    complete = h5::read_integer_attribute(root, "complete") != 0;
    if (complete && finished == check.pairs.size()) {
      const auto stored = h5::read_dataset<double>(root, "/stages/time").data;
      times.assign(stored.begin(), stored.end());
      return;  // nothing to do, nothing to change
    }
    complete = false;
    // A pair counts as finished once everything it writes exists; its CSV comes last.
    while (pair_csv && finished > 0 && !fs::exists(pair_csv_path(path, finished - 1)))
      --finished;

    for (auto& f : fields)
      f.stack.truncate(finished);
    status->truncate(finished);
    iterations->truncate(finished);
    shape_order->truncate(finished);
    frame_a->truncate(finished);
    frame_b->truncate(finished);
    noise_level->truncate(finished);
    dt->truncate(finished);
    time->truncate(finished);
    // A viewer group is written before /stages/time: one beyond the finished pairs is
    // the interrupted pair's; a missing one (before `finished`) is a corrupt file.
    layout::remove_viewer_groups(root, "", finished);
    for (hsize_t k = 0; k < finished; ++k) {
      if (!h5::exists(root, xdmf::viewer_group("", k))) {
        throw InputError(path.string() + ": no " + xdmf::viewer_group("", k) +
                         ": the file is corrupt and cannot be resumed");
      }
    }
    const auto stored = h5::read_dataset<double>(root, "/stages/time").data;
    times.assign(stored.begin(), stored.end());
    layout::count_resume(root);
    file.flush();
    write_xdmf();
    layout::restore_fft_plans(root, path);
  }

  const std::vector<double>& values_of(const std::string& name, const PairResult& r) const {
    const Field& f = r.field;
    const Kinematics& k = r.kinematics;
    if (name == "u")
      return f.u;
    if (name == "v")
      return f.v;
    if (name == "vx")
      return k.vx;
    if (name == "vy")
      return k.vy;
    if (name == "dudx")
      return f.dudx;
    if (name == "dudy")
      return f.dudy;
    if (name == "dvdx")
      return f.dvdx;
    if (name == "dvdy")
      return f.dvdy;
    if (name == "exx")
      return k.strain.exx;
    if (name == "eyy")
      return k.strain.eyy;
    if (name == "exy")
      return k.strain.exy;
    if (name == "sigma_u")
      return f.sigma_u;
    if (name == "sigma_v")
      return f.sigma_v;
    if (name == "sigma_vx")
      return k.sigma_vx;
    if (name == "sigma_vy")
      return k.sigma_vy;
    return k.strain.vorticity;
  }

  // /xdmf/xy: the facet centres in physical axes, interleaved (the XDMF geometry).
  void write_viewer_geometry(hid_t root) const {
    std::vector<double> xy(2 * grid.size());
    for (std::size_t i = 0; i < grid.size(); ++i)
      physical_position(physical, grid.centre_x(i), grid.centre_y(i), &xy[2 * i]);
    h5::write_dataset(root, "/xdmf/xy", xy.data(), {dims[0], dims[1], 2},
                      {length_unit(physical), "facet centre (x, y), physical axes: the XDMF geometry"});
  }

  void append_viewer(const PairResult& r, std::size_t index) {
    const std::size_t n = grid.size();
    const hid_t root = file.id();
    const std::string group = xdmf::viewer_group("", index) + "/";
    std::vector<bool> shown(n);
    for (std::size_t i = 0; i < n; ++i) {
      const FacetStatus s = r.field.status[i];
      shown[i] = s == FacetStatus::valid || s == FacetStatus::replaced;
    }
    const std::vector<hsize_t> vector_dims{dims[0], dims[1], 3};
    h5::write_dataset(
        root, group + "velocity",
        layout::viewer_vectors(r.kinematics.vx, r.kinematics.vy, shown, physical, false).data(),
        vector_dims, {velocity_unit(physical), "velocity (vx, vy, 0), NaN where not valid"});
    h5::write_dataset(root, group + "displacement",
                      layout::viewer_vectors(r.field.u, r.field.v, shown, physical, true).data(),
                      vector_dims,
                      {length_unit(physical), "displacement in physical axes (u, v, 0) scale, NaN where not valid"});
    std::vector<float> buffer(n);
    for (const char* name : kViewerScalars) {
      const auto& values = values_of(name, r);
      for (std::size_t i = 0; i < n; ++i)
        buffer[i] = shown[i] ? static_cast<float>(values[i]) : std::numeric_limits<float>::quiet_NaN();
      h5::write_dataset(root, group + name, buffer.data(), dims,
                        {rate_unit(physical), std::string(name) + ", NaN where not valid"});
    }
    for (const char* name : kViewerUncertainties) {
      const auto& values = values_of(name, r);
      for (std::size_t i = 0; i < n; ++i)
        buffer[i] = shown[i] ? static_cast<float>(values[i]) : std::numeric_limits<float>::quiet_NaN();
      const bool velocity = name[std::strlen(name) - 2] == 'v';
      h5::write_dataset(root, group + name, buffer.data(), dims,
                        {velocity ? velocity_unit(physical) : std::string("px"),
                         std::string(name) + ", standard uncertainty, NaN where none"});
    }
    h5::write_dataset(root, group + "zncc", r.field.zncc.data(), dims,
                      {"-", "zero-normalised cross-correlation"});
    std::vector<std::uint8_t> codes(n);
    for (std::size_t i = 0; i < n; ++i)
      codes[i] = static_cast<std::uint8_t>(r.field.status[i]);
    h5::write_dataset(root, group + "status", codes.data(), dims,
                      {"-", "facet status: " + status_legend()});
  }

  void write_xdmf() {
    static const layout::XdmfLayout sidecar{"/xdmf/xy",
                                            false,
                                            {{"velocity", true},
                                             {"displacement", true},
                                             {"exx"},
                                             {"eyy"},
                                             {"exy"},
                                             {"vorticity"},
                                             {"sigma_u"},
                                             {"sigma_v"},
                                             {"sigma_vx"},
                                             {"sigma_vy"},
                                             {"zncc"},
                                             {"status", false, "UChar", 1}}};
    if (!xmf.empty())  // none beside a device
      layout::write_xdmf(xmf, path, grid, times, sidecar);
  }
};

DicResultWriter::DicResultWriter(const fs::path& path, const FacetGrid& grid,
                                 const ResultFileInfo& info)
    : impl_(layout::removing_on_failure(
          path, [&] { return std::make_unique<Impl>(path, grid, info); })) {}

DicResultWriter::DicResultWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

DicResultWriter DicResultWriter::resume(const fs::path& path, const FacetGrid& grid,
                                        const ResultFileInfo& info, const ResumeCheck& check) {
  return DicResultWriter(std::make_unique<Impl>(path, grid, info, check));
}

DicResultWriter::~DicResultWriter() = default;
DicResultWriter::DicResultWriter(DicResultWriter&&) noexcept = default;
DicResultWriter& DicResultWriter::operator=(DicResultWriter&&) noexcept = default;

void DicResultWriter::append(const PairResult& result) {
  auto& m = *impl_;
  const std::size_t n = m.grid.size();
  // Room for the pair first, so that a full disk leaves the file as the last pair left it
  // (h5::File::reserve): a chunk of every stack (one entry, or 4 KiB of small ones).
  const std::uint64_t entry = std::max<std::uint64_t>(n * sizeof(double), 4096);
  m.file.reserve((m.fields.size() + 23) * entry + (std::uint64_t{1} << 16));
  std::vector<float> buffer(n);
  for (auto& f : m.fields) {
    if (f.name == "zncc") {
      f.stack.append(result.field.zncc.data());
      continue;
    }
    if (f.name == "peak_ratio") {
      f.stack.append(result.field.peak_ratio.data());
      continue;
    }
    const auto& values = m.values_of(f.name, result);
    for (std::size_t i = 0; i < n; ++i)
      buffer[i] = static_cast<float>(values[i]);
    f.stack.append(buffer.data());
  }
  std::vector<std::uint8_t> status(n);
  for (std::size_t i = 0; i < n; ++i)
    status[i] = static_cast<std::uint8_t>(result.field.status[i]);
  m.status->append(status.data());
  m.iterations->append(result.field.iterations.data());
  m.shape_order->append(result.field.shape_order.data());
  const std::int64_t a = result.pair.first, b = result.pair.second;
  m.frame_a->append(&a);
  m.frame_b->append(&b);
  m.append_viewer(result, m.times.size());
  m.noise_level->append(&result.field.noise_level);
  m.dt->append(&result.kinematics.dt);
  m.time->append(&result.kinematics.time);
  m.file.flush();
  m.times.push_back(result.kinematics.time);
  m.write_xdmf();
  if (m.pair_csv)
    write_pair_csv(pair_csv_path(m.path, m.times.size() - 1), m.grid, result,
                   velocity_unit(m.physical));
}

void DicResultWriter::finish() {
  h5::write_attribute(impl_->file.id(), "complete", std::int64_t{1});
  impl_->file.flush();
  impl_->write_xdmf();
}

std::size_t DicResultWriter::pairs_written() const {
  return impl_->times.size();
}
bool DicResultWriter::complete() const {
  return impl_->complete;
}
const fs::path& DicResultWriter::xdmf_path() const {
  return impl_->xmf;
}

void write_pair_csv(const fs::path& path, const FacetGrid& grid, const PairResult& result,
                    const std::string& velocity_units) {
  std::string text = "x [px], y [px], u [px], v [px], vx [" + velocity_units + "], vy [" +
                     velocity_units + "], zncc [-], status [-], sigma_u [px], sigma_v [px], " +
                     "sigma_vx [" + velocity_units + "], sigma_vy [" + velocity_units + "]\n";
  text.reserve(text.size() + grid.size() * 96);
  char line[256];
  for (std::size_t i = 0; i < grid.size(); ++i) {
    std::snprintf(line, sizeof line,
                  "%.1f, %.1f, %.6f, %.6f, %.9g, %.9g, %.5f, %d, %.6g, %.6g, %.6g, %.6g\n",
                  grid.centre_x(i), grid.centre_y(i), result.field.u[i], result.field.v[i],
                  result.kinematics.vx[i], result.kinematics.vy[i],
                  static_cast<double>(result.field.zncc[i]),
                  static_cast<int>(result.field.status[i]), result.field.sigma_u[i],
                  result.field.sigma_v[i], result.kinematics.sigma_vx[i],
                  result.kinematics.sigma_vy[i]);
    text += line;
  }
  write_text_file_atomic(path, text);
}

fs::path pair_csv_path(const fs::path& result_path, std::size_t pair) {
  return layout::numbered_csv_path(result_path, "pair", pair);
}

}  // namespace grainflow::dic
