#include "vtk_xml.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "grainflow/common/error.h"

namespace fs = std::filesystem;

namespace grainflow::compare::detail {
namespace {

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError("cannot open '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Tag {
  std::string name;
  std::map<std::string, std::string> attributes;
  bool closing = false, empty = false;
  std::size_t end = 0;  // position after '>'
};

// The next tag at or after `pos` (skipping <?..?>, <!--..-->); false at the end.
bool next_tag(const std::string& s, std::size_t pos, Tag& tag) {
  while (true) {
    const std::size_t lt = s.find('<', pos);
    if (lt == std::string::npos)
      return false;
    if (s.compare(lt, 4, "<!--") == 0) {
      const std::size_t e = s.find("-->", lt);
      if (e == std::string::npos)
        return false;
      pos = e + 3;
      continue;
    }
    if (lt + 1 < s.size() && (s[lt + 1] == '?' || s[lt + 1] == '!')) {
      pos = s.find('>', lt);
      if (pos == std::string::npos)
        return false;
      continue;
    }
    tag = Tag{};
    std::size_t i = lt + 1;
    if (i < s.size() && s[i] == '/') {
      tag.closing = true;
      ++i;
    }
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i])) && s[i] != '>' &&
           s[i] != '/')
      tag.name += s[i++];
    while (i < s.size() && s[i] != '>') {
      if (s[i] == '/') {
        tag.empty = true;
        ++i;
        continue;
      }
      if (std::isspace(static_cast<unsigned char>(s[i]))) {
        ++i;
        continue;
      }
      std::string key;
      while (i < s.size() && s[i] != '=' && s[i] != '>' &&
             !std::isspace(static_cast<unsigned char>(s[i])))
        key += s[i++];
      while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i])))
        ++i;
      if (i < s.size() && s[i] == '=') {
        ++i;
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i])))
          ++i;
        const char quote = i < s.size() ? s[i] : '"';
        const std::size_t close = s.find(quote, i + 1);
        if (close == std::string::npos)
          return false;
        tag.attributes[key] = s.substr(i + 1, close - i - 1);
        i = close + 1;
      }
    }
    if (i >= s.size())
      return false;
    tag.end = i + 1;
    return true;
  }
}

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z')
    return c - 'A';
  if (c >= 'a' && c <= 'z')
    return c - 'a' + 26;
  if (c >= '0' && c <= '9')
    return c - '0' + 52;
  if (c == '+')
    return 62;
  if (c == '/')
    return 63;
  return -1;
}

// Bytes of one array block: raw from a position, or decoded from base64 on demand. The
// decoder takes groups of 4 characters and lets a padded group end one stream and the next
// group start another, so a header encoded apart from its data reads like one encoded with
// it.
class ByteSource {
 public:
  ByteSource(const std::string& text, std::size_t pos, bool base64, std::size_t end)
      : text_(text), pos_(pos), end_(end), base64_(base64) {}

  // The first n bytes; InputError (via `what`) when the text ends before.
  const unsigned char* need(std::size_t n, const std::string& what) {
    if (!base64_) {
      if (n > end_ - pos_)
        throw InputError(what + ": the data end before the array does");
      return reinterpret_cast<const unsigned char*>(text_.data() + pos_);
    }
    // Four characters make at most three bytes: a size the text cannot hold is refused
    // before anything is decoded (a corrupt header may say 2^64).
    if (n > out_.size() && (n - out_.size()) / 3 > (end_ - pos_) / 4 + 1)
      throw InputError(what + ": the data end before the array does");
    while (out_.size() < n) {
      int group[4];
      int k = 0;
      while (k < 4 && pos_ < end_) {
        const char c = text_[pos_++];
        if (c == '=') {
          group[k++] = -2;
        } else {
          const int v = base64_value(c);
          if (v >= 0)
            group[k++] = v;
          else if (!std::isspace(static_cast<unsigned char>(c)))
            throw InputError(what + ": '" + std::string(1, c) + "' in base64 data");
        }
      }
      if (k < 4)
        throw InputError(what + ": the data end before the array does");
      if (group[0] < 0 || group[1] < 0)
        throw InputError(what + ": bad base64 padding");
      out_.push_back(static_cast<unsigned char>((group[0] << 2) | (group[1] >> 4)));
      if (group[2] >= 0) {
        out_.push_back(static_cast<unsigned char>(((group[1] & 15) << 4) | (group[2] >> 2)));
        if (group[3] >= 0)
          out_.push_back(static_cast<unsigned char>(((group[2] & 3) << 6) | group[3]));
      }
    }
    return out_.data();
  }

 private:
  const std::string& text_;
  std::size_t pos_, end_;
  bool base64_;
  std::vector<unsigned char> out_;
};

struct Layout {
  bool big_endian = false;
  int header_bytes = 4;
  bool zlib = false;
};

std::uint64_t read_uint(const unsigned char* p, int bytes, bool big_endian) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) {
    const int k = big_endian ? i : bytes - 1 - i;
    v = (v << 8) | p[k];
  }
  return v;
}

int type_size(const std::string& type) {
  if (type == "Float32" || type == "Int32" || type == "UInt32")
    return 4;
  if (type == "Float64" || type == "Int64" || type == "UInt64")
    return 8;
  if (type == "Int16" || type == "UInt16")
    return 2;
  if (type == "Int8" || type == "UInt8")
    return 1;
  return 0;
}

double value_of(const unsigned char* p, const std::string& type, bool big_endian) {
  const int n = type_size(type);
  unsigned char b[8];
  for (int i = 0; i < n; ++i)
    b[i] = p[big_endian ? n - 1 - i : i];  // little-endian order in b, as on this machine
  if (type == "Float32") {
    float f;
    std::memcpy(&f, b, 4);
    return f;
  }
  if (type == "Float64") {
    double d;
    std::memcpy(&d, b, 8);
    return d;
  }
  std::uint64_t u = 0;
  for (int i = n - 1; i >= 0; --i)
    u = (u << 8) | b[i];
  if (type[0] == 'I' && n < 8 && (u >> (8 * n - 1)) & 1)
    u |= ~std::uint64_t{0} << (8 * n);  // sign extension
  return type[0] == 'I' ? static_cast<double>(static_cast<std::int64_t>(u))
                        : static_cast<double>(u);
}

// The decoded bytes of one binary block (header, then data), decompressed.
std::vector<unsigned char> binary_block(ByteSource& src, const Layout& layout,
                                        const std::string& what) {
  const int hw = layout.header_bytes;
  if (!layout.zlib) {
    const std::uint64_t n =
        read_uint(src.need(static_cast<std::size_t>(hw), what), hw, layout.big_endian);
    // Checked before hw + n is formed: a corrupt header of 2^64 - 1 would wrap it.
    if (n > (std::uint64_t{1} << 40))
      throw InputError(what + ": a block header of " + std::to_string(n) + " bytes");
    const unsigned char* p = src.need(static_cast<std::size_t>(hw + n), what);
    return std::vector<unsigned char>(p + hw, p + hw + n);
  }
  const unsigned char* h = src.need(static_cast<std::size_t>(3 * hw), what);
  const std::uint64_t blocks = read_uint(h, hw, layout.big_endian);
  const std::uint64_t block_size = read_uint(h + hw, hw, layout.big_endian);
  const std::uint64_t last_size = read_uint(h + 2 * hw, hw, layout.big_endian);
  if (blocks > (1u << 24))
    throw InputError(what + ": " + std::to_string(blocks) + " compressed blocks");
  // zlib expands by at most about 1032:1; a block size beyond that of the whole file is a
  // corrupt header, refused before the memory for it is asked for.
  if (block_size > (std::uint64_t{1} << 32) || last_size > block_size)
    throw InputError(what + ": compressed block size " + std::to_string(block_size) + " bytes");
  const std::size_t header = static_cast<std::size_t>((3 + blocks) * hw);
  h = src.need(header, what);
  std::vector<std::uint64_t> sizes(blocks);
  std::uint64_t total = 0;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    sizes[b] = read_uint(h + (3 + b) * hw, hw, layout.big_endian);
    if (sizes[b] > (std::uint64_t{1} << 32))
      throw InputError(what + ": compressed block of " + std::to_string(sizes[b]) + " bytes");
    total += sizes[b];
  }
  const unsigned char* p = src.need(static_cast<std::size_t>(header + total), what) + header;
  if (blocks * block_size / 1100 > total + 1024)
    throw InputError(what + ": " + std::to_string(blocks * block_size) + " bytes from " +
                     std::to_string(total) + " compressed: a corrupt header");
  std::vector<unsigned char> out;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t expected = (b + 1 == blocks && last_size != 0) ? last_size : block_size;
    const std::size_t at = out.size();
    out.resize(at + expected);
    uLongf length = static_cast<uLongf>(expected);
    if (uncompress(out.data() + at, &length, p, static_cast<uLong>(sizes[b])) != Z_OK ||
        length != expected)
      throw InputError(what + ": zlib block " + std::to_string(b) + " does not decompress");
    p += sizes[b];
  }
  return out;
}

struct ArraySpec {
  std::string name, type, format;
  int components = 1;
  std::size_t offset = 0;                    // appended
  std::size_t content = 0, content_end = 0;  // inline
  bool points = false;
  std::size_t piece_points = 0;
};

}  // namespace

VtkPoints read_vtk_points(const fs::path& path) {
  const std::string text = read_file(path);
  const std::string file = path.string();
  Layout layout;
  std::vector<ArraySpec> specs;
  bool in_points = false, in_point_data = false, seen_vtk = false;
  std::size_t piece_points = 0, appended = std::string::npos, appended_end = text.size();
  bool appended_base64 = false;
  Tag tag;
  for (std::size_t pos = 0; next_tag(text, pos, tag); pos = tag.end) {
    if (tag.name == "VTKFile" && !tag.closing) {
      seen_vtk = true;
      const std::string type = tag.attributes["type"];
      if (type != "PolyData" && type != "UnstructuredGrid")
        throw InputError(file + ": a VTK '" + type +
                         "' file; PolyData (.vtp) or UnstructuredGrid (.vtu) is read");
      layout.big_endian = tag.attributes["byte_order"] == "BigEndian";
      if (tag.attributes.count("header_type"))
        layout.header_bytes = tag.attributes["header_type"] == "UInt64" ? 8 : 4;
      const std::string compressor = tag.attributes["compressor"];
      if (!compressor.empty() && compressor != "vtkZLibDataCompressor")
        throw InputError(file + ": compressor " + compressor +
                         "; only zlib (vtkZLibDataCompressor) or none is read");
      layout.zlib = !compressor.empty();
    } else if (tag.name == "Piece" && !tag.closing) {
      piece_points = static_cast<std::size_t>(
          std::strtoull(tag.attributes["NumberOfPoints"].c_str(), nullptr, 10));
    } else if (tag.name == "Points") {
      in_points = !tag.closing && !tag.empty;
    } else if (tag.name == "PointData") {
      in_point_data = !tag.closing && !tag.empty;
    } else if (tag.name == "DataArray" && !tag.closing && (in_points || in_point_data)) {
      ArraySpec a;
      a.name = tag.attributes["Name"];
      a.type = tag.attributes["type"];
      a.format = tag.attributes["format"];
      a.components = tag.attributes.count("NumberOfComponents")
                         ? std::atoi(tag.attributes["NumberOfComponents"].c_str())
                         : 1;
      a.points = in_points;
      a.piece_points = piece_points;
      if (type_size(a.type) == 0)
        throw InputError(file + ": DataArray '" + a.name + "' of type '" + a.type + "'");
      if (a.components < 1)
        throw InputError(file + ": DataArray '" + a.name + "': NumberOfComponents " +
                         tag.attributes["NumberOfComponents"]);
      if (a.format == "appended") {
        a.offset =
            static_cast<std::size_t>(std::strtoull(tag.attributes["offset"].c_str(), nullptr, 10));
      } else if (!tag.empty) {
        a.content = tag.end;
        a.content_end = text.find("</DataArray>", tag.end);
        if (a.content_end == std::string::npos)
          throw InputError(file + ": DataArray '" + a.name + "' is not closed");
      }
      specs.push_back(a);
    } else if (tag.name == "AppendedData" && !tag.closing) {
      appended_base64 = tag.attributes["encoding"] == "base64";
      appended = text.find('_', tag.end);
      if (appended == std::string::npos)
        throw InputError(file + ": AppendedData without its '_' marker");
      ++appended;
      if (appended_base64) {
        appended_end = text.find('<', appended);
        if (appended_end == std::string::npos)
          appended_end = text.size();
      }
      break;  // raw data follow: no more tags to read
    }
  }
  if (!seen_vtk)
    throw InputError(file + ": not a VTK XML file (no VTKFile element)");

  VtkPoints out;
  bool have_points = false;
  for (const ArraySpec& a : specs) {
    const std::string what =
        file + ": DataArray '" + (a.points ? std::string("Points") : a.name) + "'";
    const std::size_t count = a.piece_points * static_cast<std::size_t>(a.components);
    std::vector<double> values;
    values.reserve(std::min(count, text.size()));  // NumberOfPoints is the file's word
    if (a.format == "ascii") {
      const char* p = text.data() + a.content;
      const char* end = text.data() + a.content_end;
      while (values.size() < count) {
        while (p < end && std::isspace(static_cast<unsigned char>(*p)))
          ++p;
        if (p >= end)
          break;
        char* stop = nullptr;
        const double v = std::strtod(p, &stop);
        if (stop == p)
          throw InputError(
              what + ": '" +
              std::string(p, std::min<std::size_t>(12, static_cast<std::size_t>(end - p))) +
              "' is not a number");
        values.push_back(v);
        p = stop;
      }
    } else if (a.format == "binary" || a.format == "appended") {
      if (a.format == "appended" && appended == std::string::npos)
        throw InputError(what + ": appended, but the file has no AppendedData");
      const std::size_t start = a.format == "binary" ? a.content : appended + a.offset;
      const std::size_t stop = a.format == "binary" ? a.content_end : appended_end;
      if (start > stop)
        throw InputError(what + ": offset " + std::to_string(a.offset) + " beyond the data");
      ByteSource src(text, start, a.format == "binary" || appended_base64, stop);
      const std::vector<unsigned char> bytes = binary_block(src, layout, what);
      const std::size_t size = static_cast<std::size_t>(type_size(a.type));
      for (std::size_t i = 0; i < count && (i + 1) * size <= bytes.size(); ++i)
        values.push_back(value_of(bytes.data() + i * size, a.type, layout.big_endian));
    } else {
      throw InputError(what + ": format '" + a.format + "'; ascii, binary or appended is read");
    }
    if (values.size() != count) {
      throw InputError(what + ": holds " + std::to_string(values.size()) + " values, the piece's " +
                       std::to_string(a.piece_points) + " points need " + std::to_string(count));
    }
    if (a.points) {
      if (a.components != 3)
        throw InputError(what + ": NumberOfComponents " + std::to_string(a.components) + ", not 3");
      out.points.insert(out.points.end(), values.begin(), values.end());
      have_points = true;
    } else {
      VtkArray& target = out.arrays[a.name];
      if (!target.values.empty() && target.components != a.components)
        throw InputError(what + ": components differ between pieces");
      target.components = a.components;
      target.values.insert(target.values.end(), values.begin(), values.end());
    }
  }
  if (!have_points)
    throw InputError(file + ": no Points");
  for (const auto& [name, array] : out.arrays) {
    if (array.values.size() != out.size() * static_cast<std::size_t>(array.components))
      throw InputError(file + ": point data '" + name + "' is missing from a piece");
  }
  return out;
}

std::vector<PvdEntry> read_pvd(const fs::path& path) {
  const std::string text = read_file(path);
  std::vector<PvdEntry> entries;
  Tag tag;
  bool collection = false;
  for (std::size_t pos = 0; next_tag(text, pos, tag); pos = tag.end) {
    if (tag.name == "Collection" && !tag.closing)
      collection = true;
    if (tag.name != "DataSet" || tag.closing)
      continue;
    const std::string file = tag.attributes["file"];
    const std::string step = tag.attributes.count("timestep") ? tag.attributes["timestep"] : "0";
    if (file.empty())
      throw InputError(path.string() + ": a DataSet without a file attribute");
    char* end = nullptr;
    const double t = std::strtod(step.c_str(), &end);
    if (end == step.c_str() || !std::isfinite(t))
      throw InputError(path.string() + ": DataSet '" + file + "': timestep '" + step +
                       "' is not a number");
    const fs::path resolved =
        fs::path(file).is_absolute() ? fs::path(file) : path.parent_path() / file;
    entries.push_back({t, resolved});
  }
  if (!collection)
    throw InputError(path.string() + ": not a ParaView collection (no Collection element)");
  if (entries.empty())
    throw InputError(path.string() + ": the collection lists no DataSet");
  std::stable_sort(entries.begin(), entries.end(),
                   [](const PvdEntry& a, const PvdEntry& b) { return a.time < b.time; });
  return entries;
}

}  // namespace grainflow::compare::detail
