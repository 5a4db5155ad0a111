#include "grainflow/dic/file_series.h"

#include <fnmatch.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <optional>

#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "grainflow/dic/image_output.h"

namespace grainflow::dic {

namespace fs = std::filesystem;

namespace {

// Missing frames and unreadable matches reported one by one, up to this many.
constexpr std::int64_t kReportedGaps = 100;

std::string type_text(fs::file_type type) {
  switch (type) {
    case fs::file_type::directory:
      return "a folder";
    case fs::file_type::fifo:
      return "a FIFO";
    case fs::file_type::character:
      return "a character device";
    case fs::file_type::block:
      return "a block device";
    case fs::file_type::socket:
      return "a socket";
    default:
      return "not a regular file";
  }
}

// The numbers k in [start, end] (end < 0: no bound) for which the folder of `pattern`
// holds an entry named format_frame_name(pattern, k), ascending; nullopt when the
// conversion is in the folder part of the pattern (no one folder to list).
std::optional<std::vector<int>> listed_numbers(const std::string& pattern, int start, int end) {
  const fs::path path(pattern);
  if (path.parent_path().string().find('%') != std::string::npos)
    return std::nullopt;
  const std::string name_pattern = path.filename().string();
  std::vector<int> found;
  std::error_code ec;
  fs::directory_iterator it(path.parent_path().empty() ? fs::path(".") : path.parent_path(), ec);
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    // Each run of digits may be the frame number; the name must be the pattern's for it.
    for (std::size_t i = 0; i < name.size();) {
      if (!std::isdigit(static_cast<unsigned char>(name[i]))) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j])))
        ++j;
      const std::size_t first = std::min(name.find_first_not_of('0', i), j - 1);
      if (j - first <= 9) {
        const int k = std::stoi(name.substr(first, j - first));
        if (k >= start && (end < 0 || k <= end) && format_frame_name(name_pattern, k) == name) {
          found.push_back(k);
          break;
        }
      }
      i = j;
    }
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  return found;
}

std::vector<std::string> list_pattern(const FileSeriesParams& params) {
  const std::string& source = params.source;
  std::vector<std::string> files;
  std::int64_t missing = 0;
  std::string first_missing;
  auto gap = [&](const std::string& file) {
    if (++missing == 1)
      first_missing = file;
    if (params.allow_gaps && missing <= kReportedGaps)
      log::warn(params.noun, " series '", source, "': ", params.entry, " '", file,
                "' is missing, skipped");
  };
  std::int64_t first = params.start;
  if (const auto listed = listed_numbers(source, params.start, params.end)) {
    // The frames from start (0: the lowest number on disk) by stride to end, or to the
    // highest number the folder holds: a hole in the range is seen, not taken for the
    // end of the series.
    if (params.start == 0 && !listed->empty())
      first = listed->front();
    const std::int64_t last =
        params.end >= 0 ? params.end : (listed->empty() ? first - 1 : listed->back());
    for (std::int64_t k = first; k <= last; k += params.stride) {
      const std::string file = format_frame_name(source, static_cast<int>(k));
      if (std::binary_search(listed->begin(), listed->end(), static_cast<int>(k)) &&
          regular_file_present(file, params.noun, params.kind))
        files.push_back(file);
      else
        gap(file);
    }
  } else {
    // No one folder to list: from start (0: the first of 0 and 1 that is there) to end,
    // or to the first missing file.
    if (params.start == 0 &&
        !regular_file_present(format_frame_name(source, 0), params.noun, params.kind) &&
        regular_file_present(format_frame_name(source, 1), params.noun, params.kind))
      first = 1;
    for (std::int64_t k = first; params.end < 0 || k <= params.end; k += params.stride) {
      const std::string file = format_frame_name(source, static_cast<int>(k));
      if (regular_file_present(file, params.noun, params.kind))
        files.push_back(file);
      else if (params.end < 0)
        break;
      else
        gap(file);
    }
  }
  if (missing > 0 && params.allow_gaps && missing > kReportedGaps) {
    log::warn(params.noun, " series '", source, "': ", missing - kReportedGaps, " more missing ",
              params.entry, "s skipped");
  }
  if (missing > 0 && !params.allow_gaps && !files.empty()) {
    const std::string later =
        params.end < 0 ? ", though the series goes on to '" + files.back() + "'" : std::string();
    const std::string hint =
        params.gaps_key.empty() ? std::string() : "; " + params.gaps_key + " skips missing frames";
    throw InputError(params.noun + " '" + first_missing + "' of the series '" + source +
                     "': no such file" + later + " (" + std::to_string(missing) +
                     " missing in all" + hint + ")");
  }
  if (files.empty()) {
    throw InputError(params.noun + " series '" + source + "': no file '" +
                     format_frame_name(source, static_cast<int>(first)) + "'");
  }
  return files;
}

std::vector<std::string> list_glob(const FileSeriesParams& params) {
  const std::string& source = params.source;
  fs::path folder = fs::path(source).parent_path();
  const std::string name_pattern = fs::path(source).filename().string();
  if (folder.empty())
    folder = ".";
  std::vector<std::string> found;
  std::error_code ec;
  std::int64_t unreadable = 0;
  std::string first_unreadable;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (fnmatch(name_pattern.c_str(), name.c_str(), 0) != 0)
      continue;
    std::error_code type_ec;
    if (entry.is_directory(type_ec))
      continue;  // a folder is no frame
    if (entry.is_regular_file(type_ec)) {
      found.push_back(name);
      continue;
    }
    // A dangling link, a FIFO, a device: a hole in the recording, not a file to skip in
    // silence (neighbours in the list would be frames far apart).
    const std::string why = entry.is_symlink(type_ec) && !fs::exists(entry.path(), type_ec)
                                ? "a dangling symbolic link"
                                : type_text(entry.status(type_ec).type());
    if (++unreadable == 1)
      first_unreadable.append("'").append(entry.path().string()).append("' is ").append(why);
    if (params.allow_gaps && unreadable <= kReportedGaps) {
      log::warn(params.noun, " series '", source, "': '", entry.path().string(), "' is ", why,
                ", skipped");
    }
  }
  if (ec)
    throw InputError(params.noun + " series '" + source + "': cannot list '" + folder.string() +
                     "'");
  if (unreadable > 0 && !params.allow_gaps) {
    const std::string hint =
        params.gaps_key.empty() ? std::string() : "; " + params.gaps_key + " skips them";
    throw InputError(params.noun + " series '" + source + "': " + first_unreadable + " (" +
                     std::to_string(unreadable) + " unreadable matches in all" + hint + ")");
  }
  if (unreadable > kReportedGaps && params.allow_gaps) {
    log::warn(params.noun, " series '", source, "': ", unreadable - kReportedGaps,
              " more unreadable matches skipped");
  }
  std::sort(found.begin(), found.end(), natural_less);
  std::vector<std::string> files;
  const std::int64_t last = params.end < 0
                                ? static_cast<std::int64_t>(found.size()) - 1
                                : std::min<std::int64_t>(params.end, std::ssize(found) - 1);
  for (std::int64_t k = params.start; k <= last; k += params.stride)
    files.push_back((fs::path(source).parent_path() / found[static_cast<std::size_t>(k)]).string());
  if (files.empty())
    throw InputError(params.noun + " series '" + source + "': no file matches");
  return files;
}

}  // namespace

bool is_file_pattern(const std::string& source) {
  return source.find('%') != std::string::npos;
}

bool is_file_glob(const std::string& source) {
  return fs::path(source).filename().string().find_first_of("*?[") != std::string::npos;
}

std::vector<std::string> list_file_series(const FileSeriesParams& params) {
  if (params.stride <= 0)
    throw ConfigError(params.noun + " stride " + std::to_string(params.stride) +
                      ": must be positive");
  return is_file_pattern(params.source) ? list_pattern(params) : list_glob(params);
}

bool regular_file_present(const std::string& file, const std::string& what,
                          const std::string& kind) {
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (status.type() == fs::file_type::not_found)
    return false;
  if (ec)
    throw InputError(what + " '" + file + "': " + ec.message());
  if (!fs::is_regular_file(status))
    throw InputError(what + " '" + file + "': " + type_text(status.type()) + ", not " + kind);
  return true;
}

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie])))
        ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je])))
        ++je;
      // Compare the runs as numbers without overflow: strip leading zeros, then length.
      std::size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0')
        ++is;
      while (js + 1 < je && b[js] == '0')
        ++js;
      if (ie - is != je - js)
        return ie - is < je - js;
      const int cmp = a.compare(is, ie - is, b, js, je - js);
      if (cmp != 0)
        return cmp < 0;
      if (ie - i != je - j)
        return ie - i < je - j;  // fewer leading zeros first
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j])
        return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace grainflow::dic
