#include "grainflow/dic/file_series.h"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "grainflow/common/error.h"

namespace fs = std::filesystem;
using namespace grainflow::dic;

namespace {

// One folder per process: other build trees may run the same test at the same time.
fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("grainflow_file_series_test_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void touch(const fs::path& file) {
  std::ofstream(file) << "x\n";
}

std::vector<std::string> names(const std::vector<std::string>& files) {
  std::vector<std::string> out;
  for (const std::string& f : files)
    out.push_back(fs::path(f).filename().string());
  return out;
}

}  // namespace

TEST_CASE("natural order puts 2 before 10", "[file_series]") {
  CHECK(natural_less("img_2.png", "img_10.png"));
  CHECK_FALSE(natural_less("img_10.png", "img_2.png"));
  CHECK(natural_less("a9b", "a10a"));
  CHECK(natural_less("frame", "frame1"));
}

TEST_CASE("a pattern counted from 1 is read whole from start 0", "[file_series]") {
  const fs::path dir = scratch("from_one");
  for (int n = 1; n <= 5; ++n)
    touch(dir / ("C001S" + std::to_string(1000 + n).substr(1) + ".tif"));
  FileSeriesParams p;
  p.source = (dir / "C001S%03d.tif").string();
  CHECK(names(list_file_series(p)) == std::vector<std::string>{"C001S001.tif", "C001S002.tif",
                                                               "C001S003.tif", "C001S004.tif",
                                                               "C001S005.tif"});
  p.stride = 2;  // counted from the first number found
  CHECK(names(list_file_series(p)) ==
        std::vector<std::string>{"C001S001.tif", "C001S003.tif", "C001S005.tif"});
  p.stride = 1;
  p.start = 4;
  CHECK(names(list_file_series(p)) == std::vector<std::string>{"C001S004.tif", "C001S005.tif"});
  // An explicit first number is the first frame: missing, the series has nothing there.
  p.start = 7;
  CHECK_THROWS_AS(list_file_series(p), grainflow::InputError);
}

TEST_CASE("a hole is an error naming it, or with allow_gaps skipped", "[file_series]") {
  const fs::path dir = scratch("hole");
  for (int n : {1, 2, 4, 5})
    touch(dir / ("p_" + std::to_string(n) + ".csv"));
  FileSeriesParams p;
  p.source = (dir / "p_%d.csv").string();
  p.noun = "file";
  p.gaps_key.clear();
  CHECK_THROWS_WITH(list_file_series(p),
                    Catch::Contains("file '" + (dir / "p_3.csv").string() + "' of the series") &&
                        Catch::Contains("though the series goes on to '" +
                                        (dir / "p_5.csv").string() + "' (1 missing in all)"));
  p.allow_gaps = true;
  CHECK(names(list_file_series(p)) ==
        std::vector<std::string>{"p_1.csv", "p_2.csv", "p_4.csv", "p_5.csv"});
}

TEST_CASE("a glob is natural-sorted and refuses a dangling match", "[file_series]") {
  const fs::path dir = scratch("glob");
  for (int n : {10, 2, 1})
    touch(dir / ("part_" + std::to_string(n) + ".vtu"));
  fs::create_directory(dir / "part_folder.vtu");  // a folder is no file of the series
  FileSeriesParams p;
  p.source = (dir / "part_*.vtu").string();
  CHECK(names(list_file_series(p)) ==
        std::vector<std::string>{"part_1.vtu", "part_2.vtu", "part_10.vtu"});
  p.start = 1;
  p.end = 1;
  CHECK(names(list_file_series(p)) == std::vector<std::string>{"part_2.vtu"});
  fs::create_symlink(dir / "gone.vtu", dir / "part_3.vtu");
  p = FileSeriesParams{};
  p.source = (dir / "part_*.vtu").string();
  CHECK_THROWS_WITH(list_file_series(p), Catch::Contains("is a dangling symbolic link"));
  p.source = (dir / "nothing_*.vtu").string();
  CHECK_THROWS_WITH(list_file_series(p), Catch::Contains("no file matches"));
}
