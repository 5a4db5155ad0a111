// `grainflow synth`: a synthetic speckle image series with exactly known motion.

#include <iostream>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "grainflow/dic/synth_series.h"
#include "speckle_keys.h"
#include "subcommand.h"

namespace grainflow::tools {
namespace {

using config::Kind;

config::Schema synth_schema() {
  config::Schema s;
  add_image_output_keys(s, "synth/frame_%04d.png", "synth/truth.h5");
  s.boolean("output.truth_per_pixel", true,
            "Store the displacement of every reference pixel at every frame (large for long "
            "series)");
  s.optional("output.truth_points", Kind::real_list,
             "Points (x0, y0, x1, y1, ...) whose displacement is stored at every frame", "px");

  auto& w = s.integer("image.width", 512, "Image width", "px");
  w.min = 8;
  w.max = 16384;
  auto& h = s.integer("image.height", 512, "Image height", "px");
  h.min = 8;
  h.max = 16384;
  auto& frames = s.integer("image.frames", 2, "Number of frames, the reference included");
  frames.min = 1;
  frames.max = 1000000;
  frames.cli_alias = "-n,--frames";
  auto& depth = s.integer("image.bit_depth", 8, "Bits per pixel (8 or 16)");
  depth.min = 8;
  depth.max = 16;

  add_speckle_keys(s);

  s.choice("motion.type", "translation",
           {"translation", "rotation", "affine", "sinusoid", "shear_band"},
           "Displacement field, applied n times at frame n")
      .cli_alias = "--motion";
  s.real("motion.ux", 0.0, "Translation per frame, x", "px").cli_alias = "--ux";
  s.real("motion.uy", 0.0, "Translation per frame, y (down)", "px").cli_alias = "--uy";
  s.real("motion.angle", 0.0, "Rotation per frame, counter-clockwise on screen", "deg");
  s.optional("motion.centre_x", Kind::real,
             "Centre of rotation/affine/sinusoid phase (default: "
             "image centre)",
             "px");
  s.optional("motion.centre_y", Kind::real, "Centre, y (default: image centre)", "px");
  s.real("motion.dudx", 0.0, "Affine gradient per frame du/dx");
  s.real("motion.dudy", 0.0, "Affine gradient per frame du/dy");
  s.real("motion.dvdx", 0.0, "Affine gradient per frame dv/dx");
  s.real("motion.dvdy", 0.0, "Affine gradient per frame dv/dy");
  s.real("motion.amplitude", 0.0, "Sinusoid amplitude per frame", "px");
  auto& period = s.real("motion.period", 64.0, "Sinusoid period", "px");
  period.min = 0;
  period.min_exclusive = true;
  s.choice("motion.component", "x", {"x", "y"}, "Sinusoid: displaced component");
  s.choice("motion.along", "x", {"x", "y"}, "Sinusoid: axis it varies along");
  s.real("motion.plug_velocity", 0.0, "Shear band: plug displacement per frame (+y = down)", "px");
  auto& plug = s.real("motion.plug_width", 128.0, "Shear band: plug width", "px");
  plug.min = 0;
  auto& band = s.real("motion.band_width", 16.0, "Shear band: 10-90 % width of each band", "px");
  band.min = 0;
  band.min_exclusive = true;

  add_camera_noise_keys(s, 0.0);
  auto& contrast = s.real("camera.contrast", 1.0, "Gain on the [0,1] pattern");
  contrast.min = 0;
  contrast.min_exclusive = true;
  s.real("camera.offset", 0.0, "Offset after the gain, share of the range");
  auto& fps = s.real("camera.fps", 1000.0, "Frame rate", "1/s");
  fps.min = 0;
  fps.min_exclusive = true;
  auto& scale = s.real("camera.scale", 0.1, "Object size of one pixel", "mm/px");
  scale.min = 0;
  scale.min_exclusive = true;
  return s;
}

dic::SynthSeriesParams synth_params(const config::Config& c) {
  dic::SynthSeriesParams p;
  p.camera.width = static_cast<int>(c.integer("image.width"));
  p.camera.height = static_cast<int>(c.integer("image.height"));
  p.frames = static_cast<int>(c.integer("image.frames"));
  p.camera.bit_depth = static_cast<int>(c.integer("image.bit_depth"));
  if (p.camera.bit_depth != 8 && p.camera.bit_depth != 16)
    c.fail("image.bit_depth", "must be 8 or 16");

  p.speckle = speckle_params(c);

  auto& m = p.motion;
  m.type = dic::motion_type_from_name(c.string("motion.type"));
  m.ux = c.real("motion.ux");
  m.uy = c.real("motion.uy");
  m.angle_deg = c.real("motion.angle");
  m.centre_x = c.has("motion.centre_x") ? c.real("motion.centre_x") : 0.5 * (p.camera.width - 1);
  m.centre_y = c.has("motion.centre_y") ? c.real("motion.centre_y") : 0.5 * (p.camera.height - 1);
  m.dudx = c.real("motion.dudx");
  m.dudy = c.real("motion.dudy");
  m.dvdx = c.real("motion.dvdx");
  m.dvdy = c.real("motion.dvdy");
  m.amplitude = c.real("motion.amplitude");
  m.period = c.real("motion.period");
  m.component = c.string("motion.component")[0];
  m.along = c.string("motion.along")[0];
  m.plug_velocity = c.real("motion.plug_velocity");
  m.plug_width = c.real("motion.plug_width");
  m.band_width = c.real("motion.band_width");
  const double jacobian =
      dic::min_jacobian_over_image(dic::Motion(m), p.camera.width, p.camera.height, p.frames - 1);
  if (!(jacobian > 0.05)) {
    c.fail("motion.type",
           "the motion folds or crushes the material by the last frame "
           "(det(I + grad u) = " +
               std::to_string(jacobian) + "): use a smaller motion or fewer frames");
  }

  p.camera.contrast = c.real("camera.contrast");
  p.camera.offset = c.real("camera.offset");
  read_camera_noise(c, p.camera);
  p.fps = c.real("camera.fps");
  p.scale_m_per_px = c.real("camera.scale") * 1e-3;

  p.images = image_output_params(c, p.fps);
  p.truth_path = truth_output(c);
  p.truth_per_pixel = c.boolean("output.truth_per_pixel");
  if (c.has("output.truth_points")) {
    const auto& xy = c.reals("output.truth_points");
    if (xy.size() % 2 != 0)
      c.fail("output.truth_points", "needs pairs x, y");
    for (std::size_t i = 0; i + 1 < xy.size(); i += 2)
      p.truth_points.push_back({xy[i], xy[i + 1]});
  }
  return p;
}

void run_synth(const config::Config& config) {
  const dic::SynthSeriesParams params = synth_params(config);
  RunFiles files(config);
  add_image_outputs(files, params.images, params.frames, params.truth_path, params.truth_per_pixel);
  files.check();
  const OutputLock lock({params.truth_path, params.truth_per_pixel
                                                ? sidecar_path(params.truth_path, ".xmf")
                                                : std::filesystem::path()});
  const dic::SynthSummary summary = dic::write_synth_series(params, config.to_toml());
  std::cout << "wrote " << summary.images << " (" << params.camera.width << "x"
            << params.camera.height << ", " << params.camera.bit_depth << "-bit, "
            << dic::motion_type_name(params.motion.type) << ")\n"
            << "wrote " << summary.truth.string() << " (true displacement of "
            << (params.truth_per_pixel ? "every pixel" : "the requested points") << ", "
            << summary.frames << " frames)\n";
}

}  // namespace

Subcommand make_synth_command() {
  Subcommand command;
  command.name = "synth";
  command.summary = "Render a synthetic speckle image series with exactly known motion";
  command.description =
      "Gaussian speckles are evaluated analytically at the exact reference position of\n"
      "every pixel of every frame (no image resampling), so the true displacement written\n"
      "to the truth file is exact to machine precision. Frame n carries n times the\n"
      "per-frame motion. Example:\n"
      "  grainflow synth --motion translation --ux 0.3 -n 11 -o img/f_%03d.png --truth img/t.h5";
  command.schema = synth_schema;
  command.run = run_synth;
  return command;
}

}  // namespace grainflow::tools
