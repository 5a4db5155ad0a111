#pragma once
// Configuration keys shared by the subcommands that render speckle images (`synth` and
// `render`): the speckle pattern, the camera's noise and blur, and the image output.

#include <string>

#include "grainflow/common/config.h"
#include "grainflow/dic/image_output.h"
#include "grainflow/dic/speckle_pattern.h"
#include "grainflow/dic/synth.h"
#include "run_files.h"

namespace grainflow::tools {

// speckle.density, radius_min/max, intensity_min/max, background, seed.
void add_speckle_keys(config::Schema& schema);
// ConfigError naming the key for a max below its min.
dic::SpeckleParams speckle_params(const config::Config& config);

// camera.noise, camera.full_well, camera.blur, camera.noise_seed.
void add_camera_noise_keys(config::Schema& schema, double default_noise);
void read_camera_noise(const config::Config& config, dic::CameraParams& camera);

// output.images (-o), output.format, output.truth (--truth).
void add_image_output_keys(config::Schema& schema, const std::string& images,
                           const std::string& truth);
// The image output, checked (format and printf pattern) with the key named on error.
dic::ImageOutputParams image_output_params(const config::Config& config, double fps);
// output.truth, or, where only output.images was given, truth.h5 in the images' folder.
std::filesystem::path truth_output(const config::Config& c);

// Registers the `frames` images and the truth file (with its XDMF sidecar, where one is
// written) as outputs of `files`.
void add_image_outputs(RunFiles& files, const dic::ImageOutputParams& images, int frames,
                       const std::filesystem::path& truth, bool truth_sidecar);

}  // namespace grainflow::tools
