#include "grainflow/dic/tracking_file.h"

#include <cmath>
#include <cstdio>
#include <map>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/h5.h"
#include "result_layout.h"

namespace grainflow::dic {

namespace fs = std::filesystem;

namespace {

constexpr int kFormatVersion = 1;

struct FloatField {
  const char* name;
  h5::Meta meta;
  std::vector<double> TrackedField::*values;
};

// The single-precision stacks, in file order.
const std::vector<FloatField>& float_fields() {
  static const std::vector<FloatField> fields{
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
                   std::size_t first, bool compress)
      : group(g),
        nx(field.nx),
        ny(field.ny),
        first_stage(first),
        dims{static_cast<hsize_t>(field.ny), static_cast<hsize_t>(field.nx)},
        x(root, g + "/fields/x", dims, {"px", "current position, column"}, compress),
        y(root, g + "/fields/y", dims, {"px", "current position, row (down)"}, compress),
        x_m(root, g + "/fields/x_m", dims,
            {"m", "mesh node x: current position, lost facets where last seen"}, compress),
        y_m(root, g + "/fields/y_m", dims,
            {"m", "mesh node y: current position, lost facets where last seen"}, compress),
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
      floats.emplace_back(root, g + "/fields/" + f.name, dims, f.meta, compress);
  }

  void append(const TrackedField& s, const PhysicalParams& physical) {
    const std::size_t n = s.size();
    std::vector<double> xm(n), ym(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isnan(s.x[i])) {
        mesh_x[i] = s.x[i];
        mesh_y[i] = s.y[i];
      }
      xm[i] = (mesh_x[i] - physical.origin_x) * physical.metres_per_px;
      const double dy = (mesh_y[i] - physical.origin_y) * physical.metres_per_px;
      ym[i] = physical.y_up ? -dy : dy;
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

  Impl(const fs::path& p, const FacetGrid& g, const TrackingFileInfo& info)
      : path(p),
        xmf(fs::path(p).replace_extension(".xmf")),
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
        dt(file.id(), "/stages/dt", {}, {"s", "time since the previous stage"}),
        time(file.id(), "/stages/time", {}, {"s", "time of the stage"}) {
    file.write_header("dic", kFormatVersion, info.config_toml);
    const hid_t root = file.id();
    h5::write_attribute(root, "mode", std::string("lagrangian"));
    h5::write_attribute(root, "complete", std::int64_t{0});
    layout::write_calibration(root, g, info.physical, info.images);
    h5::write_attribute(root, "reference_update_scope", tracking_scope_name(info.tracking.scope));
    h5::write_attribute(root, "strain_source", strain_source_name(info.tracking.strain_source));
    h5::write_attribute(root, "seeding", std::int64_t{info.tracking.seed ? 1 : 0});
    layout::write_grid(root, g, info.physical, "reference position");
    TrackedField whole;
    whole.nx = g.nx();
    whole.ny = g.ny();
    for (std::size_t i = 0; i < g.size(); ++i) {
      whole.x0.push_back(g.centre_x(i));
      whole.y0.push_back(g.centre_y(i));
    }
    generations.emplace_back(root, "", whole, 0, compress);
    by_id[0] = 0;
    file.flush();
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
    generations.emplace_back(root, group, field, times.size(), compress);
    return generations.back();
  }

  void write_xdmf() {
    static const layout::XdmfLayout sidecar{
        "/fields/x_m",
        "/fields/y_m",
        true,
        {{"displacement", "u", "v", 8}, {"velocity", "vx", "vy"}},
        {{"E_xx"},
         {"E_yy"},
         {"E_xy"},
         {"eng_xx"},
         {"eng_yy"},
         {"eng_shear"},
         {"exx"},
         {"eyy"},
         {"exy"},
         {"vorticity"},
         {"zncc"},
         {"reference_stage", "Int", 4},
         {"status", "UChar", 1}}};
    std::vector<layout::XdmfMesh> meshes;
    for (const GenerationStacks& g : generations)
      meshes.push_back({g.group, g.nx, g.ny, g.first_stage, g.stages});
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
  m.generations.front().append(s, m.physical);
  for (const TrackedField& g : s.generations)
    m.stacks_of(g).append(g, m.physical);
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
}

std::size_t TrackingResultWriter::stages_written() const {
  return impl_->times.size();
}

const fs::path& TrackingResultWriter::xdmf_path() const {
  return impl_->xmf;
}

void write_stage_csv(const fs::path& path, const TrackedStage& stage) {
  std::string text =
      "x0 [px], y0 [px], x [px], y [px], ux [px], uy [px], exx [-], eyy [-], exy [-], vx [m/s], "
      "vy [m/s], zncc [-], reference [-], status [-], generation [-]\n";
  std::size_t rows = stage.size();
  for (const TrackedField& g : stage.generations)
    rows += g.size();
  text.reserve(text.size() + rows * 170);
  char line[512];
  const auto write = [&](const TrackedField& s) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      std::snprintf(
          line, sizeof line,
          "%.1f, %.1f, %.4f, %.4f, %.4f, %.4f, %.6g, %.6g, %.6g, %.9g, %.9g, %.5f, %d, %d, %d\n",
          s.x0[i], s.y0[i], s.x[i], s.y[i], s.ux[i], s.uy[i], s.exx[i], s.eyy[i], s.exy[i],
          s.vx[i], s.vy[i], static_cast<double>(s.zncc[i]), s.reference_stage[i],
          static_cast<int>(s.status[i]), s.generation);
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
