#pragma once
// Comparing the datasets of two HDF5 files bit for bit, for the resume and determinism
// tests: the files themselves differ (creation time, attributes of the run), the data
// must not.

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "grainflow/common/h5.h"

namespace grainflow::test {

// The raw bytes of a dataset, read as its own element type.
inline std::vector<unsigned char> dataset_bytes(hid_t file, const std::string& path,
                                                const std::string& dtype) {
  auto bytes = [](const auto& array) {
    const auto* p = reinterpret_cast<const unsigned char*>(array.data.data());
    return std::vector<unsigned char>(p, p + array.data.size() * sizeof(array.data[0]));
  };
  if (dtype == "float32")
    return bytes(h5::read_dataset<float>(file, path));
  if (dtype == "float64")
    return bytes(h5::read_dataset<double>(file, path));
  if (dtype == "int32")
    return bytes(h5::read_dataset<std::int32_t>(file, path));
  if (dtype == "int64")
    return bytes(h5::read_dataset<std::int64_t>(file, path));
  if (dtype == "uint8")
    return bytes(h5::read_dataset<std::uint8_t>(file, path));
  if (dtype == "uint16")
    return bytes(h5::read_dataset<std::uint16_t>(file, path));
  return {};
}

// Every dataset of `a` whose path starts with `prefix` that `b` lacks or holds with other
// dimensions or other bytes, and every one `b` has beyond `a`'s: empty when the two agree
// bit for bit.
inline std::vector<std::string> differing_datasets(const std::filesystem::path& a,
                                                   const std::filesystem::path& b,
                                                   const std::string& prefix = "/") {
  h5::File fa(a, h5::File::Mode::read), fb(b, h5::File::Mode::read);
  std::vector<std::string> out;
  std::vector<h5::ObjectInfo> in_a, in_b;
  for (auto& o : h5::list_objects(fa.id()))
    if (!o.is_group && o.path.rfind(prefix, 0) == 0)
      in_a.push_back(o);
  for (auto& o : h5::list_objects(fb.id()))
    if (!o.is_group && o.path.rfind(prefix, 0) == 0)
      in_b.push_back(o);
  for (const auto& o : in_a) {
    if (!h5::exists(fb.id(), o.path) || h5::dataset_dims(fb.id(), o.path) != o.dims ||
        dataset_bytes(fa.id(), o.path, o.dtype) != dataset_bytes(fb.id(), o.path, o.dtype)) {
      out.push_back(o.path);
    }
  }
  if (in_b.size() != in_a.size()) {
    std::string count = std::to_string(in_b.size());
    count.append(" datasets in the second file, ").append(std::to_string(in_a.size()));
    out.push_back(count);
  }
  return out;
}

// Whether the first `n` entries of stack `path` are the same bytes in both files.
inline bool same_first_entries(const std::filesystem::path& a, const std::filesystem::path& b,
                               const std::string& path, std::size_t n) {
  h5::File fa(a, h5::File::Mode::read), fb(b, h5::File::Mode::read);
  std::string dtype;
  for (const auto& o : h5::list_objects(fa.id()))
    if (o.path == path)
      dtype = o.dtype;
  const auto da = h5::dataset_dims(fa.id(), path), db = h5::dataset_dims(fb.id(), path);
  if (da.empty() || db.empty() || da[0] < n || db[0] < n ||
      !std::equal(da.begin() + 1, da.end(), db.begin() + 1, db.end()))
    return false;
  if (n == 0)
    return true;
  const auto ba = dataset_bytes(fa.id(), path, dtype), bb = dataset_bytes(fb.id(), path, dtype);
  const std::size_t bytes = ba.size() / da[0] * n;
  return std::memcmp(ba.data(), bb.data(), bytes) == 0;
}

}  // namespace grainflow::test
