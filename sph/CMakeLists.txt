# grainflow_sph: smoothed particle hydrodynamics for granular flow (2-D plane strain and axisymmetry, 3-D).
add_library(grainflow_sph
  src/cell_list.cpp
  src/drucker_prager.cpp
  src/gas.cpp
  src/krieg.cpp
  src/mesh.cpp
  src/material.cpp
  src/particles.cpp
  src/run.cpp
  src/scenario.cpp
  src/solver.cpp
  src/solver3d.cpp
  src/solver_core.cpp
  src/verlet.cpp
  src/wall_stage.cpp
  src/walls.cpp
  src/walls3d.cpp
)
add_library(grainflow::sph ALIAS grainflow_sph)
target_include_directories(grainflow_sph PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(grainflow_sph
  PUBLIC Eigen3::Eigen grainflow::common grainflow::options
  PRIVATE grainflow::warnings grainflow::openmp)
# sqrt without errno, and selects that may evaluate both sides (the results are the
# same: no code here reads floating-point exception flags), let the neighbour loops
# (kernel_terms) run in vector registers.
target_compile_options(grainflow_sph PRIVATE -fno-math-errno -fno-trapping-math)
# The pair sums pass 256-bit vectors between functions of solver.cpp's anonymous
# namespace; GCC's note that their ABI depends on AVX concerns exported functions only.
target_compile_options(grainflow_sph PRIVATE -Wno-psabi)
