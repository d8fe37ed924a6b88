# JPK archive loading: time per curve and MB/s against reading the bytes alone and
# against decompressing the zip entries alone, all in one run (bench/jpk_bench.cpp).
add_executable(bench_jpk ${CMAKE_CURRENT_SOURCE_DIR}/jpk_bench.cpp)
target_link_libraries(bench_jpk PRIVATE benchmark::benchmark afm::afm afm_warnings)
target_include_directories(bench_jpk PRIVATE ${PROJECT_SOURCE_DIR}/libafm/src)
target_compile_definitions(bench_jpk PRIVATE AFM_SHARED_DIR="${AFM_SHARED_DIR}")
set_target_properties(bench_jpk PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
