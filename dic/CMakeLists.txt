# grainflow_dic: the digital speckle photography engine, and the synthetic speckle
# series with known truth that its tests and benchmarks run on.
add_library(grainflow_dic
  src/bspline.cpp
  src/camera_file.cpp
  src/correlator.cpp
  src/refined_facet.cpp
  src/eulerian.cpp
  src/facet_grid.cpp
  src/fft_correlator.cpp
  src/field.cpp
  src/icgn.cpp
  src/image_output.cpp
  src/image_header.cpp
  src/file_series.cpp
  src/image_series.cpp
  src/integration_matrix.cpp
  src/lagrangian.cpp
  src/motion.cpp
  src/plot.cpp
  src/mat_file.cpp
  src/result_export.cpp
  src/result_file.cpp
  src/result_layout.cpp
  src/result_reader.cpp
  src/speckle_pattern.cpp
  src/strain.cpp
  src/subpixel.cpp
  src/synth.cpp
  src/synth_series.cpp
  src/tracking_file.cpp
  src/uncertainty.cpp
  src/validation.cpp
  src/vector_figure.cpp
)
add_library(grainflow::dic ALIAS grainflow_dic)
target_include_directories(grainflow_dic PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(grainflow_dic
  PUBLIC grainflow::common grainflow::opencv Eigen3::Eigen
  PRIVATE grainflow::fftw grainflow::openmp grainflow::warnings tomlplusplus::tomlplusplus)
if(TARGET PkgConfig::CAIRO)
  target_link_libraries(grainflow_dic PRIVATE PkgConfig::CAIRO)
  target_compile_definitions(grainflow_dic PRIVATE GRAINFLOW_HAVE_CAIRO)
endif()
