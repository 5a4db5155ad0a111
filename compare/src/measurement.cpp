#include "grainflow/compare/measurement.h"

#include <memory>

#include "grainflow/common/error.h"
#include "grainflow/dic/result_reader.h"

namespace grainflow::compare {

MeasurementSeries open_dic_result(const std::filesystem::path& path) {
  auto dic = std::make_shared<const dic::DicResultReader>(path);
  if (dic->lagrangian()) {
    // Its facets move with the material; the comparison resamples SPH onto a fixed grid.
    throw InputError(path.string() +
                     ": a Lagrangian result; compare needs the Eulerian mode's fixed grid "
                     "(correlate --mode eulerian)");
  }
  // Velocities are compared in m/s: a run correlated without a frame rate or a scale
  // holds px or frames, which no simulation can be set against.
  const dic::PhysicalParams& physical = dic->physical();
  if (!physical.fps_known || !physical.scale_known) {
    const bool both = !physical.fps_known && !physical.scale_known;
    throw InputError(path.string() + ": correlated without " +
                     (both                  ? std::string("a frame rate or a scale")
                      : !physical.fps_known ? "a frame rate"
                                            : "a scale") +
                     " (velocities in " + dic::velocity_unit(physical) +
                     "); compare needs m/s: rerun correlate with " +
                     (both                  ? "camera.fps and camera.scale (--fps, --scale)"
                      : !physical.fps_known ? "camera.fps (--fps)"
                                            : "camera.scale (--scale)"));
  }
  if (dic->pairs() == 0)
    throw InputError(path.string() + ": the DIC result holds no pairs");

  MeasurementSeries m;
  m.name = path.string();
  for (int ix = 0; ix < dic->nx(); ++ix)
    m.layout.centre_x.push_back(dic->x()[static_cast<std::size_t>(ix)]);
  for (int iy = 0; iy < dic->ny(); ++iy)
    m.layout.centre_y.push_back(dic->y()[static_cast<std::size_t>(iy) * dic->nx()]);
  m.layout.facet_width = dic->facet_width();
  m.layout.facet_height = dic->facet_height();
  m.integration_k = dic->integration_k();
  m.physical = physical;
  m.times = dic->time();
  // A run correlated from frames in memory (Python) names no images: maps on grey.
  if (!dic->images().empty())
    m.images = dic->series();
  m.frame_a = dic->frame_a();
  m.load = [dic](std::size_t pair) {
    MeasuredStage stage;
    stage.vx = dic->field("vx", pair);
    stage.vy = dic->field("vy", pair);
    const auto status = dic->status(pair);
    if (dic->has_field("sigma_vx") && dic->has_field("sigma_vy")) {
      stage.sigma_vx = dic->field("sigma_vx", pair);
      stage.sigma_vy = dic->field("sigma_vy", pair);
    }
    stage.usable.resize(status.size());
    for (std::size_t i = 0; i < status.size(); ++i) {
      const bool usable = status[i] == dic::FacetStatus::valid ||
                          status[i] == dic::FacetStatus::replaced ||
                          status[i] == dic::FacetStatus::recovered;
      stage.usable[i] = usable;
      if (!usable)
        stage.vx[i] = stage.vy[i] = 0;
      else if (dic->physical().y_up)
        stage.vy[i] = -stage.vy[i];  // to image axes
    }
    return stage;
  };
  return m;
}

}  // namespace grainflow::compare
