add_executable(dem_bench ${CMAKE_CURRENT_SOURCE_DIR}/dem_bench.cpp)
target_link_libraries(dem_bench PRIVATE benchmark::benchmark afm::afm afm_warnings)
set_target_properties(dem_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
