// `grainflow render`: an SPH run seen by a camera, as a speckle image series with truth.

#include <iostream>
#include <string>

#include "grainflow/common/error.h"
#include "grainflow/compare/render_series.h"
#include "grainflow/compare/simulation_file.h"
#include "speckle_keys.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

using config::Kind;

config::Schema render_schema() {
  config::Schema s;
  s.required("simulation", Kind::string, "SPH result file (grainflow simulate)");
  add_image_output_keys(s, "render/frame_%04d.png", "render/truth.h5");

  auto& w = s.integer("camera.width", 512, "Image width", "px");
  w.min = 16;
  w.max = 16384;
  auto& h = s.integer("camera.height", 384, "Image height", "px");
  h.min = 16;
  h.max = 16384;
  auto& depth = s.integer("camera.bit_depth", 8, "Bits per pixel (8 or 16)");
  depth.min = 8;
  depth.max = 16;
  auto& fps = s.real("camera.fps", 1000.0, "Frame rate", "1/s");
  fps.min = 0;
  fps.min_exclusive = true;
  fps.cli_alias = "--fps";
  auto& scale = s.real("camera.scale", 0.1, "Object size of one pixel", "mm/px");
  scale.min = 0;
  scale.min_exclusive = true;
  scale.cli_alias = "--scale";
  for (const char* axis : {"x", "y"}) {
    auto& one = s.optional(std::string("camera.scale_") + axis, Kind::real,
                           std::string("Object size of one pixel along the simulation's ") + axis +
                               " axis (default: camera.scale)",
                           "mm/px");
    one.min = 0;
    one.min_exclusive = true;
  }
  auto& origin = s.optional("camera.origin", Kind::real_list,
                            "Pixel (x, y) where the simulation origin appears (default: the "
                            "bottom-left corner of the image)",
                            "px");
  origin.list_size = 2;
  s.choice("camera.y_axis", "up", {"up", "down"}, "Direction of the simulation's y in the image");
  s.real("camera.rotation", 0.0, "Simulation axes rotated on screen, counter-clockwise", "deg");
  add_camera_noise_keys(s, 0.01);

  add_speckle_keys(s);

  s.optional("time.start", Kind::real,
             "Simulation time of the first frame (default: the "
             "first snapshot)",
             "s");
  auto& frames = s.integer("time.frames", 10, "Number of frames");
  frames.min = 2;
  frames.max = 1000000;
  frames.cli_alias = "-n,--frames";

  s.optional("sph.section", Kind::string,
             "A 3-D run seen through a glass wall: z=position,half_thickness, the particles "
             "within half_thickness of the plane z = position (e.g. z=0.0025,0.0025)",
             "m");
  s.boolean("walls.draw", true, "Draw the walls as the camera sees them");
  auto& thickness = s.real("walls.thickness", 3.0, "Drawn wall thickness", "px");
  thickness.min = 1;
  thickness.max = 100;
  auto& level = s.real("walls.level", 0.02, "Grey level of the walls (0..1)");
  level.min = 0;
  level.max = 1;
  return s;
}

void run_render(const config::Config& c) {
  compare::RenderParams p;
  p.camera.width = static_cast<int>(c.integer("camera.width"));
  p.camera.height = static_cast<int>(c.integer("camera.height"));
  p.camera.bit_depth = static_cast<int>(c.integer("camera.bit_depth"));
  if (p.camera.bit_depth != 8 && p.camera.bit_depth != 16)
    c.fail("camera.bit_depth", "must be 8 or 16");
  read_camera_noise(c, p.camera);
  p.fps = c.real("camera.fps");
  set_scale(p.alignment, c.real("camera.scale") * 1e-3);
  if (c.has("camera.scale_x"))
    p.alignment.scale_x = c.real("camera.scale_x") * 1e-3;
  if (c.has("camera.scale_y"))
    p.alignment.scale_y = c.real("camera.scale_y") * 1e-3;
  if (c.has("camera.origin")) {
    p.alignment.origin_x = c.reals("camera.origin")[0];
    p.alignment.origin_y = c.reals("camera.origin")[1];
  } else {
    p.alignment.origin_x = 0;
    p.alignment.origin_y = p.camera.height - 1;
  }
  p.alignment.y_up = c.string("camera.y_axis") == "up";
  p.alignment.rotation_deg = c.real("camera.rotation");
  p.speckle = speckle_params(c);
  p.images = image_output_params(c, p.fps);
  p.truth_path = truth_output(c);
  // The configuration is checked in full before the simulation is read.
  compare::SimulationSeries sim =
      c.has("sph.section")
          ? compare::open_simulation(c.string("simulation"),
                                     compare::parse_section(c.string("sph.section")))
          : compare::open_simulation(c.string("simulation"));
  p.start_time = c.has("time.start") ? c.real("time.start") : sim.times.front();
  p.frames = static_cast<int>(c.integer("time.frames"));
  if (!c.boolean("walls.draw"))
    sim.walls = nullptr;
  p.wall_thickness = c.real("walls.thickness");
  p.wall_level = c.real("walls.level");
  RunFiles files(c);
  files.input("simulation", c.string("simulation"));
  add_image_outputs(files, p.images, p.frames, p.truth_path, false);
  files.check();
  const OutputLock lock(p.truth_path);
  const auto summary = compare::render_series(sim, p, c.to_toml());
  std::cout << "wrote " << summary.images << " (" << p.camera.width << "x" << p.camera.height
            << ", " << summary.speckles << " speckles on the material)\n"
            << "wrote " << summary.truth.string() << " (true displacement between frames)\n";
}

}  // namespace

Subcommand make_render_command() {
  Subcommand command;
  command.name = "render";
  command.summary = "Render an SPH run as a speckle image series with known truth";
  command.description =
      "Speckles attached to the simulated material move and deform with it; walls are\n"
      "drawn where they are at each frame (the fill shoe moves). The truth file holds the\n"
      "true displacement between consecutive frames at every pixel. Correlate the images\n"
      "and compare the result with the same run to measure the DIC engine's own error.\n"
      "  grainflow render sim.h5 --fps 2000 --scale 0.1 -n 20 -o frames/f_%04d.png";
  command.positional_key = "simulation";
  command.schema = render_schema;
  command.run = run_render;
  return command;
}

}  // namespace grainflow::tools
