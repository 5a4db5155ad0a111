#pragma once
// The files of a numbered series on disk, listed one way for every reader of series (image
// frames, other tools' vector fields and particle snapshots):
//   - a printf pattern with one integer conversion ("img_%04d.tif"): the numbers start,
//     start + stride, ... up to end, or with end < 0 to the highest number the folder
//     holds. start = 0 means from the lowest number on disk (a camera's export counted
//     from 1 is not a series missing its frame 0); a number after the first one found
//     without its file is an InputError naming it (a series with a hole is not silently
//     cut short), unless allow_gaps, which skips each with a warning;
//   - a glob ("frames/*.png"; *, ? and [...] in the file name), natural-sorted so that
//     img_2 comes before img_10, then start/end/stride as positions in that list; a match
//     that is not a readable file (a dangling link, a FIFO) is an InputError, or with
//     allow_gaps skipped with a warning.
// Nothing is opened: anything that is not a regular file (a FIFO would block its reader)
// is an InputError naming it, and so is a path that cannot be resolved (a symlink loop).

#include <string>
#include <vector>

namespace grainflow::dic {

struct FileSeriesParams {
  std::string source;  // pattern or glob
  int start = 0;       // pattern number or glob position; 0: from the first file
  int end = -1;        // inclusive; < 0: to the last
  int stride = 1;      // > 0
  bool allow_gaps = false;
  // How messages name a file of the series ("image": "image series 'f_%02d.png'"), one
  // entry of it in warnings ("frame"), and what it must be ("an image file"); and the key
  // that skips gaps, which an error about a gap suggests (empty: none suggested).
  std::string noun = "image", entry = "frame", kind = "an image file";
  std::string gaps_key = "input.allow_gaps";
};

// Whether `source` is a pattern (holds '%') or a glob (*, ? or [ in its file name).
bool is_file_pattern(const std::string& source);
bool is_file_glob(const std::string& source);

// The files of the pattern or glob `params.source`, in series order. InputError when
// nothing matches, for a gap or an unreadable match (see above); ConfigError for a
// pattern that is not one integer conversion.
std::vector<std::string> list_file_series(const FileSeriesParams& params);

// Whether `file` is there as a regular file, found without opening it: false when it does
// not exist (a dangling link included); an InputError naming it as "<what> '<file>'" when
// it is something else ("<what> 'f': a FIFO, not <kind>") or cannot be resolved.
bool regular_file_present(const std::string& file, const std::string& what,
                          const std::string& kind = "an image file");

// Natural order: digit runs compare as numbers ("a2" < "a10").
bool natural_less(const std::string& a, const std::string& b);

}  // namespace grainflow::dic
