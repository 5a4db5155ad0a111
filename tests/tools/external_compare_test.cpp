// The README's route for other tools' data, run as it is written there: PIVlab-style CSV
// vector files against a DualSPHysics-style .pvd series, in a folder holding piv/ and
// run/. The PIV field is the simulated rotation plus 5 mm/s in y, so the comparison must
// report exactly that offset (in the simulation's axes, y up: +5 mm/s) and nothing in x.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "grainflow/common/h5.h"
#include "run_program.h"

namespace fs = std::filesystem;

namespace {

constexpr double kOmega = 5.0;                      // rad/s, counter-clockwise in x-z
constexpr double kCentreX = 0.03, kCentreZ = 0.02;  // m
constexpr double kOffset = 0.005;                   // m/s, added to the PIV's v

double rotation_vx(double, double z) {
  return -kOmega * (z - kCentreZ);
}
double rotation_vz(double x, double) {
  return kOmega * (x - kCentreX);
}

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

}  // namespace

TEST_CASE("the README's external CSV field against an external VTK run", "[external]") {
  const fs::path dir = grainflow::test::process_scratch("grainflow_external_compare_test");
  fs::create_directories(dir / "piv");
  fs::create_directories(dir / "run");
  // DualSPHysics 2-D: particles in the x-z plane at y = 0, dp = 1 mm, 60 x 40 mm.
  std::ofstream pvd(dir / "run" / "PartFluid.pvd");
  pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (int k = 0; k < 4; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "PartFluid_%04d.vtp", k);
    pvd << "<DataSet timestep=\"" << number(0.002 * k) << "\" group=\"\" part=\"0\" file=\"" << name
        << "\"/>\n";
    std::ofstream vtp(dir / "run" / name);
    const int n = 60 * 40;
    vtp << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
           "byte_order=\"LittleEndian\">\n<PolyData>\n<Piece NumberOfPoints=\""
        << n
        << "\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" "
           "format=\"ascii\">\n";
    std::string vel, idp;
    for (int j = 0; j < 40; ++j) {
      for (int i = 0; i < 60; ++i) {
        const double x = (i + 0.5) * 1e-3, z = (j + 0.5) * 1e-3;
        vtp << number(x) << " 0 " << number(z) << "\n";
        vel += number(rotation_vx(x, z)) + " 0 " + number(rotation_vz(x, z)) + "\n";
        idp += std::to_string(j * 60 + i) + "\n";
      }
    }
    vtp << "</DataArray>\n</Points>\n<PointData>\n"
        << "<DataArray type=\"UInt32\" Name=\"Idp\" format=\"ascii\">\n"
        << idp << "</DataArray>\n"
        << "<DataArray type=\"Float32\" Name=\"Vel\" NumberOfComponents=\"3\" format=\"ascii\">\n"
        << vel << "</DataArray>\n</PointData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  }
  pvd << "</Collection>\n</VTKFile>\n";
  pvd.close();
  // PIVlab-style CSV exports, calibrated: mm and m/s in the header, y up.
  for (int k = 1; k <= 3; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "piv_%04d.csv", k);
    std::ofstream csv(dir / "piv" / name);
    csv << "x [mm],y [mm],u [m/s],v [m/s]\n";
    for (int j = 0; j < 13; ++j) {
      for (int i = 0; i < 21; ++i) {
        const double x = 10 + 2 * i, y = 8 + 2 * j;
        csv << x << "," << y << "," << number(rotation_vx(x * 1e-3, y * 1e-3)) << ","
            << number(rotation_vz(x * 1e-3, y * 1e-3) + kOffset) << "\n";
      }
    }
  }

  // README.md, "Data from other tools" (keep the two alike).
  const std::string readme_command =
      "grainflow compare --dic 'piv/piv_%04d.csv' --dic.y_axis up --dic.interval 0.002 \\\n"
      "    --dic.start_time 0.001 --sph run/PartFluid.pvd --sph.plane xz --sph.spacing 0.001 \\\n"
      "    -o cmp.h5 --maps maps/";
  const std::string arguments = readme_command.substr(std::string("grainflow ").size());
  const auto r = grainflow::test::run_shell("cd '" + dir.string() + "' && '" + GRAINFLOW_BINARY +
                                            "' " + arguments + " 2>&1");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("compared 3 stages"));
  CHECK(fs::exists(dir / "maps" / "stage_0002.png"));
  CHECK(fs::exists(dir / "cmp.json"));

  auto file = grainflow::h5::open_grainflow_file(dir / "cmp.h5", "compare");
  const auto vx = grainflow::h5::read_dataset<double>(file.id(), "/metrics/vx");
  const auto vy = grainflow::h5::read_dataset<double>(file.id(), "/metrics/vy");
  REQUIRE(vy.dims == std::vector<hsize_t>{3, 8});
  for (std::size_t s = 0; s < 3; ++s) {
    INFO("stage " << s);
    CHECK(vy.data[s * 8] == 21 * 13);                     // every vector compared
    CHECK(vx.data[s * 8 + 2] == Approx(0).margin(1e-6));  // bias
    CHECK(vx.data[s * 8 + 3] < 1e-6);                     // RMSE
    CHECK(vy.data[s * 8 + 2] == Approx(kOffset).margin(1e-6));
    CHECK(vy.data[s * 8 + 3] == Approx(kOffset).margin(1e-6));
    CHECK(std::isnan(vy.data[s * 8 + 7]));  // a CSV without uncertainties
  }
  std::printf("README route: vy bias %.9f m/s (expected %.9f), vx RMSE %.3g m/s\n", vy.data[2],
              kOffset, vx.data[3]);
  fs::remove_all(dir);
}
