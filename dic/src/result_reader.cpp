#include "grainflow/dic/result_reader.h"

#include <toml++/toml.h>

#include "grainflow/common/error.h"

namespace grainflow::dic {

namespace {
// The newest layout of a "dic" file this reader knows (the writer's kFormatVersion in
// result_file.cpp; docs/formats.md).
constexpr int kNewestFormatVersion = 1;
}  // namespace

DicResultReader::DicResultReader(const std::filesystem::path& path)
    : path_(path), file_(h5::open_grainflow_file(path, "dic", nullptr, kNewestFormatVersion)) {
  const hid_t root = file_.id();
  const auto x = h5::read_dataset<double>(root, "/grid/x");
  if (x.dims.size() != 2)
    throw InputError(path.string() + ": /grid/x is not a 2-D grid");
  ny_ = static_cast<int>(x.dims[0]);
  nx_ = static_cast<int>(x.dims[1]);
  x_ = x.data;
  y_ = h5::read_dataset<double>(root, "/grid/y").data;
  if (y_.size() != x_.size())
    throw InputError(path.string() + ": /grid/y does not match /grid/x");
  const auto facet = h5::read_reals_attribute(root, "facet_size");
  if (facet.size() != 2)
    throw InputError(path.string() + ": attribute facet_size needs 2 values");
  for (const double f : facet) {
    if (!(f >= 1 && f <= 65536))
      throw InputError(path.string() + ": attribute facet_size holds " + std::to_string(f) +
                       ", not a facet size in px");
  }
  facet_width_ = static_cast<int>(facet[0]);
  facet_height_ = static_cast<int>(facet[1]);
  physical_.fps = h5::read_real_attribute(root, "fps");
  physical_.stride = static_cast<int>(h5::read_integer_attribute(root, "frame_stride"));
  physical_.metres_per_px = h5::read_real_attribute(root, "scale");
  const auto origin = h5::read_reals_attribute(root, "origin");
  if (origin.size() == 2) {
    physical_.origin_x = origin[0];
    physical_.origin_y = origin[1];
  }
  physical_.y_up = h5::read_string_attribute(root, "y_axis") == "up";
  physical_.start_time = h5::read_real_attribute(root, "start_time");
  images_ = h5::read_string_attribute(root, "images");
  config_ = h5::read_string_attribute(root, "config");
  complete_ = h5::read_integer_attribute(root, "complete") != 0;
  lagrangian_ = h5::has_attribute(root, "mode") &&
                h5::read_string_attribute(root, "mode") == "lagrangian";
  // The integration matrix the run applied is part of its resolved configuration.
  try {
    const toml::table config = toml::parse(config_);
    integration_k_ =
        static_cast<int>(config["smoothing"]["integration_k"].value_or<std::int64_t>(1));
    series_.source = images_;
    series_.start = static_cast<int>(config["input"]["start"].value_or<std::int64_t>(0));
    series_.end = static_cast<int>(config["input"]["end"].value_or<std::int64_t>(-1));
    series_.stride = static_cast<int>(config["input"]["stride"].value_or<std::int64_t>(1));
  } catch (const toml::parse_error&) {
    throw InputError(path.string() + ": the stored configuration is not valid TOML");
  }
  time_ = h5::read_dataset<double>(root, "/stages/time").data;
  const std::size_t n = time_.size();
  // Stacks appended before /stages/time may be one entry longer after a kill.
  dt_ = h5::read_dataset<double>(root, "/stages/dt").data;
  frame_a_ = h5::read_dataset<std::int64_t>(root, "/stages/frame_a").data;
  frame_b_ = h5::read_dataset<std::int64_t>(root, "/stages/frame_b").data;
  dt_.resize(n);
  frame_a_.resize(n);
  frame_b_.resize(n);
}

std::vector<double> DicResultReader::field(const std::string& name, std::size_t pair) const {
  const std::string dataset = "/fields/" + name;
  if (!h5::exists(file_.id(), dataset)) {
    throw InputError(path_.string() + ": no field '" + name + "'");
  }
  if (pair >= pairs()) {
    throw InputError(path_.string() + ": pair " + std::to_string(pair) + " does not exist (" +
                     std::to_string(pairs()) + " pairs)");
  }
  const auto entry = h5::read_stack_entry<float>(file_.id(), dataset, pair);
  // Every caller indexes a field by the grid; a stack of another shape is a corrupt file.
  if (entry.size() != size())
    throw InputError(path_.string() + ": " + dataset + " does not match the grid");
  return std::vector<double>(entry.data.begin(), entry.data.end());
}

std::vector<FacetStatus> DicResultReader::status(std::size_t pair) const {
  if (pair >= pairs()) {
    throw InputError(path_.string() + ": pair " + std::to_string(pair) + " does not exist (" +
                     std::to_string(pairs()) + " pairs)");
  }
  const auto entry = h5::read_stack_entry<std::uint8_t>(file_.id(), "/fields/status", pair);
  if (entry.size() != size())
    throw InputError(path_.string() + ": /fields/status does not match the grid");
  std::vector<FacetStatus> out(entry.data.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<FacetStatus>(entry.data[i]);
  return out;
}

h5::Meta DicResultReader::meta(const std::string& name) const {
  return h5::read_meta(file_.id(), "/fields/" + name);
}

}  // namespace grainflow::dic
