#include "grainflow/common/h5.h"

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/xdmf.h"

namespace fs = std::filesystem;
namespace h5 = grainflow::h5;

namespace {
fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("grainflow_h5_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir / name;
}
}  // namespace

TEST_CASE("datasets keep their values, shape, units and long name", "[h5]") {
  const fs::path path = scratch("meta.h5");
  {
    h5::File file(path, h5::File::Mode::create);
    file.write_header("test", 3, "a = 1\n");
    const std::vector<double> values{1, 2, 3, 4, 5, 6};
    h5::write_dataset(file.id(), "/group/sub/values", values.data(), {2, 3}, {"m/s", "a velocity"},
                      true);
  }
  int version = 0;
  auto file = h5::open_grainflow_file(path, "test", &version);
  CHECK(version == 3);
  CHECK(h5::read_string_attribute(file.id(), "config") == "a = 1\n");
  const auto array = h5::read_dataset<double>(file.id(), "/group/sub/values");
  CHECK(array.dims == std::vector<hsize_t>{2, 3});
  CHECK(array.data[5] == 6);
  const auto meta = h5::read_meta(file.id(), "/group/sub/values");
  CHECK(meta.units == "m/s");
  CHECK(meta.long_name == "a velocity");
  CHECK_THROWS_AS(h5::open_grainflow_file(path, "dic"), grainflow::InputError);
  CHECK_THROWS_WITH(h5::open_grainflow_file(path, "dic"),
                    Catch::Contains("is a 'test' file, expected a 'dic' file"));
}

TEST_CASE("stacks grow one entry per append and can be reopened and truncated", "[h5]") {
  const fs::path path = scratch("stack.h5");
  {
    h5::File file(path, h5::File::Mode::create);
    h5::Stack<float> stack(file.id(), "/stages/u", {2, 2}, {"px", "u"});
    for (int i = 0; i < 3; ++i) {
      const std::vector<float> frame(4, static_cast<float>(i));
      stack.append(frame.data());
    }
    CHECK(stack.size() == 3);
  }
  {
    h5::File file(path, h5::File::Mode::read_write);
    auto stack = h5::Stack<float>::open(file.id(), "/stages/u");
    CHECK(stack.size() == 3);
    stack.truncate(2);
    const std::vector<float> frame(4, 9.f);
    stack.append(frame.data());
  }
  h5::File file(path, h5::File::Mode::read);
  CHECK(h5::dataset_dims(file.id(), "/stages/u") == std::vector<hsize_t>{3, 2, 2});
  CHECK(h5::read_stack_entry<float>(file.id(), "/stages/u", 1).data[0] == 1.f);
  CHECK(h5::read_stack_entry<float>(file.id(), "/stages/u", 2).data[3] == 9.f);
  CHECK_THROWS_AS(h5::read_stack_entry<float>(file.id(), "/stages/u", 3), grainflow::InputError);
}

TEST_CASE("a process killed between stages leaves a file with every flushed stage", "[h5]") {
  const fs::path path = scratch("killed.h5");
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    h5::File file(path, h5::File::Mode::create);
    h5::Stack<double> stack(file.id(), "/stages/time", {}, {"s", "time"});
    for (int i = 0; i < 5; ++i) {
      const double t = i;
      stack.append(&t);
      file.flush();
    }
    raise(SIGKILL);  // no close, no destructors
  }
  int status = 0;
  waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  h5::File file(path, h5::File::Mode::read);
  const auto time = h5::read_dataset<double>(file.id(), "/stages/time");
  CHECK(time.data == std::vector<double>{0, 1, 2, 3, 4});
}

namespace {

// One stage the way the SPH writer writes a snapshot: a new group of datasets with their
// attributes, then one entry on a stack that counts the finished stages.
void write_stage(h5::File& file, h5::Stack<double>& time, int k, int datasets) {
  char group[32];
  std::snprintf(group, sizeof group, "/snapshots/%06d", k);
  h5::create_group(file.id(), group);
  const std::vector<double> values(500, k);
  for (int d = 0; d < datasets; ++d)
    h5::write_dataset(file.id(), std::string(group) + "/field_" + std::to_string(d),
                      values.data(), {values.size()}, {"m", "a field of the stage"});
  const double t = k;
  time.append(&t);
}

}  // namespace

TEST_CASE("a process killed in the middle of a stage leaves the file as its last flush did",
          "[h5]") {
  // Without the cache and file-space settings of h5::File this failed: a stage large
  // enough to make HDF5 evict dirty metadata and hand out freed space left groups that
  // no longer listed.
  const fs::path path = scratch("killed_mid_stage.h5");
  const int flushed = 30;
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    h5::File file(path, h5::File::Mode::create);
    h5::create_group(file.id(), "/snapshots");
    h5::Stack<double> time(file.id(), "/snapshots/time", {}, {"s", "time"});
    for (int k = 0; k < flushed; ++k) {
      write_stage(file, time, k, 20);
      file.flush();
    }
    for (int k = flushed; k < flushed + 200; ++k)  // one long stage, never flushed
      write_stage(file, time, k, 20);
    raise(SIGKILL);
  }
  int status = 0;
  waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  h5::File file(path, h5::File::Mode::read);
  const auto time = h5::read_dataset<double>(file.id(), "/snapshots/time");
  REQUIRE(time.data.size() == static_cast<std::size_t>(flushed));
  std::size_t fields = 0;
  for (const h5::ObjectInfo& o : h5::list_objects(file.id()))
    fields += o.path.find("/field_") != std::string::npos;
  CHECK(fields == static_cast<std::size_t>(flushed) * 20);
  char last[48];
  std::snprintf(last, sizeof last, "/snapshots/%06d/field_19", flushed - 1);
  CHECK(h5::read_dataset<double>(file.id(), last).data[499] == flushed - 1);
}

TEST_CASE("without read locking a file that another process writes opens", "[h5]") {
  const fs::path path = scratch("held.h5");
  int ready[2], done[2];
  REQUIRE(pipe(ready) == 0);
  REQUIRE(pipe(done) == 0);
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {  // the writer: one flushed stage, then the file stays open
    h5::File file(path, h5::File::Mode::create);
    h5::Stack<double> stack(file.id(), "/stages/time", {}, {"s", "time"});
    const double t = 0.5;
    stack.append(&t);
    file.flush();
    char c = 1;
    if (write(ready[1], &c, 1) != 1 || read(done[0], &c, 1) != 1)
      _exit(2);
    _exit(0);
  }
  char c = 0;
  REQUIRE(read(ready[0], &c, 1) == 1);
  CHECK(h5::read_file_locking());
  try {
    h5::File locked(path, h5::File::Mode::read);
    FAIL("a file held open for writing opened with HDF5's lock");
  } catch (const grainflow::InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains("held.h5") && Catch::Contains("lock"));
  }
  h5::set_read_file_locking(false);
  {
    h5::File unlocked(path, h5::File::Mode::read);
    const auto time = h5::read_dataset<double>(unlocked.id(), "/stages/time");
    CHECK(time.data == std::vector<double>{0.5});
  }
  h5::set_read_file_locking(true);
  REQUIRE(write(done[1], &c, 1) == 1);
  int status = 0;
  waitpid(child, &status, 0);
  CHECK((WIFEXITED(status) && WEXITSTATUS(status) == 0));
}

TEST_CASE("bad files are input errors that name the file", "[h5]") {
  const fs::path text = scratch("not_hdf5.h5");
  std::ofstream(text) << "hello";
  CHECK_THROWS_WITH(h5::File(text, h5::File::Mode::read), Catch::Contains("not an HDF5 file"));
  CHECK_THROWS_WITH(h5::File(scratch("missing.h5"), h5::File::Mode::read),
                    Catch::Contains("missing.h5: file not found"));
  CHECK_THROWS_AS(h5::File("/proc/no-such-folder/x.h5", h5::File::Mode::create),
                  grainflow::OutputError);
  const fs::path nested = scratch("made") / "on" / "demand.h5";
  fs::remove_all(nested.parent_path().parent_path());
  h5::File made(nested, h5::File::Mode::create);  // missing folders are made
  CHECK(fs::exists(nested));
}

TEST_CASE("an atomic output appears only when committed", "[h5]") {
  const fs::path target = scratch("atomic.txt");
  fs::remove(target);
  fs::path temp;
  {
    grainflow::AtomicOutput out(target);
    temp = out.temp_path();
    std::ofstream(out.temp_path()) << "half";
  }
  CHECK_FALSE(fs::exists(target));
  CHECK_FALSE(fs::exists(temp));
  grainflow::write_text_file_atomic(target, "whole");
  std::ifstream in(target);
  std::string content;
  in >> content;
  CHECK(content == "whole");
  // A killed run's temporary is removed by the next writer of the same output, a live
  // process's is not; the folder is listed the first time this process writes into it,
  // so the temporaries are there before that (as a killed run's are).
  const fs::path folder = scratch("later");
  fs::create_directories(folder);
  const fs::path stale = folder / "later.part999999999.txt";
  const fs::path live = folder / ("later.part" + std::to_string(getppid()) + ".txt");
  const fs::path other = folder / "later.partial.txt";
  const fs::path frame = folder / "frame_0002.part999999998.png";
  for (const fs::path& p : {stale, live, other, frame})
    std::ofstream(p) << "left";
  grainflow::write_text_file_atomic(folder / "later.txt", "again");
  CHECK_FALSE(fs::exists(stale));
  CHECK(fs::exists(live));
  CHECK(fs::exists(other));
  CHECK(fs::exists(frame));  // another output's, removed when that one is written
  grainflow::write_text_file_atomic(folder / "frame_0002.png", "frame");
  CHECK_FALSE(fs::exists(frame));
  CHECK_THROWS_WITH(grainflow::AtomicOutput("/proc/no-such-folder/x.txt"),
                    Catch::Contains("cannot create folder '/proc/no-such-folder'"));
  CHECK_THROWS_WITH(grainflow::AtomicOutput(target / "x.txt"), Catch::Contains("is not a folder"));
}

TEST_CASE("the XDMF sidecar references hyperslabs of the stacks", "[h5]") {
  namespace xdmf = grainflow::xdmf;
  xdmf::Grid grid;
  grid.time = 0.5;
  grid.nx = 4;
  grid.ny = 3;
  grid.geometry = {"/xdmf/xy", {3, 4, 2}, "Float", 8};
  grid.attributes.push_back({"velocity",
                             xdmf::Attribute::Type::vector,
                             xdmf::Attribute::Center::node,
                             {"/xdmf/velocity", {3, 4, 3}, "Float", 4, 1, 5}});
  grid.attributes.push_back({"zncc",
                             xdmf::Attribute::Type::scalar,
                             xdmf::Attribute::Center::node,
                             {"/fields/zncc", {3, 4}, "Float", 4, 1, 5}});
  const fs::path xmf = scratch("series.xmf");
  xdmf::write_time_series(xmf, "series.h5", {grid});
  std::ifstream in(xmf);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK_THAT(text, Catch::Contains("TopologyType=\"3DSMesh\" Dimensions=\"1 3 4\""));
  CHECK_THAT(text, Catch::Contains("<Time Value=\"0.5\"/>"));
  CHECK_THAT(text, Catch::Contains("<Geometry GeometryType=\"XY\">"));
  CHECK_THAT(text, Catch::Contains("Dimensions=\"3 4 2\" NumberType=\"Float\" Precision=\"8\""));
  CHECK_THAT(text, !Catch::Contains("X_Y"));
  CHECK_THAT(text, !Catch::Contains("JOIN"));
  // The vector: one entry of a [5, 3, 4, 3] stack.
  CHECK_THAT(text, Catch::Contains("1 0 0 0 1 1 1 1 1 3 4 3</DataItem>"));  // start, stride, count
  CHECK_THAT(text, Catch::Contains("Dimensions=\"5 3 4 3\" NumberType=\"Float\""));
  CHECK_THAT(text, Catch::Contains("series.h5:/xdmf/velocity"));
  CHECK_THAT(text, Catch::Contains("1 0 0 1 1 1 1 3 4</DataItem>"));
  grid.attributes.back().data = {"/xdmf/000001/zncc", {3, 4}};
  xdmf::write_time_series(xmf, "series.h5", {grid});
  std::ifstream again(xmf);
  const std::string whole((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>());
  CHECK_THAT(whole, Catch::Contains("<DataItem Dimensions=\"1 3 4\" NumberType=\"Float\" "
                                    "Precision=\"4\" Format=\"HDF\">series.h5:/xdmf/000001/zncc"));
}
