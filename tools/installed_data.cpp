#include "installed_data.h"

#include <system_error>

#include "grainflow/build_info.h"
#include "grainflow/common/version.h"

namespace grainflow::tools {

namespace fs = std::filesystem;

std::optional<fs::path> installed_data_dir() {
  std::error_code ec;
  const fs::path program = fs::read_symlink("/proc/self/exe", ec);
  if (ec || program.empty())
    return std::nullopt;
  const fs::path data = (program.parent_path() / data_dir_from_program).lexically_normal();
  if (!fs::is_directory(data / "data", ec))
    return std::nullopt;
  return data;
}

std::optional<fs::path> find_config_file(const fs::path& name) {
  std::error_code ec;
  if (fs::is_regular_file(name, ec))
    return name;
  if (name.is_absolute())
    return std::nullopt;
  if (const auto data = installed_data_dir()) {
    const fs::path installed = *data / name;
    if (fs::is_regular_file(installed, ec))
      return installed;
  }
  return std::nullopt;
}

std::string version_text() {
  const auto data = installed_data_dir();
  return std::string("grainflow ") + version_string + "\nbuild: " + build_describe + " (" +
         build_type + ")\ndata: " +
         (data ? data->string() : std::string("none installed beside this program"));
}

}  // namespace grainflow::tools
