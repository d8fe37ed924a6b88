# NanoScope force-volume load time per curve and MB/s, against reading the bytes alone.
add_executable(bench_nanoscope ${CMAKE_CURRENT_SOURCE_DIR}/nanoscope_bench.cpp)
target_link_libraries(bench_nanoscope PRIVATE benchmark::benchmark afm::afm afm_warnings)
target_compile_definitions(bench_nanoscope PRIVATE AFM_SHARED_DIR="${AFM_SHARED_DIR}")
set_target_properties(bench_nanoscope PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
