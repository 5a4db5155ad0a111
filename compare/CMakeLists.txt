# grainflow_compare: where DIC and SPH meet — alignment, resampling of particles onto the
# DIC grid, filtering as the DIC measured, metrics and maps; the readers of other tools'
# measurements and simulations.
add_library(grainflow_compare
  src/alignment.cpp
  src/comparison.cpp
  src/external_measurement.cpp
  src/external_simulation.cpp
  src/matio_reader.cpp
  src/measurement.cpp
  src/measurement_filter.cpp
  src/metrics.cpp
  src/ncorr_mat.cpp
  src/pivlab_mat.cpp
  src/render.cpp
  src/render_series.cpp
  src/resample.cpp
  src/series_plot.cpp
  src/simulation_file.cpp
  src/snapshot_plot.cpp
  src/text_table.cpp
  src/vtk_xml.cpp
)
add_library(grainflow::compare ALIAS grainflow_compare)
target_include_directories(grainflow_compare PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(grainflow_compare
  PUBLIC grainflow::dic grainflow::sph grainflow::common
  PRIVATE grainflow::openmp grainflow::warnings ZLIB::ZLIB)
if(TARGET PkgConfig::MATIO)
  target_link_libraries(grainflow_compare PRIVATE PkgConfig::MATIO)
  target_compile_definitions(grainflow_compare PRIVATE GRAINFLOW_HAVE_MATIO)
endif()
# Calibration needs NLopt's optimiser; without it the library is built without it.
if(NLopt_FOUND)
  target_sources(grainflow_compare PRIVATE src/calibrate.cpp)
  target_link_libraries(grainflow_compare PRIVATE NLopt::nlopt)
endif()
