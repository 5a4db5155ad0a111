// A 3-D run through the program: `simulate` of a custom rig (a strong block, cohesion
// 50 kPa, sliding on a frictionless floor plane at 0.1 m/s), a restart from one of its snapshots that ends in
// the same bits, and `compare` of the run on a plane section against a measured field of
// the same velocity (an external CSV in mm and m/s, y up): the bias is the SPH field's own
// deviation from a rigid slide. Without a section the comparison is refused. Then the
// closed loop on that section: rendered, correlated and compared.

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "grainflow/common/h5.h"
#include "run_program.h"

namespace fs = std::filesystem;

namespace {

constexpr double kSpeed = 0.1;  // m/s

std::vector<double> last(const fs::path& file, const std::string& name) {
  auto f = grainflow::h5::open_grainflow_file(file, "sph");
  const auto t = grainflow::h5::read_dataset<double>(f.id(), "/snapshots/time");
  char group[64];
  std::snprintf(group, sizeof group, "/snapshots/%06zu/", t.data.size() - 1);
  return grainflow::h5::read_dataset<double>(f.id(), group + name).data;
}

}  // namespace

TEST_CASE("a 3-D run simulated, restarted and compared on a section", "[3d]") {
  const fs::path dir = grainflow::test::process_scratch("grainflow_simulate_3d_test");
  std::ofstream(dir / "slide.toml") << R"([scenario]
type = "custom"
geometry = "3d"
[particles]
spacing = 0.004
[material]
density = 1540.0
bulk_modulus = 15e4
shear_modulus = 7e4
friction_angle = 30.0
cohesion = 50000.0
[initial]
stress = "geostatic"
velocity_x = 0.1
[walls]
friction = 0.0
[rig]
domain = [-0.05, 0.15, -0.05, 0.1]
domain_z = [-0.05, 0.07]
[[rig.walls]]
name = "floor"
shape = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
[[rig.blocks]]
cuboid = [0.0, 0.0, 0.0, 0.04, 0.02, 0.02]
[time]
end = 0.02
[output]
snapshot_interval = 0.005
)";
  const std::string cd = "cd '" + dir.string() + "' && '" + GRAINFLOW_BINARY + "' ";
  auto r = grainflow::test::run_shell(cd + "simulate -q --config slide.toml -o run.h5 2>&1");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("250 particles left"));
  const std::vector<double> x = last(dir / "run.h5", "x"), vz = last(dir / "run.h5", "vz");
  double mean_vx = 0.0;
  for (double v : last(dir / "run.h5", "vx"))
    mean_vx += v / static_cast<double>(x.size());
  CHECK(mean_vx == Approx(kSpeed).epsilon(0.01));  // frictionless: it keeps its speed

  // A restart from snapshot 2 ends where the run ended, to the bit.
  r = grainflow::test::run_shell(
      cd + "simulate -q --config slide.toml --restart.file run.h5 --restart.snapshot 2 -o again.h5 2>&1");
  REQUIRE(r.exit_code == 0);
  CHECK(last(dir / "again.h5", "x") == x);
  CHECK(last(dir / "again.h5", "vz") == vz);
  CHECK(last(dir / "again.h5", "sxz") == last(dir / "run.h5", "sxz"));

  // The measured field: the block's inside (its edges move 2 mm in the run), in mm.
  fs::create_directories(dir / "piv");
  for (int k = 1; k <= 4; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "piv/piv_%04d.csv", k);
    std::ofstream csv(dir / name);
    csv << "x [mm],y [mm],u [m/s],v [m/s]\n";
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 6; ++i)
        csv << 12 + 3 * i << "," << 7 + 3 * j << "," << kSpeed << ",0\n";
  }
  const std::string compare =
      cd + "compare --dic 'piv/piv_%04d.csv' --dic.y_axis up --dic.interval 0.005 "
           "--dic.start_time 0.005 --sph run.h5 -o cmp.h5";
  r = grainflow::test::run_shell(compare + " 2>&1");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("--sph.section"));
  r = grainflow::test::run_shell(compare + " --sph.section z=0.01,0.003 2>&1");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto file = grainflow::h5::open_grainflow_file(dir / "cmp.h5", "compare");
  const auto vx = grainflow::h5::read_dataset<double>(file.id(), "/metrics/vx");
  const auto vy = grainflow::h5::read_dataset<double>(file.id(), "/metrics/vy");
  REQUIRE(vx.dims.size() == 2);
  const std::size_t columns = vx.dims[1];
  for (std::size_t s = 0; s < vx.dims[0]; ++s) {
    INFO("stage " << s);
    CHECK(vx.data[s * columns] == 18);                               // every vector compared
    CHECK(vx.data[s * columns + 2] == Approx(0).margin(2e-3));       // bias [m/s]
    CHECK(vy.data[s * columns + 2] == Approx(0).margin(2e-3));
  }
  std::printf("3-D section: vx bias %.2e m/s, vy bias %.2e m/s at stage 0\n", vx.data[2],
              vy.data[2]);

  // The closed loop through a glass wall: the section rendered as a camera sees it (the
  // floor drawn where the plane cuts it), correlated, and compared with the same section.
  const std::string camera = " --scale 0.2 --camera.origin 20,110 --fps 1000 ";
  r = grainflow::test::run_shell(cd + "render -q run.h5 --sph.section z=0.01,0.003 "
                                      "--camera.width 256 --camera.height 128" + camera +
                                 "--time.start 0.005 -n 6 -o 'f_%02d.png' --truth truth.h5 2>&1");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = grainflow::test::run_shell(cd + "render -q run.h5 -o 'g_%02d.png' 2>&1");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("--sph.section"));
  r = grainflow::test::run_shell(cd + "correlate -q --images 'f_%02d.png' --facet 24 --step 12" +
                                 camera + "--camera.y_axis up --camera.start_time 0.005 -o dic.h5 2>&1");
  REQUIRE(r.exit_code == 0);
  r = grainflow::test::run_shell(cd + "compare -q --dic dic.h5 --sph run.h5 --sph.section "
                                      "z=0.01,0.003 -o loop.h5 2>&1");
  REQUIRE(r.exit_code == 0);
  {
    auto loop = grainflow::h5::open_grainflow_file(dir / "loop.h5", "compare");
    const auto lx = grainflow::h5::read_dataset<double>(loop.id(), "/metrics/vx");
    const std::size_t cols = lx.dims[1];
    for (std::size_t s = 0; s < lx.dims[0]; ++s) {
      INFO("closed loop, stage " << s << ": " << lx.data[s * cols] << " vectors, vx bias "
                                  << lx.data[s * cols + 2] << ", RMSE " << lx.data[s * cols + 3]);
      CHECK(lx.data[s * cols] >= 20);                              // the block's inside
      CHECK(std::abs(lx.data[s * cols + 2]) < 2e-3);               // against 0.1 m/s
      CHECK(lx.data[s * cols + 3] < 4e-3);
    }
    std::printf("3-D closed loop on the section, stage 0: %g vectors, vx bias %.2e, RMSE %.2e m/s\n",
                lx.data[0], lx.data[2], lx.data[3]);
  }
  fs::remove_all(dir);
}
