#pragma once
// The files one run reads and writes, checked against each other before anything is
// opened for writing, and a lock on the run's result that a second run into the same file
// meets before it touches anything. Every subcommand that writes goes through these two.
//
// A path is compared by its resolved form (std::filesystem::weakly_canonical, so symlinks
// and `..` are seen through) and, where the file exists, by device and inode (so a hard
// link is seen too). An output that is an input, or two outputs that are one file, is a
// ConfigError (exit 2) naming both: `-o` pointed at the run's own configuration or frames
// would otherwise replace them with exit 0. Devices and pipes (/dev/null, /dev/full) are
// not compared: writing to one destroys no file.
//
// Threading: plain values; use from one thread.

#include <filesystem>
#include <string>
#include <vector>

#include "grainflow/common/config.h"

namespace grainflow::tools {

class RunFiles {
 public:
  // The configuration file the run was resolved from (if any) is its first input.
  explicit RunFiles(const config::Config& config);

  // `what` names the file in messages: the key ("input.mask") or what it is ("frame of
  // input.images"). Empty paths are ignored.
  void input(const std::string& what, const std::filesystem::path& path);
  void output(const std::string& what, const std::filesystem::path& path);
  // The files `pattern` (one printf integer conversion) names for the numbers first ..
  // first + count - 1: frames of an image series, per-pair CSV files.
  void output_series(const std::string& what, const std::string& pattern, std::int64_t first,
                     std::int64_t count);

  // ConfigError naming both paths at the first clash; ConfigError naming the path when one
  // cannot be resolved (a symlink loop, a name too long) instead of a raw filesystem error.
  void check() const;

 private:
  struct Single {
    std::string what;
    std::filesystem::path path;
  };
  struct Series {
    std::string what;
    std::string pattern;
    std::int64_t first = 0, count = 0;
  };
  std::vector<Single> inputs_, outputs_;
  std::vector<Series> series_;
};

// Held while a run writes its outputs: per output an advisory lock (flock) on
// ".<name>.lock" beside it, which holds the process id and is removed when the lock goes.
// A second run into any of them (the result, or a sidecar or time series another run also
// names) gets OutputError (exit 4) "in use by process N" before it has touched anything;
// the outputs are locked in the order given, the result first, so that a run into the same
// result names the result. A killed run's lock files are left behind but no longer locked,
// so they stop nobody. Nothing is locked for a device or pipe, or where the lock file
// cannot be made (a folder that cannot be made or is read-only: the writer then reports
// the folder itself). Files that runs share by design (the FFT wisdom) are not given.
class OutputLock {
 public:
  explicit OutputLock(const std::vector<std::filesystem::path>& outputs);
  explicit OutputLock(const std::filesystem::path& result)
      : OutputLock(std::vector<std::filesystem::path>{result}) {}
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  // ".run.h5.lock" for "out/run.h5".
  static std::filesystem::path lock_path(const std::filesystem::path& result);

 private:
  void release();
  struct Held {
    std::filesystem::path lock;
    int fd = -1;
  };
  std::vector<Held> held_;
};

}  // namespace grainflow::tools
