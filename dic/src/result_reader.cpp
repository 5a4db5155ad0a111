#include "grainflow/dic/result_reader.h"

#include <toml++/toml.h>

#include <algorithm>
#include <limits>

#include "grainflow/common/error.h"
#include "result_layout.h"

namespace grainflow::dic {

namespace {
// The newest layout of a "dic" file this reader knows (the writers' kFormatVersion in
// result_file.cpp and tracking_file.cpp; docs/formats.md).
// Eulerian: 2 added /xdmf; 3 added the uncertainties (/fields/sigma_*, /stages/noise_level);
// the other /fields are as in 1. Lagrangian: 2 added /xdmf; 3 added the velocity's
// uncertainty (/fields/sigma_vx, sigma_vy).
constexpr int kNewestFormatVersion = 3;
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
  // Files written before these attributes were always in metres and seconds.
  if (h5::has_attribute(root, "length_unit"))
    physical_.scale_known = h5::read_string_attribute(root, "length_unit") != "px";
  if (h5::has_attribute(root, "time_unit"))
    physical_.fps_known = h5::read_string_attribute(root, "time_unit") != "frame";
  images_ = h5::read_string_attribute(root, "images");
  config_ = h5::read_string_attribute(root, "config");
  if (h5::has_attribute(root, "clock"))
    clock_ = h5::read_string_attribute(root, "clock");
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
    series_.allow_gaps = config["input"]["allow_gaps"].value_or(false);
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
  noise_level_.assign(n, std::numeric_limits<double>::quiet_NaN());
  if (h5::exists(root, "/stages/noise_level")) {
    const auto stored = h5::read_dataset<double>(root, "/stages/noise_level").data;
    std::copy_n(stored.begin(), std::min(stored.size(), n), noise_level_.begin());
  }
  frame_a_.resize(n);
  frame_b_.resize(n);
  if (lagrangian_)
    read_generations();
}

void DicResultReader::read_generations() {
  const hid_t root = file_.id();
  for (const std::string& group : layout::generation_groups(root)) {
    const h5::Handle g(H5Gopen2(root, group.c_str(), H5P_DEFAULT));
    if (!g.valid())
      throw InputError(path_.string() + ": cannot open " + group);
    Generation gen;
    gen.id = static_cast<int>(h5::read_integer_attribute(g.get(), "generation"));
    gen.seeded = static_cast<int>(h5::read_integer_attribute(g.get(), "seeded"));
    const std::int64_t first = h5::read_integer_attribute(g.get(), "first_stage");
    const auto sites = h5::read_reals_attribute(g.get(), "sites");
    const auto x0 = h5::read_dataset<double>(root, group + "/grid/x");
    if (first < 0 || sites.size() != 2 || x0.dims.size() != 2)
      throw InputError(path_.string() + ": " + group + " is not a facet generation");
    gen.first_stage = static_cast<std::size_t>(first);
    gen.ix0 = static_cast<int>(sites[0]);
    gen.iy0 = static_cast<int>(sites[1]);
    gen.ny = static_cast<int>(x0.dims[0]);
    gen.nx = static_cast<int>(x0.dims[1]);
    if (gen.ix0 < 0 || gen.iy0 < 0 || gen.ix0 + gen.nx > nx_ || gen.iy0 + gen.ny > ny_)
      throw InputError(path_.string() + ": " + group + " lies outside the facet grid");
    gen.x0 = x0.data;
    gen.y0 = h5::read_dataset<double>(root, group + "/grid/y").data;
    if (gen.y0.size() != gen.x0.size())
      throw InputError(path_.string() + ": " + group + "/grid/y does not match its grid/x");
    // Finished stages only: a killed run may have appended to a generation past
    // /stages/time.
    const std::string status = group + "/fields/status";
    const auto dims =
        h5::exists(root, status) ? h5::dataset_dims(root, status) : std::vector<hsize_t>{};
    const std::size_t held = dims.empty() ? 0 : static_cast<std::size_t>(dims[0]);
    gen.stages = gen.first_stage >= pairs() ? 0 : std::min(held, pairs() - gen.first_stage);
    generations_.push_back(std::move(gen));
  }
  std::sort(generations_.begin(), generations_.end(),
            [](const Generation& a, const Generation& b) { return a.id < b.id; });
}

template <typename T>
std::vector<T> DicResultReader::entry(const std::string& dataset, std::size_t index,
                                      std::size_t points) const {
  if (!h5::exists(file_.id(), dataset))
    throw InputError(path_.string() + ": no dataset " + dataset);
  const auto e = h5::read_stack_entry<T>(file_.id(), dataset, index);
  // Every caller indexes a field by its grid; a stack of another shape is a corrupt file.
  if (e.size() != points)
    throw InputError(path_.string() + ": " + dataset + " does not match its grid");
  return e.data;
}

std::vector<double> DicResultReader::field(const std::string& name, std::size_t pair,
                                           const Generation& g) const {
  if (!g.holds(pair)) {
    throw InputError(path_.string() + ": generation " + std::to_string(g.id) +
                     " holds no stage " + std::to_string(pair));
  }
  const auto values = entry<float>("/generations/" + std::to_string(g.id) + "/fields/" + name,
                                   pair - g.first_stage, g.x0.size());
  return std::vector<double>(values.begin(), values.end());
}

std::vector<FacetStatus> DicResultReader::status(std::size_t pair, const Generation& g) const {
  if (!g.holds(pair)) {
    throw InputError(path_.string() + ": generation " + std::to_string(g.id) +
                     " holds no stage " + std::to_string(pair));
  }
  const auto codes = entry<std::uint8_t>("/generations/" + std::to_string(g.id) + "/fields/status",
                                         pair - g.first_stage, g.x0.size());
  std::vector<FacetStatus> out(codes.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<FacetStatus>(codes[i]);
  return out;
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
  const auto values = entry<float>(dataset, pair, size());
  return std::vector<double>(values.begin(), values.end());
}

std::vector<double> DicResultReader::field_as_stored(const std::string& name,
                                                     std::size_t pair) const {
  const std::string dataset = "/fields/" + name;
  if (!h5::exists(file_.id(), dataset))
    throw InputError(path_.string() + ": no field '" + name + "'");
  if (pair >= pairs()) {
    throw InputError(path_.string() + ": pair " + std::to_string(pair) + " does not exist (" +
                     std::to_string(pairs()) + " pairs)");
  }
  return entry<double>(dataset, pair, size());
}

std::vector<FacetStatus> DicResultReader::status(std::size_t pair) const {
  if (pair >= pairs()) {
    throw InputError(path_.string() + ": pair " + std::to_string(pair) + " does not exist (" +
                     std::to_string(pairs()) + " pairs)");
  }
  const auto codes = entry<std::uint8_t>("/fields/status", pair, size());
  std::vector<FacetStatus> out(codes.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<FacetStatus>(codes[i]);
  return out;
}

bool DicResultReader::has_field(const std::string& name) const {
  return h5::exists(file_.id(), "/fields/" + name);
}

h5::Meta DicResultReader::meta(const std::string& name) const {
  return h5::read_meta(file_.id(), "/fields/" + name);
}

}  // namespace grainflow::dic
