#pragma once
// Writing an output under a temporary name in the same folder and renaming it into place
// on success, so that a failed or killed run never leaves a half-written file under the
// final name (and never destroys the previous result before the new one is complete).
// An output that already exists and is not a regular file (/dev/null, /dev/full, a FIFO)
// is written in place instead: there is nothing to rename, and a failed write (ENOSPC on
// /dev/full) is reported like any other.

#include <filesystem>
#include <string>

#include "grainflow/common/error.h"

namespace grainflow {

class AtomicOutput {
 public:
  // Makes the folder if needed and checks it is writable (OutputError naming it otherwise);
  // OutputError too when final_path is a folder.
  explicit AtomicOutput(std::filesystem::path final_path);
  ~AtomicOutput();  // removes the temporary file unless commit() succeeded
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& final_path() const { return final_; }
  void commit();  // rename temp -> final (atomic on POSIX within one filesystem)
  // Throws `error` again, of the same class, its message naming the final path where it
  // named the temporary one (which is gone by the time anyone reads the message).
  [[noreturn]] void rethrow_named(const Error& error) const;

 private:
  std::filesystem::path final_, temp_;
  bool committed_ = false;
  bool direct_ = false;  // writing straight into a device or pipe
};

// True when `path` is a device or pipe, which AtomicOutput writes in place: the files that
// go beside an output (an XDMF sidecar, a summary) are not written for it, into /dev.
bool is_device_or_pipe(const std::filesystem::path& path);

// The file written beside `output` with `extension` (".xmf", ".csv"): `output` with its
// extension replaced; empty when `output` is a device or pipe, which has no folder of its
// own to put a sidecar in (`-o /dev/null` must not make /dev/null.xmf).
std::filesystem::path sidecar_path(const std::filesystem::path& output,
                                   const std::string& extension);

// Writes `text` to `path` atomically.
void write_text_file_atomic(const std::filesystem::path& path, const std::string& text);

// Makes `path`'s parent folder if it is missing; throws OutputError naming the folder if
// it cannot be made or is not writable. Nothing to check when `path` is a device or pipe.
void check_output_folder(const std::filesystem::path& path);

}  // namespace grainflow
