#include "run_files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <map>
#include <optional>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/dic/image_output.h"

namespace grainflow::tools {
namespace {

namespace fs = std::filesystem;

// What makes two paths one file: the resolved path, and device and inode where it exists.
struct Identity {
  std::string resolved;
  bool exists = false;
  dev_t device = 0;
  ino_t inode = 0;
  bool special = false;  // a device, pipe or socket: never compared
};

std::string quoted(const fs::path& path) {
  return "'" + path.string() + "'";
}

fs::path resolve(const fs::path& path) {
  std::error_code ec;
  fs::path resolved = fs::weakly_canonical(path, ec);
  if (ec) {
    // ELOOP (a symlink loop), ENAMETOOLONG, EACCES: one line naming the path, not the
    // library's "filesystem error: ..." text.
    throw ConfigError(quoted(path) + ": cannot resolve the path (" + ec.message() + ")");
  }
  return resolved;
}

// `resolved_folder` is the already resolved parent of `path`, so that the frames of a
// series cost one stat each, not a walk of every component.
Identity identify(const fs::path& path, const fs::path& resolved) {
  Identity id;
  id.resolved = resolved.string();
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    id.exists = true;
    id.device = st.st_dev;
    id.inode = st.st_ino;
    id.special = !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode);
  } else if (errno == ELOOP || errno == ENAMETOOLONG) {
    throw ConfigError(quoted(path) + ": cannot resolve the path (" + std::strerror(errno) + ")");
  }
  return id;
}

struct Known {
  std::string what;
  fs::path path;
  bool is_input = false;
};

std::string clash_message(const Known& first, const std::string& what, const fs::path& path,
                          const Identity& id, bool by_inode) {
  const std::string same = by_inode ? "the same file (device " + std::to_string(id.device) +
                                          ", inode " + std::to_string(id.inode) + ")"
                                    : "the same file (" + id.resolved + ")";
  if (first.is_input) {
    return what + " " + quoted(path) + " and the input " + first.what + " " + quoted(first.path) +
           " are " + same + ": an output must not overwrite an input";
  }
  return what + " " + quoted(path) + " and " + first.what + " " + quoted(first.path) + " are " +
         same + ": give each output its own name";
}

// Every file seen so far, by resolved path and by inode.
class Registry {
 public:
  void add(const Known& known, const Identity& id) {
    if (id.special)
      return;
    auto clash = by_path_.find(id.resolved);
    if (clash != by_path_.end() && !(known.is_input && clash->second.is_input))
      throw ConfigError(clash_message(clash->second, known.what, known.path, id, false));
    if (id.exists) {
      auto same = by_inode_.find({id.device, id.inode});
      if (same != by_inode_.end() && !(known.is_input && same->second.is_input))
        throw ConfigError(clash_message(same->second, known.what, known.path, id, true));
      by_inode_.emplace(std::pair{id.device, id.inode}, known);
    }
    by_path_.emplace(id.resolved, known);
  }

 private:
  std::map<std::string, Known> by_path_;
  std::map<std::pair<dev_t, ino_t>, Known> by_inode_;
};

}  // namespace

RunFiles::RunFiles(const config::Config& config) {
  input("configuration file", config.source_file());
}

void RunFiles::input(const std::string& what, const fs::path& path) {
  if (!path.empty())
    inputs_.push_back({what, path});
}

void RunFiles::output(const std::string& what, const fs::path& path) {
  if (!path.empty())
    outputs_.push_back({what, path});
}

void RunFiles::output_series(const std::string& what, const std::string& pattern,
                             std::int64_t first, std::int64_t count) {
  if (!pattern.empty() && count > 0)
    series_.push_back({what, pattern, first, count});
}

void RunFiles::check() const {
  Registry registry;
  // A file's folder is resolved once for all files in it (a run reads every frame of a
  // series and may write a CSV file per pair); the file itself is stat'ed, which follows a
  // symlink to its target's inode, so a link is caught by inode where its name differs.
  std::map<fs::path, fs::path> folders;
  const auto identify_in_folder = [&folders](const fs::path& path) {
    const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    auto folder = folders.find(parent);
    if (folder == folders.end())
      folder = folders.emplace(parent, resolve(parent)).first;
    return identify(path, folder->second / path.filename());
  };
  for (const Single& in : inputs_)
    registry.add({in.what, in.path, true}, identify_in_folder(in.path));
  for (const Single& out : outputs_)
    registry.add({out.what, out.path, false}, identify_in_folder(out.path));
  for (const Series& s : series_) {
    // The folder is resolved once; each frame is its name in it. A frame that exists is
    // stat'ed for its inode (a symlink or hard link to an input); one that does not cannot
    // be a link, and its resolved name is all there is to compare.
    const fs::path pattern(s.pattern);
    const std::string name_pattern = pattern.filename().string();
    const bool per_frame_folder = pattern.parent_path().string().find('%') != std::string::npos;
    const fs::path folder =
        per_frame_folder
            ? fs::path()
            : resolve(pattern.parent_path().empty() ? fs::path(".") : pattern.parent_path());
    for (std::int64_t k = s.first; k < s.first + s.count; ++k) {
      const int index = static_cast<int>(k);
      const fs::path path = dic::format_frame_name(s.pattern, index);
      const Identity id =
          per_frame_folder ? identify_in_folder(path)
                           : identify(path, folder / dic::format_frame_name(name_pattern, index));
      registry.add({s.what, path, false}, id);
    }
  }
}

fs::path OutputLock::lock_path(const fs::path& result) {
  std::string name = ".";  // appended, not `"." + name`: that trips GCC 12's -Wrestrict
  name += result.filename().string();
  name += ".lock";
  return result.parent_path() / name;
}

namespace {

// The lock file and its descriptor, held, for `result`; nullopt where nothing is locked.
std::optional<std::pair<fs::path, int>> lock_one(const fs::path& result) {
  if (result.empty() || is_device_or_pipe(result))
    return std::nullopt;
  std::error_code ec;
  if (fs::is_directory(result, ec))
    return std::nullopt;  // the writer names it ("it is a folder")
  const fs::path lock = OutputLock::lock_path(result);
  // The writers make a missing folder anyway; made here, the lock covers a first run too.
  if (!lock.parent_path().empty())
    fs::create_directories(lock.parent_path(), ec);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0)
      return std::nullopt;  // no folder or not writable: nothing else can write there either
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      if (error == EWOULDBLOCK) {
        char text[32] = {};
        const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
        ::close(fd);
        const std::string pid = n > 0 ? std::string(text, static_cast<std::size_t>(n)) : "?";
        throw OutputError(quoted(result) + ": in use by process " + pid.substr(0, pid.find('\n')) +
                          ", which is writing it (lock " + quoted(lock) +
                          "); wait for that run to end, or give this one another output");
      }
      ::close(fd);
      return std::nullopt;  // a file system without flock: run unlocked, as before
    }
    // A run that just finished may have removed the file we opened: lock the one that is
    // there now.
    struct stat held {
    }, now{};
    if (::fstat(fd, &held) != 0 || ::stat(lock.c_str(), &now) != 0 || held.st_ino != now.st_ino ||
        held.st_dev != now.st_dev) {
      ::close(fd);
      continue;
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
      // The process id is only for the message of a second run; the lock holds without it.
    }
    return std::make_pair(lock, fd);
  }
  return std::nullopt;
}

}  // namespace

OutputLock::OutputLock(const std::vector<fs::path>& outputs) {
  try {
    for (const fs::path& result : outputs) {
      if (const auto held = lock_one(result))
        held_.push_back({held->first, held->second});
    }
  } catch (...) {
    release();  // a destructor does not run for a constructor that throws
    throw;
  }
}

OutputLock::~OutputLock() {
  release();
}

void OutputLock::release() {
  // Removed while still held, so that a run waiting on this file finds it gone and locks
  // a new one (see the check after flock in lock_one).
  for (const Held& h : held_) {
    ::unlink(h.lock.c_str());
    ::close(h.fd);
  }
  held_.clear();
}

}  // namespace grainflow::tools
