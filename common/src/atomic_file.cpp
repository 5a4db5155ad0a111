#include "grainflow/common/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <system_error>

#include "grainflow/common/error.h"

namespace fs = std::filesystem;

namespace grainflow {

bool is_device_or_pipe(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  return fs::exists(status) && !fs::is_regular_file(status) && !fs::is_directory(status);
}

fs::path sidecar_path(const fs::path& output, const std::string& extension) {
  if (is_device_or_pipe(output))
    return {};
  return fs::path(output).replace_extension(extension);
}

void check_output_folder(const fs::path& path) {
  if (is_device_or_pipe(path))
    return;  // written in place: its folder need not be writable
  std::error_code ec;
  fs::path folder = path.parent_path();
  if (folder.empty())
    folder = ".";
  if (!fs::exists(folder, ec)) {
    // Missing folders are made, as `mkdir -p` would; failing that is the error.
    fs::create_directories(folder, ec);
    if (ec) {
      throw OutputError("cannot write '" + path.string() + "': cannot create folder '" +
                        folder.string() + "' (" + ec.message() + ")");
    }
  }
  if (!fs::is_directory(folder, ec)) {
    throw OutputError("cannot write '" + path.string() + "': '" + folder.string() +
                      "' is not a folder");
  }
  if (access(folder.c_str(), W_OK) != 0) {
    throw OutputError("cannot write '" + path.string() + "': folder '" + folder.string() +
                      "' is not writable (" + std::strerror(errno) + ")");
  }
}

namespace {

// A run killed between writing a temporary and renaming it leaves "<stem>.part<pid><ext>"
// behind (an XDMF sidecar is rewritten after every snapshot, so a SIGKILL often finds one).
// The next writer of the same output removes those whose process is gone; a live process
// with that pid, grainflow or not, keeps its file. Each folder is listed once per process,
// the first time something is written into it, and its temporaries indexed by output
// name: an image series of thousands of frames is not listed at every frame (that made
// writing N frames cost N² directory entries).
void remove_stale_temporaries(const fs::path& final) {
  static std::mutex mutex;
  // Per folder, the temporaries found when it was listed, by "<stem><ext>" of their output.
  static std::map<fs::path, std::multimap<std::string, std::pair<fs::path, pid_t>>> index;
  fs::path folder = final.parent_path();
  if (folder.empty())
    folder = ".";
  std::lock_guard lock(mutex);
  auto [entry, first] = index.try_emplace(folder);
  auto& found = entry->second;
  if (first) {
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      const std::size_t at = name.rfind(".part");
      if (at == std::string::npos || at == 0)
        continue;
      const std::size_t digits_end = name.find_first_not_of("0123456789", at + 5);
      const std::size_t length = (digits_end == std::string::npos ? name.size() : digits_end) - at - 5;
      if (length == 0 || length > 9)
        continue;
      const std::string ext = digits_end == std::string::npos ? "" : name.substr(digits_end);
      if (!ext.empty() && (ext[0] != '.' || ext.find('.', 1) != std::string::npos))
        continue;
      found.emplace(name.substr(0, at) + ext,
                    std::pair{it->path(), static_cast<pid_t>(std::stol(name.substr(at + 5, length)))});
    }
  }
  const auto [begin, stop] = found.equal_range(final.stem().string() + final.extension().string());
  for (auto it = begin; it != stop; ++it) {
    const pid_t pid = it->second.second;
    if (pid == getpid() || (::kill(pid, 0) != 0 && errno == ESRCH)) {
      std::error_code ignored;  // best effort: a file we cannot remove is left as it was
      fs::remove(it->second.first, ignored);
    }
  }
  found.erase(begin, stop);
}

}  // namespace

AtomicOutput::AtomicOutput(fs::path final_path) : final_(std::move(final_path)) {
  std::error_code ec;
  const fs::file_status existing = fs::status(final_, ec);
  if (fs::is_directory(existing)) {
    throw OutputError("cannot write '" + final_.string() + "': it is a folder");
  }
  if (is_device_or_pipe(final_)) {
    // A device or a pipe (/dev/null, /dev/stdout, a FIFO) is written in place: renaming a
    // temporary over it would replace the device node with a plain file.
    temp_ = final_;
    direct_ = true;
    return;
  }
  check_output_folder(final_);
  // Same folder, so that the rename cannot cross filesystems; the pid keeps two
  // concurrent runs from sharing a temporary.
  // The extension is kept because image and video writers choose their encoder by it.
  temp_ = final_.parent_path() / (final_.stem().string() + ".part" + std::to_string(getpid()) +
                                  final_.extension().string());
  remove_stale_temporaries(final_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_ && !direct_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicOutput::commit() {
  if (direct_) {
    committed_ = true;
    return;
  }
  std::error_code ec;
  fs::rename(temp_, final_, ec);
  if (ec) {
    throw OutputError("cannot move '" + temp_.string() + "' to '" + final_.string() +
                      "': " + ec.message());
  }
  committed_ = true;
}

void AtomicOutput::rethrow_named(const Error& error) const {
  std::string message = error.what();
  const std::string temp = temp_.string(), final = final_.string();
  for (auto at = message.find(temp); !direct_ && at != std::string::npos;
       at = message.find(temp, at + final.size())) {
    message.replace(at, temp.size(), final);
  }
  switch (error.code()) {
    case ExitCode::usage:
      throw ConfigError(message);
    case ExitCode::input:
      throw InputError(message);
    case ExitCode::output:
      throw OutputError(message);
    case ExitCode::interrupted:
      throw Interrupted(message);
    default:
      throw Error(error.code(), message);
  }
}

void write_text_file_atomic(const fs::path& path, const std::string& text) {
  AtomicOutput out(path);
  {
    errno = 0;
    std::ofstream file(out.temp_path(), std::ios::binary);
    file << text;
    file.flush();
    if (!file) {
      const int error = errno;
      throw OutputError("cannot write '" + path.string() +
                        "': " + (error != 0 ? std::strerror(error) : "write failed"));
    }
  }
  out.commit();
}

}  // namespace grainflow
