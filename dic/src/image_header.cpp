#include "image_header.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <vector>

namespace grainflow::dic {
namespace {

std::uint32_t big_endian(const unsigned char* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i)
    v = (v << 8) | p[i];
  return v;
}

std::uint32_t little_endian(const unsigned char* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i)
    v = (v << 8) | p[i];
  return v;
}

bool read_at(std::ifstream& in, std::uint64_t offset, unsigned char* out, std::size_t n) {
  in.clear();
  in.seekg(static_cast<std::streamoff>(offset));
  in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
  return static_cast<std::size_t>(in.gcount()) == n;
}

// JPEG: the first start-of-frame segment (SOF0..SOF15 but DHT, JPG and DAC).
std::optional<ImageExtent> jpeg_extent(std::ifstream& in) {
  std::uint64_t at = 2;
  unsigned char seg[9];
  for (int segments = 0; segments < 10000; ++segments) {
    if (!read_at(in, at, seg, 4) || seg[0] != 0xFF)
      return std::nullopt;
    const unsigned marker = seg[1];
    if (marker == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    const std::uint32_t length = big_endian(seg + 2, 2);
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
      if (!read_at(in, at + 4, seg, 5))
        return std::nullopt;
      return ImageExtent{big_endian(seg + 3, 2), big_endian(seg + 1, 2)};
    }
    if (marker == 0xD9 || marker == 0xDA || length < 2)
      return std::nullopt;  // end of image or scan data before any frame header
    at += 2 + length;
  }
  return std::nullopt;
}

// TIFF (classic, either byte order): the largest ImageWidth x ImageLength of its pages.
std::optional<ImageExtent> tiff_extent(std::ifstream& in, bool little) {
  auto value = [little](const unsigned char* p, int bytes) {
    return little ? little_endian(p, bytes) : big_endian(p, bytes);
  };
  unsigned char word[4];
  if (!read_at(in, 4, word, 4))
    return std::nullopt;
  std::uint64_t ifd = value(word, 4);
  ImageExtent largest;
  std::vector<std::uint64_t> seen;
  for (int pages = 0; ifd != 0 && pages < 100000; ++pages) {
    if (std::find(seen.begin(), seen.end(), ifd) != seen.end())
      break;  // a loop in the page chain
    seen.push_back(ifd);
    unsigned char count_bytes[2];
    if (!read_at(in, ifd, count_bytes, 2))
      return std::nullopt;
    const std::uint32_t count = value(count_bytes, 2);
    std::vector<unsigned char> entries(static_cast<std::size_t>(count) * 12 + 4);
    if (!read_at(in, ifd + 2, entries.data(), entries.size()))
      return std::nullopt;
    ImageExtent page;
    for (std::uint32_t e = 0; e < count; ++e) {
      const unsigned char* entry = entries.data() + 12 * e;
      const std::uint32_t tag = value(entry, 2), type = value(entry + 2, 2);
      const std::uint32_t v = type == 3 ? value(entry + 8, 2) : value(entry + 8, 4);
      if (tag == 256)
        page.width = v;
      else if (tag == 257)
        page.height = v;
    }
    if (page.width * page.height > largest.width * largest.height)
      largest = page;
    ifd = value(entries.data() + 12 * count, 4);
  }
  if (largest.width == 0)
    return std::nullopt;
  return largest;
}

// PNM (P1..P6): width and height are the first two numbers after the magic, comments aside.
std::optional<ImageExtent> pnm_extent(std::ifstream& in) {
  in.clear();
  in.seekg(2);
  std::int64_t numbers[2] = {0, 0};
  for (std::int64_t& number : numbers) {
    int c = in.get();
    while (c != EOF && (std::isspace(c) || c == '#')) {
      if (c == '#')
        while (c != EOF && c != '\n')
          c = in.get();
      c = in.get();
    }
    if (c == EOF || !std::isdigit(c))
      return std::nullopt;
    for (int digits = 0; c != EOF && std::isdigit(c) && digits < 12; ++digits) {
      number = number * 10 + (c - '0');
      c = in.get();
    }
  }
  return ImageExtent{numbers[0], numbers[1]};
}

}  // namespace

std::optional<ImageExtent> read_image_extent(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char head[26] = {};
  if (!in || !read_at(in, 0, head, 2))
    return std::nullopt;
  const bool full_head = read_at(in, 0, head, sizeof head);
  if (full_head && head[0] == 0x89 && head[1] == 'P' && head[2] == 'N' && head[3] == 'G')
    return ImageExtent{big_endian(head + 16, 4), big_endian(head + 20, 4)};
  if (head[0] == 0xFF && head[1] == 0xD8)
    return jpeg_extent(in);
  if (full_head && head[0] == 'B' && head[1] == 'M') {
    const auto height = static_cast<std::int32_t>(little_endian(head + 22, 4));
    return ImageExtent{static_cast<std::int32_t>(little_endian(head + 18, 4)),
                       height < 0 ? -static_cast<std::int64_t>(height) : height};
  }
  if (head[0] == 'P' && head[1] >= '1' && head[1] <= '6')
    return pnm_extent(in);
  if (full_head && head[0] == 'I' && head[1] == 'I' && head[2] == 42 && head[3] == 0)
    return tiff_extent(in, true);
  if (full_head && head[0] == 'M' && head[1] == 'M' && head[2] == 0 && head[3] == 42)
    return tiff_extent(in, false);
  return std::nullopt;
}

}  // namespace grainflow::dic
