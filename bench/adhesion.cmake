# Adhesion chain throughput: curves per second for the full per-curve pull-off analysis
# on 2 x 2000-point curves (one core), and its ratio to parsing the same curves.
add_executable(bench_adhesion ${CMAKE_CURRENT_SOURCE_DIR}/adhesion_bench.cpp)
target_link_libraries(bench_adhesion PRIVATE benchmark::benchmark afm::afm afm_warnings fmt::fmt)
target_include_directories(bench_adhesion PRIVATE ${PROJECT_SOURCE_DIR}/libafm/src)
set_target_properties(bench_adhesion PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
