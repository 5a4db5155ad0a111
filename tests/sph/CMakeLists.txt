# Tests of grainflow_sph. Solver tests run coarse resolutions (dx 1–5 mm, a few hundred
# to a few thousand particles) with the stiffness scaled by 0.01 (0.002 for the silo),
# so the whole suite stays within a few minutes on two cores.
foreach(name kernel_test cell_list_test verlet_test wall_stage_test drucker_prager_test krieg_test
             scenario_test gas_test)
  grainflow_add_test(NAME sph_${name} SOURCES ${name}.cpp LIBS grainflow::sph
                     LABELS unit TIMEOUT 60)
endforeach()

foreach(name elastic_wave_test hydrostatic_test column_collapse_test silo_test
             die_filling_test run_test continuity_test geostatic_test free_grain_test
             sliding_block_test axisymmetric_test)
  grainflow_add_test(NAME sph_${name} SOURCES ${name}.cpp LIBS grainflow::sph
                     LABELS integration TIMEOUT 240)
endforeach()

# One thread per test so that a parallel ctest does not oversubscribe the cores; the
# determinism test runs 1, 2 and 3 threads itself.
# Paper A's shoe-speed trend at dx 1 mm: three passes, about two minutes on one core.
grainflow_add_test(NAME sph_die_filling_trend_test SOURCES die_filling_trend_test.cpp
                   LIBS grainflow::sph LABELS integration TIMEOUT 600)

foreach(name kernel_test cell_list_test verlet_test wall_stage_test drucker_prager_test krieg_test
             scenario_test gas_test
             die_filling_trend_test elastic_wave_test hydrostatic_test column_collapse_test silo_test
             die_filling_test run_test continuity_test geostatic_test free_grain_test
             sliding_block_test axisymmetric_test)
  set_tests_properties(sph_${name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")
endforeach()

# About 120 s alone on one thread; the limit leaves room for a loaded machine.
grainflow_add_test(NAME sph_solver3d_test SOURCES solver3d_test.cpp
                   LIBS grainflow::sph grainflow::openmp LABELS integration TIMEOUT 600)
set_tests_properties(sph_solver3d_test PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")

# Mesh walls: the STL reader, the signed distance against the built-in box, and 3-D runs
# with mesh walls bit for bit those with the built-in shapes.
grainflow_add_test(NAME sph_mesh_test SOURCES mesh_test.cpp
                   LIBS grainflow::sph grainflow::openmp LABELS integration TIMEOUT 300)
set_tests_properties(sph_mesh_test PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")

grainflow_add_test(NAME sph_determinism_test SOURCES determinism_test.cpp
                   LIBS grainflow::sph grainflow::openmp LABELS integration TIMEOUT 300)
