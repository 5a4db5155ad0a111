// Other tools' data through the comparison. A grainflow run written out as a CSV series
// and as a .pvd + .vtp series (by writers in this file, which share nothing with the
// readers) and read back as another solver's gives the metrics of the run itself; a
// DualSPHysics-style .vtu series (x-z plane, Float32, zlib-compressed base64 appended
// data) against a DaVis-style Tecplot field built from a known velocity gives the offset
// put into the field; a 3-D run cut by a section gives the in-plane field.

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "grainflow/common/config.h"
#include "grainflow/common/error.h"
#include "grainflow/compare/comparison.h"
#include "grainflow/compare/external_measurement.h"
#include "grainflow/compare/external_simulation.h"
#include "grainflow/compare/simulation_file.h"
#include "grainflow/sph/run.h"
#include "grainflow/sph/scenario.h"

using namespace grainflow;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("grainflow_external_data_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const auto b = [&](std::size_t k) {
      return k < bytes.size() ? static_cast<unsigned char>(bytes[k]) : 0u;
    };
    const unsigned v = (b(i) << 16) | (b(i + 1) << 8) | b(i + 2);
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? table[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? table[v & 63] : '=';
  }
  return out;
}

template <typename T>
std::string raw_bytes(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

template <typename H>
std::string with_header(const std::string& data) {
  const H n = static_cast<H>(data.size());
  return std::string(reinterpret_cast<const char*>(&n), sizeof n) + data;
}

// One zlib block, with VTK's header (blocks, block size, last block size, compressed size).
std::string zlib_block(const std::string& data) {
  uLongf size = compressBound(static_cast<uLong>(data.size()));
  std::string out(size, '\0');
  REQUIRE(compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                    reinterpret_cast<const Bytef*>(data.data()), static_cast<uLong>(data.size()),
                    6) == Z_OK);
  out.resize(size);
  const std::uint64_t header[4] = {1, data.size(), data.size(), size};
  return std::string(reinterpret_cast<const char*>(header), sizeof header) + out;
}

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

compare::ComparisonSummary run(const compare::MeasurementSeries& m,
                               const compare::SimulationSeries& sim,
                               const compare::ComparisonParams& p, const fs::path& out) {
  return compare::run_comparison(m, sim, p, out, "");
}

// The largest difference of bias and RMSE over the stages and components [m/s].
double check_same_metrics(const compare::ComparisonSummary& a,
                          const compare::ComparisonSummary& b) {
  REQUIRE(a.stages.size() == b.stages.size());
  double largest = 0;
  for (std::size_t s = 0; s < a.stages.size(); ++s) {
    for (const auto component :
         {&compare::StageMetrics::vx, &compare::StageMetrics::vy, &compare::StageMetrics::speed}) {
      const compare::Metrics &x = a.stages[s].*component, &y = b.stages[s].*component;
      CHECK(x.count == y.count);
      CHECK(x.bias == Approx(y.bias).margin(1e-12));
      CHECK(x.rmse == Approx(y.rmse).margin(1e-12));
      largest = std::max({largest, std::abs(x.bias - y.bias), std::abs(x.rmse - y.rmse)});
      // r is undefined (NaN) where the measured field is uniform; then on both sides.
      CHECK(std::isnan(x.pearson) == std::isnan(y.pearson));
      if (!std::isnan(x.pearson))
        CHECK(x.pearson == Approx(y.pearson).margin(1e-10));
    }
  }
  return largest;
}

}  // namespace

TEST_CASE("a grainflow run read back as CSV and VTK files gives its own metrics", "[compare]") {
  const fs::path dir = scratch("roundtrip");
  const fs::path h5 = dir / "run.h5";
  const config::Config c = config::Config::resolve(
      sph::scenario_schema(),
      fs::path(GRAINFLOW_SOURCE_DIR) / "data" / "scenarios" / "column_collapse.toml",
      {{"particles.spacing", "0.005", ""},
       {"time.end", "0.02", ""},
       {"output.snapshot_interval", "0.005", ""},
       {"output.file", h5.string(), "-o"}});
  sph::RunOptions o = sph::run_options(c);
  o.progress = false;
  o.threads = 1;
  sph::run_simulation(sph::build_scenario(c), c, o);
  const compare::SimulationSeries own = compare::open_simulation(h5);
  REQUIRE(own.times.size() == 5);

  // The snapshots as CSV (volume column) and as VTK PolyData (DualSPHysics names: Vel, Idp,
  // Mass, Rhop), the points inline base64, Vel appended raw, the rest ASCII.
  std::ostringstream pvd;
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  std::vector<double> csv_times;
  for (std::size_t k = 0; k < own.times.size(); ++k) {
    const sph::Snapshot s = sph::read_snapshot(h5, static_cast<std::int64_t>(k));
    const sph::Particles& p = s.particles;
    char name[64];
    std::snprintf(name, sizeof name, "part_%02zu.csv", k);
    std::ofstream csv(dir / name);
    csv << "# written by external_data_test\nx [m], y [m], vx [m/s], vy [m/s], id, volume, time "
           "[s]\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
      csv << number(p.x[i]) << ", " << number(p.y[i]) << ", " << number(p.vx[i]) << ", "
          << number(p.vy[i]) << ", " << p.id[i] << ", " << number(p.mass[i] / p.density[i]) << ", "
          << number(s.time) << "\n";
    }
    std::vector<double> points, vel;
    for (std::size_t i = 0; i < p.size(); ++i) {
      points.insert(points.end(), {p.x[i], p.y[i], 0.0});
      vel.insert(vel.end(), {p.vx[i], p.vy[i], 0.0});
    }
    std::snprintf(name, sizeof name, "PartFluid_%04zu.vtp", k);
    std::ofstream vtp(dir / name, std::ios::binary);
    vtp << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
           "byte_order=\"LittleEndian\">\n<PolyData>\n<Piece NumberOfPoints=\""
        << p.size() << "\" NumberOfVerts=\"0\">\n<Points>\n"
        << "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"binary\">\n"
        << base64(with_header<std::uint32_t>(raw_bytes(points))) << "\n</DataArray>\n</Points>\n"
        << "<PointData>\n<DataArray type=\"Int64\" Name=\"Idp\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < p.size(); ++i)
      vtp << p.id[i] << (i % 8 == 7 ? "\n" : " ");
    vtp << "\n</DataArray>\n<DataArray type=\"Float64\" Name=\"Mass\" format=\"ascii\">";
    for (std::size_t i = 0; i < p.size(); ++i)
      vtp << " " << number(p.mass[i]);
    vtp << "</DataArray>\n<DataArray type=\"Float64\" Name=\"Rhop\" format=\"ascii\">";
    for (std::size_t i = 0; i < p.size(); ++i)
      vtp << " " << number(p.density[i]);
    vtp << "</DataArray>\n<DataArray type=\"Float64\" Name=\"Vel\" NumberOfComponents=\"3\" "
           "format=\"appended\" offset=\"0\"/>\n</PointData>\n</Piece>\n</PolyData>\n"
        << "<AppendedData encoding=\"raw\">\n_" << with_header<std::uint32_t>(raw_bytes(vel))
        << "\n</AppendedData>\n</VTKFile>\n";
    pvd << "<DataSet timestep=\"" << number(s.time) << "\" group=\"\" part=\"0\" file=\"" << name
        << "\"/>\n";
  }
  pvd << "</Collection>\n</VTKFile>\n";
  std::ofstream(dir / "PartFluid.pvd") << pvd.str();

  // A measured field at stage times between the snapshots (particles followed by id), a
  // uniform velocity over a grid that covers the column and the air beside it.
  compare::MeasurementSeries m;
  m.name = "uniform field";
  for (int ix = 0; ix < 30; ++ix)
    m.layout.centre_x.push_back(8 + 8 * ix);
  for (int iy = 0; iy < 14; ++iy)
    m.layout.centre_y.push_back(8 + 8 * iy);
  m.layout.facet_width = m.layout.facet_height = 16;
  m.times = {0.0025, 0.0075, 0.0125, 0.0175};
  m.load = [n = m.layout.size()](std::size_t k) {
    compare::MeasuredStage s;
    s.vx.assign(n, 0.01 * static_cast<double>(k));
    s.vy.assign(n, 0.02);
    s.usable.assign(n, 1);
    return s;
  };
  compare::ComparisonParams p;
  set_scale(p.alignment, 1e-3);
  p.alignment.origin_x = 0;
  p.alignment.origin_y = 110;
  p.resample.smoothing_length = own.smoothing_length;

  compare::ExternalSimulationParams e;  // volumes and times are in the files, h given
  e.smoothing_length = own.smoothing_length;
  const auto reference = run(m, own, p, dir / "own.h5");
  const auto csv = run(m, compare::open_external_simulation((dir / "part_*.csv").string(), e), p,
                       dir / "csv.h5");
  const auto vtk = run(m, compare::open_external_simulation((dir / "PartFluid.pvd").string(), e), p,
                       dir / "vtk.h5");
  REQUIRE(reference.stages.size() == 4);
  CHECK(reference.stages[1].vy.count > 50);
  CHECK(reference.stages[1].vy.rmse > 1e-3);  // the column moves: a field to agree on
  const double csv_difference = check_same_metrics(reference, csv);
  const double vtk_difference = check_same_metrics(reference, vtk);
  std::printf(
      "run vs CSV vs VTK copy, stage 1: vy RMSE %.12g, %.12g, %.12g m/s; largest "
      "difference of a bias or RMSE: %.3g (CSV), %.3g (VTK) m/s\n",
      reference.stages[1].vy.rmse, csv.stages[1].vy.rmse, vtk.stages[1].vy.rmse, csv_difference,
      vtk_difference);

  // Without ids the snapshot nearest in time stands for the stage.
  {
    std::ofstream a(dir / "noid_0.csv"), b(dir / "noid_1.csv");
    a << "x,y,vx,vy\n0,0,1,0\n0.001,0,1,0\n";
    b << "x,y,vx,vy\n0,0,3,0\n0.001,0,3,0\n";
  }
  compare::ExternalSimulationParams ne;
  ne.times = {0.0, 1.0};
  ne.spacing = 0.001;
  const auto noid = compare::open_external_simulation((dir / "noid_%d.csv").string(), ne);
  CHECK_FALSE(noid.stable_ids);
  CHECK(noid.smoothing_length == Approx(1.2e-3));
  CHECK(noid.load(1).volume[0] == Approx(1e-6));
  fs::remove_all(dir);
}

namespace {

// The known flow of the hand-made files [m/s], x and z in m, t in s.
double flow_vx(double x, double z, double t) {
  (void)x;
  return 0.1 + 0.5 * z + 2.0 * t;
}
double flow_vz(double x, double z, double t) {
  (void)t;
  return -0.2 + 0.3 * x + 0.4 * z;
}

// DualSPHysics-style 2-D output: the x-z plane at y = 0, Float32 arrays, Idp, Rhop and
// Mass, as an UnstructuredGrid of vertex cells; appended base64 with zlib-compressed
// blocks and UInt64 headers.
void write_dualsphysics_vtu(const fs::path& path, double t, double dp) {
  std::vector<float> points, vel, rhop, mass;
  std::vector<std::uint32_t> idp;
  std::vector<std::int32_t> connectivity, offsets;
  std::vector<std::uint8_t> types;
  const int nx = 60, nz = 40;
  for (int k = 0; k < nz; ++k) {
    for (int i = 0; i < nx; ++i) {
      const double x = (i + 0.5) * dp, z = (k + 0.5) * dp;
      points.insert(points.end(), {static_cast<float>(x), 0.0f, static_cast<float>(z)});
      vel.insert(vel.end(), {static_cast<float>(flow_vx(x, z, t)), 0.0f,
                             static_cast<float>(flow_vz(x, z, t))});
      rhop.push_back(1000.0f);
      mass.push_back(static_cast<float>(1000.0 * dp * dp));
      idp.push_back(static_cast<std::uint32_t>(k * nx + i));
      connectivity.push_back(static_cast<std::int32_t>(idp.back()));
      offsets.push_back(static_cast<std::int32_t>(idp.back() + 1));
      types.push_back(1);
    }
  }
  std::string appended;
  std::ostringstream xml;
  const auto array = [&](const char* name, const char* type, int components, const std::string& raw,
                         const char* section) {
    (void)section;
    xml << "<DataArray type=\"" << type << "\" Name=\"" << name << "\" NumberOfComponents=\""
        << components << "\" format=\"appended\" offset=\"" << appended.size() << "\"/>\n";
    appended += base64(zlib_block(raw));
  };
  const std::size_t n = idp.size();
  xml << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
         "byte_order=\"LittleEndian\" header_type=\"UInt64\" "
         "compressor=\"vtkZLibDataCompressor\">\n"
         "<UnstructuredGrid>\n<Piece NumberOfPoints=\""
      << n << "\" NumberOfCells=\"" << n << "\">\n<PointData>\n";
  array("Idp", "UInt32", 1, raw_bytes(idp), "point");
  array("Vel", "Float32", 3, raw_bytes(vel), "point");
  array("Rhop", "Float32", 1, raw_bytes(rhop), "point");
  array("Mass", "Float32", 1, raw_bytes(mass), "point");
  xml << "</PointData>\n<Points>\n";
  array("Points", "Float32", 3, raw_bytes(points), "points");
  xml << "</Points>\n<Cells>\n";
  array("connectivity", "Int32", 1, raw_bytes(connectivity), "cells");
  array("offsets", "Int32", 1, raw_bytes(offsets), "cells");
  array("types", "UInt8", 1, raw_bytes(types), "cells");
  xml << "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"base64\">\n   _"
      << appended << "\n</AppendedData>\n</VTKFile>\n";
  std::ofstream(path, std::ios::binary) << xml.str();
}

// DaVis-style Tecplot export of the flow plus an offset in x, x and y in mm, y up, Vx and Vy
// in m/s (units given on the command line, not in the file), isValid 0 on one column; the
// variables over two lines, an auxiliary-data line before the zone.
void write_davis_tecplot(const fs::path& path, double t, double offset_vx) {
  std::ofstream out(path);
  out << "TITLE = \"B00001\"\nVARIABLES = \"x\", \"y\", \"Vx\", \"Vy\",\n  \"isValid\"\n"
         "DATASETAUXDATA Application=\"DaVis\"\n"
         "ZONE T=\"Frame 0\", I=11, J=6, F=POINT, STRANDID=1, SOLUTIONTIME=0\n";
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 11; ++i) {
      const double x = 10.0 + 4.0 * i, y = 30.0 - 4.0 * j;  // mm, top row first
      const double vx = flow_vx(x * 1e-3, y * 1e-3, t) + offset_vx;
      const double vy = flow_vz(x * 1e-3, y * 1e-3, t);
      out << x << " " << y << " " << number(vx) << " " << number(vy) << " " << (i == 10 ? 0 : 1)
          << "\n";
    }
  }
}

}  // namespace

TEST_CASE("a DaVis Tecplot field against a DualSPHysics .vtu series", "[compare]") {
  const fs::path dir = scratch("dualsphysics");
  const double dp = 1e-3;
  std::ofstream pvd(dir / "PartFluid.pvd");
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
  for (int k = 0; k < 3; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "PartFluid_%04d.vtu", k);
    write_dualsphysics_vtu(dir / name, 0.01 * k, dp);
    pvd << "    <DataSet timestep=\"" << 0.01 * k << "\" group=\"\" part=\"0\" file=\"" << name
        << "\"/>\n";
  }
  pvd << "  </Collection>\n</VTKFile>\n";
  pvd.close();
  const double offset = 0.01;
  write_davis_tecplot(dir / "B00001.dat", 0.005, offset);
  write_davis_tecplot(dir / "B00002.dat", 0.015, offset);

  compare::ExternalMeasurementParams mp;
  mp.units = compare::LengthUnit::mm;
  mp.vector_units = "m/s";
  mp.y_up = true;
  mp.interval = 0.01;
  mp.start_time = 0.005;
  const compare::MeasurementSeries m =
      compare::open_external_measurement((dir / "B*.dat").string(), mp);
  REQUIRE(m.times.size() == 2);
  compare::ExternalSimulationParams sp;
  sp.plane = {0, 2};               // x-z
  sp.smoothing_length = 1.2 * dp;  // the volumes are in the files (Mass / Rhop)
  const compare::SimulationSeries sim =
      compare::open_external_simulation((dir / "PartFluid.pvd").string(), sp);
  CHECK(sim.stable_ids);
  CHECK(sim.load(1).volume[0] == Approx(dp * dp).epsilon(1e-6));
  compare::ComparisonParams p;
  set_scale(p.alignment, m.physical.metres_per_px);
  p.alignment.origin_x = m.physical.origin_x;
  p.alignment.origin_y = m.physical.origin_y;
  p.alignment.y_up = m.physical.y_up;
  p.resample.smoothing_length = sim.smoothing_length;
  const auto summary = compare::run_comparison(m, sim, p, dir / "cmp.h5", "");
  REQUIRE(summary.stages.size() == 2);
  for (const auto& s : summary.stages) {
    CHECK(s.vx.count == 60);  // 11 x 6, one column not valid
    // DIC - SPH: the offset in x; in image axes (y down) vy is -vz, both sides alike.
    CHECK(s.vx.bias == Approx(offset).margin(2e-6));
    CHECK(s.vx.rmse == Approx(offset).margin(2e-6));
    CHECK(std::abs(s.vy.bias) < 2e-6);
    CHECK(s.vy.rmse < 2e-6);
    std::printf("DaVis vs DualSPHysics at t = %g s: vx bias %.9f, vy RMSE %.3g m/s\n", s.time,
                s.vx.bias, s.vy.rmse);
  }

  // The same flow as an OpenPIV text file: its header a comment, tab-separated, pixel
  // coordinates (0.5 mm/px, rows down from z = 40 mm) and displacements in px per frame at
  // 1000 fps, image axes; the alignment puts the run's origin at pixel (0, 80), y up.
  {
    std::ofstream txt(dir / "openpiv_001.txt");
    txt << "# x\ty\tu\tv\tflags\tmask\n";
    for (int j = 0; j < 6; ++j) {
      for (int i = 0; i < 11; ++i) {
        const double x_mm = 10.0 + 4.0 * i, z_mm = 30.0 - 4.0 * j;
        const double vx = flow_vx(x_mm * 1e-3, z_mm * 1e-3, 0.005) + offset;
        const double vz = flow_vz(x_mm * 1e-3, z_mm * 1e-3, 0.005);
        txt << x_mm / 0.5 << "\t" << (40.0 - z_mm) / 0.5 << "\t" << number(vx / 0.5) << "\t"
            << number(-vz / 0.5) << "\t0\t0\n";  // m/s over 0.5 mm/px at 1000 fps
      }
    }
  }
  compare::ExternalMeasurementParams op;
  op.units = compare::LengthUnit::px;
  op.vector_units = "px";
  op.scale = 0.5e-3;
  op.fps = 1000;
  op.y_up = false;
  op.times = {0.005};
  op.window = 8;  // px: the 4 mm grid step
  const compare::MeasurementSeries piv =
      compare::open_external_measurement((dir / "openpiv_%03d.txt").string(), op);
  compare::ComparisonParams pp = p;
  set_scale(pp.alignment, 0.5e-3);
  pp.alignment.origin_x = 0;
  pp.alignment.origin_y = 80;
  pp.alignment.y_up = true;
  const auto openpiv = compare::run_comparison(piv, sim, pp, dir / "openpiv.h5", "");
  REQUIRE(openpiv.stages.size() == 1);
  CHECK(openpiv.stages[0].vx.count == 66);
  CHECK(openpiv.stages[0].vx.bias == Approx(offset).margin(2e-6));
  CHECK(openpiv.stages[0].vy.rmse < 2e-6);

  // The same flow as a DICe solution file: its "***" preamble, then SUBSET_ID,
  // COORDINATE_X, ... in px and image axes, DISPLACEMENT_X/Y [px] over one frame (an
  // incremental correlation), SIGMA [px] and −1 where a point failed (here the first
  // subset). No unit and no y axis need be declared: the format fixes them.
  {
    std::ofstream txt(dir / "DICe_solution_0.txt");
    txt << "***\n*** Digital Image Correlation Engine (DICe)\n*** Subset size: 8\n***\n"
        << "SUBSET_ID,COORDINATE_X,COORDINATE_Y,DISPLACEMENT_X,DISPLACEMENT_Y,SIGMA,GAMMA,"
           "BETA,STATUS_FLAG,UNCERTAINTY\n";
    int id = 0;
    for (int j = 0; j < 6; ++j) {
      for (int i = 0; i < 11; ++i, ++id) {
        const double x_mm = 10.0 + 4.0 * i, z_mm = 30.0 - 4.0 * j;
        const double vx = flow_vx(x_mm * 1e-3, z_mm * 1e-3, 0.005) + offset;
        const double vz = flow_vz(x_mm * 1e-3, z_mm * 1e-3, 0.005);
        // σ 0.02 px = 0.01 m/s: the 0.01 m/s offset lies within 2σ everywhere.
        txt << id << "," << x_mm / 0.5 << "," << (40.0 - z_mm) / 0.5 << "," << number(vx / 0.5)
            << "," << number(-vz / 0.5) << "," << (id == 0 ? -1.0 : 0.02) << ",0.01,0,4,0.01\n";
      }
    }
  }
  compare::ExternalMeasurementParams dp_params;
  dp_params.scale = 0.5e-3;
  dp_params.fps = 1000;
  dp_params.times = {0.005};
  dp_params.window = 8;
  const compare::MeasurementSeries dice =
      compare::open_external_measurement((dir / "DICe_solution_0.txt").string(), dp_params);
  const auto dice_summary = compare::run_comparison(dice, sim, pp, dir / "dice.h5", "");
  REQUIRE(dice_summary.stages.size() == 1);
  const auto& d = dice_summary.stages[0];
  CHECK(d.vx.count == 65);  // the failed subset left out
  CHECK(d.vx.bias == Approx(offset).margin(2e-6));
  CHECK(d.vy.rmse < 2e-6);
  CHECK(d.vx.within_2_sigma == 1.0);
  CHECK(d.vy.within_2_sigma == 1.0);
  fs::remove_all(dir);
}

TEST_CASE("a 3-D run is compared on a section", "[compare]") {
  const fs::path dir = scratch("section");
  // A 3-D lattice, dp = 1 mm, 40 x 30 x 20 mm, the velocity (x + 10 z, y, 9) m/s, twice.
  for (int k = 0; k < 2; ++k) {
    std::ofstream csv(dir / ("p" + std::to_string(k) + ".csv"));
    csv << "x,y,z,vx,vy,vz,time\n";
    for (int c = 0; c < 20; ++c)
      for (int b = 0; b < 30; ++b)
        for (int a = 0; a < 40; ++a) {
          const double x = (a + 0.5) * 1e-3, y = (b + 0.5) * 1e-3, z = (c + 0.5) * 1e-3;
          csv << x << "," << y << "," << z << "," << x + 10 * z << "," << y << ",9," << k << "\n";
        }
  }
  compare::ExternalSimulationParams sp;
  sp.section = compare::parse_section("z=0.011,0.001");  // the layers z = 10.5 and 11.5 mm
  sp.spacing = 1e-3;
  const auto sim = compare::open_external_simulation((dir / "p*.csv").string(), sp);
  REQUIRE(sim.times == std::vector<double>{0.0, 1.0});
  const compare::ParticleSnapshot s = sim.load(0);
  REQUIRE(s.size() == 2 * 40 * 30);
  for (std::size_t i = 0; i < s.size(); ++i) {
    CHECK(s.vx[i] == Approx(s.x[i] + (s.id[i] < 1200 ? 0.0105 : 0.0115) * 10).margin(1e-9));
    CHECK(s.vy[i] == s.y[i]);
    CHECK(s.volume[i] == Approx(1e-9 / 2e-3));  // dp^3 over the 2 mm slab: 2 layers, S = 1
  }
  // Without a section the 3-D run is refused, naming the axis to cut.
  CHECK_THROWS_WITH(
      compare::open_external_simulation((dir / "p*.csv").string(), {}),
      Catch::Contains("a 3-D snapshot (z from") && Catch::Contains("--sph.section z="));
  CHECK_THROWS_WITH(compare::parse_section("z=0.01"),
                    Catch::Contains("axis=position,half_thickness"));
  fs::remove_all(dir);
}

// One Tecplot file of several zones, a stage each (what `grainflow export -o run.dat`
// writes): every zone read, the times from SOLUTIONTIME; in frames (vectors per frame)
// the times must be given.
TEST_CASE("a Tecplot file of one zone per stage", "[compare]") {
  const fs::path dir = scratch("zones");
  auto write = [&](const fs::path& path, const std::string& vector_unit) {
    std::ofstream f(path);
    f << "TITLE = \"zones\"\nVARIABLES = \"x [mm]\", \"y [mm]\", \"vx [" << vector_unit
      << "]\", \"vy [" << vector_unit << "]\", \"status [-]\"\n";
    for (int k = 0; k < 3; ++k) {
      f << "ZONE T=\"stage " << k
        << "\", I=4, J=3, DATAPACKING=POINT, SOLUTIONTIME=" << 0.01 * (k + 1) << ", STRANDID=1\n";
      for (int iy = 0; iy < 3; ++iy) {
        for (int ix = 0; ix < 4; ++ix)
          f << 2 * ix << " " << 2 * iy << " " << 0.1 * k << " " << -0.05 << " "
            << (ix == 1 && iy == 1 ? 4 : 0) << "\n";
      }
    }
  };
  write(dir / "run.dat", "m/s");
  compare::ExternalMeasurementParams p;
  p.y_up = true;
  const compare::MeasurementSeries m =
      compare::open_external_measurement((dir / "run.dat").string(), p);
  REQUIRE(m.times.size() == 3);
  CHECK(m.times[0] == Approx(0.01));
  CHECK(m.times[2] == Approx(0.03));
  const compare::MeasuredStage s = m.load(2);
  REQUIRE(s.usable.size() == 12);
  CHECK(s.vx[0] == Approx(0.2));
  CHECK(s.vy[0] == Approx(0.05));  // y up in the file, image axes here
  std::size_t usable = 0;
  for (const auto u : s.usable)
    usable += u;
  CHECK(usable == 11);  // status 4 (an outlier) is not usable
  write(dir / "frames.dat", "px/frame");
  p.scale = 1e-4;
  p.fps = 100;
  CHECK_THROWS_WITH(compare::open_external_measurement((dir / "frames.dat").string(), p),
                    Catch::Contains("SOLUTIONTIME counts frames"));
  p.interval = 0.01;
  CHECK(compare::open_external_measurement((dir / "frames.dat").string(), p).times.size() == 3);
  fs::remove_all(dir);
}

// PIVlab's MAT export (tests/compare/data/make_pivlab_mat.py writes the files with SciPy):
// a three-frame series in px and px/frame, and one calibrated frame in m and m/s.
#ifndef GRAINFLOW_HAVE_MATIO
TEST_CASE("PIVlab MAT files: refused with the reason where libmatio is missing", "[compare]") {
  const fs::path data = fs::path(GRAINFLOW_SOURCE_DIR) / "tests" / "compare" / "data";
  compare::ExternalMeasurementParams p;
  p.y_up = false;
  p.interval = 0.002;
  CHECK_THROWS_WITH(compare::open_external_measurement((data / "pivlab_series.mat").string(), p),
                    Catch::Contains("built without libmatio"));
}
#else
TEST_CASE("PIVlab MAT files: every frame, the chosen vectors, masked ones unusable", "[compare]") {
  const fs::path data = fs::path(GRAINFLOW_SOURCE_DIR) / "tests" / "compare" / "data";
  compare::ExternalMeasurementParams p;
  p.y_up = false;  // PIVlab's image axes
  p.scale = 1e-4;  // m/px
  p.fps = 500;
  p.interval = 0.002;
  const compare::MeasurementSeries m =
      compare::open_external_measurement((data / "pivlab_series.mat").string(), p);
  REQUIRE(m.times.size() == 3);
  CHECK(m.times[2] == Approx(0.004));
  REQUIRE(m.layout.centre_x.size() == 10);
  REQUIRE(m.layout.centre_y.size() == 8);
  CHECK(m.layout.centre_x.front() == Approx(16));
  CHECK(m.layout.centre_y.back() == Approx(96));
  const double to_ms = 1e-4 * 500;  // px/frame -> m/s
  for (std::size_t k = 0; k < 3; ++k) {
    const compare::MeasuredStage s = m.load(k);
    std::size_t usable = 0;
    double worst = 0;
    for (std::size_t iy = 0; iy < 8; ++iy) {
      for (std::size_t ix = 0; ix < 10; ++ix) {
        const std::size_t i = iy * 10 + ix;
        const double x = 16.0 * static_cast<double>(ix + 1), y = 12.0 * static_cast<double>(iy + 1);
        if (!s.usable[i])
          continue;
        ++usable;
        worst = std::max({worst,
                          std::abs(s.vx[i] - static_cast<double>(k + 1) * (0.5 + 0.01 * x) * to_ms),
                          std::abs(s.vy[i] - (-0.2 + 0.002 * y) * to_ms)});
      }
    }
    CHECK(usable == 78);  // 80 less the masked one and the filtered outlier
    CHECK_FALSE(s.usable[0]);
    CHECK_FALSE(s.usable[2 * 10 + 3]);
    CHECK(worst < 1e-12);
  }
  // The correlation's own vectors keep the outlier.
  p.mat_fields = "original";
  const compare::MeasuredStage original =
      compare::open_external_measurement((data / "pivlab_series.mat").string(), p).load(1);
  CHECK(original.usable[2 * 10 + 3]);
  CHECK(original.vx[2 * 10 + 3] == Approx((2 * (0.5 + 0.01 * 64) + 5) * to_ms));
  // Smoothed vectors were not computed: their cells are empty.
  p.mat_fields = "smoothed";
  CHECK_THROWS_WITH(
      compare::open_external_measurement((data / "pivlab_series.mat").string(), p),
      Catch::Contains("u_smoothed is empty") && Catch::Contains("--dic.mat_fields original"));
  p.mat_fields = "filtered";
  p.times = {0.1, 0.2};  // three frames
  CHECK_THROWS_WITH(compare::open_external_measurement((data / "pivlab_series.mat").string(), p),
                    Catch::Contains("2 times for the 3 frames"));

  // One calibrated frame: metres and m/s from the file's `units`, no scale or rate needed.
  compare::ExternalMeasurementParams q;
  q.y_up = false;
  q.times = {0.002};
  const compare::MeasurementSeries c =
      compare::open_external_measurement((data / "pivlab_calibrated.mat").string(), q);
  const compare::MeasuredStage s = c.load(0);
  CHECK(c.physical.metres_per_px == Approx(1.2e-3 / 8));  // the grid step over 8 pixels
  const std::size_t i = 4 * 10 + 6;                       // x = 112 px, y = 60 px
  REQUIRE(s.usable[i]);
  CHECK(s.vx[i] == Approx(2 * (0.5 + 0.01 * 112) * to_ms).epsilon(1e-12));
  CHECK(s.vy[i] == Approx((-0.2 + 0.002 * 60) * to_ms).epsilon(1e-12));
}
#endif

#ifdef GRAINFLOW_HAVE_MATIO
TEST_CASE("Ncorr MAT files: a Lagrangian measurement on the reference grid", "[compare]") {
  const fs::path data = fs::path(GRAINFLOW_SOURCE_DIR) / "tests" / "compare" / "data";
  // Image k displaced by u = k (0.8 + 0.01 y), v = k (-0.3 + 0.004 x) px (make_ncorr_mat.py);
  // images 2 ms apart, the reference at 10 ms; 0.05 mm per pixel from the file.
  compare::ExternalMeasurementParams p;
  p.interval = 0.002;
  p.start_time = 0.01;
  const compare::MeasurementSeries m =
      compare::open_external_measurement((data / "ncorr_series.mat").string(), p);
  CHECK(m.moving);
  REQUIRE(m.times.size() == 3);
  CHECK(m.times[0] == Approx(0.011));
  CHECK(m.times[2] == Approx(0.015));
  CHECK(m.file_stages == std::vector<std::int64_t>{1, 2, 3});
  REQUIRE(m.layout.nx() == 11);
  REQUIRE(m.layout.ny() == 9);
  CHECK(m.layout.centre_x.back() == 40);
  CHECK(m.layout.centre_y.back() == 32);
  CHECK(m.layout.facet_width == 21);  // the subsets' radius 10
  CHECK(m.physical.metres_per_px == Approx(0.05e-3).epsilon(1e-12));
  const double to_ms = 0.05e-3 / 0.002;  // px per image interval -> m/s
  for (std::size_t j = 0; j < 3; ++j) {
    const compare::MeasuredStage s = m.load(j);
    std::size_t usable = 0;
    double worst = 0, worst_position = 0;
    for (std::size_t r = 0; r < 9; ++r) {
      for (std::size_t c = 0; c < 11; ++c) {
        const std::size_t i = r * 11 + c;
        const double x = 4.0 * static_cast<double>(c), y = 4.0 * static_cast<double>(r);
        if (!s.usable[i])
          continue;
        ++usable;
        const double mid = static_cast<double>(j) + 0.5;  // images j and j + 1
        worst = std::max({worst, std::abs(s.vx[i] - (0.8 + 0.01 * y) * to_ms),
                          std::abs(s.vy[i] - (-0.3 + 0.004 * x) * to_ms)});
        worst_position =
            std::max({worst_position, std::abs(s.facets.x[i] - (x + mid * (0.8 + 0.01 * y))),
                      std::abs(s.facets.y[i] - (y + mid * (-0.3 + 0.004 * x)))});
      }
    }
    INFO("stage " << j);
    // Column 0 is outside the region; the point (row 4, column 5) is out at image 2, so
    // at stages 1 (images 1 to 2) and 2 (2 to 3).
    CHECK(usable == (j == 0 ? 90u : 89u));
    CHECK(s.usable[4 * 11 + 5] == (j == 0));
    CHECK(worst < 1e-12);
    CHECK(worst_position < 1e-12);
    CHECK(s.sigma_vx.empty());  // Ncorr gives no uncertainty
  }

  // Against a simulation carrying the same motion (every point moves at its own constant
  // velocity, linear in space): compared at the mid-positions, nothing is left.
  compare::SimulationSeries sim;
  sim.name = "linear motion";
  sim.times = {0.01, 0.012, 0.014, 0.016};
  const auto snapshot = [to_ms](double t) {
    compare::ParticleSnapshot s;
    s.time = t;
    const double k = (t - 0.01) / 0.002;  // images since the reference
    std::int64_t id = 0;
    for (double y = -20; y <= 52; y += 1.0) {
      for (double x = -20; x <= 60; x += 1.0) {
        const double u = 0.8 + 0.01 * y, v = -0.3 + 0.004 * x;  // px per image
        s.id.push_back(id++);
        // Pixels to the simulation's metres: y up from the image's row 0.
        s.x.push_back((x + k * u) * 0.05e-3);
        s.y.push_back(-(y + k * v) * 0.05e-3);
        s.vx.push_back(u * to_ms);
        s.vy.push_back(-v * to_ms);
        s.volume.push_back(0.05e-3 * 0.05e-3);
      }
    }
    return s;
  };
  sim.load = [&](std::size_t k) { return snapshot(sim.times[k]); };
  compare::ComparisonParams params;
  compare::set_scale(params.alignment, 0.05e-3);
  params.resample.smoothing_length = 1.3 * 0.05e-3;
  const auto compared = compare::compare_stages(m, sim, params, {0, 1, 2});
  for (const auto& s : compared) {
    INFO("stage at " << s.metrics.time << " s: vx rmse " << s.metrics.vx.rmse << ", vy rmse "
                     << s.metrics.vy.rmse << " m/s of about 0.02");
    CHECK(s.metrics.vx.count >= 80);
    CHECK(s.metrics.vx.rmse < 1e-9);
    CHECK(s.metrics.vy.rmse < 1e-9);
  }

  // Ncorr's own class object for the region: the zero displacements outside mark it.
  compare::ExternalMeasurementParams q;
  q.interval = 0.002;
  CHECK_THROWS_WITH(compare::open_external_measurement((data / "ncorr_object_roi.mat").string(), q),
                    Catch::Contains("in pixels") && Catch::Contains("--dic.scale"));
  q.scale = 1e-4;
  const compare::MeasurementSeries o =
      compare::open_external_measurement((data / "ncorr_object_roi.mat").string(), q);
  const compare::MeasuredStage s = o.load(1);
  std::size_t usable = 0;
  for (const auto u : s.usable)
    usable += u;
  CHECK(usable == 90);
  CHECK_FALSE(s.usable[0]);
  CHECK(s.vx[11 + 1] == Approx((0.8 + 0.01 * 4) * 1e-4 / 0.002).epsilon(1e-12));
  // The file's scale and --dic.scale together, and a wrong count of times, are refused.
  p.scale = 1e-4;
  CHECK_THROWS_WITH(compare::open_external_measurement((data / "ncorr_series.mat").string(), p),
                    Catch::Contains("the file gives its scale"));
  p.scale.reset();
  p.interval.reset();
  p.times = {0.01, 0.012, 0.014};
  CHECK_THROWS_WITH(compare::open_external_measurement((data / "ncorr_series.mat").string(), p),
                    Catch::Contains("needs 4 (the reference image's"));
}
#endif
