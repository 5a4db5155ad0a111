#include "grainflow/compare/render_series.h"

#include <sstream>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/interrupt.h"
#include "grainflow/common/progress.h"
#include "grainflow/common/xdmf.h"
#include "grainflow/compare/render.h"

namespace fs = std::filesystem;

namespace grainflow::compare {
namespace {
constexpr int render_format_version = 1;
}

RenderSummary render_series(const SimulationSeries& sim, const RenderParams& p,
                            const std::string& config_toml) {
  validate(p.alignment);
  if (sim.times.empty())
    throw InputError(sim.name + ": the simulation holds no snapshots");
  if (!(sim.smoothing_length > 0))
    throw InputError(sim.name + ": no smoothing length recorded");
  if (p.frames < 2)
    throw ConfigError("render needs at least 2 frames");
  const double end_time = p.start_time + (p.frames - 1) / p.fps;
  if (p.start_time < sim.times.front() - 1e-12 || end_time > sim.times.back() + 1e-12) {
    std::ostringstream message;
    message << "the frames span [" << p.start_time << ", " << end_time << "] s but " << sim.name
            << " holds [" << sim.times.front() << ", " << sim.times.back()
            << "] s: use fewer frames, a higher fps or another start time";
    throw InputError(message.str());
  }
  const int w = p.camera.width, h = p.camera.height;
  auto snapshot_at = [&](double t) {
    std::size_t k = 0;
    while (k + 2 < sim.times.size() && sim.times[k + 1] < t)
      ++k;
    const std::size_t k1 = std::min(k + 1, sim.times.size() - 1);
    if (k == k1)
      return interpolate_snapshots({sim.load(k)}, t);
    return interpolate_snapshots({sim.load(k), sim.load(k1)}, t);
  };

  ParticleSnapshot current = snapshot_at(p.start_time);
  const MaterialSpeckles speckles(current, p.speckle, p.alignment, sim.smoothing_length);

  dic::ImageSeriesWriter images(p.images);
  AtomicOutput truth_out(p.truth_path);
  try {
    h5::File truth(truth_out.temp_path(), h5::File::Mode::create);
    truth.write_header("render_truth", render_format_version, config_toml);
    const hid_t root = truth.id();
    h5::write_attribute(root, "fps", p.fps);
    h5::write_attribute(root, "scale", mean_scale(p.alignment));
    if (!is_similarity(p.alignment)) {
      h5::write_attribute(root, "scale_x", p.alignment.scale_x);
      h5::write_attribute(root, "scale_y", p.alignment.scale_y);
    }
    h5::write_attribute(root, "origin",
                        std::vector<double>{p.alignment.origin_x, p.alignment.origin_y});
    h5::write_attribute(root, "y_axis", std::string(p.alignment.y_up ? "up" : "down"));
    h5::write_attribute(root, "rotation", p.alignment.rotation_deg);
    h5::write_attribute(root, "start_time", p.start_time);
    h5::write_attribute(root, "width", static_cast<std::int64_t>(w));
    h5::write_attribute(root, "height", static_cast<std::int64_t>(h));
    h5::write_attribute(root, "simulation", sim.name);
    h5::write_attribute(root, "images", p.images.path);
    const std::vector<hsize_t> dims{static_cast<hsize_t>(h), static_cast<hsize_t>(w)};
    h5::Stack<float> u_stack(root, "/truth/u", dims,
                             {"px", "displacement from frame n to n+1 of the pixel of frame n, x"},
                             true);
    h5::Stack<float> v_stack(
        root, "/truth/v", dims,
        {"px", "displacement from frame n to n+1 of the pixel of frame n, y (down)"}, true);
    h5::Stack<std::uint8_t> covered_stack(root, "/truth/covered", dims,
                                          {"-", "1 where material surrounds the pixel in frame n"},
                                          true);
    h5::Stack<double> time_stack(root, "/frames/time", {}, {"s", "simulation time of the frame"});

    Progress progress("render", p.frames, "frames");
    for (int n = 0; n < p.frames; ++n) {
      if (interrupt_requested())
        throw Interrupted("interrupted: the render was not completed");
      const double t = p.start_time + n / p.fps;
      cv::Mat ideal = dic::render_spots(speckles.spots_at(current), speckles.background(), w, h);
      if (sim.walls)
        draw_walls(ideal, sim.walls(t), p.alignment, p.wall_thickness, p.wall_level);
      images.write(dic::apply_camera(ideal, n, p.camera));
      if (n + 1 < p.frames) {
        ParticleSnapshot next = snapshot_at(t + 1 / p.fps);
        const PixelDisplacement d =
            true_displacement(current, next, p.alignment, sim.smoothing_length, w, h);
        u_stack.append(d.u.ptr<float>());
        v_stack.append(d.v.ptr<float>());
        covered_stack.append(d.covered.ptr<std::uint8_t>());
        current = std::move(next);
      }
      time_stack.append(&t);
      progress.advance();
    }
    truth.close();  // before the images are final: a truth file that fails takes them back
    images.finish();
  } catch (const Error& error) {
    truth_out.rethrow_named(error);
  }
  truth_out.commit();

  RenderSummary summary;
  summary.images = images.describe();
  summary.truth = p.truth_path;
  summary.frames = p.frames;
  summary.speckles = speckles.size();
  return summary;
}

}  // namespace grainflow::compare
