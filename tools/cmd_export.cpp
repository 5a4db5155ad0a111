// `grainflow export RESULT.h5 -o FILE`: a correlate result as CSV, Tecplot, MATLAB or VTK.

#include <iostream>

#include "grainflow/common/error.h"
#include "grainflow/dic/result_export.h"
#include "grainflow/dic/result_reader.h"
#include "run_files.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

using config::Kind;

config::Schema export_schema() {
  config::Schema s;
  s.required("input.file", Kind::string, "DIC result file (grainflow correlate)");
  s.required("output.file", Kind::string,
             "Output: .csv/.txt, .dat/.tec (Tecplot), .mat (MATLAB v7.3) or .pvd (VTK); a "
             "printf pattern (out/v_%04d.csv) writes one CSV or Tecplot file per stage")
      .cli_alias = "-o,--output";
  s.choice("export.format", "auto", {"auto", "csv", "tecplot", "mat", "vtk"},
           "Output format (auto: from the output's extension)")
      .cli_alias = "--format";
  auto& stage = s.optional("export.stage", Kind::integer,
                           "Export only this stage (0-based; default: every stage)");
  stage.min = 0;
  stage.cli_alias = "--stage";
  s.choice("export.invalid", "nan", {"nan", "omit"},
           "Facets that are not valid, replaced or recovered: NaN values (status kept), or "
           "omit: no row (CSV only)")
      .cli_alias = "--invalid";
  return s;
}

void run_export(const config::Config& c) {
  dic::ExportParams p;
  p.output = c.string("output.file");
  const std::string format = c.string("export.format");
  if (format == "auto") {
    const auto from_name = dic::export_format_of(p.output);
    if (!from_name) {
      c.fail("output.file", "'" + p.output +
                                "': no format for this extension (.csv, .txt, .dat, .tec, "
                                ".mat, .pvd); name one with --format");
    }
    p.format = *from_name;
  } else {
    p.format = dic::parse_export_format(format);
  }
  if (c.has("export.stage"))
    p.stage = static_cast<std::size_t>(c.integer("export.stage"));
  p.omit_invalid = c.string("export.invalid") == "omit";

  const std::string input = c.string("input.file");
  const dic::DicResultReader result(input);
  const auto outputs = dic::export_outputs(result, p);
  RunFiles files(c);
  files.input("input.file", input);
  for (const auto& out : outputs)
    files.output("output.file", out);
  files.check();
  const OutputLock lock(outputs.back());
  const dic::ExportSummary summary = dic::export_result(result, p);
  std::cout << "wrote " << (summary.files.size() == 1 ? summary.files.front().string() : p.output)
            << " (" << summary.stages << (summary.stages == 1 ? " stage" : " stages") << ", "
            << result.nx() << "x" << result.ny() << " facets";
  if (summary.files.size() > 1)
    std::cout << ", " << summary.files.size() << " files";
  std::cout << ")\n";
}

}  // namespace

Subcommand make_export_command() {
  Subcommand command;
  command.name = "export";
  command.summary = "Write a correlate result as CSV, Tecplot, MATLAB .mat or VTK";
  command.description =
      "Converts a DIC result (Eulerian or Lagrangian) to the formats other tools load, in\n"
      "physical axes and the run's units (m, s, m/s; px and frames for a run without\n"
      "scale or frame rate): CSV with stage and time columns, Tecplot ASCII (a zone per\n"
      "stage), MATLAB v7.3 (ny x nx x stages arrays), or a ParaView collection of .vtu\n"
      "grids.\n"
      "  grainflow export run.h5 -o out/v_%04d.csv\n"
      "  grainflow export run.h5 -o run.mat";
  command.positional_key = "input.file";
  command.schema = export_schema;
  command.run = run_export;
  return command;
}

}  // namespace grainflow::tools
