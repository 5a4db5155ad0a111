#include "grainflow/compare/measurement.h"

#include <cmath>
#include <limits>
#include <memory>

#include "grainflow/common/error.h"
#include "grainflow/common/log.h"
#include "grainflow/dic/result_reader.h"
#include "grainflow/dic/uncertainty.h"

namespace grainflow::compare {
namespace {

bool usable_status(dic::FacetStatus s) {
  return s == dic::FacetStatus::valid || s == dic::FacetStatus::replaced ||
         s == dic::FacetStatus::recovered;
}

// Stage k (> 0) of a tracking result as the velocity between stages k-1 and k, at the
// facets' mid-positions (measurement.h).
MeasuredStage load_tracking_stage(const dic::DicResultReader& dic, std::size_t k) {
  const std::size_t n = dic.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MeasuredStage stage;
  stage.vx = dic.field("vx", k);
  stage.vy = dic.field("vy", k);
  const auto status = dic.status(k);
  const auto x0 = dic.field_as_stored("x", k - 1), y0 = dic.field_as_stored("y", k - 1);
  const auto x1 = dic.field_as_stored("x", k), y1 = dic.field_as_stored("y", k);
  stage.usable.assign(n, 0);
  stage.facets.x.assign(n, nan);
  stage.facets.y.assign(n, nan);
  for (std::size_t i = 0; i < n; ++i) {
    const bool usable =
        usable_status(status[i]) && std::isfinite(stage.vx[i]) && std::isfinite(stage.vy[i]);
    if (std::isfinite(x0[i]) && std::isfinite(x1[i]) && std::isfinite(y0[i]) &&
        std::isfinite(y1[i])) {
      stage.facets.x[i] = 0.5 * (x0[i] + x1[i]);
      stage.facets.y[i] = 0.5 * (y0[i] + y1[i]);
    }
    stage.usable[i] = usable && std::isfinite(stage.facets.x[i]);
    if (!stage.usable[i])
      stage.vx[i] = stage.vy[i] = 0;
    else if (dic.physical().y_up)
      stage.vy[i] = -stage.vy[i];  // to image axes
  }
  if (dic.has_field("fxx")) {
    std::vector<double>* f[] = {&stage.facets.fxx, &stage.facets.fxy, &stage.facets.fyx,
                                &stage.facets.fyy};
    const char* names[] = {"fxx", "fxy", "fyx", "fyy"};
    for (int c = 0; c < 4; ++c) {
      const auto a = dic.field(names[c], k - 1), b = dic.field(names[c], k);
      f[c]->resize(n);
      for (std::size_t i = 0; i < n; ++i)
        (*f[c])[i] = std::isfinite(a[i]) ? 0.5 * (a[i] + b[i]) : b[i];
    }
  }
  if (dic.has_field("sigma_vx") && dic.has_field("sigma_vy")) {
    // Written by the tracker (tracking files of format 3).
    stage.sigma_vx = dic.field("sigma_vx", k);
    stage.sigma_vy = dic.field("sigma_vy", k);
    for (std::size_t i = 0; i < n; ++i) {
      if (!stage.usable[i])
        stage.sigma_vx[i] = stage.sigma_vy[i] = nan;
    }
  } else if (dic.has_field("sigma_u_reference") && dic.has_field("sigma_v_reference") &&
             dic.has_field("reference_stage")) {
    // An older file: the same rule from the stored per-reference uncertainties, where the
    // reference stages tell whether the two positions were measured on one reference.
    const auto su1 = dic.field("sigma_u_reference", k), sv1 = dic.field("sigma_v_reference", k);
    const auto su0 = dic.field("sigma_u_reference", k - 1),
               sv0 = dic.field("sigma_v_reference", k - 1);
    const auto reference0 = dic.field("reference_stage", k - 1);
    const double previous = static_cast<double>(dic.frame_b()[k - 1]);
    const double to_velocity = dic.physical().metres_per_px / std::abs(dic.dt()[k]);
    stage.sigma_vx.assign(n, nan);
    stage.sigma_vy.assign(n, nan);
    for (std::size_t i = 0; i < n; ++i) {
      if (!stage.usable[i])
        continue;
      const bool same_reference = reference0[i] != previous;
      stage.sigma_vx[i] =
          dic::tracked_velocity_uncertainty(su1[i], su0[i], same_reference, to_velocity);
      stage.sigma_vy[i] =
          dic::tracked_velocity_uncertainty(sv1[i], sv0[i], same_reference, to_velocity);
    }
  }
  return stage;
}

}  // namespace

MeasurementSeries open_dic_result(const std::filesystem::path& path) {
  auto dic = std::make_shared<const dic::DicResultReader>(path);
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
  if (dic->lagrangian() && dic->pairs() < 2)
    throw InputError(path.string() +
                     ": the Lagrangian result holds only its reference stage (no velocity)");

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
  // A run correlated from frames in memory (Python) names no images: maps on grey.
  if (!dic->images().empty())
    m.images = dic->series();
  if (dic->lagrangian()) {
    if (!dic->generations().empty())
      log::warn(path.string(), ": its ", dic->generations().size(),
                " seeded generations are not compared (only the facets of stage 0)");
    m.moving = true;
    for (std::size_t k = 1; k < dic->pairs(); ++k) {
      m.times.push_back(0.5 * (dic->time()[k - 1] + dic->time()[k]));
      m.frame_a.push_back(dic->frame_a()[k]);
      m.file_stages.push_back(static_cast<std::int64_t>(k));
    }
    m.load = [dic](std::size_t stage) { return load_tracking_stage(*dic, stage + 1); };
    return m;
  }
  m.times = dic->time();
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
      const bool usable = usable_status(status[i]);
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
