#include "grainflow/dic/result_export.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/dic/image_output.h"
#include "mat_file.h"

namespace fs = std::filesystem;

namespace grainflow::dic {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One quantity of a stage, one value per facet (row-major ny x nx).
struct Column {
  std::string name, unit;
  bool masked = true;  // NaN where the facet is not usable
  bool fixed = false;  // the same at every stage: a grid (the MATLAB file holds it once)
  std::vector<double> values;
};

struct Stage {
  std::size_t index = 0;
  double time = 0, dt = 0;
  std::vector<Column> columns;  // x, y first; the same names and order at every stage
  std::vector<std::uint8_t> usable;
  const Column& column(const std::string& name) const {
    for (const Column& c : columns) {
      if (c.name == name)
        return c;
    }
    throw std::logic_error("export: no column " + name);
  }
};

bool usable(FacetStatus s) {
  return s == FacetStatus::valid || s == FacetStatus::replaced || s == FacetStatus::recovered;
}

Stage read_stage(const DicResultReader& r, std::size_t index) {
  const PhysicalParams& physical = r.physical();
  const std::string length = length_unit(physical), velocity = velocity_unit(physical),
                    rate = rate_unit(physical);
  const double scale = physical.metres_per_px;
  const double flip = physical.y_up ? -1.0 : 1.0;
  const bool lagrangian = r.lagrangian();
  Stage s;
  s.index = index;
  s.time = r.time()[index];
  s.dt = r.dt()[index];

  const auto field = [&](const std::string& name) { return r.field_as_stored(name, index); };
  const auto scaled = [&](const std::string& name, double factor) {
    std::vector<double> v = field(name);
    for (double& value : v)
      value *= factor;
    return v;
  };
  // The facet centres of the grid: the Eulerian points, the Lagrangian material points'
  // reference positions.
  Column x0{lagrangian ? "x0" : "x", length, false, true, {}};
  Column y0{lagrangian ? "y0" : "y", length, false, true, {}};
  for (std::size_t i = 0; i < r.size(); ++i) {
    double xy[2];
    physical_position(physical, r.x()[i], r.y()[i], xy);
    x0.values.push_back(xy[0]);
    y0.values.push_back(xy[1]);
  }
  if (lagrangian) {
    // Where the material point is at this stage (where it was last seen, once lost).
    s.columns.push_back({"x", length, false, false, field("x_m")});
    s.columns.push_back({"y", length, false, false, field("y_m")});
  }
  s.columns.push_back(std::move(x0));
  s.columns.push_back(std::move(y0));
  // The file's u, v are image-axis pixels; the export's are the physical axes' lengths,
  // like every other vector in it.
  s.columns.push_back({"u", length, true, false, scaled("u", scale)});
  s.columns.push_back({"v", length, true, false, scaled("v", scale * flip)});
  s.columns.push_back({"vx", velocity, true, false, field("vx")});
  s.columns.push_back({"vy", velocity, true, false, field("vy")});
  for (const char* strain : {"exx", "eyy", "exy", "vorticity"}) {
    if (r.has_field(strain))
      s.columns.push_back({strain, rate, true, false, field(strain)});
  }
  if (lagrangian) {
    for (const char* strain : {"E_xx", "E_yy", "E_xy", "eng_xx", "eng_yy", "eng_shear"}) {
      if (r.has_field(strain)) {
        s.columns.push_back(
            {strain, std::string(strain) == "eng_shear" ? "rad" : "-", true, false, field(strain)});
      }
    }
  }
  s.columns.push_back({"zncc", "-", false, false, field("zncc")});
  if (lagrangian && r.has_field("reference_stage"))
    s.columns.push_back({"reference_stage", "-", false, false, field("reference_stage")});
  const std::vector<FacetStatus> status = r.status(index);
  Column code{"status", "-", false, false, {}};
  for (const FacetStatus f : status) {
    code.values.push_back(static_cast<double>(f));
    s.usable.push_back(usable(f) ? 1 : 0);
  }
  s.columns.push_back(std::move(code));
  // An uncertainty has no sign: it is scaled, never flipped.
  if (r.has_field("sigma_u")) {
    s.columns.push_back({"sigma_u", length, true, false, scaled("sigma_u", scale)});
    s.columns.push_back({"sigma_v", length, true, false, scaled("sigma_v", scale)});
  }
  // A tracking file has them since its format 3.
  if (r.has_field("sigma_vx")) {
    s.columns.push_back({"sigma_vx", velocity, true, false, field("sigma_vx")});
    s.columns.push_back({"sigma_vy", velocity, true, false, field("sigma_vy")});
  }
  for (Column& c : s.columns) {
    if (!c.masked)
      continue;
    for (std::size_t i = 0; i < c.values.size(); ++i) {
      if (!s.usable[i])
        c.values[i] = kNaN;
    }
  }
  return s;
}

bool is_pattern(const std::string& output) {
  return output.find('%') != std::string::npos;
}

std::string lower_extension(const std::string& output) {
  std::string ext = fs::path(output).extension().string();
  for (char& c : ext)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::vector<std::size_t> stages_of(const DicResultReader& r, const ExportParams& p) {
  if (p.stage)
    return {*p.stage};
  std::vector<std::size_t> all(r.pairs());
  for (std::size_t k = 0; k < all.size(); ++k)
    all[k] = k;
  return all;
}

// NAME_NNNN.vtu beside NAME.pvd, at least 4 digits, as many as the last stage needs.
fs::path vtu_path(const fs::path& pvd, std::size_t stage, std::size_t last) {
  const int digits = std::max(4, static_cast<int>(std::to_string(last).size()));
  char suffix[32];
  std::snprintf(suffix, sizeof suffix, "_%0*zu", digits, stage);
  return pvd.parent_path() / (pvd.stem().string() + suffix + ".vtu");
}

std::string number(double v) {
  if (std::isnan(v))
    return "nan";
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", v);
  return text;
}

std::string header_name(const Column& c) {
  return c.name + " [" + c.unit + "]";
}

// CSV: the stage and its time first, then the columns; rows of unusable facets left out
// with omit_invalid.
std::string csv_header(const Stage& s, const std::string& time_unit) {
  std::string text = "stage [-], time [" + time_unit + "]";
  for (const Column& c : s.columns)
    text += ", " + header_name(c);
  return text + "\n";
}

void append_csv_rows(std::string& text, const Stage& s, bool omit_invalid) {
  const std::string stage = std::to_string(s.index) + ", " + number(s.time);
  const std::size_t points = s.usable.size();
  for (std::size_t i = 0; i < points; ++i) {
    if (omit_invalid && !s.usable[i])
      continue;
    text += stage;
    for (const Column& c : s.columns)
      text += ", " + number(c.values[i]);
    text += '\n';
  }
}

std::string tecplot_header(const DicResultReader& r, const Stage& s) {
  std::string text = "TITLE = \"grainflow export of " + r.path().filename().string() + "\"\n";
  text += "VARIABLES =";
  for (std::size_t k = 0; k < s.columns.size(); ++k)
    text += std::string(k ? ", " : " ") + "\"" + header_name(s.columns[k]) + "\"";
  return text + "\n";
}

// One POINT zone: I runs along x (fastest), J along y, the row-major order of the grid.
void append_tecplot_zone(std::string& text, const DicResultReader& r, const Stage& s) {
  text += "ZONE T=\"stage " + std::to_string(s.index) + "\", I=" + std::to_string(r.nx()) +
          ", J=" + std::to_string(r.ny()) + ", DATAPACKING=POINT, SOLUTIONTIME=" + number(s.time) +
          ", STRANDID=1\n";
  for (std::size_t i = 0; i < s.usable.size(); ++i) {
    for (std::size_t k = 0; k < s.columns.size(); ++k) {
      if (k)
        text += ' ';
      text += number(s.columns[k].values[i]);
    }
    text += '\n';
  }
}

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t word = static_cast<std::uint32_t>(bytes[i]) << 16;
    if (n > 1)
      word |= static_cast<std::uint32_t>(bytes[i + 1]) << 8;
    if (n > 2)
      word |= bytes[i + 2];
    out += table[(word >> 18) & 63];
    out += table[(word >> 12) & 63];
    out += n > 1 ? table[(word >> 6) & 63] : '=';
    out += n > 2 ? table[word & 63] : '=';
  }
  return out;
}

// VTK's inline binary: a UInt64 byte count, then the values, base64 together; the file
// says byte_order="LittleEndian", which is what is written on the platforms we build on.
template <class T>
std::string vtk_data_array(const std::string& name, const char* type, int components,
                           const std::vector<T>& values) {
  std::vector<unsigned char> bytes(sizeof(std::uint64_t) + values.size() * sizeof(T));
  const std::uint64_t size = values.size() * sizeof(T);
  std::memcpy(bytes.data(), &size, sizeof size);
  if (!values.empty())
    std::memcpy(bytes.data() + sizeof size, values.data(), size);
  std::string text = "        <DataArray type=\"" + std::string(type) + "\"";
  if (!name.empty())
    text += " Name=\"" + name + "\"";
  return text + " NumberOfComponents=\"" + std::to_string(components) +
         "\" format=\"binary\">\n          " + base64(bytes) + "\n        </DataArray>\n";
}

std::string vtu_text(const DicResultReader& r, const Stage& s) {
  const std::size_t nx = static_cast<std::size_t>(r.nx()), ny = static_cast<std::size_t>(r.ny());
  const std::size_t points = nx * ny;
  const std::size_t cells = (nx > 1 && ny > 1) ? (nx - 1) * (ny - 1) : 0;
  const auto vector3 = [&](const std::string& a, const std::string& b) {
    std::vector<double> v(3 * points, 0.0);
    const Column &ca = s.column(a), &cb = s.column(b);
    for (std::size_t i = 0; i < points; ++i) {
      v[3 * i] = ca.values[i];
      v[3 * i + 1] = cb.values[i];
    }
    return v;
  };
  std::string text =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n  <UnstructuredGrid>\n"
      "    <Piece NumberOfPoints=\"" +
      std::to_string(points) + "\" NumberOfCells=\"" + std::to_string(cells) +
      "\">\n      <PointData Vectors=\"velocity\">\n";
  text += vtk_data_array("velocity", "Float64", 3, vector3("vx", "vy"));
  text += vtk_data_array("displacement", "Float64", 3, vector3("u", "v"));
  for (const Column& c : s.columns) {
    if (c.name == "x" || c.name == "y" || c.name == "u" || c.name == "v" || c.name == "vx" ||
        c.name == "vy")
      continue;
    if (c.name == "status") {
      std::vector<std::uint8_t> codes(c.values.begin(), c.values.end());
      text += vtk_data_array("status", "UInt8", 1, codes);
    } else {
      text += vtk_data_array(c.name, "Float64", 1, c.values);
    }
  }
  text += "      </PointData>\n      <Points>\n";
  text += vtk_data_array("", "Float64", 3, vector3("x", "y"));
  text += "      </Points>\n      <Cells>\n";
  std::vector<std::int64_t> connectivity, offsets;
  for (std::size_t iy = 0; iy + 1 < ny; ++iy) {
    for (std::size_t ix = 0; ix + 1 < nx; ++ix) {
      const auto at = [&](std::size_t jx, std::size_t jy) {
        return static_cast<std::int64_t>(jy * nx + jx);
      };
      for (const std::int64_t p : {at(ix, iy), at(ix + 1, iy), at(ix + 1, iy + 1), at(ix, iy + 1)})
        connectivity.push_back(p);
      offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
    }
  }
  const std::vector<std::uint8_t> types(cells, 9);  // VTK_QUAD
  text += vtk_data_array("connectivity", "Int64", 1, connectivity);
  text += vtk_data_array("offsets", "Int64", 1, offsets);
  text += vtk_data_array("types", "UInt8", 1, types);
  text += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return text;
}

std::string xml_escaped(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A stage's column as MATLAB's column-major ny x nx slice.
std::vector<double> matlab_slice(const Column& c, std::size_t nx, std::size_t ny) {
  std::vector<double> out(nx * ny);
  for (std::size_t iy = 0; iy < ny; ++iy) {
    for (std::size_t ix = 0; ix < nx; ++ix)
      out[ix * ny + iy] = c.values[iy * nx + ix];
  }
  return out;
}

// The outputs, each under its temporary name until every one is complete.
class PendingOutputs {
 public:
  AtomicOutput& add(const fs::path& path) {
    outputs_.push_back(std::make_unique<AtomicOutput>(path));
    return *outputs_.back();
  }
  void commit() {
    for (auto& out : outputs_)
      out->commit();
  }

 private:
  std::vector<std::unique_ptr<AtomicOutput>> outputs_;
};

// A text output written piece by piece (a stage at a time) into its temporary file.
class TextOutput {
 public:
  TextOutput(PendingOutputs& pending, const fs::path& path)
      : path_(path), file_(pending.add(path).temp_path(), std::ios::binary) {
    check();
  }
  void write(const std::string& text) {
    errno = 0;
    file_ << text;
    check();
  }
  void close() {
    errno = 0;
    file_.close();
    check();
  }

 private:
  void check() {
    if (file_)
      return;
    const int error = errno;
    throw OutputError("cannot write '" + path_.string() +
                      "': " + (error != 0 ? std::strerror(error) : "write failed"));
  }
  fs::path path_;
  std::ofstream file_;
};

// The stages are read one at a time: a long run's fields need not fit in memory.
using Stages = std::vector<std::size_t>;

// One text file per stage (an output pattern) or one for every stage: `header` starts a
// file, `append` adds a stage to it.
template <class Header, class Append>
void write_text(const DicResultReader& r, const ExportParams& p, const Stages& stages,
                const std::vector<fs::path>& files, PendingOutputs& pending, Header&& header,
                Append&& append) {
  std::unique_ptr<TextOutput> out;
  for (std::size_t k = 0; k < stages.size(); ++k) {
    const Stage s = read_stage(r, stages[k]);
    if (!out || is_pattern(p.output)) {
      if (out)
        out->close();
      out = std::make_unique<TextOutput>(pending, files[is_pattern(p.output) ? k : 0]);
      out->write(header(s));
    }
    std::string text;
    append(text, s);
    out->write(text);
  }
  out->close();
}

void write_csv(const DicResultReader& r, const ExportParams& p, const Stages& stages,
               const std::vector<fs::path>& files, PendingOutputs& pending) {
  const std::string time = time_unit(r.physical());
  write_text(
      r, p, stages, files, pending, [&](const Stage& s) { return csv_header(s, time); },
      [&](std::string& text, const Stage& s) { append_csv_rows(text, s, p.omit_invalid); });
}

void write_tecplot(const DicResultReader& r, const ExportParams& p, const Stages& stages,
                   const std::vector<fs::path>& files, PendingOutputs& pending) {
  write_text(
      r, p, stages, files, pending, [&](const Stage& s) { return tecplot_header(r, s); },
      [&](std::string& text, const Stage& s) { append_tecplot_zone(text, r, s); });
}

void write_vtk(const DicResultReader& r, const Stages& stages, const std::vector<fs::path>& files,
               PendingOutputs& pending) {
  std::string pvd =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" "
      "byte_order=\"LittleEndian\">\n  <Collection>\n";
  for (std::size_t k = 0; k < stages.size(); ++k) {
    const Stage s = read_stage(r, stages[k]);
    TextOutput vtu(pending, files[k]);
    vtu.write(vtu_text(r, s));
    vtu.close();
    pvd += "    <DataSet timestep=\"" + number(s.time) + "\" part=\"0\" file=\"" +
           xml_escaped(files[k].filename().string()) + "\"/>\n";
  }
  pvd += "  </Collection>\n</VTKFile>\n";
  TextOutput collection(pending, files.back());
  collection.write(pvd);
  collection.close();
}

void write_mat(const DicResultReader& r, const Stages& stages, PendingOutputs& pending,
               const fs::path& path) {
  AtomicOutput& out = pending.add(path);
  try {
    mat::MatFile file(out.temp_path());
    const std::size_t nx = static_cast<std::size_t>(r.nx()), ny = static_cast<std::size_t>(r.ny());
    const hsize_t n = stages.size();
    std::vector<double> time, dt, index;
    std::vector<std::pair<std::string, std::string>> units;
    for (std::size_t k = 0; k < stages.size(); ++k) {
      const Stage s = read_stage(r, stages[k]);
      if (k == 0) {
        // The grids once, the stacks made to be filled stage by stage.
        for (const Column& c : s.columns) {
          if (c.fixed) {
            file.write_double(c.name, matlab_slice(c, nx, ny), {ny, nx});
          } else {
            file.create_array(
                c.name, {ny, nx, n},
                c.name == "status" ? mat::MatFile::Class::uint8 : mat::MatFile::Class::double_);
          }
          units.emplace_back(c.name, c.unit);
        }
      }
      for (const Column& c : s.columns) {
        if (!c.fixed)
          file.write_slice(c.name, k, matlab_slice(c, nx, ny));
      }
      time.push_back(s.time);
      dt.push_back(s.dt);
      index.push_back(static_cast<double>(s.index));
    }
    file.write_double("time", time, {n, 1});
    file.write_double("dt", dt, {n, 1});
    file.write_double("stage", index, {n, 1});
    const std::string t = time_unit(r.physical());
    units.emplace_back("time", t);
    units.emplace_back("dt", t);
    units.emplace_back("stage", "-");
    file.write_char_struct("units", units);
    file.write_char("source", r.path().string());
    file.close();
  } catch (const Error& e) {
    out.rethrow_named(e);
  }
}

}  // namespace

ExportFormat parse_export_format(const std::string& name) {
  if (name == "csv")
    return ExportFormat::csv;
  if (name == "tecplot")
    return ExportFormat::tecplot;
  if (name == "mat")
    return ExportFormat::mat;
  if (name == "vtk")
    return ExportFormat::vtk;
  throw ConfigError("export format '" + name + "': not csv, tecplot, mat or vtk");
}

std::optional<ExportFormat> export_format_of(const std::string& output) {
  const std::string ext = lower_extension(output);
  if (ext == ".csv" || ext == ".txt")
    return ExportFormat::csv;
  if (ext == ".dat" || ext == ".tec")
    return ExportFormat::tecplot;
  if (ext == ".mat")
    return ExportFormat::mat;
  if (ext == ".pvd")
    return ExportFormat::vtk;
  return std::nullopt;
}

std::vector<fs::path> export_outputs(const DicResultReader& r, const ExportParams& p) {
  if (!r.generations().empty()) {
    throw InputError(r.path().string() + ": holds " + std::to_string(r.generations().size()) +
                     " seeded facet generations (tracking.seed), which export does not write "
                     "yet; correlate without tracking.seed to export the tracked grid");
  }
  if (r.pairs() == 0)
    throw InputError(r.path().string() + ": the DIC result holds no pairs");
  if (p.stage && *p.stage >= r.pairs()) {
    throw ConfigError("export.stage = " + std::to_string(*p.stage) + ": " + r.path().string() +
                      " holds stages 0 to " + std::to_string(r.pairs() - 1));
  }
  if (p.output.empty())
    throw ConfigError("output.file: give the output (-o FILE)");
  const bool pattern = is_pattern(p.output);
  if (pattern && (p.format == ExportFormat::mat || p.format == ExportFormat::vtk)) {
    throw ConfigError("output.file '" + p.output + "': a " +
                      (p.format == ExportFormat::mat ? std::string("MATLAB file holds")
                                                     : std::string("VTK collection (.pvd) lists")) +
                      " every stage; give one file name, not a pattern");
  }
  if (p.omit_invalid && p.format != ExportFormat::csv) {
    throw ConfigError("export.invalid = omit: only a CSV file can leave facets out; the " +
                      std::string(p.format == ExportFormat::tecplot ? "Tecplot zone" : "grid") +
                      " needs every point (use nan)");
  }
  if (p.format == ExportFormat::vtk && lower_extension(p.output) != ".pvd") {
    throw ConfigError("output.file '" + p.output +
                      "': a VTK export is a ParaView collection, NAME.pvd (its stages go to "
                      "NAME_NNNN.vtu beside it)");
  }
  const std::vector<std::size_t> stages = stages_of(r, p);
  std::vector<fs::path> files;
  if (pattern) {
    for (const std::size_t s : stages)
      files.emplace_back(format_frame_name(p.output, static_cast<int>(s)));
  } else if (p.format == ExportFormat::vtk) {
    for (const std::size_t s : stages)
      files.push_back(vtu_path(p.output, s, r.pairs() - 1));
    files.emplace_back(p.output);  // the collection last: it names the others
  } else {
    files.emplace_back(p.output);
  }
  return files;
}

ExportSummary export_result(const DicResultReader& r, const ExportParams& p) {
  ExportSummary summary;
  summary.files = export_outputs(r, p);
  const Stages stages = stages_of(r, p);
  summary.stages = stages.size();
  PendingOutputs pending;
  switch (p.format) {
    case ExportFormat::csv:
      write_csv(r, p, stages, summary.files, pending);
      break;
    case ExportFormat::tecplot:
      write_tecplot(r, p, stages, summary.files, pending);
      break;
    case ExportFormat::mat:
      write_mat(r, stages, pending, summary.files.front());
      break;
    case ExportFormat::vtk:
      write_vtk(r, stages, summary.files, pending);
      break;
  }
  pending.commit();
  return summary;
}

}  // namespace grainflow::dic
