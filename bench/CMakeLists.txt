# Benchmarks print figures (facets/s, particle-steps/s, memory, ratios against a peer
# measured in the same run). They are never run as tests and never fail on a time.

add_executable(dic_bench dic_bench.cpp)
target_link_libraries(dic_bench PRIVATE grainflow::dic grainflow::openmp grainflow::warnings
                                        grainflow::options)

add_executable(sph_bench sph_bench.cpp)
target_link_libraries(sph_bench PRIVATE grainflow::sph grainflow::openmp grainflow::warnings
                                        grainflow::options)

add_executable(dic_tracking_bench dic_tracking_bench.cpp)
target_link_libraries(dic_tracking_bench PRIVATE grainflow::dic grainflow::openmp
                                                 grainflow::warnings grainflow::options)

add_executable(sph_run_diff sph_run_diff.cpp)
target_link_libraries(sph_run_diff PRIVATE grainflow::compare grainflow::openmp grainflow::warnings
                                           grainflow::options)

add_executable(camera_read_bench camera_read_bench.cpp)
target_link_libraries(camera_read_bench PRIVATE grainflow::dic grainflow::warnings
                                                grainflow::options)
