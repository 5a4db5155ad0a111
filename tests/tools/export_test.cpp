// `grainflow export` of a small correlate result (a translation of (0.4, -0.2) px per
// frame on a 7 x 5 facet grid, y axis up, origin off the corner) read back by readers that
// did not write it: compare's readers of other tools' CSV and Tecplot fields and of VTK
// particle collections, HDF5 for the MATLAB file. Each must give the result's own values
// (NaN where a facet is not usable) to 1e-9; the bad outputs are refused and leave nothing.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "grainflow/common/h5.h"
#include "grainflow/compare/external_measurement.h"
#include "grainflow/compare/external_simulation.h"
#include "grainflow/dic/result_reader.h"
#include "run_program.h"

namespace fs = std::filesystem;
using namespace grainflow;
using test::run_grainflow;

namespace {

const fs::path& scratch() {
  static const fs::path dir = test::process_scratch("grainflow_export_test");
  return dir;
}

std::string q(const fs::path& p) {
  std::string quoted(1, '\'');
  quoted += p.string();
  quoted += '\'';
  return quoted;
}

// Four frames, 128 x 96 px: facets 32 px every 16 px make a grid of 7 x 5.
const fs::path& series() {
  static const fs::path pattern = [] {
    const fs::path p = scratch() / "img" / "f_%02d.png";
    const auto r = run_grainflow(
        "synth -q --motion translation --ux 0.4 --uy -0.2 --frames 4 --image.width 128 "
        "--image.height 96 -o " +
        q(p) + " --truth " + q(scratch() / "img" / "truth.h5"));
    REQUIRE(r.exit_code == 0);
    return p;
  }();
  return pattern;
}

fs::path correlate(const std::string& name, const std::string& options) {
  const fs::path file = scratch() / (name + ".h5");
  if (!fs::exists(file)) {
    const auto r = run_grainflow("correlate -q --images " + q(series()) + " --facet 32 --step 16 " +
                                 options + " -o " + q(file));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
  return file;
}

// Scaled, y up, origin at pixel (10, 80).
const fs::path& scaled() {
  static const fs::path file =
      correlate("scaled", "--fps 1000 --scale 0.1 --camera.y_axis up --camera.origin 10,80");
  return file;
}

void export_ok(const std::string& arguments) {
  const auto r = run_grainflow("export -q " + arguments);
  INFO(arguments << "\n" << r.output);
  REQUIRE(r.exit_code == 0);
}

bool usable(dic::FacetStatus s) {
  return s == dic::FacetStatus::valid || s == dic::FacetStatus::replaced ||
         s == dic::FacetStatus::recovered;
}

// Equal to 1e-9 of the value (or of `reference` where the value is near zero), or both NaN.
bool same(double a, double b, double reference) {
  if (std::isnan(a) || std::isnan(b))
    return std::isnan(a) && std::isnan(b);
  return std::abs(a - b) <= 1e-9 * std::max(std::abs(b), reference);
}

// The velocity of one stage in image axes (what compare's readers give), 0 where unusable.
struct Expected {
  std::vector<double> vx, vy;
  std::vector<std::uint8_t> usable;
};
Expected expected(const dic::DicResultReader& r, std::size_t stage) {
  Expected e;
  e.vx = r.field("vx", stage);
  e.vy = r.field("vy", stage);
  for (const auto s : r.status(stage))
    e.usable.push_back(usable(s));
  for (std::size_t i = 0; i < e.vx.size(); ++i) {
    if (!e.usable[i])
      e.vx[i] = e.vy[i] = 0;
    else if (r.physical().y_up)
      e.vy[i] = -e.vy[i];
  }
  return e;
}

// A vector file series read back through compare's reader of other tools' fields: the same
// velocities at the same physical points.
void check_measurement(const dic::DicResultReader& r, const std::string& pattern,
                       const std::vector<std::size_t>& stages,
                       compare::ExternalMeasurementParams params) {
  for (const std::size_t k : stages)
    params.times.push_back(r.time()[k]);
  const compare::MeasurementSeries m = compare::open_external_measurement(pattern, params);
  REQUIRE(m.layout.centre_x.size() == static_cast<std::size_t>(r.nx()));
  REQUIRE(m.layout.centre_y.size() == static_cast<std::size_t>(r.ny()));
  const double step = std::abs(r.x()[1] - r.x()[0]) * r.physical().metres_per_px;
  double worst_position = 0;
  for (int iy = 0; iy < r.ny(); ++iy) {
    for (int ix = 0; ix < r.nx(); ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy * r.nx() + ix);
      double mine[2], theirs[2] = {m.layout.centre_x[static_cast<std::size_t>(ix)],
                                   m.layout.centre_y[static_cast<std::size_t>(iy)]};
      dic::physical_position(r.physical(), r.x()[i], r.y()[i], mine);
      // Pixel files are taken as image pixels as they are; lengths map back through the
      // reader's calibration.
      if (!params.scale)
        dic::physical_position(m.physical, theirs[0], theirs[1], theirs);
      worst_position = std::max({worst_position, std::abs(mine[0] - theirs[0]) / step,
                                 std::abs(mine[1] - theirs[1]) / step});
    }
  }
  CHECK(worst_position < 1e-9);
  std::size_t compared = 0;
  for (std::size_t n = 0; n < stages.size(); ++n) {
    const Expected e = expected(r, stages[n]);
    const compare::MeasuredStage got = m.load(n);
    double reference = 0;
    for (const double v : e.vx)
      reference = std::max(reference, std::abs(v));
    for (std::size_t i = 0; i < e.vx.size(); ++i) {
      INFO("stage " << stages[n] << " facet " << i);
      REQUIRE(got.usable[i] == e.usable[i]);
      CHECK(same(got.vx[i], e.vx[i], reference));
      CHECK(same(got.vy[i], e.vy[i], reference));
      compared += e.usable[i];
    }
  }
  CHECK(compared > stages.size() * 20);  // most of the 35 facets of a stage are valid
}

compare::ExternalMeasurementParams y_up_params() {
  compare::ExternalMeasurementParams p;
  p.y_up = true;
  return p;
}

}  // namespace

TEST_CASE("CSV export reads back through compare's CSV reader", "[export]") {
  const dic::DicResultReader r(scaled());
  REQUIRE(r.pairs() == 3);
  REQUIRE(r.nx() == 7);
  REQUIRE(r.ny() == 5);
  const fs::path dir = scratch() / "csv";
  export_ok(q(scaled()) + " -o " + q(dir / "v_%04d.csv"));
  for (int k = 0; k < 3; ++k)
    CHECK(fs::exists(dir / ("v_000" + std::to_string(k) + ".csv")));
  CHECK_FALSE(fs::exists(dir / "v_0003.csv"));
  check_measurement(r, (dir / "v_%04d.csv").string(), {0, 1, 2}, y_up_params());

  const std::string text = test::file_text(dir / "v_0001.csv");
  const std::string header = text.substr(0, text.find('\n'));
  CHECK(header ==
        "stage [-], time [s], x [m], y [m], u [m], v [m], vx [m/s], vy [m/s], exx [1/s], "
        "eyy [1/s], exy [1/s], vorticity [1/s], zncc [-], status [-], sigma_u [m], "
        "sigma_v [m], sigma_vx [m/s], sigma_vy [m/s]");
  // Every row carries its stage and time; u is the displacement in metres, physical axes
  // (y up: the image's -0.2 px per frame is +0.02 mm).
  std::istringstream rows(text.substr(text.find('\n') + 1));
  std::size_t valid_rows = 0;
  for (std::string line; std::getline(rows, line);) {
    double stage = 0, time = 0, x = 0, y = 0, u = 0, v = 0;
    REQUIRE(std::sscanf(line.c_str(), "%lf, %lf, %lf, %lf, %lf, %lf", &stage, &time, &x, &y, &u,
                        &v) == 6);
    CHECK(stage == 1);
    CHECK(time == Approx(r.time()[1]).epsilon(1e-11));
    if (std::isfinite(u)) {
      CHECK(u == Approx(0.4e-4).margin(0.05e-4));
      CHECK(v == Approx(0.2e-4).margin(0.05e-4));
      ++valid_rows;
    }
  }
  CHECK(valid_rows > 20);

  // One long file, unusable facets left out: one row per usable facet of every stage.
  const fs::path all = scratch() / "csv_all" / "v.csv";
  export_ok(q(scaled()) + " -o " + q(all) + " --invalid omit");
  std::size_t usable_facets = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    for (const auto s : r.status(k))
      usable_facets += usable(s);
  }
  const std::string long_text = test::file_text(all);
  CHECK(test::occurrences(long_text, "\n") == usable_facets + 1);
}

TEST_CASE("Tecplot export reads back through compare's Tecplot reader", "[export]") {
  const dic::DicResultReader r(scaled());
  const fs::path dir = scratch() / "tecplot";
  export_ok(q(scaled()) + " -o " + q(dir / "v_%04d.dat"));
  check_measurement(r, (dir / "v_%04d.dat").string(), {0, 1, 2}, y_up_params());

  // One stage into one file.
  export_ok(q(scaled()) + " -o " + q(dir / "stage1.dat") + " --stage 1");
  check_measurement(r, (dir / "stage1.dat").string(), {1}, y_up_params());

  // Every stage into one file: a zone per stage, with its time.
  export_ok(q(scaled()) + " -o " + q(dir / "all.tec"));
  const std::string text = test::file_text(dir / "all.tec");
  CHECK(text.rfind("TITLE = \"grainflow export of scaled.h5\"\nVARIABLES = \"x [m]\", \"y [m]\"",
                   0) == 0);
  CHECK(test::occurrences(text, "\nZONE T=") == 3);
  CHECK(test::occurrences(text, "I=7, J=5, DATAPACKING=POINT") == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t at = text.find("ZONE T=\"stage " + std::to_string(k) + "\"");
    REQUIRE(at != std::string::npos);
    const std::size_t t = text.find("SOLUTIONTIME=", at);
    CHECK(std::stod(text.substr(t + 13)) == Approx(r.time()[k]).epsilon(1e-11));
  }
}

TEST_CASE("MATLAB v7.3 export: header, orientation, classes and values", "[export]") {
  const dic::DicResultReader r(scaled());
  const fs::path file = scratch() / "mat" / "run.mat";
  export_ok(q(scaled()) + " -o " + q(file));

  // MATLAB's 128-byte header at the start of the 512-byte user block.
  char header[128];
  {
    std::ifstream in(file, std::ios::binary);
    in.read(header, sizeof header);
    REQUIRE(in.gcount() == 128);
  }
  CHECK(std::string(header, 19) == "MATLAB 7.3 MAT-file");
  CHECK(std::string(header, 116).find("HDF5 schema 1.00 .") != std::string::npos);
  CHECK(header[124] == 0x00);
  CHECK(header[125] == 0x02);
  CHECK(header[126] == 'I');
  CHECK(header[127] == 'M');

  h5::File f(file, h5::File::Mode::read);
  const hid_t root = f.id();
  {
    h5::Handle fcpl(H5Fget_create_plist(root));
    hsize_t block = 0;
    H5Pget_userblock(fcpl.get(), &block);
    CHECK(block == 512);
  }
  const auto matlab_class = [&](const std::string& path) {
    h5::Handle obj(H5Oopen(root, path.c_str(), H5P_DEFAULT));
    return h5::read_string_attribute(obj.get(), "MATLAB_class");
  };
  const hsize_t nx = 7, ny = 5, n = 3;
  // MATLAB's ny x nx x N is HDF5's [N, nx, ny].
  for (const char* name : {"u", "v", "vx", "vy", "exx", "zncc", "sigma_vx"}) {
    INFO(name);
    CHECK(h5::dataset_dims(root, name) == std::vector<hsize_t>{n, nx, ny});
    CHECK(matlab_class(name) == "double");
  }
  CHECK(h5::dataset_dims(root, "x") == std::vector<hsize_t>{nx, ny});
  CHECK(h5::dataset_dims(root, "status") == std::vector<hsize_t>{n, nx, ny});
  CHECK(matlab_class("status") == "uint8");
  CHECK(h5::dataset_dims(root, "time") == std::vector<hsize_t>{1, n});
  CHECK(matlab_class("units") == "struct");
  CHECK(matlab_class("units/vx") == "char");

  const auto vx = h5::read_dataset<double>(root, "vx").data;
  const auto status = h5::read_dataset<std::uint8_t>(root, "status").data;
  const auto x = h5::read_dataset<double>(root, "x").data;
  const auto y = h5::read_dataset<double>(root, "y").data;
  const auto time = h5::read_dataset<double>(root, "time").data;
  std::size_t checked = 0;
  for (std::size_t k = 0; k < n; ++k) {
    CHECK(time[k] == r.time()[k]);
    const auto field = r.field("vx", k);
    const auto codes = r.status(k);
    for (std::size_t iy = 0; iy < ny; ++iy) {
      for (std::size_t ix = 0; ix < nx; ++ix) {
        const std::size_t mine = iy * nx + ix, theirs = k * nx * ny + ix * ny + iy;
        INFO("stage " << k << " ix " << ix << " iy " << iy);
        CHECK(status[theirs] == static_cast<std::uint8_t>(codes[mine]));
        if (usable(codes[mine])) {
          CHECK(vx[theirs] == field[mine]);
          ++checked;
        } else {
          CHECK(std::isnan(vx[theirs]));
        }
        if (k == 0) {
          double xy[2];
          dic::physical_position(r.physical(), r.x()[mine], r.y()[mine], xy);
          CHECK(x[ix * ny + iy] == xy[0]);
          CHECK(y[ix * ny + iy] == xy[1]);
        }
      }
    }
  }
  CHECK(checked > 60);
  // Char arrays are uint16 code units, 1 x L in MATLAB: [L, 1] in HDF5.
  const auto unit = h5::read_dataset<std::uint16_t>(root, "units/vx");
  CHECK(unit.dims == std::vector<hsize_t>{3, 1});
  CHECK(std::string(unit.data.begin(), unit.data.end()) == "m/s");
  h5::Handle decode_obj(H5Oopen(root, "units/vx", H5P_DEFAULT));
  CHECK(h5::read_integer_attribute(decode_obj.get(), "MATLAB_int_decode") == 2);
}

TEST_CASE("VTK export reads back through compare's VTK collection reader", "[export]") {
  const dic::DicResultReader r(scaled());
  const fs::path pvd = scratch() / "vtk" / "run.pvd";
  export_ok(q(scaled()) + " -o " + q(pvd));
  for (const char* name : {"run_0000.vtu", "run_0001.vtu", "run_0002.vtu"})
    CHECK(fs::exists(pvd.parent_path() / name));
  compare::ExternalSimulationParams params;
  params.spacing = 1.6e-3;
  const compare::SimulationSeries sim = compare::open_external_simulation(pvd.string(), params);
  REQUIRE(sim.times.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(sim.times[k] == Approx(r.time()[k]).epsilon(1e-11));
    const compare::ParticleSnapshot s = sim.load(k);
    REQUIRE(s.x.size() == r.size());
    const auto vx = r.field("vx", k), vy = r.field("vy", k);
    const auto codes = r.status(k);
    for (std::size_t i = 0; i < r.size(); ++i) {
      INFO("stage " << k << " point " << i);
      double xy[2];
      dic::physical_position(r.physical(), r.x()[i], r.y()[i], xy);
      CHECK(s.x[i] == xy[0]);
      CHECK(s.y[i] == xy[1]);
      if (usable(codes[i])) {
        CHECK(s.vx[i] == vx[i]);
        CHECK(s.vy[i] == vy[i]);
      } else {
        CHECK(std::isnan(s.vx[i]));
      }
    }
  }
}

TEST_CASE("an unscaled result exports in px and frames", "[export]") {
  const fs::path file = correlate("unscaled", "");
  const dic::DicResultReader r(file);
  const fs::path dir = scratch() / "unscaled";
  export_ok(q(file) + " -o " + q(dir / "v_%04d.csv"));
  const std::string text = test::file_text(dir / "v_0000.csv");
  CHECK(text.rfind("stage [-], time [frame], x [px], y [px], u [px], v [px], vx [px/frame], "
                   "vy [px/frame]",
                   0) == 0);
  // px and px/frame read back as metres and m/s with a scale of 1 m/px and 1 frame/s.
  compare::ExternalMeasurementParams params;
  params.y_up = false;
  params.scale = 1.0;
  params.fps = 1.0;
  check_measurement(r, (dir / "v_%04d.csv").string(), {0, 1, 2}, params);
}

TEST_CASE("bad exports are refused and leave nothing behind", "[export]") {
  const fs::path dir = scratch() / "bad";
  fs::create_directories(dir);
  const auto refused = [&](const std::string& arguments, int code, const std::string& says) {
    const auto r = run_grainflow("export " + arguments);
    INFO(arguments << "\n" << r.output);
    CHECK(r.exit_code == code);
    CHECK(r.output.find(says) != std::string::npos);
  };
  refused(q(scaled()) + " -o " + q(dir / "v.csv") + " --format xls", 2, "--format xls");
  refused(q(scaled()) + " -o " + q(dir / "v.xyz"), 2, "no format for this extension");
  refused(q(scaled()) + " -o " + q(dir / "v.csv") + " --stage 3", 2,
          "export.stage = 3: " + scaled().string() + " holds stages 0 to 2");
  refused(q(scaled()) + " -o " + q(dir / "v.mat") + " --invalid omit", 2, "export.invalid");
  refused(q(scaled()) + " -o " + q(dir / "v_%02d.mat"), 2, "not a pattern");
  refused(q(scaled()) + " -o " + q(dir / "v.vtu") + " --format vtk", 2, "NAME.pvd");
  refused(q(dir / "missing.h5") + " -o " + q(dir / "v.csv"), 3, "missing.h5");
  // An output under a regular file cannot be made.
  refused(q(scaled()) + " -o " + q(scaled() / "v.csv"), 4, scaled().string());
  CHECK(fs::is_empty(dir));

  // The result itself as the output: refused, the result untouched.
  const auto before = fs::file_size(scaled());
  const auto time_before = fs::last_write_time(scaled());
  refused(q(scaled()) + " -o " + q(scaled()) + " --format mat", 2, "input.file");
  CHECK(fs::file_size(scaled()) == before);
  CHECK(fs::last_write_time(scaled()) == time_before);

  CHECK(fs::is_empty(dir));
}

TEST_CASE("a Lagrangian result exports the moving material points", "[export]") {
  const fs::path file = correlate("tracked", "--mode lagrangian --fps 1000 --scale 0.1");
  const dic::DicResultReader r(file);
  REQUIRE(r.lagrangian());
  REQUIRE(r.pairs() == 4);
  const fs::path dir = scratch() / "tracked";

  // CSV: current and reference positions, the displacement accumulated since stage 0.
  export_ok(q(file) + " -o " + q(dir / "t.csv"));
  const std::string text = test::file_text(dir / "t.csv");
  CHECK(text.rfind("stage [-], time [s], x [m], y [m], x0 [m], y0 [m], u [m], v [m], vx [m/s], "
                   "vy [m/s], exx [1/s], eyy [1/s], exy [1/s], vorticity [1/s], E_xx [-], "
                   "E_yy [-], E_xy [-], eng_xx [-], eng_yy [-], eng_shear [rad], zncc [-], "
                   "reference_stage [-], status [-], sigma_u [m], sigma_v [m], sigma_vx [m/s], "
                   "sigma_vy [m/s]\n",
                   0) == 0);
  std::istringstream rows(text.substr(text.find('\n') + 1));
  std::size_t last_stage_valid = 0;
  for (std::string line; std::getline(rows, line);) {
    double stage = 0, time = 0, x = 0, y = 0, x0 = 0, y0 = 0, u = 0, v = 0;
    REQUIRE(std::sscanf(line.c_str(), "%lf, %lf, %lf, %lf, %lf, %lf, %lf, %lf", &stage, &time, &x,
                        &y, &x0, &y0, &u, &v) == 8);
    if (stage == 3 && std::isfinite(u)) {
      // Three frames of (0.4, -0.2) px at 0.1 mm/px, y down.
      CHECK(u == Approx(1.2e-4).margin(0.05e-4));
      CHECK(v == Approx(-0.6e-4).margin(0.05e-4));
      CHECK(x - x0 == Approx(u).margin(1e-12));
      CHECK(y - y0 == Approx(v).margin(1e-12));
      ++last_stage_valid;
    }
  }
  CHECK(last_stage_valid > 20);

  // VTK: the points are where the material is at each stage.
  export_ok(q(file) + " -o " + q(dir / "vtk" / "t.pvd"));
  compare::ExternalSimulationParams params;
  params.spacing = 1.6e-3;
  const compare::SimulationSeries sim =
      compare::open_external_simulation((dir / "vtk" / "t.pvd").string(), params);
  REQUIRE(sim.times.size() == 4);
  for (std::size_t k = 0; k < 4; ++k) {
    const compare::ParticleSnapshot s = sim.load(k);
    REQUIRE(s.x.size() == r.size());
    const auto x = r.field_as_stored("x_m", k), y = r.field_as_stored("y_m", k);
    const auto vx = r.field_as_stored("vx", k);
    const auto codes = r.status(k);
    for (std::size_t i = 0; i < r.size(); ++i) {
      INFO("stage " << k << " point " << i);
      CHECK(s.x[i] == x[i]);
      CHECK(s.y[i] == y[i]);
      CHECK((usable(codes[i]) ? same(s.vx[i], vx[i], 1.0) : std::isnan(s.vx[i])));
    }
  }

  // MATLAB: x, y change with the stage (ny x nx x N), x0, y0 do not (ny x nx).
  export_ok(q(file) + " -o " + q(dir / "t.mat"));
  h5::File f(dir / "t.mat", h5::File::Mode::read);
  CHECK(h5::dataset_dims(f.id(), "x") == std::vector<hsize_t>{4, 7, 5});
  CHECK(h5::dataset_dims(f.id(), "x0") == std::vector<hsize_t>{7, 5});
  CHECK(h5::dataset_dims(f.id(), "E_xx") == std::vector<hsize_t>{4, 7, 5});
  const auto u = h5::read_dataset<double>(f.id(), "u").data;
  const auto sigma_vx = h5::read_dataset<double>(f.id(), "sigma_vx").data;
  const auto stored = r.field_as_stored("u", 3);
  const auto stored_sigma = r.field_as_stored("sigma_vx", 3);
  const auto codes = r.status(3);
  std::size_t with_sigma = 0;
  for (std::size_t iy = 0; iy < 5; ++iy) {
    for (std::size_t ix = 0; ix < 7; ++ix) {
      const std::size_t i = iy * 7 + ix, m = 3 * 35 + ix * 5 + iy;
      CHECK((usable(codes[i]) ? u[m] == stored[i] * r.physical().metres_per_px : std::isnan(u[m])));
      // The velocity's uncertainty [m/s], NaN where the facet is not usable or has none.
      CHECK(same(sigma_vx[m], usable(codes[i]) ? stored_sigma[i] : std::nan(""), 0.0));
      with_sigma += std::isfinite(sigma_vx[m]) ? 1 : 0;
    }
  }
  CHECK(with_sigma > 20);
}

// MATLAB's view of the file through matio (its `matdump`, built with HDF5), a reader of
// v7.3 files that grainflow did not write: sizes rows x columns x stages, classes, values.
// Hidden from the default run: its own CTest, registered where CMake finds matdump.
TEST_CASE("the MATLAB export as matio reads it", "[.matio]") {
  const dic::DicResultReader r(scaled());
  const fs::path file = scratch() / "matio" / "run.mat";
  export_ok(q(scaled()) + " -o " + q(file));
  const auto whos = test::run_shell(std::string("'") + GRAINFLOW_MATDUMP + "' -f whos " + q(file));
  INFO(whos.output);
  REQUIRE(whos.exit_code == 0);
  std::map<std::string, std::pair<std::string, std::string>> variables;  // size, class
  std::istringstream lines(whos.output);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::string name, size, bytes, matlab_class;
    if (words >> name >> size >> bytes >> matlab_class)
      variables[name] = {size, matlab_class};
  }
  using Variable = std::pair<std::string, std::string>;
  CHECK(variables["x"] == Variable{"5x7", "mxDOUBLE_CLASS"});
  CHECK(variables["y"] == Variable{"5x7", "mxDOUBLE_CLASS"});
  for (const char* name : {"u", "v", "vx", "vy", "exx", "vorticity", "zncc", "sigma_u"})
    CHECK(variables[name] == Variable{"5x7x3", "mxDOUBLE_CLASS"});
  CHECK(variables["status"] == Variable{"5x7x3", "mxUINT8_CLASS"});
  CHECK(variables["time"] == Variable{"3x1", "mxDOUBLE_CLASS"});
  CHECK(variables["units"] == Variable{"1x1", "mxSTRUCT_CLASS"});
  CHECK(variables["source"].second == "mxCHAR_CLASS");

  // vx(:,:,1) in MATLAB (matio counts from 0), row by row: row iy holds the facets of image
  // row iy, left to right.
  const auto dump =
      test::run_shell(std::string("'") + GRAINFLOW_MATDUMP + "' -d " + q(file) + " vx");
  INFO(dump.output);
  REQUIRE(dump.exit_code == 0);
  std::istringstream values(dump.output.substr(dump.output.find("vx(:,:,0) =") + 11));
  const auto vx = r.field("vx", 0);
  const auto codes = r.status(0);
  std::size_t numbers = 0;
  for (std::size_t i = 0; i < 35; ++i) {
    std::string word;
    values >> word;
    INFO("row " << i / 7 << " column " << i % 7 << ": " << word);
    if (usable(codes[i])) {
      CHECK(std::stod(word) == Approx(vx[i]).epsilon(1e-5));  // matdump prints 6 digits
      ++numbers;
    } else {
      CHECK(word == "nan");
    }
  }
  CHECK(numbers > 20);
  const auto units =
      test::run_shell(std::string("'") + GRAINFLOW_MATDUMP + "' -d " + q(file) + " units");
  CHECK(units.output.find("Name: vx") != std::string::npos);
  CHECK(units.output.find("m/s") != std::string::npos);
}
