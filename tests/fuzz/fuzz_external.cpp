// Fuzz target: the readers of other tools' files on arbitrary file contents.
//
// The input is written under every name the readers tell apart and read as `compare`
// would: as a VTK XML snapshot (.vtp), as a ParaView collection (.pvd, which may name the
// .vtp beside it), as a particle CSV and as vector files (a delimited table, .csv, or a
// Tecplot file, .dat: the content decides). What a reader hands out must be consistent
// with what it says it holds (one value per grid point or per particle), since the
// comparison indexes by those sizes.

#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "grainflow/compare/external_measurement.h"
#include "grainflow/compare/external_simulation.h"

namespace {

using grainflow::fuzz::check;
using grainflow::fuzz::expect_user_errors;
namespace compare = grainflow::compare;

void read_particles(const std::string& input, bool with_times) {
  compare::ExternalSimulationParams p;
  if (with_times)
    p.interval = 0.001;
  p.spacing = 0.001;
  const compare::SimulationSeries sim = compare::open_external_simulation(input, p);
  check(!sim.times.empty(), "a simulation has snapshot times");
  const compare::ParticleSnapshot s = sim.load(0);
  check(s.x.size() == s.size() && s.y.size() == s.size() && s.vx.size() == s.size() &&
            s.vy.size() == s.size() && s.volume.size() == s.size(),
        "a loaded snapshot has one value per particle");
}

void read_vectors(const std::string& input) {
  compare::ExternalMeasurementParams p;
  p.units = compare::LengthUnit::mm;
  p.vector_units = "m/s";
  p.y_up = true;
  p.times = {0.0};
  const compare::MeasurementSeries m = compare::open_external_measurement(input, p);
  const std::size_t n = m.layout.size();
  check(n > 0, "a measurement grid holds points");
  const compare::MeasuredStage stage = m.load(0);
  check(stage.vx.size() == n && stage.vy.size() == n && stage.usable.size() == n,
        "a measured stage has one value per grid point");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto vtp = grainflow::fuzz::write_input("input.vtp", data, size);
  const auto pvd = grainflow::fuzz::write_input("input.pvd", data, size);
  const auto csv = grainflow::fuzz::write_input("input.csv", data, size);
  const auto dat = grainflow::fuzz::write_input("input.dat", data, size);
  expect_user_errors([&] { read_particles(vtp.string(), true); });
  expect_user_errors([&] { read_particles(pvd.string(), false); });
  expect_user_errors([&] { read_particles(csv.string(), true); });
  expect_user_errors([&] { read_vectors(csv.string()); });
  expect_user_errors([&] { read_vectors(dat.string()); });
  return 0;
}
