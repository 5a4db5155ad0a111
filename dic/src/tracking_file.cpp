#include "grainflow/dic/tracking_file.h"

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <map>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/xdmf.h"
#include "result_layout.h"

namespace grainflow::dic {

namespace fs = std::filesystem;

namespace {

// 2: the /xdmf stacks (interleaved geometry, 3-component vectors); 3: the velocity's
// uncertainty /fields/sigma_vx, sigma_vy.
constexpr int kFormatVersion = 3;

struct FloatField {
  const char* name;
  h5::Meta meta;
  std::vector<double> TrackedField::*values;
};

// The single-precision stacks, in file order.
const std::vector<FloatField>& float_fields() {
  static const std::vector<FloatField> fields{
      {"sigma_u",
       {"px", "standard uncertainty of the accumulated displacement u (NaN: none)"},
       &TrackedField::sigma_ux},
      {"sigma_v",
       {"px", "standard uncertainty of the accumulated displacement v (NaN: none)"},
       &TrackedField::sigma_uy},
      {"sigma_u_reference",
       {"px", "standard uncertainty of the displacement since the reference stage, x (NaN: none)"},
       &TrackedField::sigma_ux_reference},
      {"sigma_v_reference",
       {"px", "standard uncertainty of the displacement since the reference stage, y (NaN: none)"},
       &TrackedField::sigma_uy_reference},
      {"sigma_vx", {"m/s", "standard uncertainty of vx (NaN: none)"}, &TrackedField::sigma_vx},
      {"sigma_vy", {"m/s", "standard uncertainty of vy (NaN: none)"}, &TrackedField::sigma_vy},
      {"fxx", {"-", "deformation gradient dx/dX since stage 0"}, &TrackedField::fxx},
      {"fxy", {"-", "deformation gradient dx/dY since stage 0"}, &TrackedField::fxy},
      {"fyx", {"-", "deformation gradient dy/dX since stage 0"}, &TrackedField::fyx},
      {"fyy", {"-", "deformation gradient dy/dY since stage 0"}, &TrackedField::fyy},
      {"E_xx", {"-", "Green-Lagrange strain xx"}, &TrackedField::exx},
      {"E_yy", {"-", "Green-Lagrange strain yy"}, &TrackedField::eyy},
      {"E_xy", {"-", "Green-Lagrange strain xy (tensor component)"}, &TrackedField::exy},
      {"eng_xx", {"-", "engineering strain xx (stretch - 1)"}, &TrackedField::eng_xx},
      {"eng_yy", {"-", "engineering strain yy (stretch - 1)"}, &TrackedField::eng_yy},
      {"eng_shear",
       {"rad", "engineering shear strain (decrease of the right angle)"},
       &TrackedField::eng_shear},
      {"vx", {"m/s", "velocity since the previous stage, physical x"}, &TrackedField::vx},
      {"vy", {"m/s", "velocity since the previous stage, physical y"}, &TrackedField::vy},
      {"exx", {"1/s", "strain rate xx"}, &TrackedField::rate_xx},
      {"eyy", {"1/s", "strain rate yy"}, &TrackedField::rate_yy},
      {"exy", {"1/s", "strain rate xy (tensor component)"}, &TrackedField::rate_xy},
      {"vorticity", {"1/s", "vorticity dvy/dx - dvx/dy"}, &TrackedField::vorticity},
  };
  return fields;
}

}  // namespace

// The per-stage stacks of one facet generation: the reference grid's under the root,
// a seeded generation's under /generations/<id>.
struct GenerationStacks {
  std::string group;
  int id = 0;
  int nx = 0, ny = 0;
  std::size_t first_stage = 0;  // index in /stages of its first entry
  std::vector<hsize_t> dims;
  h5::Stack<double> x, y, x_m, y_m, u, v;
  std::vector<h5::Stack<float>> floats;
  h5::Stack<float> zncc;
  h5::Stack<std::uint8_t> status;
  h5::Stack<std::int32_t> reference;
  std::vector<double> mesh_x, mesh_y;  // last known positions [px], for the XDMF mesh
  std::size_t stages = 0;

  GenerationStacks(hid_t root, const std::string& g, const TrackedField& field,
                   std::size_t first, const PhysicalParams& physical, bool compress)
      : group(g),
        id(field.generation),
        nx(field.nx),
        ny(field.ny),
        first_stage(first),
        dims{static_cast<hsize_t>(field.ny), static_cast<hsize_t>(field.nx)},
        x(root, g + "/fields/x", dims, {"px", "current position, column"}, compress),
        y(root, g + "/fields/y", dims, {"px", "current position, row (down)"}, compress),
        x_m(root, g + "/fields/x_m", dims,
            {length_unit(physical), "mesh node x: current position, lost facets where last seen"},
            compress),
        y_m(root, g + "/fields/y_m", dims,
            {length_unit(physical), "mesh node y: current position, lost facets where last seen"},
            compress),
        u(root, g + "/fields/u", dims, {"px", "accumulated displacement since seeded, x"}, compress),
        v(root, g + "/fields/v", dims, {"px", "accumulated displacement since seeded, y (down)"},
          compress),
        zncc(root, g + "/fields/zncc", dims, {"-", "zero-normalised cross-correlation"}, compress),
        status(root, g + "/fields/status", dims, {"-", "facet status: " + status_legend()},
               compress),
        reference(root, g + "/fields/reference_stage", dims,
                  {"-", "series position of the facet's reference image (-1: none)"}, compress),
        mesh_x(field.x0),
        mesh_y(field.y0) {
    for (const auto& f : float_fields())
      floats.emplace_back(root, g + "/fields/" + f.name, dims,
                          layout::in_run_units(physical, f.meta), compress);
  }

  // The stacks of an existing file (resume); mesh_x, mesh_y come from the saved state.
  GenerationStacks(hid_t root, const fs::path& path, const std::string& g, int generation,
                   int columns, int rows, std::size_t first)
      : group(g),
        id(generation),
        nx(columns),
        ny(rows),
        first_stage(first),
        dims{static_cast<hsize_t>(rows), static_cast<hsize_t>(columns)},
        x(layout::open_resume_stack<double>(root, path, g + "/fields/x", dims)),
        y(layout::open_resume_stack<double>(root, path, g + "/fields/y", dims)),
        x_m(layout::open_resume_stack<double>(root, path, g + "/fields/x_m", dims)),
        y_m(layout::open_resume_stack<double>(root, path, g + "/fields/y_m", dims)),
        u(layout::open_resume_stack<double>(root, path, g + "/fields/u", dims)),
        v(layout::open_resume_stack<double>(root, path, g + "/fields/v", dims)),
        zncc(layout::open_resume_stack<float>(root, path, g + "/fields/zncc", dims)),
        status(layout::open_resume_stack<std::uint8_t>(root, path, g + "/fields/status", dims)),
        reference(layout::open_resume_stack<std::int32_t>(root, path,
                                                          g + "/fields/reference_stage", dims)) {
    for (const auto& f : float_fields()) {
      floats.push_back(
          layout::open_resume_stack<float>(root, path, g + "/fields/" + f.name, dims));
    }
  }

  // Keeps the first `entries` entries of every stack (InputError when one holds fewer).
  void rewind(hid_t root, const fs::path& path, std::size_t entries) {
    const auto n = static_cast<hsize_t>(entries);
    const auto keep = [&](auto& stack, const std::string& name) {
      if (stack.size() < n) {
        throw InputError(path.string() + ": " + group + name + " holds " +
                         std::to_string(stack.size()) + " entries, the saved state needs " +
                         std::to_string(n) + ": the file is corrupt and cannot be resumed");
      }
      stack.truncate(n);
    };
    keep(x, "/fields/x");
    keep(y, "/fields/y");
    keep(x_m, "/fields/x_m");
    keep(y_m, "/fields/y_m");
    keep(u, "/fields/u");
    keep(v, "/fields/v");
    keep(zncc, "/fields/zncc");
    keep(status, "/fields/status");
    keep(reference, "/fields/reference_stage");
    for (std::size_t k = 0; k < floats.size(); ++k)
      keep(floats[k], std::string("/fields/") + float_fields()[k].name);
    layout::remove_viewer_groups(root, group, entries);
    stages = entries;
  }

  // What the sidecar shows of this entry, whole datasets in its viewer group (undefined
  // values are NaN in the fields already).
  void write_viewer(hid_t root, const TrackedField& s, const std::vector<double>& xy,
                    const PhysicalParams& physical) const {
    const std::size_t n = s.size();
    const std::string at = xdmf::viewer_group(group, stages) + "/";
    const std::vector<hsize_t> vector_dims{dims[0], dims[1], 3};
    h5::write_dataset(root, at + "xy", xy.data(), {dims[0], dims[1], 2},
                      {length_unit(physical), "mesh node (x_m, y_m): the XDMF geometry"});
    const std::vector<bool> all(n, true);
    h5::write_dataset(root, at + "velocity",
                      layout::viewer_vectors(s.vx, s.vy, all, physical, false).data(), vector_dims,
                      {velocity_unit(physical), "velocity (vx, vy, 0)"});
    h5::write_dataset(root, at + "displacement",
                      layout::viewer_vectors(s.ux, s.uy, all, physical, true).data(), vector_dims,
                      {length_unit(physical), "displacement since seeded, physical axes (u, v, 0)"});
    std::vector<float> buffer(n);
    for (const auto& f : float_fields()) {
      const auto& values = s.*(f.values);
      for (std::size_t i = 0; i < n; ++i)
        buffer[i] = static_cast<float>(values[i]);
      h5::write_dataset(root, at + f.name, buffer.data(), dims,
                        layout::in_run_units(physical, f.meta));
    }
    h5::write_dataset(root, at + "zncc", s.zncc.data(), dims,
                      {"-", "zero-normalised cross-correlation"});
    h5::write_dataset(root, at + "reference_stage", s.reference_stage.data(), dims,
                      {"-", "series position of the facet's reference image (-1: none)"});
    std::vector<std::uint8_t> codes(n);
    for (std::size_t i = 0; i < n; ++i)
      codes[i] = static_cast<std::uint8_t>(s.status[i]);
    h5::write_dataset(root, at + "status", codes.data(), dims,
                      {"-", "facet status: " + status_legend()});
  }

  void append(hid_t root, const TrackedField& s, const PhysicalParams& physical) {
    const std::size_t n = s.size();
    std::vector<double> xm(n), ym(n), xy(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isnan(s.x[i])) {
        mesh_x[i] = s.x[i];
        mesh_y[i] = s.y[i];
      }
      physical_position(physical, mesh_x[i], mesh_y[i], &xy[2 * i]);
      xm[i] = xy[2 * i];
      ym[i] = xy[2 * i + 1];
    }
    x.append(s.x.data());
    y.append(s.y.data());
    x_m.append(xm.data());
    y_m.append(ym.data());
    u.append(s.ux.data());
    v.append(s.uy.data());
    std::vector<float> buffer(n);
    const auto& fields = float_fields();
    for (std::size_t k = 0; k < fields.size(); ++k) {
      const auto& values = s.*(fields[k].values);
      for (std::size_t i = 0; i < n; ++i)
        buffer[i] = static_cast<float>(values[i]);
      floats[k].append(buffer.data());
    }
    zncc.append(s.zncc.data());
    std::vector<std::uint8_t> codes(n);
    for (std::size_t i = 0; i < n; ++i)
      codes[i] = static_cast<std::uint8_t>(s.status[i]);
    status.append(codes.data());
    reference.append(s.reference_stage.data());
    write_viewer(root, s, xy, physical);
    ++stages;
  }
};

struct TrackingResultWriter::Impl {
  fs::path path, xmf;
  h5::File file;
  const FacetGrid& grid;
  PhysicalParams physical;
  bool compress = false;
  std::vector<GenerationStacks> generations;  // the reference grid first, then by id
  std::map<int, std::size_t> by_id;
  h5::Stack<std::int64_t> frame_a, frame_b, updates, seeded, valid, recovered, lost;
  h5::Stack<double> dt, time;  // time last: its length is the number of finished stages
  std::vector<double> times;
  int previous_frame = 0;
  std::string config_toml, created;  // for the saved state: whose it is
  bool complete = false;             // a resumed file that was finished
  // Every generation at the saved state, by id: its entries then and its mesh (last
  // known positions).
  struct SavedGeneration {
    std::size_t entries = 0;
    std::vector<double> x, y;
  };
  std::map<int, SavedGeneration> saved;

  Impl(const fs::path& p, const FacetGrid& g, const TrackingFileInfo& info)
      : path(p),
        xmf(sidecar_path(p, ".xmf")),
        file(p, h5::File::Mode::create),
        grid(g),
        physical(info.physical),
        compress(info.compress),
        frame_a(file.id(), "/stages/frame_a", {}, {"-", "previous stage (series position)"}),
        frame_b(file.id(), "/stages/frame_b", {}, {"-", "this stage (series position)"}),
        updates(file.id(), "/stages/reference_updates", {},
                {"-", "facets whose reference moved to this stage"}),
        seeded(file.id(), "/stages/seeded", {}, {"-", "facets seeded at this stage"}),
        valid(file.id(), "/stages/valid", {}, {"-", "facets tracked at this stage (all generations)"}),
        recovered(file.id(), "/stages/recovered", {},
                  {"-", "lost facets recovered from their neighbours (all generations)"}),
        lost(file.id(), "/stages/lost", {},
             {"-", "facets lost and not recovered (generations still tracked)"}),
        dt(file.id(), "/stages/dt", {}, layout::in_run_units(info.physical, {"s", "time since the previous stage"})),
        time(file.id(), "/stages/time", {}, layout::in_run_units(info.physical, {"s", "time of the stage"})) {
    file.write_header("dic", kFormatVersion, info.config_toml);
    const hid_t root = file.id();
    h5::write_attribute(root, "mode", std::string("lagrangian"));
    h5::write_attribute(root, "complete", std::int64_t{0});
    layout::write_calibration(root, g, info.physical, info.images);
    h5::write_attribute(root, "reference_update_scope", tracking_scope_name(info.tracking.scope));
    h5::write_attribute(root, "strain_source", strain_source_name(info.tracking.strain_source));
    h5::write_attribute(root, "seeding", std::int64_t{info.tracking.seed ? 1 : 0});
    h5::write_attribute(root, "fft_wisdom", info.fft_wisdom);
    layout::write_grid(root, g, info.physical, "reference position");
    TrackedField whole;
    whole.nx = g.nx();
    whole.ny = g.ny();
    for (std::size_t i = 0; i < g.size(); ++i) {
      whole.x0.push_back(g.centre_x(i));
      whole.y0.push_back(g.centre_y(i));
    }
    generations.emplace_back(root, "", whole, 0, physical, compress);
    by_id[0] = 0;
    config_toml = info.config_toml;
    created = h5::read_string_attribute(root, "created");
    file.flush();
  }

  // An existing file, to continue (TrackingResultWriter::resume).
  Impl(const fs::path& p, const FacetGrid& g, const TrackingFileInfo& info,
       const ResumeCheck& check)
      : path(p),
        xmf(sidecar_path(p, ".xmf")),
        file(layout::open_for_resume(p, kFormatVersion)),
        grid(g),
        physical(info.physical),
        compress(info.compress),
        frame_a(stage_stack<std::int64_t>("/stages/frame_a")),
        frame_b(stage_stack<std::int64_t>("/stages/frame_b")),
        updates(stage_stack<std::int64_t>("/stages/reference_updates")),
        seeded(stage_stack<std::int64_t>("/stages/seeded")),
        valid(stage_stack<std::int64_t>("/stages/valid")),
        recovered(stage_stack<std::int64_t>("/stages/recovered")),
        lost(stage_stack<std::int64_t>("/stages/lost")),
        dt(stage_stack<double>("/stages/dt")),
        time(stage_stack<double>("/stages/time")),
        config_toml(info.config_toml) {
    const hid_t root = file.id();
    if (!h5::has_attribute(root, "mode") || h5::read_string_attribute(root, "mode") != "lagrangian")
      throw InputError(path.string() + ": an Eulerian result; the Lagrangian mode cannot resume it");
    layout::check_resume_configuration(root, path, check);
    layout::check_resume_grid(root, path, grid);
    created = h5::read_string_attribute(root, "created");
    generations.emplace_back(root, path, "", 0, grid.nx(), grid.ny(), 0);
    by_id[0] = 0;
    std::vector<std::pair<int, std::string>> groups;
    for (const std::string& name : layout::generation_groups(root)) {
      const h5::Handle group(H5Gopen2(root, name.c_str(), H5P_DEFAULT));
      groups.emplace_back(static_cast<int>(h5::read_integer_attribute(group.get(), "generation")),
                          name);
    }
    std::sort(groups.begin(), groups.end());
    for (const auto& [id, name] : groups) {
      const h5::Handle group(H5Gopen2(root, name.c_str(), H5P_DEFAULT));
      const auto first = h5::read_integer_attribute(group.get(), "first_stage");
      const auto dims = h5::dataset_dims(root, name + "/grid/x");
      if (first < 0 || dims.size() != 2)
        throw InputError(path.string() + ": " + name + " is not a facet generation");
      by_id[id] = generations.size();
      generations.emplace_back(root, path, name, id, static_cast<int>(dims[1]),
                               static_cast<int>(dims[0]), static_cast<std::size_t>(first));
    }
    const auto stored = h5::read_dataset<double>(root, "/stages/time").data;
    times.assign(stored.begin(), stored.end());
    complete = h5::read_integer_attribute(root, "complete") != 0;
  }

  template <class T>
  h5::Stack<T> stage_stack(const std::string& name) const {
    return layout::open_resume_stack<T>(file.id(), path, name, {});
  }

  GenerationStacks& stacks_of(const TrackedField& field) {
    const auto known = by_id.find(field.generation);
    if (known != by_id.end())
      return generations[known->second];
    // A generation seeded at this stage: its grid, then its stacks.
    const hid_t root = file.id();
    const std::string group = "/generations/" + std::to_string(field.generation);
    std::vector<std::uint8_t> active(field.size());
    for (std::size_t i = 0; i < field.size(); ++i)
      active[i] = field.status[i] != FacetStatus::masked ? 1 : 0;
    layout::write_grid(root, group, field.nx, field.ny, field.x0, field.y0, active, physical,
                       "reference position (where seeded)");
    const h5::Handle g(H5Gopen2(root, group.c_str(), H5P_DEFAULT));
    h5::write_attribute(g.get(), "generation", std::int64_t{field.generation});
    h5::write_attribute(g.get(), "seeded", std::int64_t{field.seeded});
    h5::write_attribute(g.get(), "first_stage", static_cast<std::int64_t>(times.size()));
    h5::write_attribute(g.get(), "sites",
                        std::vector<double>{static_cast<double>(field.ix0),
                                            static_cast<double>(field.iy0)});
    by_id[field.generation] = generations.size();
    generations.emplace_back(root, group, field, times.size(), physical, compress);
    return generations.back();
  }

  void write_xdmf() {
    static const layout::XdmfLayout sidecar = [] {
      layout::XdmfLayout l{"xy", true, {{"displacement", true}, {"velocity", true}}};
      for (const auto& f : float_fields())
        l.arrays.push_back({f.name});
      l.arrays.push_back({"zncc"});
      l.arrays.push_back({"reference_stage", false, "Int", 4});
      l.arrays.push_back({"status", false, "UChar", 1});
      return l;
    }();
    std::vector<layout::XdmfMesh> meshes;
    for (const GenerationStacks& g : generations)
      meshes.push_back({g.group, g.nx, g.ny, g.first_stage, g.stages});
    if (!xmf.empty())  // none beside a device
      layout::write_xdmf(xmf, path, meshes, times, sidecar);
  }
};

TrackingResultWriter::TrackingResultWriter(const fs::path& path, const FacetGrid& grid,
                                           const TrackingFileInfo& info)
    : impl_(layout::removing_on_failure(
          path, [&] { return std::make_unique<Impl>(path, grid, info); })) {}

TrackingResultWriter::~TrackingResultWriter() = default;

void TrackingResultWriter::append(const TrackedStage& s) {
  auto& m = *impl_;
  // Room for the stage first, so that a full disk leaves the file as the last stage left
  // it (h5::File::reserve): a chunk of each generation's stacks and of the stage stacks.
  std::uint64_t bytes = 16 * 4096 + (std::uint64_t{1} << 16);
  for (const GenerationStacks& g : m.generations) {
    const auto n = static_cast<std::uint64_t>(g.nx) * static_cast<std::uint64_t>(g.ny);
    bytes += (10 + g.floats.size()) * std::max<std::uint64_t>(n * sizeof(double), 4096);
  }
  m.file.reserve(bytes);
  m.generations.front().append(m.file.id(), s, m.physical);
  for (const TrackedField& g : s.generations)
    m.stacks_of(g).append(m.file.id(), g, m.physical);
  const std::int64_t a = m.times.empty() ? s.stage : m.previous_frame, b = s.stage;
  const std::int64_t updates = s.reference_updates, seeded = s.seeded_facets;
  const auto valid = static_cast<std::int64_t>(s.count_all(FacetStatus::valid));
  const auto recovered = static_cast<std::int64_t>(s.count_all(FacetStatus::recovered));
  const auto lost = static_cast<std::int64_t>(s.count_all(FacetStatus::lost));
  m.frame_a.append(&a);
  m.frame_b.append(&b);
  m.updates.append(&updates);
  m.seeded.append(&seeded);
  m.valid.append(&valid);
  m.recovered.append(&recovered);
  m.lost.append(&lost);
  m.dt.append(&s.dt);
  m.time.append(&s.time);
  m.file.flush();
  m.times.push_back(s.time);
  m.previous_frame = s.stage;
  m.write_xdmf();
}

void TrackingResultWriter::finish() {
  h5::write_attribute(impl_->file.id(), "complete", std::int64_t{1});
  impl_->file.flush();
  impl_->write_xdmf();
  std::error_code ec;  // nothing to resume any more
  fs::remove(state_path(impl_->path), ec);
}

TrackingResultWriter::TrackingResultWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TrackingResultWriter::TrackingResultWriter(TrackingResultWriter&&) noexcept = default;
TrackingResultWriter& TrackingResultWriter::operator=(TrackingResultWriter&&) noexcept = default;

TrackingResultWriter TrackingResultWriter::resume(const fs::path& path, const FacetGrid& grid,
                                                  const TrackingFileInfo& info,
                                                  const ResumeCheck& check) {
  return TrackingResultWriter(std::make_unique<Impl>(path, grid, info, check));
}

bool TrackingResultWriter::complete() const {
  return impl_->complete;
}

fs::path TrackingResultWriter::state_path(const fs::path& result_path) {
  fs::path out = result_path;
  out.replace_filename(result_path.stem().string() + "_state.h5");
  return out;
}

namespace {
constexpr const char* kStateKind = "dic_tracking_state";
constexpr int kStateVersion = 1;
}  // namespace

void TrackingResultWriter::checkpoint(TrackerCheckpoint state) {
  auto& m = *impl_;
  state.stages = static_cast<std::int64_t>(m.times.size());
  AtomicOutput out(state_path(m.path));
  try {
    h5::File f(out.temp_path(), h5::File::Mode::create);
    f.write_header(kStateKind, kStateVersion, m.config_toml);
    const hid_t root = f.id();
    h5::write_attribute(root, "result_created", m.created);
    h5::write_attribute(root, "stages", state.stages);
    const auto rows = [](std::size_t size, int per) {
      return std::vector<hsize_t>{static_cast<hsize_t>(size / static_cast<std::size_t>(per)),
                                  static_cast<hsize_t>(per)};
    };
    h5::write_dataset(root, "/counters", state.counters.data(),
                      {static_cast<hsize_t>(state.counters.size())}, {"-", "tracker counters"});
    h5::write_dataset(root, "/generations", state.generations.data(),
                      rows(state.generations.size(), TrackerCheckpoint::kIntsPerGeneration),
                      {"-", "id, seeded, ix0, iy0, nx, ny, alive"});
    h5::write_dataset(root, "/facet_ints", state.facet_ints.data(),
                      rows(state.facet_ints.size(), TrackerCheckpoint::kIntsPerFacet),
                      {"-", "state, tracked before, reference, x0, y0, stages on reference"});
    h5::write_dataset(root, "/facet_reals", state.facet_reals.data(),
                      rows(state.facet_reals.size(), TrackerCheckpoint::kRealsPerFacet),
                      {"-", "origin, offset, F_ref, warp, increment, position, previous, zncc"});
    for (const GenerationStacks& g : m.generations) {
      const std::string id = std::to_string(g.id);
      const std::vector<hsize_t> dims{static_cast<hsize_t>(g.mesh_x.size())};
      h5::write_dataset(root, "/mesh/" + id + "/x", g.mesh_x.data(), dims,
                        {"px", "last known positions"});
      h5::write_dataset(root, "/mesh/" + id + "/y", g.mesh_y.data(), dims,
                        {"px", "last known positions"});
      const h5::Handle group(H5Gopen2(root, ("/mesh/" + id).c_str(), H5P_DEFAULT));
      h5::write_attribute(group.get(), "entries", static_cast<std::int64_t>(g.stages));
    }
    f.close();
  } catch (const Error& error) {
    out.rethrow_named(error);
  }
  out.commit();
}

TrackerCheckpoint TrackingResultWriter::saved_state() const {
  auto& m = *impl_;
  const fs::path state = state_path(m.path);
  if (!fs::exists(state)) {
    throw InputError(m.path.string() + ": no saved tracking state (" + state.string() +
                     "): the run stopped before its first checkpoint; rerun it without resume");
  }
  h5::File f = h5::open_grainflow_file(state, kStateKind, nullptr, kStateVersion);
  const hid_t root = f.id();
  if (h5::read_string_attribute(root, "result_created") != m.created) {
    throw InputError(state.string() + " is the saved state of another run than " +
                     m.path.string() + ": cannot resume from it");
  }
  TrackerCheckpoint c;
  c.stages = h5::read_integer_attribute(root, "stages");
  if (c.stages < 1 || static_cast<std::size_t>(c.stages) > m.times.size()) {
    throw InputError(state.string() + ": saved at stage " + std::to_string(c.stages) + ", but " +
                     m.path.string() + " holds " + std::to_string(m.times.size()) +
                     " stages: cannot resume from it");
  }
  c.counters = h5::read_dataset<std::int64_t>(root, "/counters").data;
  c.generations = h5::read_dataset<std::int32_t>(root, "/generations").data;
  c.facet_ints = h5::read_dataset<std::int32_t>(root, "/facet_ints").data;
  c.facet_reals = h5::read_dataset<double>(root, "/facet_reals").data;
  m.saved.clear();
  for (const auto& [id, index] : m.by_id) {
    const std::string group = "/mesh/" + std::to_string(id);
    if (!h5::exists(root, group))
      continue;  // seeded after the checkpoint: rewind removes it
    const h5::Handle g(H5Gopen2(root, group.c_str(), H5P_DEFAULT));
    const std::int64_t entries = h5::read_integer_attribute(g.get(), "entries");
    if (entries < 0)
      throw InputError(state.string() + ": " + group + " holds a negative entry count");
    m.saved[id] = {static_cast<std::size_t>(entries),
                   h5::read_dataset<double>(root, group + "/x").data,
                   h5::read_dataset<double>(root, group + "/y").data};
  }
  return c;
}

void TrackingResultWriter::rewind(std::size_t stages) {
  auto& m = *impl_;
  const hid_t root = m.file.id();
  std::vector<GenerationStacks> kept;
  std::map<int, std::size_t> kept_ids;
  for (auto& [id, index] : m.by_id) {
    GenerationStacks& g = m.generations[index];
    if (g.first_stage >= stages) {  // seeded after the saved state: seeded again
      H5Ldelete(root, g.group.c_str(), H5P_DEFAULT);
      continue;
    }
    const auto then = m.saved.find(id);
    const auto points = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
    if (then == m.saved.end() || then->second.x.size() != points ||
        then->second.y.size() != points || then->second.entries > stages - g.first_stage) {
      throw InputError(state_path(m.path).string() + " does not match generation " +
                       std::to_string(id) + " of " + m.path.string() + ": cannot resume from it");
    }
    // A generation no longer tracked at the saved state stopped growing before it.
    g.rewind(m.file.id(), m.path, then->second.entries);
    g.mesh_x = then->second.x;
    g.mesh_y = then->second.y;
    kept_ids[id] = kept.size();
    kept.push_back(std::move(g));
  }
  m.generations = std::move(kept);
  m.by_id = std::move(kept_ids);
  const auto n = static_cast<hsize_t>(stages);
  for (auto* stack : {&m.frame_a, &m.frame_b, &m.updates, &m.seeded, &m.valid, &m.recovered,
                      &m.lost}) {
    stack->truncate(n);
  }
  m.dt.truncate(n);
  m.time.truncate(n);
  m.times.resize(stages);
  m.previous_frame =
      static_cast<int>(h5::read_dataset<std::int64_t>(root, "/stages/frame_b").data.at(stages - 1));
  layout::count_resume(root);
  m.file.flush();
  m.write_xdmf();
  layout::restore_fft_plans(root, m.path);
}

std::size_t TrackingResultWriter::stages_written() const {
  return impl_->times.size();
}

const fs::path& TrackingResultWriter::xdmf_path() const {
  return impl_->xmf;
}

void write_stage_csv(const fs::path& path, const TrackedStage& stage,
                     const std::string& velocity_units) {
  std::string text =
      "x0 [px], y0 [px], x [px], y [px], ux [px], uy [px], exx [-], eyy [-], exy [-], vx [" +
      velocity_units + "], vy [" + velocity_units +
      "], zncc [-], reference [-], status [-], generation [-], sigma_u [px], sigma_v [px], "
      "sigma_vx [" +
      velocity_units + "], sigma_vy [" + velocity_units + "]\n";
  std::size_t rows = stage.size();
  for (const TrackedField& g : stage.generations)
    rows += g.size();
  text.reserve(text.size() + rows * 220);
  char line[512];
  const auto write = [&](const TrackedField& s) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      std::snprintf(
          line, sizeof line,
          "%.1f, %.1f, %.4f, %.4f, %.4f, %.4f, %.6g, %.6g, %.6g, %.9g, %.9g, %.5f, %d, %d, %d, "
          "%.6g, %.6g, %.6g, %.6g\n",
          s.x0[i], s.y0[i], s.x[i], s.y[i], s.ux[i], s.uy[i], s.exx[i], s.eyy[i], s.exy[i], s.vx[i],
          s.vy[i], static_cast<double>(s.zncc[i]), s.reference_stage[i],
          static_cast<int>(s.status[i]), s.generation, s.sigma_ux[i], s.sigma_uy[i], s.sigma_vx[i],
          s.sigma_vy[i]);
      text += line;
    }
  };
  write(stage);
  for (const TrackedField& g : stage.generations)
    write(g);
  write_text_file_atomic(path, text);
}

fs::path stage_csv_path(const fs::path& result_path, std::size_t stage) {
  return layout::numbered_csv_path(result_path, "stage", stage);
}

}  // namespace grainflow::dic
