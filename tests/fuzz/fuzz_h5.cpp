// Fuzz target: every reader of grainflow HDF5 files on arbitrary file contents.
//
// The input is written to a .h5 file and given to each reader in turn, as the program's
// subcommands would: `grainflow info` (the real command, its output discarded), the DIC
// result reader with every field and status of every pair, the SPH snapshot reader (first
// and last snapshot) and the comparison's view of a simulation (its scenario rebuilt from
// the stored configuration, a snapshot loaded, the walls placed). What a reader hands out
// must be consistent with what it says it holds (a grid of nx*ny facets, one entry per
// pair, one value per particle), since every caller indexes by those sizes. After each
// input no HDF5 object may be left open.

#include <cstdint>
#include <iostream>
#include <streambuf>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "grainflow/common/config.h"
#include "grainflow/common/h5.h"
#include "grainflow/compare/simulation_file.h"
#include "grainflow/dic/result_reader.h"
#include "grainflow/sph/run.h"
#include "subcommand.h"

namespace {

using grainflow::fuzz::check;
using grainflow::fuzz::expect_user_errors;

class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return c; }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

void read_dic(const std::filesystem::path& path) {
  const grainflow::dic::DicResultReader reader(path);
  check(reader.x().size() == reader.size() && reader.y().size() == reader.size(),
        "DIC grid holds nx*ny facet centres");
  const std::size_t pairs = reader.pairs();
  check(reader.dt().size() == pairs && reader.frame_a().size() == pairs &&
            reader.frame_b().size() == pairs,
        "DIC stage stacks hold one entry per pair");
  for (std::size_t pair = 0; pair < std::min<std::size_t>(pairs, 3); ++pair) {
    for (const char* name : {"u", "v", "vx", "vy", "exx", "zncc"}) {
      expect_user_errors([&] {
        check(reader.field(name, pair).size() == reader.size(), "a DIC field has nx*ny values");
        reader.meta(name);
      });
    }
    expect_user_errors([&] {
      check(reader.status(pair).size() == reader.size(), "a DIC status has nx*ny values");
    });
  }
}

void read_sph(const std::filesystem::path& path) {
  for (const std::int64_t index : {std::int64_t{-1}, std::int64_t{0}}) {
    expect_user_errors([&] {
      const grainflow::sph::Snapshot s = grainflow::sph::read_snapshot(path, index);
      check(s.count > 0, "a snapshot file holds a snapshot");
      const auto& p = s.particles;
      check(p.x.size() == p.size() && p.vy.size() == p.size() && p.id.size() == p.size() &&
                p.material.size() == p.size(),
            "every particle array has one value per particle");
    });
  }
}

void read_simulation(const std::filesystem::path& path) {
  const grainflow::compare::SimulationSeries sim = grainflow::compare::open_simulation(path);
  check(!sim.times.empty(), "a simulation has snapshot times");
  sim.walls(sim.times.front());
  const auto snapshot = sim.load(0);
  check(snapshot.x.size() == snapshot.id.size() && snapshot.vx.size() == snapshot.id.size() &&
            snapshot.volume.size() == snapshot.id.size(),
        "a loaded snapshot has one value per particle");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Never destroyed: std::cout is flushed after every static of this file is gone, and a
  // destroyed buffer there crashes the process at exit.
  static NullBuffer* const null = new NullBuffer;
  std::cout.rdbuf(null);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = grainflow::fuzz::write_input("input.h5", data, size);
  static const grainflow::tools::Subcommand info = grainflow::tools::make_info_command();
  expect_user_errors([&] {
    const auto config = grainflow::config::Config::resolve_text(
        info.schema(), {}, {}, {{"file", path.string(), "FILE"}, {"show_config", "true", ""}});
    info.run(config);
  });
  expect_user_errors([&] { read_dic(path); });
  expect_user_errors([&] { read_sph(path); });
  expect_user_errors([&] { read_simulation(path); });
  check(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0, "no HDF5 object is left open");
  return 0;
}
