#include "grainflow/dic/tracking_file.h"

#include <cmath>
#include <cstdio>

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
  std::vector<double> TrackedStage::*values;
};

// The single-precision stacks, in file order.
const std::vector<FloatField>& float_fields() {
  static const std::vector<FloatField> fields{
      {"fxx", {"-", "deformation gradient dx/dX since stage 0"}, &TrackedStage::fxx},
      {"fxy", {"-", "deformation gradient dx/dY since stage 0"}, &TrackedStage::fxy},
      {"fyx", {"-", "deformation gradient dy/dX since stage 0"}, &TrackedStage::fyx},
      {"fyy", {"-", "deformation gradient dy/dY since stage 0"}, &TrackedStage::fyy},
      {"E_xx", {"-", "Green-Lagrange strain xx"}, &TrackedStage::exx},
      {"E_yy", {"-", "Green-Lagrange strain yy"}, &TrackedStage::eyy},
      {"E_xy", {"-", "Green-Lagrange strain xy (tensor component)"}, &TrackedStage::exy},
      {"eng_xx", {"-", "engineering strain xx (stretch - 1)"}, &TrackedStage::eng_xx},
      {"eng_yy", {"-", "engineering strain yy (stretch - 1)"}, &TrackedStage::eng_yy},
      {"eng_shear",
       {"rad", "engineering shear strain (decrease of the right angle)"},
       &TrackedStage::eng_shear},
      {"vx", {"m/s", "velocity since the previous stage, physical x"}, &TrackedStage::vx},
      {"vy", {"m/s", "velocity since the previous stage, physical y"}, &TrackedStage::vy},
      {"exx", {"1/s", "strain rate xx"}, &TrackedStage::rate_xx},
      {"eyy", {"1/s", "strain rate yy"}, &TrackedStage::rate_yy},
      {"exy", {"1/s", "strain rate xy (tensor component)"}, &TrackedStage::rate_xy},
      {"vorticity", {"1/s", "vorticity dvy/dx - dvx/dy"}, &TrackedStage::vorticity},
  };
  return fields;
}

}  // namespace

struct TrackingResultWriter::Impl {
  fs::path path, xmf;
  h5::File file;
  const FacetGrid& grid;
  PhysicalParams physical;
  std::vector<hsize_t> dims;
  h5::Stack<double> x, y, x_m, y_m, u, v;
  std::vector<h5::Stack<float>> floats;
  h5::Stack<float> zncc;
  h5::Stack<std::uint8_t> status;
  h5::Stack<std::int32_t> reference;
  h5::Stack<std::int64_t> frame_a, frame_b, updates, valid, recovered, lost;
  h5::Stack<double> dt, time;  // time last: its length is the number of finished stages
  std::vector<double> times;
  std::vector<double> mesh_x, mesh_y;  // last known positions [px], for the XDMF mesh
  int previous_frame = 0;

  Impl(const fs::path& p, const FacetGrid& g, const TrackingFileInfo& info)
      : path(p),
        xmf(fs::path(p).replace_extension(".xmf")),
        file(p, h5::File::Mode::create),
        grid(g),
        physical(info.physical),
        dims{static_cast<hsize_t>(g.ny()), static_cast<hsize_t>(g.nx())},
        x(file.id(), "/fields/x", dims, {"px", "current position, column"}, info.compress),
        y(file.id(), "/fields/y", dims, {"px", "current position, row (down)"}, info.compress),
        x_m(file.id(), "/fields/x_m", dims,
            {"m", "mesh node x: current position, lost facets where last seen"}, info.compress),
        y_m(file.id(), "/fields/y_m", dims,
            {"m", "mesh node y: current position, lost facets where last seen"}, info.compress),
        u(file.id(), "/fields/u", dims, {"px", "accumulated displacement since stage 0, x"},
          info.compress),
        v(file.id(), "/fields/v", dims, {"px", "accumulated displacement since stage 0, y (down)"},
          info.compress),
        zncc(file.id(), "/fields/zncc", dims, {"-", "zero-normalised cross-correlation"},
             info.compress),
        status(file.id(), "/fields/status", dims, {"-", "facet status: " + status_legend()},
               info.compress),
        reference(file.id(), "/fields/reference_stage", dims,
                  {"-", "series position of the facet's reference image (-1: none)"},
                  info.compress),
        frame_a(file.id(), "/stages/frame_a", {}, {"-", "previous stage (series position)"}),
        frame_b(file.id(), "/stages/frame_b", {}, {"-", "this stage (series position)"}),
        updates(file.id(), "/stages/reference_updates", {},
                {"-", "facets whose reference moved to this stage"}),
        valid(file.id(), "/stages/valid", {}, {"-", "facets tracked at this stage"}),
        recovered(file.id(), "/stages/recovered", {},
                  {"-", "lost facets recovered from their neighbours"}),
        lost(file.id(), "/stages/lost", {}, {"-", "facets lost and not recovered"}),
        dt(file.id(), "/stages/dt", {}, {"s", "time since the previous stage"}),
        time(file.id(), "/stages/time", {}, {"s", "time of the stage"}) {
    file.write_header("dic", kFormatVersion, info.config_toml);
    const hid_t root = file.id();
    h5::write_attribute(root, "mode", std::string("lagrangian"));
    h5::write_attribute(root, "complete", std::int64_t{0});
    layout::write_calibration(root, g, info.physical, info.images);
    h5::write_attribute(root, "reference_update_scope", tracking_scope_name(info.tracking.scope));
    h5::write_attribute(root, "strain_source", strain_source_name(info.tracking.strain_source));

    layout::write_grid(root, g, info.physical, "reference position");
    for (const auto& f : float_fields()) {
      floats.emplace_back(root, std::string("/fields/") + f.name, dims, f.meta, info.compress);
    }
    mesh_x.resize(g.size());
    mesh_y.resize(g.size());
    for (std::size_t i = 0; i < g.size(); ++i) {
      mesh_x[i] = g.centre_x(i);
      mesh_y[i] = g.centre_y(i);
    }
    file.flush();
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
    layout::write_xdmf(xmf, path, grid, times, sidecar);
  }
};

TrackingResultWriter::TrackingResultWriter(const fs::path& path, const FacetGrid& grid,
                                           const TrackingFileInfo& info)
    : impl_(layout::removing_on_failure(
          path, [&] { return std::make_unique<Impl>(path, grid, info); })) {}

TrackingResultWriter::~TrackingResultWriter() = default;

void TrackingResultWriter::append(const TrackedStage& s) {
  auto& m = *impl_;
  const std::size_t n = m.grid.size();
  std::vector<double> xm(n), ym(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isnan(s.x[i])) {
      m.mesh_x[i] = s.x[i];
      m.mesh_y[i] = s.y[i];
    }
    xm[i] = (m.mesh_x[i] - m.physical.origin_x) * m.physical.metres_per_px;
    const double dy = (m.mesh_y[i] - m.physical.origin_y) * m.physical.metres_per_px;
    ym[i] = m.physical.y_up ? -dy : dy;
  }
  m.x.append(s.x.data());
  m.y.append(s.y.data());
  m.x_m.append(xm.data());
  m.y_m.append(ym.data());
  m.u.append(s.ux.data());
  m.v.append(s.uy.data());
  std::vector<float> buffer(n);
  const auto& fields = float_fields();
  for (std::size_t k = 0; k < fields.size(); ++k) {
    const auto& values = s.*(fields[k].values);
    for (std::size_t i = 0; i < n; ++i)
      buffer[i] = static_cast<float>(values[i]);
    m.floats[k].append(buffer.data());
  }
  m.zncc.append(s.zncc.data());
  std::vector<std::uint8_t> status(n);
  for (std::size_t i = 0; i < n; ++i)
    status[i] = static_cast<std::uint8_t>(s.status[i]);
  m.status.append(status.data());
  m.reference.append(s.reference_stage.data());
  const std::int64_t a = m.times.empty() ? s.stage : m.previous_frame, b = s.stage;
  const std::int64_t updates = s.reference_updates;
  const auto valid = static_cast<std::int64_t>(s.count(FacetStatus::valid));
  const auto recovered = static_cast<std::int64_t>(s.count(FacetStatus::recovered));
  const auto lost = static_cast<std::int64_t>(s.count(FacetStatus::lost));
  m.frame_a.append(&a);
  m.frame_b.append(&b);
  m.updates.append(&updates);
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

void write_stage_csv(const fs::path& path, const FacetGrid& grid, const TrackedStage& s) {
  std::string text =
      "x0 [px], y0 [px], x [px], y [px], ux [px], uy [px], exx [-], eyy [-], exy [-], vx [m/s], "
      "vy [m/s], zncc [-], reference [-], status [-]\n";
  text.reserve(text.size() + grid.size() * 160);
  char line[512];
  for (std::size_t i = 0; i < grid.size(); ++i) {
    std::snprintf(
        line, sizeof line,
        "%.1f, %.1f, %.4f, %.4f, %.4f, %.4f, %.6g, %.6g, %.6g, %.9g, %.9g, %.5f, %d, %d\n",
        grid.centre_x(i), grid.centre_y(i), s.x[i], s.y[i], s.ux[i], s.uy[i], s.exx[i], s.eyy[i],
        s.exy[i], s.vx[i], s.vy[i], static_cast<double>(s.zncc[i]), s.reference_stage[i],
        static_cast<int>(s.status[i]));
    text += line;
  }
  write_text_file_atomic(path, text);
}

fs::path stage_csv_path(const fs::path& result_path, std::size_t stage) {
  return layout::numbered_csv_path(result_path, "stage", stage);
}

}  // namespace grainflow::dic
