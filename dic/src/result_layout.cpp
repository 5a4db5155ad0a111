#include "result_layout.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <vector>

#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "grainflow/common/xdmf.h"
#include "grainflow/dic/fft_correlator.h"

namespace grainflow::dic::layout {

std::string run_unit(const PhysicalParams& physical, const std::string& si) {
  if (si == "m")
    return length_unit(physical);
  if (si == "s")
    return time_unit(physical);
  if (si == "m/s")
    return velocity_unit(physical);
  if (si == "1/s")
    return rate_unit(physical);
  return si;
}

h5::Meta in_run_units(const PhysicalParams& physical, h5::Meta meta) {
  meta.units = run_unit(physical, meta.units);
  return meta;
}

void write_calibration(hid_t root, const FacetGrid& grid, const PhysicalParams& physical,
                       const std::string& images) {
  h5::write_attribute(root, "images", images);
  h5::write_attribute(root, "fps", physical.fps);
  h5::write_attribute(root, "frame_stride", static_cast<std::int64_t>(physical.stride));
  h5::write_attribute(root, "scale", physical.metres_per_px);
  h5::write_attribute(root, "origin", std::vector<double>{physical.origin_x, physical.origin_y});
  h5::write_attribute(root, "y_axis", std::string(physical.y_up ? "up" : "down"));
  h5::write_attribute(root, "start_time", physical.start_time);
  h5::write_attribute(root, "clock", clock_name(physical));
  h5::write_attribute(root, "length_unit", length_unit(physical));
  h5::write_attribute(root, "time_unit", time_unit(physical));
  const auto& gp = grid.params();
  h5::write_attribute(root, "facet_size",
                      std::vector<double>{static_cast<double>(gp.facet_width),
                                          static_cast<double>(gp.facet_height)});
  h5::write_attribute(
      root, "step",
      std::vector<double>{static_cast<double>(gp.step_x), static_cast<double>(gp.step_y)});
}

std::vector<float> viewer_vectors(const std::vector<double>& x, const std::vector<double>& y,
                                  const std::vector<bool>& shown, const PhysicalParams& physical,
                                  bool to_physical) {
  const std::size_t n = x.size();
  std::vector<float> out(3 * n, 0.0f);
  const double sx = to_physical ? physical.metres_per_px : 1.0;
  const double sy = to_physical ? (physical.y_up ? -sx : sx) : 1.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!shown[i]) {
      out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    out[3 * i] = static_cast<float>(x[i] * sx);
    out[3 * i + 1] = static_cast<float>(y[i] * sy);
  }
  return out;
}

void remove_viewer_groups(hid_t root, const std::string& group, std::size_t keep) {
  for (std::size_t k = keep; h5::exists(root, xdmf::viewer_group(group, k)); ++k)
    H5Ldelete(root, xdmf::viewer_group(group, k).c_str(), H5P_DEFAULT);
}

void write_grid(hid_t root, const std::string& group, int nx, int ny, const std::vector<double>& x,
                const std::vector<double>& y, const std::vector<std::uint8_t>& active,
                const PhysicalParams& physical, const std::string& what) {
  const std::vector<hsize_t> dims{static_cast<hsize_t>(ny), static_cast<hsize_t>(nx)};
  std::vector<double> x_m(x.size()), y_m(y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    double xy[2];
    physical_position(physical, x[i], y[i], xy);
    x_m[i] = xy[0];
    y_m[i] = xy[1];
  }
  h5::write_dataset(root, group + "/grid/x", x.data(), dims, {"px", what + ", column"});
  h5::write_dataset(root, group + "/grid/y", y.data(), dims, {"px", what + ", row (down)"});
  const std::string unit = length_unit(physical);
  h5::write_dataset(root, group + "/grid/x_m", x_m.data(), dims, {unit, what + ", physical x"});
  h5::write_dataset(root, group + "/grid/y_m", y_m.data(), dims, {unit, what + ", physical y"});
  h5::write_dataset(root, group + "/grid/active", active.data(), dims,
                    {"-", "1 where the facet holds enough material"});
}

void write_grid(hid_t root, const FacetGrid& grid, const PhysicalParams& physical,
                const std::string& what) {
  std::vector<double> x(grid.size()), y(grid.size());
  std::vector<std::uint8_t> active(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    x[i] = grid.centre_x(i);
    y[i] = grid.centre_y(i);
    active[i] = grid.active(i) ? 1 : 0;
  }
  write_grid(root, "", grid.nx(), grid.ny(), x, y, active, physical, what);
}

void write_xdmf(const std::filesystem::path& xmf, const std::filesystem::path& h5,
                const std::vector<XdmfMesh>& meshes, const std::vector<double>& times,
                const XdmfLayout& layout) {
  std::vector<std::vector<xdmf::Grid>> steps(times.size());
  for (const XdmfMesh& mesh : meshes) {
    const std::vector<unsigned long long> dims{static_cast<unsigned long long>(mesh.ny),
                                               static_cast<unsigned long long>(mesh.nx)};
    auto ref = [&](const std::string& dataset, const std::string& type, int precision,
                   unsigned long long components) {
      xdmf::DataRef r;
      r.dataset = dataset;
      r.dims = dims;
      if (components > 0)
        r.dims.push_back(components);
      r.number_type = type;
      r.precision = precision;
      return r;
    };
    for (std::size_t e = 0; e < mesh.stages && mesh.first_stage + e < times.size(); ++e) {
      const std::string stage = xdmf::viewer_group(mesh.group, e) + "/";
      xdmf::Grid g;
      g.time = times[mesh.first_stage + e];
      g.nx = dims[1];
      g.ny = dims[0];
      g.geometry = ref(layout.moving ? stage + layout.geometry : mesh.group + layout.geometry,
                       "Float", 8, 2);
      for (const XdmfArray& a : layout.arrays) {
        g.attributes.push_back(
            {a.name,
             a.vector ? xdmf::Attribute::Type::vector : xdmf::Attribute::Type::scalar,
             xdmf::Attribute::Center::node,
             ref(stage + a.name, a.number_type, a.precision, a.vector ? 3 : 0)});
      }
      steps[mesh.first_stage + e].push_back(std::move(g));
    }
  }
  xdmf::write_time_series(xmf, h5.filename().string(), steps);
}

void write_xdmf(const std::filesystem::path& xmf, const std::filesystem::path& h5,
                const FacetGrid& grid, const std::vector<double>& times, const XdmfLayout& layout) {
  write_xdmf(xmf, h5, {XdmfMesh{"", grid.nx(), grid.ny(), 0, times.size()}}, times, layout);
}

std::vector<std::string> generation_groups(hid_t root) {
  std::vector<std::string> groups;
  if (!h5::exists(root, "/generations"))
    return groups;
  const std::string prefix = "/generations/";
  for (const h5::ObjectInfo& o : h5::list_objects(root)) {
    if (o.is_group && o.path.rfind(prefix, 0) == 0 &&
        o.path.find('/', prefix.size()) == std::string::npos) {
      groups.push_back(o.path);
    }
  }
  return groups;
}

h5::File open_for_resume(const std::filesystem::path& p, int version) {
  h5::File f(p, h5::File::Mode::read_write);  // InputError: missing, not HDF5, locked
  const hid_t root = f.id();
  if (!h5::has_attribute(root, "grainflow_kind") ||
      h5::read_string_attribute(root, "grainflow_kind") != "dic") {
    throw InputError(p.string() + ": not a DIC result file (grainflow correlate), cannot resume it");
  }
  const std::int64_t stored = h5::read_integer_attribute(root, "grainflow_format_version");
  if (stored != version) {
    throw InputError(p.string() + ": DIC result format " + std::to_string(stored) +
                     ", this grainflow writes format " + std::to_string(version) +
                     ": cannot resume it");
  }
  for (const char* name : {"config", "complete"}) {
    if (!h5::has_attribute(root, name)) {
      throw InputError(p.string() + ": no root attribute '" + name +
                       "': the file is corrupt and cannot be resumed");
    }
  }
  return f;
}

void check_resume_configuration(hid_t root, const std::filesystem::path& path,
                                const ResumeCheck& check) {
  const config::Config& now = *check.config;
  const std::string stored_toml = h5::read_string_attribute(root, "config");
  config::Config stored;
  try {
    stored = config::Config::resolve_text(now.schema(), stored_toml, path.string() + ":config");
  } catch (const ConfigError& e) {
    throw ConfigError(path.string() + " was written with a configuration this run cannot " +
                      "compare with its own (" + e.what() + "): cannot resume it");
  }
  const auto& skip = check.run_only_keys;
  const auto difference = config::first_difference(now, stored, [&](const std::string& key) {
    return std::find(skip.begin(), skip.end(), key) == skip.end();
  });
  if (difference) {
    const std::string then = difference->other_value == "(unset)"
                                 ? "without " + difference->key
                                 : "with " + difference->key + " = " + difference->other_value;
    now.fail(difference->key, path.string() + " was written " + then +
                                  ": a run continues only with the configuration it was "
                                  "started with");
  }
}

void check_resume_grid(hid_t root, const std::filesystem::path& path, const FacetGrid& grid) {
  const auto active = h5::read_dataset<std::uint8_t>(root, "/grid/active");
  std::vector<std::uint8_t> expected(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i)
    expected[i] = grid.active(i) ? 1 : 0;
  const std::vector<hsize_t> dims{static_cast<hsize_t>(grid.ny()), static_cast<hsize_t>(grid.nx())};
  if (active.dims != dims || active.data != expected) {
    throw InputError(path.string() + ": its facet grid differs from this run's (" +
                     std::to_string(active.dims.size() == 2 ? active.dims[1] : 0) + "x" +
                     std::to_string(active.dims.size() == 2 ? active.dims[0] : 0) +
                     " facets there, " + std::to_string(grid.nx()) + "x" +
                     std::to_string(grid.ny()) +
                     " here, or other active facets): the images or the mask changed");
  }
}

template <class T>
h5::Stack<T> open_resume_stack(hid_t root, const std::filesystem::path& path,
                               const std::string& name, const std::vector<hsize_t>& frame_dims) {
  if (!h5::exists(root, name)) {
    throw InputError(path.string() + ": no " + name + ": the file is corrupt and cannot be resumed");
  }
  h5::Stack<T> stack = h5::Stack<T>::open(root, name);
  if (stack.frame_dims() != frame_dims) {
    throw InputError(path.string() + ": " + name +
                     " does not have the grid's shape: the file is corrupt");
  }
  return stack;
}
template h5::Stack<float> open_resume_stack(hid_t, const std::filesystem::path&,
                                            const std::string&, const std::vector<hsize_t>&);
template h5::Stack<double> open_resume_stack(hid_t, const std::filesystem::path&,
                                             const std::string&, const std::vector<hsize_t>&);
template h5::Stack<std::uint8_t> open_resume_stack(hid_t, const std::filesystem::path&,
                                                   const std::string&,
                                                   const std::vector<hsize_t>&);
template h5::Stack<std::int32_t> open_resume_stack(hid_t, const std::filesystem::path&,
                                                   const std::string&,
                                                   const std::vector<hsize_t>&);
template h5::Stack<std::int64_t> open_resume_stack(hid_t, const std::filesystem::path&,
                                                   const std::string&,
                                                   const std::vector<hsize_t>&);

void restore_fft_plans(hid_t root, const std::filesystem::path& path) {
  const std::string wisdom = h5::has_attribute(root, "fft_wisdom")
                                 ? h5::read_string_attribute(root, "fft_wisdom")
                                 : std::string();
  if (wisdom.empty() || !import_fft_wisdom(wisdom)) {
    log::warn(path.string(), ": the FFT plans of the first run cannot be restored here; the ",
              "stages added now may differ from an uninterrupted run in the last bits");
  }
}

void count_resume(hid_t root) {
  h5::write_attribute(root, "complete", std::int64_t{0});
  const std::int64_t resumed =
      h5::has_attribute(root, "resumed") ? h5::read_integer_attribute(root, "resumed") : 0;
  h5::write_attribute(root, "resumed", resumed + 1);
}

std::filesystem::path numbered_csv_path(const std::filesystem::path& result, const char* what,
                                        std::size_t index) {
  char suffix[48];
  std::snprintf(suffix, sizeof suffix, "_%s_%04zu.csv", what, index);
  std::filesystem::path out = result;
  out.replace_filename(result.stem().string() + suffix);
  return out;
}

}  // namespace grainflow::dic::layout
