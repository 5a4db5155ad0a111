// `grainflow info FILE.h5`: what a result file holds.

#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "grainflow/common/h5.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

std::string shape_text(const std::vector<hsize_t>& dims) {
  std::string s = "[";
  for (std::size_t i = 0; i < dims.size(); ++i)
    s += (i ? " x " : "") + std::to_string(dims[i]);
  return s + "]";
}

void run_info(const config::Config& config) {
  const std::filesystem::path path = config.string("file");
  int version = 0;
  h5::File file = h5::open_grainflow_file(path, "", &version);
  const hid_t root = file.id();
  std::ostringstream out;
  out << path.string() << "\n";
  out << "  kind            " << h5::read_string_attribute(root, "grainflow_kind") << " (format "
      << version << ")\n";
  if (h5::has_attribute(root, "grainflow_version")) {
    out << "  written by      grainflow " << h5::read_string_attribute(root, "grainflow_version")
        << "\n";
  }
  if (h5::has_attribute(root, "created")) {
    out << "  created         " << h5::read_string_attribute(root, "created") << "\n";
  }
  if (h5::has_attribute(root, "mode"))
    out << "  mode            " << h5::read_string_attribute(root, "mode") << "\n";
  if (h5::has_attribute(root, "complete")) {
    out << "  complete        "
        << (h5::read_integer_attribute(root, "complete") ? "yes" : "no (interrupted run)") << "\n";
  }
  // Stage/snapshot/frame counts are the length of the time stack each kind writes.
  for (const char* stack : {"/frames/time", "/stages/time", "/snapshots/time"}) {
    if (h5::exists(root, stack)) {
      const auto dims = h5::dataset_dims(root, stack);
      const std::string what = std::string(stack).substr(1, std::string(stack).find('/', 1) - 1);
      out << "  " << what << std::string(16 - what.size(), ' ') << (dims.empty() ? 0 : dims[0])
          << "\n";
    }
  }
  // Seeded facet generations of a tracked run all have the layout of the first: it is
  // listed, the others counted.
  const auto objects = h5::list_objects(root);
  std::vector<std::string> generations;
  for (const auto& object : objects) {
    if (object.is_group && object.path.rfind("/generations/", 0) == 0 &&
        object.path.find('/', 13) == std::string::npos) {
      generations.push_back(object.path);
    }
  }
  if (!generations.empty()) {
    out << "  generations     " << generations.size() << " seeded (" << generations.front()
        << (generations.size() > 1 ? " ... " + generations.back() : "") << ")\n";
  }
  out << "  datasets:\n";
  for (const auto& object : objects) {
    if (object.is_group)
      continue;
    if (!generations.empty() && object.path.rfind("/generations/", 0) == 0 &&
        object.path.rfind(generations.front() + "/", 0) != 0) {
      continue;
    }
    std::string line = "    " + object.path;
    line.resize(std::max<std::size_t>(line.size() + 1, 30), ' ');
    line += object.dtype + " " + shape_text(object.dims);
    line.resize(std::max<std::size_t>(line.size() + 1, 60), ' ');
    line += "[" + object.units + "]";
    if (!object.long_name.empty())
      line += "  " + object.long_name;
    out << line << "\n";
  }
  if (config.boolean("show_config") && h5::has_attribute(root, "config")) {
    out << "  configuration:\n" << h5::read_string_attribute(root, "config");
  }
  std::cout << out.str();
}

}  // namespace

Subcommand make_info_command() {
  Subcommand command;
  command.name = "info";
  command.summary = "Show what a grainflow result file holds";
  command.description =
      "Prints the kind and format version of a grainflow HDF5 file, the program version\n"
      "that wrote it, the number of stages, snapshots or frames, and every dataset with\n"
      "its type, shape and units.";
  command.positional_key = "file";
  command.schema = [] {
    config::Schema schema;
    schema.required("file", config::Kind::string, "grainflow HDF5 file to describe");
    schema.boolean("show_config", false, "Also print the configuration the file was made with");
    return schema;
  };
  command.run = run_info;
  return command;
}

}  // namespace grainflow::tools
