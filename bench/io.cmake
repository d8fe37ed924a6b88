# bench_io: parse throughput of the native and JPK text readers, each beside a baseline
# that touches the same bytes without parsing (a memchr newline count), in the same run.
add_executable(bench_io ${CMAKE_CURRENT_SOURCE_DIR}/io_parse.cpp)
target_link_libraries(bench_io PRIVATE benchmark::benchmark afm::afm afm_warnings fmt::fmt)
target_include_directories(bench_io PRIVATE ${PROJECT_SOURCE_DIR}/libafm/src ${FAST_FLOAT_INCLUDE_DIR})
set_target_properties(bench_io PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
