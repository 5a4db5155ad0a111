#include "speckle_keys.h"

#include <algorithm>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"

namespace grainflow::tools {

void add_speckle_keys(config::Schema& s) {
  auto& density = s.real("speckle.density", 0.5, "Share of the area covered by spots");
  density.min = 0;
  density.min_exclusive = true;
  density.max = 4;
  for (const char* key : {"speckle.radius_min", "speckle.radius_max"}) {
    const bool min = std::string(key).ends_with("min");
    auto& k = s.real(key, min ? 2.0 : 4.0,
                     min ? "Spot 1/e radius, smallest" : "Spot 1/e radius, largest", "px");
    k.min = 0.3;
    k.max = 100;
  }
  for (const char* key : {"speckle.intensity_min", "speckle.intensity_max"}) {
    const bool min = std::string(key).ends_with("min");
    auto& k =
        s.real(key, min ? 0.6 : 1.0,
               min ? "Spot peak contrast, lowest (0..1)" : "Spot peak contrast, highest (0..1)");
    k.min = 0;
    k.max = 1;
  }
  auto& background = s.real("speckle.background", 0.1, "Level between spots (0..1)");
  background.min = 0;
  background.max = 0.99;
  s.integer("speckle.seed", 1, "Random seed of the pattern").min = 0;
}

dic::SpeckleParams speckle_params(const config::Config& c) {
  dic::SpeckleParams p;
  p.density = c.real("speckle.density");
  p.radius_min = c.real("speckle.radius_min");
  p.radius_max = c.real("speckle.radius_max");
  if (p.radius_max < p.radius_min) {
    c.fail("speckle.radius_max", "must not be smaller than speckle.radius_min");
  }
  p.intensity_min = c.real("speckle.intensity_min");
  p.intensity_max = c.real("speckle.intensity_max");
  if (p.intensity_max < p.intensity_min) {
    c.fail("speckle.intensity_max", "must not be smaller than speckle.intensity_min");
  }
  p.background = c.real("speckle.background");
  p.seed = static_cast<std::uint64_t>(c.integer("speckle.seed"));
  return p;
}

void add_camera_noise_keys(config::Schema& s, double default_noise) {
  auto& noise =
      s.real("camera.noise", default_noise, "Gaussian read noise, share of the dynamic range");
  noise.min = 0;
  noise.max = 1;
  s.real("camera.full_well", 0.0, "Poisson shot noise: electrons at full scale (0: none)").min = 0;
  auto& blur = s.real("camera.blur", 0.0, "Gaussian blur of the optics (sigma)", "px");
  blur.min = 0;
  blur.max = 20;
  s.integer("camera.noise_seed", 7, "Random seed of the noise").min = 0;
}

void read_camera_noise(const config::Config& c, dic::CameraParams& camera) {
  camera.noise_sigma = c.real("camera.noise");
  camera.full_well = c.real("camera.full_well");
  camera.blur_sigma = c.real("camera.blur");
  camera.noise_seed = static_cast<std::uint64_t>(c.integer("camera.noise_seed"));
}

void add_image_output_keys(config::Schema& s, const std::string& images, const std::string& truth) {
  s.string("output.images", images,
           "Image output: a printf pattern (frame_%04d.png/.tif), a .tif file (multi-page) or "
           "a video (.avi lossless FFV1, .mp4 lossy)")
      .cli_alias = "-o,--images";
  s.choice("output.format", "auto", {"auto", "series", "multipage", "video"},
           "Image output format (auto: from the name)");
  s.string("output.truth", truth,
           "HDF5 truth file (not given: truth.h5 in the folder of output.images)")
      .cli_alias = "--truth";
}

std::filesystem::path truth_output(const config::Config& c) {
  const auto given = [&](std::string_view key) {
    const config::Origin& o = c.origin(key);
    return o.command_line || !o.file.empty();
  };
  // Beside the images it describes, not in the default's folder below the working
  // directory, when only the images were given a place.
  if (!given("output.truth") && given("output.images"))
    return std::filesystem::path(c.string("output.images")).parent_path() / "truth.h5";
  return c.string("output.truth");
}

dic::ImageOutputParams image_output_params(const config::Config& c, double fps) {
  dic::ImageOutputParams p;
  p.path = c.string("output.images");
  p.format = dic::image_format_from_name(c.string("output.format"));
  p.fps = std::min(fps, 60.0);  // a video to watch, not the camera's rate
  try {
    if (dic::resolve_image_format(p.path, p.format) == dic::ImageOutputParams::Format::series) {
      dic::format_frame_name(p.path, 0);
    }
  } catch (const ConfigError& error) {
    c.fail("output.images", error.what());
  }
  return p;
}

void add_image_outputs(RunFiles& files, const dic::ImageOutputParams& images, int frames,
                       const std::filesystem::path& truth, bool truth_sidecar) {
  if (dic::resolve_image_format(images.path, images.format) ==
      dic::ImageOutputParams::Format::series) {
    files.output_series("a frame of output.images", images.path, images.first_index, frames);
  } else {
    files.output("output.images", images.path);
  }
  files.output("output.truth", truth);
  if (truth_sidecar)
    files.output("the XDMF sidecar of output.truth", sidecar_path(truth, ".xmf"));
}

}  // namespace grainflow::tools
