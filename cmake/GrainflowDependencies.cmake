# Every dependency comes from a Debian 12 package (scripts/install-deps.sh installs them).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
# zlib: compressed VTK XML data of other solvers' snapshots (compare/src/vtk_xml.cpp).
find_package(ZLIB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
# cairo: figures as SVG and PDF (dic/vector_figure.h). Optional: without it (or with
# -DGRAINFLOW_CAIRO=OFF) `plot` and `compare --maps` write PNG only and refuse .svg/.pdf
# before any work, naming this option.
option(GRAINFLOW_CAIRO "SVG and PDF figures through cairo, where it is installed" ON)
if(GRAINFLOW_CAIRO)
  pkg_check_modules(CAIRO IMPORTED_TARGET cairo)
endif()
if(CAIRO_FOUND)
  message(STATUS "grainflow: cairo ${CAIRO_VERSION}: plot and compare write SVG and PDF figures")
elseif(NOT GRAINFLOW_CAIRO)
  message(STATUS "grainflow: cairo off (GRAINFLOW_CAIRO=OFF): plot and compare write PNG only")
else()
  message(STATUS "grainflow: cairo not found (Debian: libcairo2-dev): plot and compare write PNG only")
endif()
# libmatio: PIVlab's MAT-file exports as measurements for `compare`
# (compare/src/pivlab_mat.cpp). Optional: without it (or with -DGRAINFLOW_MATIO=OFF)
# `compare` refuses a .mat file, saying why.
option(GRAINFLOW_MATIO "PIVlab MAT files for compare through libmatio, where it is installed" ON)
if(GRAINFLOW_MATIO)
  pkg_check_modules(MATIO IMPORTED_TARGET matio)
endif()
if(MATIO_FOUND)
  message(STATUS "grainflow: libmatio ${MATIO_VERSION}: compare reads PIVlab MAT files")
elseif(NOT GRAINFLOW_MATIO)
  message(STATUS "grainflow: libmatio off (GRAINFLOW_MATIO=OFF): compare reads no MAT files")
else()
  message(STATUS "grainflow: libmatio not found (Debian: libmatio-dev): compare reads no MAT files")
endif()

# FFTW's threading libraries have no pkg-config file of their own.
find_library(FFTW3F_THREADS_LIBRARY NAMES fftw3f_threads REQUIRED)
find_library(FFTW3_THREADS_LIBRARY NAMES fftw3_threads REQUIRED)
add_library(grainflow_fftw INTERFACE)
add_library(grainflow::fftw ALIAS grainflow_fftw)
target_link_libraries(grainflow_fftw INTERFACE
  PkgConfig::FFTW3F PkgConfig::FFTW3 ${FFTW3F_THREADS_LIBRARY} ${FFTW3_THREADS_LIBRARY})

add_library(grainflow_hdf5 INTERFACE)
add_library(grainflow::hdf5 ALIAS grainflow_hdf5)
target_include_directories(grainflow_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(grainflow_hdf5 INTERFACE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
target_compile_definitions(grainflow_hdf5 INTERFACE ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})

add_library(grainflow_opencv INTERFACE)
add_library(grainflow::opencv ALIAS grainflow_opencv)
target_include_directories(grainflow_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(grainflow_opencv INTERFACE opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)

if(GRAINFLOW_OPENMP)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
endif()
add_library(grainflow_openmp INTERFACE)
add_library(grainflow::openmp ALIAS grainflow_openmp)
if(GRAINFLOW_OPENMP)
  target_link_libraries(grainflow_openmp INTERFACE OpenMP::OpenMP_CXX)
endif()

# NLopt: the bounded optimiser of `grainflow calibrate` (compare/calibrate.h). Optional:
# without it (or with -DGRAINFLOW_NLOPT=OFF) the program is built without that subcommand.
option(GRAINFLOW_NLOPT "grainflow calibrate through NLopt, where it is installed" ON)
if(GRAINFLOW_NLOPT)
  find_package(NLopt CONFIG QUIET)
endif()
if(NLopt_FOUND)
  message(STATUS "grainflow: NLopt ${NLopt_VERSION}: grainflow calibrate is built")
else()
  message(STATUS "grainflow: NLopt not found (Debian: libnlopt-dev): grainflow calibrate is not built")
endif()
