#include "grainflow/dic/synth_series.h"

#include <algorithm>
#include <limits>

#include "grainflow/common/atomic_file.h"
#include "grainflow/common/error.h"
#include "grainflow/common/h5.h"
#include "grainflow/common/progress.h"
#include "grainflow/common/xdmf.h"

namespace fs = std::filesystem;

namespace grainflow::dic {
namespace {
// 2: /xdmf (the pixel grid in metres, interleaved; per-frame copies of the truth for
// XDMF) instead of /xdmf/zeros.
constexpr int truth_format_version = 2;
}

double min_jacobian_over_image(const Motion& motion, int width, int height, double frame) {
  double smallest = std::numeric_limits<double>::infinity();
  // A 2-px lattice resolves every field of the synth models (the narrowest feature is a
  // shear band a few pixels wide).
  for (int y = 0; y < height; y += 2) {
    for (int x = 0; x < width; x += 2) {
      const auto g = motion.gradient(x, y, frame);
      smallest = std::min(smallest, (1 + g[0]) * (1 + g[3]) - g[1] * g[2]);
    }
  }
  return smallest;
}

SynthSummary write_synth_series(const SynthSeriesParams& p, const std::string& config_toml) {
  const int w = p.camera.width, h = p.camera.height;
  const Motion motion(p.motion);
  SpeckleParams speckle = p.speckle;
  speckle.width = w;
  speckle.height = h;
  const SpecklePattern pattern(speckle);

  ImageSeriesWriter images(p.images);
  AtomicOutput truth_out(p.truth_path);
  Progress progress("synth", p.frames, "frames");
  try {
    h5::File truth(truth_out.temp_path(), h5::File::Mode::create);
    truth.write_header("synth_truth", truth_format_version, config_toml);
    h5::write_attribute(truth.id(), "fps", p.fps);
    h5::write_attribute(truth.id(), "scale", p.scale_m_per_px);
    h5::write_attribute(truth.id(), "width", static_cast<std::int64_t>(w));
    h5::write_attribute(truth.id(), "height", static_cast<std::int64_t>(h));
    h5::write_attribute(truth.id(), "frames", static_cast<std::int64_t>(p.frames));
    h5::write_attribute(truth.id(), "motion_type", motion_type_name(p.motion.type));
    h5::write_attribute(truth.id(), "images", p.images.path);

    const std::vector<hsize_t> image_dims{static_cast<hsize_t>(h), static_cast<hsize_t>(w)};
    std::optional<h5::Stack<float>> u_stack, v_stack;
    if (p.truth_per_pixel) {
      std::vector<float> gx(static_cast<std::size_t>(w) * h), gy(gx.size());
      std::vector<double> xy(2 * gx.size());
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * w + x;
          gx[i] = static_cast<float>(x);
          gy[i] = static_cast<float>(y);
          xy[2 * i] = x * p.scale_m_per_px;
          xy[2 * i + 1] = y * p.scale_m_per_px;
        }
      }
      h5::write_dataset(truth.id(), "/grid/x", gx.data(), image_dims,
                        {"px", "reference pixel column"}, true);
      h5::write_dataset(truth.id(), "/grid/y", gy.data(), image_dims, {"px", "reference pixel row"},
                        true);
      h5::write_dataset(truth.id(), "/xdmf/xy", xy.data(), {image_dims[0], image_dims[1], 2},
                        {"m", "pixel (x, y) times the scale, y down: the XDMF geometry"}, true);
      u_stack.emplace(truth.id(), "/truth/u", image_dims,
                      h5::Meta{"px", "horizontal displacement of the reference pixel"}, true);
      v_stack.emplace(truth.id(), "/truth/v", image_dims,
                      h5::Meta{"px", "vertical displacement of the reference pixel"}, true);
    }
    const hsize_t n_points = p.truth_points.size();
    std::optional<h5::Stack<double>> pu_stack, pv_stack;
    if (n_points > 0) {
      std::vector<double> xy;
      for (const auto& point : p.truth_points)
        xy.insert(xy.end(), point.begin(), point.end());
      h5::write_dataset(truth.id(), "/points/xy", xy.data(), {n_points, 2},
                        {"px", "reference position of each point (x, y)"});
      pu_stack.emplace(truth.id(), "/points/u", std::vector<hsize_t>{n_points},
                       h5::Meta{"px", "horizontal displacement of each point"});
      pv_stack.emplace(truth.id(), "/points/v", std::vector<hsize_t>{n_points},
                       h5::Meta{"px", "vertical displacement of each point"});
    }
    h5::Stack<double> time_stack(truth.id(), "/frames/time", {}, {"s", "time of the frame"});

    std::vector<float> u(static_cast<std::size_t>(w) * h), v(u.size());
    std::vector<double> pu(n_points), pv(n_points);
    for (int n = 0; n < p.frames; ++n) {
      images.write(render_frame(pattern, motion, n, p.camera));
      if (p.truth_per_pixel) {
#pragma omp parallel for schedule(static)
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) {
            const auto d = motion.displacement(x, y, n);
            u[static_cast<std::size_t>(y) * w + x] = static_cast<float>(d[0]);
            v[static_cast<std::size_t>(y) * w + x] = static_cast<float>(d[1]);
          }
        }
        u_stack->append(u.data());
        v_stack->append(v.data());
        // ParaView's XDMF readers do not read hyperslabs alike: whole datasets per frame.
        char group[32];
        std::snprintf(group, sizeof group, "/xdmf/%06d/", n);
        h5::write_dataset(truth.id(), group + std::string("u"), u.data(), image_dims,
                          {"px", "horizontal displacement of the reference pixel"}, true);
        h5::write_dataset(truth.id(), group + std::string("v"), v.data(), image_dims,
                          {"px", "vertical displacement of the reference pixel"}, true);
      }
      for (hsize_t i = 0; i < n_points; ++i) {
        const auto d = motion.displacement(p.truth_points[i][0], p.truth_points[i][1], n);
        pu[i] = d[0];
        pv[i] = d[1];
      }
      if (n_points > 0) {
        pu_stack->append(pu.data());
        pv_stack->append(pv.data());
      }
      const double t = n / p.fps;
      time_stack.append(&t);
      progress.advance();
    }
    truth.close();  // before the images are final: a truth file that fails takes them back
    images.finish();
  } catch (const Error& error) {
    truth_out.rethrow_named(error);
  }
  truth_out.commit();

  if (p.truth_per_pixel && !is_device_or_pipe(p.truth_path)) {
    std::vector<xdmf::Grid> grids;
    const std::vector<unsigned long long> dims{static_cast<unsigned long long>(h),
                                               static_cast<unsigned long long>(w)};
    for (int n = 0; n < p.frames; ++n) {
      xdmf::Grid grid;
      grid.time = n / p.fps;
      grid.nx = static_cast<unsigned long long>(w);
      grid.ny = static_cast<unsigned long long>(h);
      grid.geometry = {"/xdmf/xy", {dims[0], dims[1], 2}, "Float", 8};
      // The truth's components as scalars [px]: a vector would need an interleaved copy
      // of the largest datasets in the file.
      char group[32];
      std::snprintf(group, sizeof group, "/xdmf/%06d/", n);
      for (const char* name : {"u", "v"}) {
        grid.attributes.push_back({name,
                                   xdmf::Attribute::Type::scalar,
                                   xdmf::Attribute::Center::node,
                                   {group + std::string(name), dims}});
      }
      grids.push_back(std::move(grid));
    }
    fs::path xmf = p.truth_path;
    xmf.replace_extension(".xmf");
    xdmf::write_time_series(xmf, p.truth_path.filename().string(), grids);
  }

  SynthSummary summary;
  summary.images = images.describe();
  summary.truth = p.truth_path;
  summary.frames = p.frames;
  summary.seconds = progress.elapsed_seconds();
  return summary;
}

}  // namespace grainflow::dic
