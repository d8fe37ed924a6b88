add_executable(contact_bench ${CMAKE_CURRENT_SOURCE_DIR}/contact_bench.cpp)
target_link_libraries(contact_bench PRIVATE benchmark::benchmark afm::afm GSL::gsl afm_warnings)
set_target_properties(contact_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
