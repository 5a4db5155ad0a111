// The readers: every result kind into NumPy arrays with their units and coordinates, and
// the run's metadata as dicts. The DIC and SPH readers are the libraries' own
// (dic::DicResultReader, compare::open_simulation), so Python sees a file as `grainflow
// plot` and `grainflow compare` do; what they do not carry (the other datasets of a
// group, a compare result) is read through the common HDF5 layer, each dataset with its
// `units` attribute. Every file is opened without HDF5's file lock (h5.h), so a file that
// a running `grainflow correlate` or `simulate` is writing reads as its finished stages.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "arrays.h"
#include "bindings.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/compare/external_simulation.h"
#include "grainflow/compare/simulation_file.h"
#include "grainflow/dic/eulerian.h"
#include "grainflow/dic/result_reader.h"

namespace grainflow::python {

namespace {

template <class T>
py::array read_as(hid_t file, const std::string& path) {
  h5::Array<T> a = h5::read_dataset<T>(file, path);
  std::vector<py::ssize_t> shape(a.dims.begin(), a.dims.end());
  return to_array(std::move(a.data), std::move(shape));
}

// A dataset in the type it is stored in (integers the layer does not read as such are
// widened to int64; floats other than 32 bits to float64).
py::object read_dataset(hid_t file, const h5::ObjectInfo& info) {
  const std::string& t = info.dtype;
  if (t == "float32")
    return read_as<float>(file, info.path);
  if (t == "float64")
    return read_as<double>(file, info.path);
  if (t == "int32")
    return read_as<std::int32_t>(file, info.path);
  if (t == "uint8")
    return read_as<std::uint8_t>(file, info.path);
  if (t == "uint16")
    return read_as<std::uint16_t>(file, info.path);
  if (t.rfind("int", 0) == 0 || t.rfind("uint", 0) == 0)
    return read_as<std::int64_t>(file, info.path);
  return py::none();  // strings and compound types: none in a grainflow file's data
}

herr_t collect_attribute(hid_t obj, const char* name, const H5A_info_t*, void* out) {
  auto& attributes = *static_cast<py::dict*>(out);
  const h5::Handle attr(H5Aopen(obj, name, H5P_DEFAULT));
  const h5::Handle type(H5Aget_type(attr.get()));
  const h5::Handle space(H5Aget_space(attr.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  switch (H5Tget_class(type.get())) {
    case H5T_STRING:
      attributes[name] = h5::read_string_attribute(obj, name);
      break;
    case H5T_INTEGER:
      if (n == 1)
        attributes[name] = h5::read_integer_attribute(obj, name);
      else
        attributes[name] = h5::read_reals_attribute(obj, name);
      break;
    case H5T_FLOAT: {
      const auto values = h5::read_reals_attribute(obj, name);
      if (n == 1 && H5Sget_simple_extent_ndims(space.get()) == 0)
        attributes[name] = values.at(0);
      else
        attributes[name] = values;
      break;
    }
    default:
      break;
  }
  return 0;
}

// The attributes of the object at `path` ("/": the root) by name.
py::dict attributes(hid_t file, const std::string& path) {
  py::dict out;
  const h5::Handle obj(H5Oopen(file, path.c_str(), H5P_DEFAULT));
  if (!obj.valid())
    throw InputError("cannot open '" + path + "'");
  hsize_t index = 0;
  if (H5Aiterate2(obj.get(), H5_INDEX_NAME, H5_ITER_INC, &index, collect_attribute, &out) < 0)
    throw InputError("cannot read the attributes of '" + path + "'");
  return out;
}

// Every dataset directly in group `group` ("/stages") by its name, and their units.
struct Group {
  py::dict data, units, long_names;
};
// The names of the datasets directly in `group` (not below it: a long run's snapshot
// groups are not visited to read its stage lists).
std::vector<std::string> dataset_names(hid_t group) {
  std::vector<std::string> names;
  hsize_t index = 0;
  const herr_t status = H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, &index,
      [](hid_t loc, const char* name, const H5L_info_t*, void* out) -> herr_t {
        H5O_info_t info;
        if (H5Oget_info_by_name2(loc, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) >= 0 &&
            info.type == H5O_TYPE_DATASET)
          static_cast<std::vector<std::string>*>(out)->push_back(name);
        return 0;
      },
      &names);
  if (status < 0)
    throw InputError("cannot list a group (HDF5 error)");
  return names;
}

// The stored element type of a dataset as list_objects names it ("float32", "int64", ...).
std::string stored_type(hid_t loc, const std::string& name) {
  const h5::Handle dataset(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  const h5::Handle type(H5Dget_type(dataset.get()));
  const std::size_t bits = 8 * H5Tget_size(type.get());
  switch (H5Tget_class(type.get())) {
    case H5T_FLOAT:
      return bits == 32 ? "float32" : "float64";
    case H5T_INTEGER:
      return (H5Tget_sign(type.get()) == H5T_SGN_2 ? "int" : "uint") + std::to_string(bits);
    default:
      return "other";
  }
}

Group read_group(hid_t file, const std::string& group) {
  Group g;
  if (!h5::exists(file, group))
    return g;
  const h5::Handle loc = h5::open_group(file, group);
  for (const auto& name : dataset_names(loc.get())) {
    h5::ObjectInfo info;
    info.path = name;
    info.dtype = stored_type(loc.get(), name);
    py::object value = read_dataset(loc.get(), info);
    if (value.is_none())
      continue;
    const h5::Meta meta = h5::read_meta(loc.get(), name);
    g.data[name.c_str()] = value;
    g.units[name.c_str()] = meta.units;
    g.long_names[name.c_str()] = meta.long_name;
  }
  return g;
}

py::dict header(hid_t file) {
  py::dict h;
  const py::dict root = attributes(file, "/");
  const auto get = [&](const char* name) -> py::object {
    return root.contains(name) ? py::object(root[name]) : py::object(py::none());
  };
  h["kind"] = get("grainflow_kind");
  h["format_version"] = get("grainflow_format_version");
  h["config"] = get("config");
  h["attributes"] = root;
  return h;
}

py::dict read_file(const std::filesystem::path& path) {
  h5::File file(path, h5::File::Mode::read);
  py::dict r = header(file.id());
  py::dict data, units, long_names;
  for (const auto& info : h5::list_objects(file.id())) {
    if (info.is_group)
      continue;
    py::object value = read_dataset(file.id(), info);
    if (value.is_none())
      continue;
    data[info.path.c_str()] = value;
    units[info.path.c_str()] = info.units;
    long_names[info.path.c_str()] = info.long_name;
  }
  r["datasets"] = data;
  r["units"] = units;
  r["long_names"] = long_names;
  r["path"] = path.string();
  return r;
}

py::dict camera(const dic::PhysicalParams& p) {
  py::dict c;
  c["fps"] = p.fps_known ? py::cast(p.fps) : py::none();
  c["scale"] = p.scale_known ? py::cast(p.metres_per_px) : py::none();
  c["origin"] = std::vector<double>{p.origin_x, p.origin_y};
  c["y_axis"] = p.y_up ? "up" : "down";
  c["start_time"] = p.start_time;
  c["stride"] = p.stride;
  c["units"] = py::dict(py::arg("fps") = "1/s", py::arg("scale") = "m/px", py::arg("origin") = "px",
                        py::arg("start_time") = dic::time_unit(p));
  return c;
}

// The fields of one facet grid over every pair: name -> pairs x ny x nx.
template <class Read>
void put_fields(py::dict& fields, py::dict& units, const dic::DicResultReader& reader,
                const std::vector<std::string>& names, std::size_t first, std::size_t count, int nx,
                int ny, Read read) {
  const std::size_t points = static_cast<std::size_t>(nx) * ny;
  for (const auto& name : names) {
    std::vector<double> stacked(count * points);
    for (std::size_t k = 0; k < count; ++k) {
      const std::vector<double> one = read(name, first + k);
      std::copy(one.begin(), one.end(), stacked.begin() + k * points);
    }
    fields[name.c_str()] = to_array(std::move(stacked), {static_cast<py::ssize_t>(count), ny, nx});
    units[name.c_str()] = reader.meta(name).units;
  }
}

py::dict read_dic(const std::filesystem::path& path,
                  std::optional<std::vector<std::string>> wanted) {
  const dic::DicResultReader reader(path);
  std::vector<std::string> names;
  const h5::File file(path, h5::File::Mode::read);
  if (wanted) {
    for (const auto& name : *wanted) {
      if (!reader.has_field(name))
        throw InputError(path.string() + ": no field '" + name + "' (/fields/" + name + ")");
      if (name != "status")
        names.push_back(name);
    }
  } else {
    for (const auto& info : h5::list_objects(file.id())) {
      if (!info.is_group && info.path.rfind("/fields/", 0) == 0 && info.dims.size() == 3 &&
          info.path != "/fields/status")
        names.push_back(info.path.substr(8));
    }
  }
  const int nx = reader.nx(), ny = reader.ny();
  const std::size_t pairs = reader.pairs(), points = reader.size();
  py::dict r = header(file.id());
  r["path"] = path.string();
  r["complete"] = reader.complete();
  r["lagrangian"] = reader.lagrangian();
  r["facet"] = std::vector<int>{reader.facet_width(), reader.facet_height()};
  r["integration_k"] = reader.integration_k();
  r["images"] = reader.images();
  py::dict cam = camera(reader.physical());
  cam["clock"] = reader.clock();
  r["camera"] = cam;
  py::dict units;
  r["x"] = to_array(reader.x(), {ny, nx});
  r["y"] = to_array(reader.y(), {ny, nx});
  units["x"] = "px";
  units["y"] = "px";
  const Group stages = read_group(file.id(), "/stages");
  // The stacks are appended stage by stage and /stages/time last, so a stage is finished
  // where time has it: every stage list is cut to that length.
  py::dict finished;
  for (auto item : stages.data) {
    py::array a = py::reinterpret_borrow<py::array>(item.second);
    finished[item.first] = a[py::slice(0, static_cast<py::ssize_t>(pairs), 1)];
  }
  r["stages"] = finished;
  r["stage_units"] = stages.units;
  r["time"] = to_array(reader.time(), {static_cast<py::ssize_t>(pairs)});
  r["dt"] = to_array(reader.dt(), {static_cast<py::ssize_t>(pairs)});
  r["frame_a"] = to_array(reader.frame_a(), {static_cast<py::ssize_t>(pairs)});
  r["frame_b"] = to_array(reader.frame_b(), {static_cast<py::ssize_t>(pairs)});
  units["time"] = dic::time_unit(reader.physical());
  units["dt"] = dic::time_unit(reader.physical());
  r["noise_level"] = to_array(reader.noise_level(), {static_cast<py::ssize_t>(pairs)});
  units["noise_level"] = "grey levels";

  py::dict fields;
  put_fields(fields, units, reader, names, 0, pairs, nx, ny,
             [&](const std::string& name, std::size_t k) { return reader.field(name, k); });
  std::vector<std::uint8_t> status(pairs * points);
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto s = reader.status(k);
    for (std::size_t i = 0; i < points; ++i)
      status[k * points + i] = static_cast<std::uint8_t>(s[i]);
  }
  fields["status"] = to_array(std::move(status), {static_cast<py::ssize_t>(pairs), ny, nx});
  units["status"] = "-";
  r["fields"] = fields;
  r["units"] = units;
  r["status_legend"] = dic::status_legend();

  py::list generations;
  for (const auto& g : reader.generations()) {
    py::dict d;
    d["id"] = g.id;
    d["seeded"] = g.seeded;
    d["sites"] = std::vector<int>{g.ix0, g.iy0, g.nx, g.ny};
    d["first_stage"] = g.first_stage;
    d["stages"] = g.stages;
    d["x0"] = to_array(g.x0, {g.ny, g.nx});
    d["y0"] = to_array(g.y0, {g.ny, g.nx});
    py::dict gfields, gunits;
    const std::size_t count = g.first_stage < pairs ? std::min(g.stages, pairs - g.first_stage) : 0;
    put_fields(gfields, gunits, reader, names, g.first_stage, count, g.nx, g.ny,
               [&](const std::string& name, std::size_t k) { return reader.field(name, k, g); });
    d["fields"] = gfields;
    d["units"] = gunits;
    generations.append(d);
  }
  r["generations"] = generations;
  return r;
}

py::dict read_tracking(const std::filesystem::path& path,
                       std::optional<std::vector<std::string>> fields) {
  py::dict r = read_dic(path, std::move(fields));
  if (!r["lagrangian"].cast<bool>()) {
    throw InputError(path.string() +
                     ": an Eulerian DIC result, not a Lagrangian tracking result (read_dic "
                     "reads it)");
  }
  return r;
}

std::optional<compare::PlaneSection> section_of(const std::optional<std::string>& text) {
  if (!text)
    return std::nullopt;
  return compare::parse_section(*text);
}

py::dict read_simulation(const std::filesystem::path& path, std::optional<std::string> section,
                         std::optional<std::vector<std::size_t>> which) {
  const compare::SimulationSeries sim = compare::open_simulation(path, section_of(section));
  const h5::File file(path, h5::File::Mode::read);
  py::dict r = header(file.id());
  r["path"] = path.string();
  const Group snapshots = read_group(file.id(), "/snapshots");
  const std::size_t count = sim.times.size();
  py::dict stages;
  for (auto item : snapshots.data) {
    py::array a = py::reinterpret_borrow<py::array>(item.second);
    stages[item.first] = a[py::slice(0, static_cast<py::ssize_t>(count), 1)];
  }
  r["time"] = to_array(sim.times, {static_cast<py::ssize_t>(count)});
  r["stages"] = stages;
  r["stage_units"] = snapshots.units;
  r["smoothing_length"] = sim.smoothing_length;
  r["stable_ids"] = sim.stable_ids;
  r["section"] = section ? py::cast(*section) : py::none();
  py::dict units;
  units["time"] = "s";
  units["smoothing_length"] = "m";

  std::vector<std::size_t> indices;
  if (which) {
    for (std::size_t k : *which) {
      if (k >= count)
        throw InputError(path.string() + ": no snapshot " + std::to_string(k) + " (it holds " +
                         std::to_string(count) + ")");
      indices.push_back(k);
    }
  } else {
    for (std::size_t k = 0; k < count; ++k)
      indices.push_back(k);
  }
  py::list list;
  for (std::size_t k : indices) {
    const compare::ParticleSnapshot s = sim.load(k);
    const auto n = static_cast<py::ssize_t>(s.size());
    // The file's own arrays of the snapshot (stress, density, ...) where they are the
    // particles the loader gave: all of them, unless a section picked some.
    char group[32];
    std::snprintf(group, sizeof group, "/snapshots/%06zu", k);
    Group raw = read_group(file.id(), group);
    py::dict d = raw.data;
    py::dict du = raw.units;
    if (section) {
      d = py::dict();
      du = py::dict();
    }
    d["index"] = k;
    d["time"] = s.time;
    d["id"] = to_array(s.id, {n});
    d["x"] = to_array(s.x, {n});
    d["y"] = to_array(s.y, {n});
    d["vx"] = to_array(s.vx, {n});
    d["vy"] = to_array(s.vy, {n});
    d["volume"] = to_array(s.volume, {n});
    for (const char* name : {"x", "y"})
      du[name] = "m";
    du["vx"] = "m/s";
    du["vy"] = "m/s";
    du["volume"] = "m^2";
    du["id"] = "-";
    du["time"] = "s";
    d["units"] = du;
    list.append(d);
  }
  r["snapshots"] = list;
  r["units"] = units;
  py::list walls;
  for (const auto& line : sim.walls ? sim.walls(sim.times.front()) : compare::WallLines{}) {
    std::vector<double> xy;
    for (const auto& p : line) {
      xy.push_back(p[0]);
      xy.push_back(p[1]);
    }
    walls.append(to_array(std::move(xy), {static_cast<py::ssize_t>(line.size()), 2}));
  }
  r["walls"] = walls;
  return r;
}

py::dict read_compare(const std::filesystem::path& path) {
  const h5::File file = h5::open_grainflow_file(path, "compare");
  py::dict r = header(file.id());
  r["path"] = path.string();
  const Group grid = read_group(file.id(), "/grid");
  const Group stages = read_group(file.id(), "/stages");
  const Group fields = read_group(file.id(), "/fields");
  const Group metrics = read_group(file.id(), "/metrics");
  py::dict units;
  for (const Group* g : {&grid, &stages})
    for (auto item : g->data) {
      r[item.first] = item.second;
      units[item.first] = g->units[item.first];
    }
  r["fields"] = fields.data;
  for (auto item : fields.units)
    units[item.first] = item.second;
  r["metrics"] = metrics.data;
  if (h5::exists(file.id(), "/metrics/vx")) {
    const py::dict a = attributes(file.id(), "/metrics/vx");
    if (a.contains("columns"))  // "count coverage bias ...": one name per column
      r["metric_columns"] = py::str(a["columns"]).attr("split")();
  }
  py::dict profiles;
  if (h5::exists(file.id(), "/profiles")) {
    const h5::Handle group = h5::open_group(file.id(), "/profiles");
    for (const auto& info : h5::list_objects(group.get())) {
      const std::string name = info.path.substr(1);
      if (!info.is_group || name.find('/') != std::string::npos)
        continue;
      Group line = read_group(file.id(), "/profiles/" + name);
      line.data["units"] = line.units;
      profiles[name.c_str()] = line.data;
    }
  }
  r["profiles"] = profiles;
  // Named regions (region.masks, region.boxes): /regions/<name>/vx, vy, speed, rows as
  // /metrics.
  py::dict regions;
  if (h5::exists(file.id(), "/regions")) {
    const h5::Handle group = h5::open_group(file.id(), "/regions");
    for (const auto& info : h5::list_objects(group.get())) {
      const std::string name = info.path.substr(1);
      if (!info.is_group || name.find('/') != std::string::npos)
        continue;
      Group region = read_group(file.id(), "/regions/" + name);
      region.data["units"] = region.units;
      regions[name.c_str()] = region.data;
    }
  }
  r["regions"] = regions;
  r["units"] = units;
  return r;
}

// A read that meets a running writer's flush can find the file between two of its writes
// (the superblock naming an end of file the raw data has not reached yet, a group being
// rewritten): HDF5 then refuses to open or list it. Such a read is tried again for up to a
// second before its error is raised; a missing file or one that is no HDF5 file fails at
// once.
template <class Read>
py::dict retrying(const std::filesystem::path& path, Read read) {
  constexpr int attempts = 20;
  for (int attempt = 1;; ++attempt) {
    try {
      return read();
    } catch (const InputError&) {
      std::error_code ec;
      const bool hdf5 = std::filesystem::is_regular_file(path, ec) && H5Fis_hdf5(path.c_str()) > 0;
      H5Eclear2(H5E_DEFAULT);
      if (attempt == attempts || !hdf5)
        throw;
    }
    py::gil_scoped_release unlocked;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

}  // namespace

void bind_readers(py::module_& m) {
  m.def(
      "read",
      [](const std::filesystem::path& p) { return retrying(p, [&] { return read_file(p); }); },
      py::arg("path"),
      R"(Every dataset of an HDF5 file (any grainflow result) as a NumPy array in its stored
type, by its path ('/fields/u'): a dict with datasets, units and long_names (path ->
string), attributes (the root attributes), kind, format_version and config.)");
  m.def(
      "read_dic",
      [](const std::filesystem::path& p, std::optional<std::vector<std::string>> f) {
        return retrying(p, [&] { return read_dic(p, f); });
      },
      py::arg("path"), py::kw_only(), py::arg("fields") = py::none(),
      R"(A DIC result of `grainflow correlate` (Eulerian or Lagrangian), read by the engine's
reader: x, y (facet centres, ny x nx [px]); time, dt, frame_a, frame_b, noise_level (one
per finished pair); fields (name -> pairs x ny x nx, every field or those named in
`fields`; status as uint8); units (name -> unit); stages (every /stages dataset);
camera (fps [1/s], scale [m/px], origin [px], y_axis, start_time: None where the run was
given none); facet, integration_k, complete, lagrangian, generations, config.)");
  m.def(
      "read_tracking",
      [](const std::filesystem::path& p, std::optional<std::vector<std::string>> f) {
        return retrying(p, [&] { return read_tracking(p, f); });
      },
      py::arg("path"), py::kw_only(), py::arg("fields") = py::none(),
      R"(A Lagrangian tracking result (`grainflow correlate --mode lagrangian`), as read_dic
reads it: fields x, y (current positions), u, v (accumulated), the strains, ...; stages
with the reference updates and the valid, recovered and lost counts; generations (each
with its sites, reference positions x0, y0 and fields over the stages it was tracked).
InputError for an Eulerian result.)");
  m.def(
      "read_simulation",
      [](const std::filesystem::path& p, std::optional<std::string> section,
         std::optional<std::vector<std::size_t>> which) {
        return retrying(p, [&] { return read_simulation(p, section, which); });
      },
      py::arg("path"), py::kw_only(), py::arg("section") = py::none(),
      py::arg("snapshots") = py::none(),
      R"(An SPH run of `grainflow simulate`, read as `grainflow compare` reads it: time (one per
finished snapshot [s]), smoothing_length [m], stable_ids, walls (polylines at the first
snapshot [m]), stages (step, particles, ...), and snapshots: a list of dicts, one per
snapshot (all, or the indices in `snapshots`), with x, y [m], vx, vy [m/s], volume
[m^2 per metre], id and the file's other particle arrays (stress, density, ...) with their
units. A 3-D run needs `section`, 'z=0.01,0.005' (the particles within 5 mm of z = 10 mm,
as --sph.section).)");
  m.def(
      "read_compare",
      [](const std::filesystem::path& p) { return retrying(p, [&] { return read_compare(p); }); },
      py::arg("path"),
      R"(A result of `grainflow compare`: x, y (the DIC grid [px]), time, sim_time, dic_pair;
fields (dic_vx, sph_vx, diff_vx, both, ... stages x ny x nx [m/s]); metrics (vx, vy,
speed: stages x 8, columns in metric_columns); regions (per named region: vx, vy, speed
as metrics, and their units); profiles; units. A Lagrangian measurement's fields also hold
x, y [px] and x_m, y_m [m], the compared positions per stage.)");
}

}  // namespace grainflow::python
