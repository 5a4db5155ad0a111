#pragma once
// The pixel size an image file declares, read from its header without decoding it, so that
// an image too large for memory is refused before a decoder allocates it (a valid
// 30000 x 30000 PNG took the process past 4.6 GB before anything could say no).

#include <cstdint>
#include <optional>
#include <string>

namespace grainflow::dic {

struct ImageExtent {
  std::int64_t width = 0, height = 0;
};

// PNG, JPEG, BMP, PNM and TIFF (the largest of its pages); nullopt for any other format or
// a header that cannot be read, which the decoder then judges as before.
std::optional<ImageExtent> read_image_extent(const std::string& path);

}  // namespace grainflow::dic
